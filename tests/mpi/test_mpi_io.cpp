// Parallel I/O at several rank counts: the global-order redistribution against a serial sort,
// HDF5 tables written in blocks by every rank and read back whole, and the table checksum.
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "io/global_order.hpp"
#include "io/h5.hpp"
#include "parallel/comm.hpp"
#include "parallel/redistribute.hpp"

using namespace bdem;

namespace {
struct Row {
  std::uint64_t id;
  double value;
};

/// The same 2,000 rows on every rank (sparse, shuffled ids), dealt to the ranks at random.
std::vector<Row> all_rows() {
  std::mt19937_64 rng(42);
  std::vector<Row> rows;
  std::uint64_t id = 5;
  for (int k = 0; k < 2000; ++k) {
    id += 1 + rng() % 7;
    rows.push_back({id, std::ldexp(static_cast<double>(rng() >> 11), -53)});
  }
  std::shuffle(rows.begin(), rows.end(), rng);
  return rows;
}

std::vector<Row> my_share(const std::vector<Row>& rows, const Comm& comm) {
  std::vector<Row> mine;
  std::mt19937_64 deal(7);
  for (const auto& r : rows)
    if (static_cast<int>(deal() % static_cast<unsigned>(comm.size())) == comm.rank()) mine.push_back(r);
  return mine;
}

std::string tmp_file(const Comm& comm, const std::string& name) {
  std::string dir = BDEM_TEST_TMP "/mpi_io_np" + std::to_string(comm.size());
  if (comm.root()) std::filesystem::create_directories(dir);
  comm.barrier();
  return dir + "/" + name;
}
}  // namespace

TEST_CASE("to_global_order gives every rank a block of the sorted table, tiling it", "[mpi][io]") {
  const Comm comm;
  const auto rows = all_rows();
  const auto b = to_global_order(
      my_share(rows, comm), comm, [](const Row& r) { return r.id; },
      [](const Row& x, const Row& y) { return x.id < y.id; });
  CHECK(b.total == rows.size());
  auto sorted = rows;
  std::sort(sorted.begin(), sorted.end(), [](const Row& x, const Row& y) { return x.id < y.id; });
  bool same = b.offset + b.rows.size() <= sorted.size();
  for (std::size_t k = 0; same && k < b.rows.size(); ++k)
    same = b.rows[k].id == sorted[b.offset + k].id && b.rows[k].value == sorted[b.offset + k].value;
  CHECK(same);
  // The blocks tile [0, total): each starts where the previous rank's ends.
  std::uint64_t end = b.offset + b.rows.size(), prev_end = 0;
  MPI_Exscan(&end, &prev_end, 1, MPI_UINT64_T, MPI_MAX, comm.raw());
  if (comm.root()) prev_end = 0;
  CHECK(prev_end == b.offset);
}

TEST_CASE("an HDF5 table written in blocks by every rank reads back whole, and a flipped byte is found", "[mpi][io]") {
  const Comm comm;
  const auto rows = all_rows();
  const auto b = to_global_order(
      my_share(rows, comm), comm, [](const Row& r) { return r.id; },
      [](const Row& x, const Row& y) { return x.id < y.id; });
  std::vector<std::int64_t> ids;
  std::vector<double> pairs;  // a two-column table: value, -value
  for (const auto& r : b.rows) {
    ids.push_back(static_cast<std::int64_t>(r.id));
    pairs.insert(pairs.end(), {r.value, -r.value});
  }
  const std::string path = tmp_file(comm, "table.h5");
  {
    auto f = h5::File::create(path, comm);
    f.group("/t");
    f.write_rows("/t/id", ids.data(), ids.size(), b.offset, b.total);
    f.write_rows("/t/pairs", pairs.data(), ids.size(), b.offset, b.total, 2);
    f.write_rows<double>("/t/empty", nullptr, 0, 0, 0, 3);
    f.attr("note", std::string("bdem test"));
    f.close();
  }
  auto sorted = rows;
  std::sort(sorted.begin(), sorted.end(), [](const Row& x, const Row& y) { return x.id < y.id; });
  std::uint64_t offset_pairs = 0;
  {
    auto f = h5::File::open(path, comm);
    std::vector<std::uint64_t> dims;
    const auto id = f.read<std::int64_t>("/t/id", &dims);
    CHECK(dims == std::vector<std::uint64_t>{rows.size()});
    const auto pr = f.read<double>("/t/pairs", &dims);
    CHECK(dims == std::vector<std::uint64_t>{rows.size(), 2});
    bool same = id.size() == sorted.size() && pr.size() == 2 * sorted.size();
    for (std::size_t k = 0; same && k < sorted.size(); ++k)
      same = id[k] == static_cast<std::int64_t>(sorted[k].id) && pr[2 * k] == sorted[k].value &&
             pr[2 * k + 1] == -sorted[k].value;
    CHECK(same);
    CHECK(f.read<double>("/t/empty", &dims).empty());
    CHECK(dims == std::vector<std::uint64_t>{0, 3});
    CHECK(f.attr_string("note") == "bdem test");
  }
  comm.barrier();
  // Flip one bit of a stored value (rank 0 edits the file) and read again: the checksum fails.
  if (comm.root()) {
    std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(io)), std::istreambuf_iterator<char>());
    double v = sorted[1000].value;
    std::string pattern(reinterpret_cast<const char*>(&v), sizeof v);
    offset_pairs = bytes.find(pattern);
    if (offset_pairs != std::string::npos) {
      io.seekp(static_cast<std::streamoff>(offset_pairs));
      const char c = static_cast<char>(bytes[offset_pairs] ^ 0x01);
      io.write(&c, 1);
    }
  }
  MPI_Bcast(&offset_pairs, 1, MPI_UINT64_T, 0, comm.raw());
  CHECK(offset_pairs != std::string::npos);
  comm.barrier();
  bool caught = false;
  try {
    auto f = h5::File::open(path, comm);
    (void)f.read<double>("/t/pairs");
  } catch (const h5::Error& e) {
    caught = std::string(e.what()).find("fails its checksum") != std::string::npos;
  }
  CHECK(caught);
}
