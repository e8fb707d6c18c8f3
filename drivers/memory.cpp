#include "drivers/memory.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/bond_store.hpp"
#include "core/contact_store.hpp"
#include "core/particle_store.hpp"

namespace bdem {

namespace {

constexpr double kMiB = 1024.0 * 1024.0;

// Bytes of the engine's stores (core/particle_store.hpp, core/contact_store.hpp,
// core/bond_store.hpp), per disk, pair-table row and bond.
/// ParticleStore: its columns (core/particle_fields.hpp).
constexpr double kDiskBytes = field_bytes(0);
/// A pair-table row: its shear history, flags, two local indices, fn, fs and the force on j, and
/// its two entries of the adjacency; with rolling resistance also its rolling history and moment.
constexpr double kRowBytes =
    sizeof(double) + sizeof(std::uint8_t) + 2 * sizeof(Index) + 4 * sizeof(double) + 2 * sizeof(std::uint32_t);
constexpr double kRollingRowBytes = 2 * sizeof(double);
/// A bond of the registry: its key and its state.
constexpr double kBondBytes = sizeof(PairKey) + sizeof(BreakMode);
/// A checkpoint's row of the pair history on its way to global order: its history, fn and fs.
constexpr double kHistoryBytes = sizeof(ContactStore::HistoryRow) + 2 * sizeof(double);

/// MPI, the libraries and the code: 22.0 MiB for a 100-disk run on one rank, 40.6 MiB on two
/// (benchmarks/RESULTS.md, "Memory"), 28 MiB for a 2,000-disk specimen's generation; rounded up.
constexpr double kFixedPerRank = 30 * kMiB;
/// Rows of the pair table per disk at the default skin (0.2 r_min): 2.18 in a dense packing at
/// rest (benchmarks/RESULTS.md, "Memory"); more under a high confining stress.
constexpr double kRowsPerDisk = 2.6;
/// Bonds ever formed, per disk: 1.72 with every contact of a dense packing bonded.
constexpr double kBondsPerDisk = 2.0;
/// Contacts with a history (touching, or bonded), per disk.
constexpr double kHistoryPerDisk = 2.0;

/// Pair-table rows per disk for the scene's skin: the default's, scaled by the area of the ring
/// the skin adds around a disk of mean diameter d (pairs closer than d + skin), and never more
/// than every other disk.
double rows_per_disk(const Scene& s, double d_mean, double r_min, double n) {
  const double s0 = 0.2 * r_min, skin = s.model.skin;
  double rows = kRowsPerDisk;
  if (skin > s0 && d_mean > 0) {
    const double ring0 = std::pow(d_mean + s0, 2) - d_mean * d_mean;
    const double ring = std::pow(d_mean + skin, 2) - d_mean * d_mean;
    rows = std::max(rows, kRowsPerDisk * ring / ring0);
  }
  return std::min(rows, 0.5 * std::max(n - 1.0, 0.0) + 1.0);
}

/// The engine of one rank holding `n` owned disks and `ghosts` ghost copies.
double engine_bytes(double n, double ghosts, double rows, bool bonds, bool rolling) {
  const double row = kRowBytes + (rolling ? kRollingRowBytes : 0.0);
  return kDiskBytes * (n + ghosts) + row * rows * (n + ghosts) + (bonds ? kBondBytes * kBondsPerDisk * n : 0.0);
}

/// A checkpoint's buffers on one rank holding `n` disks: its particle records and pair history
/// in global order, and the file's columns of the records.
double checkpoint_bytes(double n, bool bonds) {
  const double records = sizeof(ParticleRecord) * n + kHistoryBytes * kHistoryPerDisk * n;
  const double columns = static_cast<double>(field_bytes(kCheckpoint)) * n;
  return records + columns + (bonds ? 24.0 * kBondsPerDisk * n : 0.0);
}

}  // namespace

MemoryEstimate estimate_memory(const Scene& s, int ranks) {
  MemoryEstimate e;
  e.ranks = std::max(ranks, 1);
  const double N = static_cast<double>(s.particle_count());
  const double R = e.ranks;
  const double n = std::ceil(N / R);
  // Mean diameter and smallest radius (a specimen's from its grading).
  double d_mean = 0, r_min = 0;
  if (s.specimen) {
    d_mean = 0.5 * (s.specimen->d_min + s.specimen->d_max);
    r_min = 0.5 * s.specimen->d_min;
  } else if (!s.particles.empty()) {
    r_min = s.particles.front().r;
    for (const auto& p : s.particles) {
      d_mean += 2.0 * p.r;
      r_min = std::min(r_min, p.r);
    }
    d_mean /= N;
  }
  const double rows = rows_per_disk(s, d_mean, r_min, N);
  const double ghosts = e.ranks > 1 ? std::min(N - n, 5.0 * std::sqrt(n)) : 0.0;
  const double spec = sizeof(ParticleSpec);

  struct Phase {
    const char* name;
    double bytes;
  };
  std::vector<Phase> phases;
  // Every rank holds the scene's whole list of disks until the engine holds its own: reading it
  // (the list, grown by doubling, its lines and the checks' indices) and setting up (the list,
  // a copy of the centres for the partition, and the rank's own disks).
  const double setup = (spec + 16.0) * N + kDiskBytes * n;
  if (!s.specimen) {
    phases.push_back({"reading the scene", (2.0 * spec + 48.0) * N});
    phases.push_back({"the set-up", setup});
  } else if (s.specimen->method == SpecimenMethod::Undercompaction) {
    // Every rank generates the whole specimen with an engine of its own, and keeps a copy of it
    // while the last layer is compacted (drivers/specimen.cpp: a jammed layer starts again).
    phases.push_back({"the generation", 2.0 * engine_bytes(N, 0, rows, false, false) + (spec + 8.0) * N});
    phases.push_back({"the set-up", setup});
  } else {
    // Every rank places every disk (radii, order, centres and the list), then grows its own.
    phases.push_back({"the generation", (6.0 * sizeof(double) + spec) * N});
    phases.push_back({"the set-up", setup + 8.0 * N});
  }
  // On several ranks disks migrate between them at a re-partition, their records in send and
  // receive buffers.
  const double migration = e.ranks > 1 ? static_cast<double>(sizeof(ParticleRecord)) * n : 0.0;
  bool rolling = s.model.material.rolling();
  for (const auto& g : s.stages) rolling = rolling || g.rolling_friction > 0;
  double run =
      engine_bytes(n, ghosts, rows, s.bonds_possible, rolling) + checkpoint_bytes(n, s.bonds_possible) + migration;
  if (s.specimen && s.specimen->method == SpecimenMethod::Expansion) run += 8.0 * N;                // the full radii
  if (s.snapshot_every > 0 || s.snapshot_stage_end || !s.snapshot_strains.empty()) run += 8.0 * N;  // every id
  phases.push_back({"the run", run});
  const auto peak =
      std::max_element(phases.begin(), phases.end(), [](const Phase& a, const Phase& b) { return a.bytes < b.bytes; });
  e.per_rank = kFixedPerRank + peak->bytes;
  e.total = R * e.per_rank;
  e.phase = peak->name;
  return e;
}

std::string format_bytes(double bytes) {
  if (bytes < 10.0 * 1024.0 * kMiB) return fmt::format("{:.0f} MiB", bytes / kMiB);
  return fmt::format("{:.1f} GiB", bytes / (1024.0 * kMiB));
}

namespace {

/// A figure of /proc/meminfo (kB), or -1.
double meminfo(const std::string& key) {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) != 0) continue;
    std::istringstream ss(line.substr(key.size() + 1));
    double kb = -1;
    ss >> kb;
    return kb >= 0 ? kb * 1024.0 : -1.0;
  }
  return -1.0;
}

