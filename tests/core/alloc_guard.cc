// The counting replacement of the global operator new/delete behind
// AllocationGuard (alloc_guard.h). Defined exactly once per test binary.
#include "tests/core/alloc_guard.h"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {

std::atomic<std::int64_t> g_allocations{0};
std::atomic<std::int64_t> g_bytes{0};
thread_local std::int64_t t_allocations = 0;  // constant-initialised: no TLS allocation

void Count(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_bytes.fetch_add(static_cast<std::int64_t>(size), std::memory_order_relaxed);
  ++t_allocations;
}

void* Allocate(std::size_t size) {
  Count(size);
  // malloc(0) may return nullptr; operator new must return a unique pointer.
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}

void* AllocateNoThrow(std::size_t size) noexcept {
  Count(size);
  return std::malloc(size == 0 ? 1 : size);
}

void* AllocateAligned(std::size_t size, std::align_val_t alignment) {
  Count(size);
  const std::size_t align = static_cast<std::size_t>(alignment);
  // aligned_alloc wants a size that is a multiple of the alignment.
  const std::size_t rounded = ((size == 0 ? 1 : size) + align - 1) / align * align;
  if (void* p = std::aligned_alloc(align, rounded)) return p;
  throw std::bad_alloc();
}

void* AllocateAlignedNoThrow(std::size_t size, std::align_val_t alignment) noexcept {
  try {
    return AllocateAligned(size, alignment);
  } catch (...) {
    return nullptr;
  }
}

}  // namespace

namespace diffctl::test {

AllocationGuard::AllocationGuard()
    : start_count_(g_allocations.load(std::memory_order_relaxed)),
      start_thread_count_(t_allocations),
      start_bytes_(g_bytes.load(std::memory_order_relaxed)) {}

int AllocationGuard::count() const {
  return static_cast<int>(g_allocations.load(std::memory_order_relaxed) - start_count_);
}

int AllocationGuard::count_this_thread() const {
  return static_cast<int>(t_allocations - start_thread_count_);
}

std::int64_t AllocationGuard::bytes() const {
  return g_bytes.load(std::memory_order_relaxed) - start_bytes_;
}

std::int64_t AllocationGuard::TotalAllocations() {
  return g_allocations.load(std::memory_order_relaxed);
}

}  // namespace diffctl::test

// Replacements ([new.delete]): every allocating form counts; every
// deallocating form frees (memory from malloc and aligned_alloc is released
// with free on glibc).
void* operator new(std::size_t size) { return Allocate(size); }
void* operator new[](std::size_t size) { return Allocate(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return AllocateNoThrow(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return AllocateNoThrow(size);
}
void* operator new(std::size_t size, std::align_val_t a) { return AllocateAligned(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) { return AllocateAligned(size, a); }
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return AllocateAlignedNoThrow(size, a);
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return AllocateAlignedNoThrow(size, a);
}

void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
