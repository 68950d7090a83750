#pragma once
// Counts heap allocations made while a guard is alive, to prove that update() never
// allocates. operator new is replaced, and so is malloc (Eigen allocates with malloc) except
// under a sanitizer, which owns malloc itself.

#include <atomic>
#include <cstddef>

namespace pamctl::test {

/// Allocations counted since the program started (only while counting is on).
std::size_t allocations() noexcept;

/// Counts allocations on all threads while alive.
class CountAllocations {
 public:
  CountAllocations() noexcept;
  ~CountAllocations();
  /// Allocations since construction.
  std::size_t count() const noexcept;

 private:
  std::size_t start_;
};

}  // namespace pamctl::test
