add_library(bdem_parallel STATIC comm.cpp partition.cpp migration.cpp ghosts.cpp domain.cpp)
# comm.hpp includes mpi.h; METIS is used in partition.cpp alone.
target_link_libraries(bdem_parallel PUBLIC bdem_core MPI::MPI_CXX PRIVATE METIS::METIS)
