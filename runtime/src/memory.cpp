#include "fovea/runtime/memory.hpp"

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

// A sanitizer replaces malloc with its own allocator, which ignores glibc's tunables.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define FOVEA_SANITIZER_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define FOVEA_SANITIZER_ALLOCATOR 1
#endif
#endif

namespace fovea::runtime {

AllocatorTuning keep_freed_memory() noexcept {
  AllocatorTuning t;
  t.mmap_threshold_bytes = 32L << 20;
  t.trim_threshold_bytes = 512L << 20;
#if defined(__GLIBC__) && !defined(FOVEA_SANITIZER_ALLOCATOR)
  t.applied = mallopt(M_MMAP_THRESHOLD, static_cast<int>(t.mmap_threshold_bytes)) == 1 &&
              mallopt(M_TRIM_THRESHOLD, static_cast<int>(t.trim_threshold_bytes)) == 1;
#endif
  return t;
}

}  // namespace fovea::runtime
