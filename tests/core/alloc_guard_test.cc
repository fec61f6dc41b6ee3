// Self-test of AllocationGuard (tests/core/alloc_guard.h): it must see the
// allocations it is meant to catch, or a "never allocates" test proves nothing.
#include "tests/core/alloc_guard.h"

#include <gtest/gtest.h>

#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

namespace diffctl::test {
namespace {

// Keeps the compiler from eliding a new/delete pair (allowed since C++14).
void* volatile g_sink = nullptr;

struct alignas(64) OverAligned {
  double value[8];
};

TEST(AllocationGuardTest, CountsNothingWithoutAllocation) {
  AllocationGuard guard;
  int sum = 0;
  for (int i = 0; i < 100; ++i) sum += i;
  g_sink = &sum;
  EXPECT_EQ(guard.count(), 0);
  EXPECT_EQ(guard.count_this_thread(), 0);
  EXPECT_EQ(guard.bytes(), 0);
}

TEST(AllocationGuardTest, CountsEveryFormOfNew) {
  AllocationGuard guard;
  auto* one = new int(1);
  g_sink = one;
  delete one;
  auto* many = new int[10];
  g_sink = many;
  delete[] many;
  auto* nothrow = new (std::nothrow) int(2);
  g_sink = nothrow;
  delete nothrow;
  auto* aligned = new OverAligned();
  g_sink = aligned;
  delete aligned;
  auto* aligned_many = new OverAligned[3];
  g_sink = aligned_many;
  delete[] aligned_many;
  const int count = guard.count();
  EXPECT_EQ(count, 5);
  EXPECT_EQ(guard.count_this_thread(), 5);
  // 4 + 40 + 4 + 64 + 3·64 bytes, plus whatever the array cookies add (none
  // for trivially destructible types with the Itanium ABI).
  EXPECT_GE(guard.bytes(), 4 + 40 + 4 + 64 + 192);
}

TEST(AllocationGuardTest, CountsLibraryAllocations) {
  AllocationGuard guard;
  std::vector<double> v(1000, 1.0);
  g_sink = v.data();
  std::string s(200, 'x');  // beyond any small-string buffer
  g_sink = s.data();
  EXPECT_GE(guard.count(), 2);
}

TEST(AllocationGuardTest, GuardsNestAndSeeOtherThreads) {
  AllocationGuard outer;
  std::unique_ptr<int> a = std::make_unique<int>(1);
  g_sink = a.get();
  AllocationGuard inner;
  std::thread worker([] {
    std::unique_ptr<int> b = std::make_unique<int>(2);
    g_sink = b.get();
  });
  worker.join();
  const int inner_count = inner.count();
  const int inner_thread = inner.count_this_thread();
  const int outer_count = outer.count();
  // The worker's allocation is seen by count(); std::thread itself may
  // allocate its state on this thread, so only lower bounds hold here.
  EXPECT_GE(inner_count, 1);
  EXPECT_GE(outer_count, inner_count + 1);
  EXPECT_LE(inner_thread, inner_count - 1);
}

}  // namespace
}  // namespace diffctl::test
