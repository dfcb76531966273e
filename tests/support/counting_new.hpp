#pragma once
// Counts heap allocations through the global operator new, for the "no allocation per frame"
// tests. Include it in exactly ONE source file of a test binary: it replaces that binary's
// global operator new and delete (counting changes nothing else). Buffers OpenCV allocates with
// cv::fastMalloc do not pass through operator new: tests check those by their data pointers.

#include <atomic>
#include <cstdlib>
#include <new>

/// Heap allocations through operator new since the binary started.
inline std::atomic<std::size_t> g_allocations{0};

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
