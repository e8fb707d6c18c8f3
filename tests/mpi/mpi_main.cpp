// Catch2 main for tests run under mpirun: every rank runs every test case; the exit status is
// reduced over ranks, so a failure on any rank fails the test on all of them. Test cases must
// keep their collective calls unconditional (use CHECK, not REQUIRE, before a collective) so that
// a failing rank cannot leave the others waiting.
#define CATCH_CONFIG_RUNNER
#include <mpi.h>

#include <catch2/catch.hpp>
#include <cstdio>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  Catch::Session session;
  int rc = session.applyCommandLine(argc, argv);
  if (rc == 0) rc = session.run();
  int worst = rc;
  MPI_Allreduce(&rc, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0 && worst != 0) std::fprintf(stderr, "mpi test: failed on at least one rank (status %d)\n", worst);
  MPI_Finalize();
  return worst != 0 ? 1 : 0;
}
