// Test support: counts heap allocations made by the current thread, to prove
// that a real-time step allocates nothing (the Drake "no allocation" guard).
//
//   xvert::test_support::AllocationCounter guard;
//   loop.Step();
//   EXPECT_EQ(guard.allocations(), 0u);
//
// Link the object library xvert_alloc_counter into the test executable (not
// into production code): its alloc_counter.cpp replaces
//   - every global operator new / new[] / delete / delete[] (plain, sized,
//     aligned, nothrow), and
//   - malloc, calloc, realloc, free, aligned_alloc, posix_memalign, memalign,
//     valloc, pvalloc (ELF interposition in the executable; each forwards to
//     glibc's own __libc_* entry point, so memory from either side may be
//     freed by the other, as before),
// with versions that count a call when a counter is live on the calling
// thread. What it does not see: mmap/brk/sbrk called directly, allocations
// made by other threads on this thread's behalf (a DDS writer thread, a
// logger), and memory obtained inside glibc without going through its public
// malloc symbol (e.g. internal buffers of a few libc functions,
// reallocarray). Do not combine with a sanitizer (ASan replaces malloc too)
// or define XVERT_ALLOC_COUNTER_NO_MALLOC_HOOK to count operator new/delete
// only; malloc_hooked() says which build is in force.
#pragma once

#include <cstdint>

namespace xvert::test_support {

class AllocationCounter {
 public:
  // Starts counting on the calling thread. Counters nest; each sees the
  // calls made during its own lifetime.
  AllocationCounter();
  // Stops counting (unless an enclosing counter is still live).
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  // Allocation calls (operator new of any form, malloc, calloc, realloc
  // to a non-zero size, the aligned C allocators) on this thread since
  // construction, including failed ones. Call from the constructing thread.
  std::uint64_t allocations() const;
  // Release calls (operator delete of any form, free, realloc to size 0) of
  // non-null pointers on this thread since construction. A realloc that
  // moves the block counts as an allocation only.
  std::uint64_t deallocations() const;

  // True if the C allocation functions are counted too (see the file comment).
  static bool malloc_hooked();

 private:
  std::uint64_t start_allocations_;
  std::uint64_t start_deallocations_;
};

}  // namespace xvert::test_support