/// A number of bytes in a file (a cgroup's limit or usage), or -1 ("max", absent, unreadable).
double bytes_in(const std::string& path) {
  std::ifstream in(path);
  std::string text;
  if (!(in >> text) || text == "max") return -1.0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && v >= 0 ? v : -1.0;
}

/// What the process's cgroup still allows (limit - usage), bytes, or -1 without a limit.
double cgroup_room() {
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  double room = -1.0;
  while (std::getline(in, line)) {
    // "0::/path" (cgroup v2) or "N:memory:/path" (v1)
    const auto a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    double limit = -1, usage = -1;
    if (controllers.empty()) {
      limit = bytes_in("/sys/fs/cgroup" + path + "/memory.max");
      usage = bytes_in("/sys/fs/cgroup" + path + "/memory.current");
    } else if (("," + controllers + ",").find(",memory,") != std::string::npos) {
      limit = bytes_in("/sys/fs/cgroup/memory" + path + "/memory.limit_in_bytes");
      usage = bytes_in("/sys/fs/cgroup/memory" + path + "/memory.usage_in_bytes");
      if (limit > 1e18) limit = -1;  // v1 writes "no limit" as a huge number
    }
    if (limit >= 0) {
      const double r = std::max(0.0, limit - std::max(usage, 0.0));
      room = room < 0 ? r : std::min(room, r);
    }
  }
  return room;
}

}  // namespace

