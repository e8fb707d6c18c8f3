add_library(bdem_parallel STATIC comm.cpp partition.cpp migration.cpp ghosts.cpp domain.cpp)
target_link_libraries(bdem_parallel PUBLIC bdem_core MPI::MPI_CXX METIS::METIS)
