# xvert_ranks: the MPI ranks a campaign's flights are spread over
# (include/xvert/ranks/world.hpp). A leaf: libc and, when Debian's Open MPI
# is installed (libopenmpi-dev), MPI; without it everything is one rank.
find_package(MPI COMPONENTS CXX QUIET)
add_library(xvert_ranks STATIC ranks.cpp)
target_include_directories(xvert_ranks PUBLIC include)
target_compile_options(xvert_ranks PRIVATE ${XVERT_WARNINGS})
if(MPI_CXX_FOUND)
  target_link_libraries(xvert_ranks PRIVATE MPI::MPI_CXX)
  target_compile_definitions(xvert_ranks PRIVATE XVERT_HAVE_MPI=1)
  message(STATUS "xvert_ranks: MPI ${MPI_CXX_VERSION} (campaigns spread over mpirun's ranks)")
else()
  target_compile_definitions(xvert_ranks PRIVATE XVERT_HAVE_MPI=0)
  message(STATUS "xvert_ranks: no MPI (libopenmpi-dev): campaigns run in one process")
endif()
