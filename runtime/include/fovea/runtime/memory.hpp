#pragma once
// Process-wide allocator settings for programs that stream frames.
//
// A frame in flight is a few buffers of 0.1-0.4 MB (images, an encoded range frame, a decoded
// one), allocated and freed at 25-50 Hz on several threads. glibc serves blocks that large with
// mmap (and returns freed heap tops to the kernel), so every frame faults its pages in afresh:
// on a virtual machine that costs about 2 ms per 0.37 MB range frame encoded, ten times the
// encoding itself, and it was most of the network interface's time in Table 3
// (docs/protocol.md). Keeping freed memory in the process makes the steady state fault-free.

namespace fovea::runtime {

/// What keep_freed_memory() did.
struct AllocatorTuning {
  bool applied = false;           ///< false: not glibc, or mallopt refused
  long mmap_threshold_bytes = 0;  ///< blocks below this come from the heap (reused once freed)
  long trim_threshold_bytes = 0;  ///< free memory kept at the heap's top before returning it
};

/// Raises glibc's mmap and trim thresholds (32 MiB, glibc's largest, and 512 MiB) so buffers of
/// streamed frames are reused from the heap instead of mapped, faulted in and unmapped per frame.
/// Call once, early in main, before threads start. Resident memory then stays at its high-water
/// mark (a few tens of MB for fovea's programs) instead of shrinking between frames. A no-op
/// returning applied = false where the C library is not glibc or a sanitizer's allocator replaces it.
AllocatorTuning keep_freed_memory() noexcept;

}  // namespace fovea::runtime
