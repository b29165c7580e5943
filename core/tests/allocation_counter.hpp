// Counts heap allocations while `g_count_allocations` is set, so a test can assert that a hot
// path (BatchSolver::run, the Doppler estimators) never allocates. It replaces the global
// operator new/delete, so include it from exactly one source file of a test binary.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

inline std::atomic<bool> g_count_allocations{false};
inline std::atomic<int> g_allocations{0};

// malloc/free pair on purpose (a counting replacement of the global operators); GCC cannot see
// that the replaced operator new is the malloc below.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (g_count_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#pragma GCC diagnostic pop
