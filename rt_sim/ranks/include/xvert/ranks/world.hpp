// The processes a campaign's flights are spread over: the ranks of MPI when
// the program runs under an MPI launcher (mpirun) and was built with MPI,
// else this process alone (one rank).
//
// The programs that use it (xvert_batch's Monte Carlo and sweeps,
// xvert_hil_tune) are SPMD: every rank builds the same list of flights,
// flies its own contiguous block of it (Block), and the blocks are then
// exchanged (Share) so that every rank holds every result, bit for bit what
// one process would have computed alone: a flight depends only on its own
// inputs, never on where or beside what it ran. A search (the tuner's NLopt)
// then takes the same steps on every rank; only the root rank prints and
// writes files.
//
// Without MPI (not built with it, or not started by a launcher) everything
// is one rank, and MPI is never initialised.
#pragma once

#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

namespace xvert::ranks {

class World {
 public:
  // This process alone: one rank, MPI untouched.
  World() = default;
  // MPI_Init when built with MPI and an MPI launcher started the process
  // (it sets OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK); else one rank.
  // One per program, made first thing in main.
  World(int* argc, char*** argv);
  ~World();  // MPI_Finalize, if MPI_Init was called
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  int rank() const noexcept { return rank_; }
  int size() const noexcept { return size_; }
  bool root() const noexcept { return rank_ == 0; }
  // Whether this binary can use MPI at all.
  static bool BuiltWithMpi() noexcept;
  // "1 rank" or "N MPI ranks", for reports.
  const char* Describe() const noexcept { return size_ > 1 ? describe_ : "1 rank"; }

  // This rank's block [first, second) of n items: contiguous, in rank order,
  // the first n % size ranks one item more.
  std::pair<std::size_t, std::size_t> Block(std::size_t n) const noexcept;

  // items holds n elements of elem_bytes each; this rank's Block(n) is
  // filled in. Afterwards every rank holds every rank's block. Collective:
  // every rank calls it with the same n.
  void AllGather(void* items, std::size_t elem_bytes, std::size_t n) const;

 private:
  int rank_ = 0;
  int size_ = 1;
  bool initialised_ = false;
  char describe_[32] = {};
};

// Share(world, &v): World::AllGather over a vector of plain values.
template <class T>
void Share(const World& w, std::vector<T>* v) {
  static_assert(std::is_trivially_copyable_v<T>, "results are exchanged as bytes");
  w.AllGather(v->data(), sizeof(T), v->size());
}

}  // namespace xvert::ranks
