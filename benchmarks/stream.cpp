/// \file stream.cpp
/// bdem_stream: the memory bandwidth one core gets, by a STREAM-style triad (McCalpin's STREAM,
/// https://www.cs.virginia.edu/stream/): a[i] = b[i] + s c[i] over three arrays far larger than
/// any cache, the best of R repetitions. Bytes are counted as STREAM does, 24 per element (two
/// reads and one write; the write-allocate read of a is not counted). The bound bdem's step loop
/// is set against in benchmarks/RESULTS.md ("Memory bandwidth").
///
/// Usage: bdem_stream [MIB_PER_ARRAY] [REPEAT]   (default 256 MiB per array, 10 repetitions)
/// Prints one line: triad GB/s (1e9 bytes per second), and copy (a[i] = b[i], 16 B an element).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  const double mib = argc > 1 ? std::atof(argv[1]) : 256.0;
  const int repeat = argc > 2 ? std::atoi(argv[2]) : 10;
  if (!(mib > 0) || repeat < 1) {
    std::fprintf(stderr, "usage: bdem_stream [MIB_PER_ARRAY > 0] [REPEAT >= 1]\n");
    return 2;
  }
  const auto n = static_cast<std::size_t>(mib * 1024.0 * 1024.0 / sizeof(double));
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  const double s = 3.0;
  using clock = std::chrono::steady_clock;
  double best_triad = 1e300, best_copy = 1e300;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = clock::now();
    for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
    auto t1 = clock::now();
    best_triad = std::min(best_triad, std::chrono::duration<double>(t1 - t0).count());
    t0 = clock::now();
    for (std::size_t i = 0; i < n; ++i) c[i] = a[i];
    t1 = clock::now();
    best_copy = std::min(best_copy, std::chrono::duration<double>(t1 - t0).count());
  }
  // Use the results, so that the loops are not optimised away.
  double check = 0;
  for (std::size_t i = 0; i < n; i += 4096) check += a[i] + c[i];
  fmt::print("bdem_stream: {} MiB per array, best of {}: triad {:.2f} GB/s, copy {:.2f} GB/s (check {:.6g})\n", mib,
             repeat, 24.0 * static_cast<double>(n) / best_triad / 1e9, 16.0 * static_cast<double>(n) / best_copy / 1e9,
             check);
  return 0;
}