const char* MemoryLimit::source_name() const {
  switch (source) {
    case Source::Variable:
      return "BDEM_MEMORY_LIMIT";
    case Source::MemAvailable:
      return "MemAvailable in /proc/meminfo";
    case Source::Cgroup:
      return "the memory limit of this job's cgroup";
    case Source::Sysconf:
      return "the available pages (sysconf)";
  }
  return "";
}

std::optional<MemoryLimit> available_memory() {
  if (const char* env = std::getenv("BDEM_MEMORY_LIMIT"); env && *env) {
    const std::string text = env;
    if (text == "none") return std::nullopt;
    char* end = nullptr;
    double v = std::strtod(text.c_str(), &end);
    std::string unit = end ? std::string(end) : std::string();
    double scale = 1.0;
    if (unit.size() == 1) {
      const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(unit[0])));
      scale = u == 'K' ? 1024.0 : u == 'M' ? kMiB : u == 'G' ? 1024.0 * kMiB : u == 'T' ? 1024.0 * 1024.0 * kMiB : 0.0;
      unit.clear();
    }
    if (end == text.c_str() || !unit.empty() || !(scale > 0) || !(v >= 0) || !std::isfinite(v))
      throw SceneError(fmt::format(
          "BDEM_MEMORY_LIMIT={}: expected a number of bytes, with an optional K, M, G or T (e.g. 16G), or none",
          SceneError::one_line(text)));
    return MemoryLimit{v * scale, MemoryLimit::Source::Variable};
  }
  MemoryLimit m;
  m.bytes = meminfo("MemAvailable");
  m.source = MemoryLimit::Source::MemAvailable;
  if (m.bytes < 0) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || size <= 0) return std::nullopt;  // nothing to compare with
    m.bytes = static_cast<double>(pages) * static_cast<double>(size);
    m.source = MemoryLimit::Source::Sysconf;
  }
  if (const double room = cgroup_room(); room >= 0 && room < m.bytes) {
    m.bytes = room;
    m.source = MemoryLimit::Source::Cgroup;
  }
  return m;
}

void check_memory(const Scene& s, const MemoryEstimate& e, const Comm& comm) {
  // The ranks of each machine: its first rank compares their share with what it has.
  const Comm::Node node = comm.node();
  const int local = node.size, local_rank = node.rank;
  std::optional<MemoryLimit> limit;
  std::string error;
  try {
    limit = available_memory();
  } catch (const SceneError& x) {
    error = x.what();
  }
  if (comm.any(!error.empty())) {
    // BDEM_MEMORY_LIMIT is not a figure (on rank 0's machine, or on another).
    std::vector<char> text(error.begin(), error.end());
    comm.broadcast(text);
    throw SceneError(text.empty() ? std::string("BDEM_MEMORY_LIMIT: not a number of bytes on every machine of the run")
                                  : std::string(text.begin(), text.end()));
  }
  // Each machine's first rank sends its verdict; the others send nothing.
  struct Verdict {
    double need, available;
    int over, source;
    char host[64];
  };
  std::vector<Verdict> mine;
  if (local_rank == 0) {
    Verdict v{};
    v.need = e.per_rank * local;
    if (limit) {
      v.available = limit->bytes;
      v.over = v.need > limit->bytes ? 1 : 0;
      v.source = static_cast<int>(limit->source);
    }
    if (gethostname(v.host, sizeof v.host - 1) != 0) v.host[0] = '\0';
    v.host[sizeof v.host - 1] = '\0';
    mine.push_back(v);
  }
  const auto all = comm.gather(mine);
  std::vector<char> message;
  if (comm.root())
    for (const auto& v : all) {
      if (!v.over) continue;
      const MemoryLimit m{v.available, static_cast<MemoryLimit::Source>(v.source)};
      const std::string on = all.size() > 1 ? fmt::format(" on {}", v.host[0] ? v.host : "one machine") : "";
      const std::string text = fmt::format(
          "{}: the run needs an estimated {} ({} disks; {} a rank on {} rank(s){}, at its peak in {}), more than "
          "the {} available{} ({}); use fewer disks, or spread the ranks over more machines",
          s.count_at.empty() ? s.path : s.count_at, format_bytes(v.need), s.particle_count(), format_bytes(e.per_rank),
          std::lround(v.need / e.per_rank), on, e.phase, format_bytes(v.available), on, m.source_name());
      message.assign(text.begin(), text.end());
      break;
    }
  comm.broadcast(message);
  if (!message.empty()) throw SceneError(std::string(message.begin(), message.end()));
}

}  // namespace bdem
