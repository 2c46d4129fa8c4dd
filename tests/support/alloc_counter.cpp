// Counting replacements of the global allocation functions; see
// alloc_counter.hpp for what is and is not caught.
#include "alloc_counter.hpp"

#include <malloc.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

// glibc's own allocator entry points (exported by libc.so.6 since 2.2.5 and
// still present after the removal of the malloc hooks in 2.34). Forwarding
// to them rather than to dlsym(RTLD_NEXT, "malloc") needs no allocation and
// no lazy initialisation.
extern "C" {
void* __libc_malloc(std::size_t size);
void __libc_free(void* ptr);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
}

namespace {

// Plain data, constant-initialised, trivially destructible: no TLS
// initialisation function, so reading it can never itself allocate.
// initial-exec: a fixed offset from the thread pointer (the object is linked
// into the executable), never __tls_get_addr.
struct ThreadCounts {
  std::uint64_t allocations;
  std::uint64_t deallocations;
  int depth;
};
constinit thread_local ThreadCounts t_counts [[gnu::tls_model("initial-exec")]] = {0, 0, 0};

inline void CountAllocation() {
  if (t_counts.depth > 0) ++t_counts.allocations;
}
inline void CountDeallocation(const void* ptr) {
  if (ptr != nullptr && t_counts.depth > 0) ++t_counts.deallocations;
}

bool IsPowerOfTwo(std::size_t x) { return x != 0 && (x & (x - 1)) == 0; }

// operator new's contract: retry through the new-handler, else throw.
void* NewOrThrow(std::size_t size) {
  CountAllocation();
  if (size == 0) size = 1;
  for (;;) {
    if (void* p = __libc_malloc(size)) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

void* AlignedNewOrThrow(std::size_t size, std::align_val_t align) {
  CountAllocation();
  if (size == 0) size = 1;
  for (;;) {
    if (void* p = __libc_memalign(static_cast<std::size_t>(align), size)) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

void Delete(void* ptr) {
  CountDeallocation(ptr);
  __libc_free(ptr);
}

}  // namespace

namespace xvert::test_support {

AllocationCounter::AllocationCounter()
    : start_allocations_(t_counts.allocations), start_deallocations_(t_counts.deallocations) {
  ++t_counts.depth;
}

AllocationCounter::~AllocationCounter() { --t_counts.depth; }

std::uint64_t AllocationCounter::allocations() const { return t_counts.allocations - start_allocations_; }

std::uint64_t AllocationCounter::deallocations() const { return t_counts.deallocations - start_deallocations_; }

bool AllocationCounter::malloc_hooked() {
#ifdef XVERT_ALLOC_COUNTER_NO_MALLOC_HOOK
  return false;
#else
  return true;
#endif
}

}  // namespace xvert::test_support

// ---- Replaceable global allocation functions ([new.delete]) ----

void* operator new(std::size_t size) { return NewOrThrow(size); }
void* operator new[](std::size_t size) { return NewOrThrow(size); }
void* operator new(std::size_t size, std::align_val_t align) { return AlignedNewOrThrow(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return AlignedNewOrThrow(size, align); }

void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return NewOrThrow(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return NewOrThrow(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
  try {
    return AlignedNewOrThrow(size, align);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
  try {
    return AlignedNewOrThrow(size, align);
  } catch (...) {
    return nullptr;
  }
}

void operator delete(void* ptr) noexcept { Delete(ptr); }
void operator delete[](void* ptr) noexcept { Delete(ptr); }
void operator delete(void* ptr, std::size_t) noexcept { Delete(ptr); }
void operator delete[](void* ptr, std::size_t) noexcept { Delete(ptr); }
void operator delete(void* ptr, std::align_val_t) noexcept { Delete(ptr); }
void operator delete[](void* ptr, std::align_val_t) noexcept { Delete(ptr); }
void operator delete(void* ptr, std::size_t, std::align_val_t) noexcept { Delete(ptr); }
void operator delete[](void* ptr, std::size_t, std::align_val_t) noexcept { Delete(ptr); }
void operator delete(void* ptr, const std::nothrow_t&) noexcept { Delete(ptr); }
void operator delete[](void* ptr, const std::nothrow_t&) noexcept { Delete(ptr); }
void operator delete(void* ptr, std::align_val_t, const std::nothrow_t&) noexcept { Delete(ptr); }
void operator delete[](void* ptr, std::align_val_t, const std::nothrow_t&) noexcept { Delete(ptr); }

// ---- C allocation functions, interposed in the executable ----
// glibc supports replacing these by ELF interposition (manual, "Replacing
// malloc"): malloc, free, calloc and realloc at least; the aligned ones are
// replaced too so that they are counted. All forward to glibc's allocator, so
// malloc_usable_size, mallinfo and blocks allocated before main keep
// working.

#ifndef XVERT_ALLOC_COUNTER_NO_MALLOC_HOOK
extern "C" {

void* malloc(std::size_t size) noexcept {
  CountAllocation();
  return __libc_malloc(size);
}

void free(void* ptr) noexcept { Delete(ptr); }

void* calloc(std::size_t count, std::size_t size) noexcept {
  CountAllocation();
  return __libc_calloc(count, size);
}

void* realloc(void* ptr, std::size_t size) noexcept {
  if (size == 0 && ptr != nullptr) {
    CountDeallocation(ptr);  // glibc frees and returns NULL
  } else {
    CountAllocation();
  }
  return __libc_realloc(ptr, size);
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  CountAllocation();
  return __libc_memalign(alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  CountAllocation();
  if (!IsPowerOfTwo(alignment)) {
    errno = EINVAL;
    return nullptr;
  }
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  CountAllocation();
  if (!IsPowerOfTwo(alignment) || alignment % sizeof(void*) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

void* valloc(std::size_t size) noexcept {
  CountAllocation();
  return __libc_valloc(size);
}

void* pvalloc(std::size_t size) noexcept {
  CountAllocation();
  return __libc_pvalloc(size);
}

}  // extern "C"
#endif
