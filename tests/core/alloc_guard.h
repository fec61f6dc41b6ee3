// AllocationGuard: counts heap allocations made through the global operator
// new (every form: plain, array, nothrow, aligned) while it is alive, for tests
// that a real-time path (validation, one control cycle, ...) never allocates.
// The Drake habit (`test::LimitMalloc`), in its simplest form.
//
//   {
//     diffctl::test::AllocationGuard guard;
//     ValidateCommand(command, params, &why);
//     EXPECT_EQ(guard.count(), 0);
//   }
//
// How it works: tests/core/alloc_guard.cc replaces the global operator
// new/delete (once per binary) with versions that forward to malloc/free and
// bump two counters: one for the whole process and one for the calling
// thread. A guard remembers both at construction; count() and
// count_this_thread() are the differences since then. Guards nest; they are
// cheap (two loads); the counters are lock-free.
//
// Scope and limits:
// - Counts operator new only: std::string, std::vector, std::function,
//   make_shared, ... Direct malloc/calloc/realloc calls are NOT seen: C
//   code, glibc's printf internals, and Eigen's dynamic-size matrices
//   (Eigen allocates with std::malloc). Fixed-size Eigen types never allocate.
// - count() sees every thread: any allocation anywhere in the process while
//   the guard lives is counted. Use count_this_thread() when the test has
//   other threads that may legitimately allocate.
// - gtest's EXPECT_* macros allocate when they fail (message text), so read
//   count() into a local before asserting on anything else.
//
// Using it from another test binary (e.g. tests/runtime): that binary needs
// the replacement operators exactly once. Add a one-line source file to the
// folder, `#include "tests/core/alloc_guard.cc"`, and include this header.
// Do not add a second replacement to tests/core: the core binary already has
// one.
#pragma once

#include <cstdint>

namespace diffctl::test {

class AllocationGuard {
 public:
  AllocationGuard();
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;

  /// Allocations (calls to any global operator new) on any thread since construction.
  int count() const;
  /// Allocations on the thread that calls this, since construction. Only
  /// meaningful when called on the thread that constructed the guard.
  int count_this_thread() const;
  /// Bytes requested by those allocations, on any thread.
  std::int64_t bytes() const;

  /// Process totals since start-up (for diagnostics).
  static std::int64_t TotalAllocations();

 private:
  std::int64_t start_count_;
  std::int64_t start_thread_count_;
  std::int64_t start_bytes_;
};

}  // namespace diffctl::test
