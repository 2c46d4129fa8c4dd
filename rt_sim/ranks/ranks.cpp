#include "xvert/ranks/world.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#if XVERT_HAVE_MPI
#include <mpi.h>
#endif

namespace xvert::ranks {

namespace {

// Rank r's block of n items among s ranks (World::Block).
std::pair<std::size_t, std::size_t> BlockOf(std::size_t r, std::size_t s, std::size_t n) {
  const std::size_t base = n / s, extra = n % s;
  const std::size_t first = r * base + (r < extra ? r : extra);
  return {first, first + base + (r < extra ? 1 : 0)};
}

bool UnderLauncher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

}  // namespace

bool World::BuiltWithMpi() noexcept { return XVERT_HAVE_MPI != 0; }

World::World(int* argc, char*** argv) {
#if XVERT_HAVE_MPI
  if (!UnderLauncher()) return;
  int provided = 0;
  // Threads fly flights inside a rank; only the main thread calls MPI.
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    throw std::runtime_error("MPI_Init_thread failed");
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  std::snprintf(describe_, sizeof describe_, "%d MPI ranks", size_);
#else
  (void)argc;
  (void)argv;
  (void)UnderLauncher;
#endif
}

World::~World() {
#if XVERT_HAVE_MPI
  if (initialised_) MPI_Finalize();
#endif
}

std::pair<std::size_t, std::size_t> World::Block(std::size_t n) const noexcept {
  return BlockOf(static_cast<std::size_t>(rank_), static_cast<std::size_t>(size_), n);
}

void World::AllGather(void* items, std::size_t elem_bytes, std::size_t n) const {
  if (size_ <= 1) return;
#if XVERT_HAVE_MPI
  std::vector<int> counts(static_cast<std::size_t>(size_)), displs(static_cast<std::size_t>(size_));
  if (n * elem_bytes > static_cast<std::size_t>(INT32_MAX))
    throw std::runtime_error("World::AllGather: more than 2 GiB of results");
  for (std::size_t r = 0; r < counts.size(); ++r) {
    const auto [first, end] = BlockOf(r, counts.size(), n);
    counts[r] = static_cast<int>((end - first) * elem_bytes);
    displs[r] = static_cast<int>(first * elem_bytes);
  }
  if (MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, items, counts.data(), displs.data(), MPI_BYTE,
                     MPI_COMM_WORLD) != MPI_SUCCESS)
    throw std::runtime_error("MPI_Allgatherv failed");
#else
  (void)items;
  (void)elem_bytes;
  (void)n;
#endif
}

}  // namespace xvert::ranks
