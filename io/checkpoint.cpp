#include "io/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <type_traits>

#include "bdem/version.hpp"
#include "io/global_order.hpp"
#include "io/h5.hpp"

namespace bdem {

namespace {

constexpr const char* kSchema = "bdem-checkpoint";

/// A checkpointed double goes into the table /particles/state, at its column; any other
/// checkpointed field into a dataset /particles/<name> of its own (core/particle_fields.hpp).
template <class F>
constexpr bool in_state_table(F f) {
  return (f.roles & kCheckpoint) && std::is_same_v<typename F::value_type, double>;
}
template <class F>
constexpr bool own_dataset(F f) {
  return (f.roles & kCheckpoint) && !std::is_same_v<typename F::value_type, double>;
}
/// Columns of /particles/state.
constexpr std::size_t kStateColumns = [] {
  std::size_t n = 0;
  for_each_field([&](auto f) { n += in_state_table(f) ? 1 : 0; });
  return n;
}();
constexpr bool state_columns_tile() {
  std::array<int, kStateColumns> seen{};
  bool ok = true;
  for_each_field([&](auto f) {
    if (!in_state_table(f)) return;
    ok = ok && f.state_column >= 0 && static_cast<std::size_t>(f.state_column) < kStateColumns &&
         seen[static_cast<std::size_t>(f.state_column)]++ == 0;
  });
  return ok;
}
static_assert(state_columns_tile(), "the checkpointed doubles' state columns are not 0, 1, ... each once");

/// A row of the pair table as checkpointed: its history and its forces of the last evaluation.
/// /contacts/state holds the history values, then fn and fs; /contacts/flags the flags.
struct PairRow {
  PairKey key;
  std::array<double, ContactStore::kHistoryWidth> value;
  double fn, fs;  ///< N
  std::uint8_t flags;
};
constexpr std::size_t kPairColumns = ContactStore::kHistoryWidth + 2;

// Schema 5: the particle fields id, motion, type, wall_a, wall_b and the 13 columns of
// /particles/state; two history values, u_s and theta_r (schema 4 had one, schema 3 no wall
// slots, schema 2 no type). A field or history value added to the checkpoints changes the layout:
// raise CheckpointInfo::kSchemaVersion (an older file is then refused), update this check and
// docs/restart.md.
static_assert(CheckpointInfo::kSchemaVersion == 5 && count_fields(kCheckpoint) == 18 && kStateColumns == 13 &&
                  ContactStore::kHistoryWidth == 2,
              "the checkpoint layout changed: raise the schema version");

/// Makes the file's bytes durable before the rename publishes it.
void sync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::vector<PairKey> read_pairs(const h5::File& f, const std::string& name) {
  std::vector<std::uint64_t> dims;
  const auto ids = f.read<std::int64_t>(name, &dims);
  if (dims.size() != 2 || dims[1] != 2)
    throw h5::Error(fmt::format("{}: {} is not a table of id pairs", f.path(), name));
  std::vector<PairKey> keys(dims[0]);
  for (std::size_t k = 0; k < keys.size(); ++k)
    keys[k] = {static_cast<Gid>(ids[2 * k]), static_cast<Gid>(ids[2 * k + 1])};
  return keys;
}

void expect_rows(const h5::File& f, const std::string& name, const std::vector<std::uint64_t>& dims, std::uint64_t n,
                 std::uint64_t cols) {
  const bool ok = cols ? (dims.size() == 2 && dims[0] == n && dims[1] == cols) : (dims.size() == 1 && dims[0] == n);
  if (!ok) throw h5::Error(fmt::format("{}: {} has the wrong shape", f.path(), name));
}

CheckpointInfo read_attributes(const h5::File& f) {
  CheckpointInfo info;
  if (!f.has_attr("schema") || f.attr_string("schema") != kSchema)
    throw h5::Error(fmt::format("{}: not a bdem checkpoint (no schema attribute '{}')", f.path(), kSchema));
  info.schema_version = f.attr_int("schema_version");
  if (info.schema_version != CheckpointInfo::kSchemaVersion)
    throw h5::Error(fmt::format("{}: checkpoint schema version {}, but this bdem ({}) reads version {}", f.path(),
                                info.schema_version, kVersion, CheckpointInfo::kSchemaVersion));
  info.bdem_version = f.attr_string("bdem_version");
  info.step = f.attr_int("step");
  info.time = f.attr_doubles("time").at(0);
  info.ranks = f.attr_int("ranks");
  info.stage = f.attr_string("stage");
  info.scene_path = f.attr_string("scene_path");
  info.scene = f.attr_string("scene");
  const auto sizes = f.attr_ints("sizes");
  if (sizes.size() != 4) throw h5::Error(fmt::format("{}: attribute sizes is damaged", f.path()));
  info.particles = static_cast<std::uint64_t>(sizes[0]);
  info.contacts = static_cast<std::uint64_t>(sizes[1]);
  info.bonds = static_cast<std::uint64_t>(sizes[2]);
  info.walls = static_cast<std::uint64_t>(sizes[3]);
  return info;
}

}  // namespace

GlobalBlock<BondEntry> bonds_in_global_order(const Engine& e, const Comm& comm) {
  const auto& p = e.particles;
  std::vector<Gid> owned(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(p.n_owned()));
  std::sort(owned.begin(), owned.end());
  std::vector<BondEntry> bonds;
  for (std::size_t k = 0; k < e.bonds.size(); ++k)
    if (std::binary_search(owned.begin(), owned.end(), e.bonds.key[k].lo))
      bonds.push_back({e.bonds.key[k], e.bonds.state[k]});
  return to_global_order(
      std::move(bonds), comm, [](const BondEntry& r) { return r.key.lo; },
      [](const BondEntry& a, const BondEntry& b) { return a.key < b.key; });
}

void write_checkpoint(const std::string& path, const Engine& e, const Comm& comm, CheckpointInfo info,
                      const DriverState& driver) {
  const auto& p = e.particles;
  const std::size_t n = p.n_owned();
  // Particles, in id order.
  std::vector<ParticleRecord> mine;
  mine.reserve(n);
  for (std::size_t k = 0; k < n; ++k) mine.push_back(p.record(k));
  const auto parts = to_global_order(
      std::move(mine), comm, [](const ParticleRecord& r) { return get<&ParticleStore::id>(r); },
      [](const ParticleRecord& a, const ParticleRecord& b) {
        return get<&ParticleStore::id>(a) < get<&ParticleStore::id>(b);
      });
  // Pair history: rows whose lower id is owned here, with any state worth keeping.
  const auto& c = e.contacts;
  std::vector<PairRow> pairs;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.i[k] >= n) continue;
    const auto h = c.history_row(p, k);
    const bool any = h.flags != 0 || c.fn[k] != 0.0 || c.fs[k] != 0.0 ||
                     std::any_of(h.value.begin(), h.value.end(), [](double v) { return v != 0.0; });
    if (any) pairs.push_back({h.key, h.value, c.fn[k], c.fs[k], h.flags});
  }
  const auto prow = to_global_order(
      std::move(pairs), comm, [](const PairRow& r) { return r.key.lo; },
      [](const PairRow& a, const PairRow& b) { return a.key < b.key; });
  const auto brow = bonds_in_global_order(e, comm);
  // Walls: the force sums, contact counts and gaps of all ranks combined.
  const std::size_t nw = e.walls.size();
  std::vector<ExactSum> wf(2 * nw);
  std::vector<std::int64_t> wc(nw);
  std::vector<double> neg_gap(nw);
  for (std::size_t w = 0; w < nw; ++w) {
    wf[2 * w] = e.walls[w].force_x;
    wf[2 * w + 1] = e.walls[w].force_y;
    wc[w] = e.walls[w].contacts;
    neg_gap[w] = -e.walls[w].min_gap;
  }
  if (nw) {
    comm.sum(wf.data(), static_cast<int>(2 * nw));
    comm.sum(wc.data(), static_cast<int>(nw));
    comm.max(neg_gap.data(), static_cast<int>(nw));
  }
  std::int64_t counts[5] = {e.counts.bonds_formed, e.counts.broken[0], e.counts.broken[1], e.counts.broken[2],
                            e.counts.broken[3]};
  comm.sum(counts, 5);

  info.schema_version = CheckpointInfo::kSchemaVersion;
  info.bdem_version = kVersion;
  info.ranks = comm.size();
  info.particles = parts.total;
  info.contacts = prow.total;
  info.bonds = brow.total;
  info.walls = nw;

  const std::string tmp = path + ".tmp";
  try {
    auto f = h5::File::create(tmp, comm);
    f.attr("schema", std::string(kSchema));
    f.attr("schema_version", info.schema_version);
    f.attr("bdem_version", info.bdem_version);
    f.attr("step", info.step);
    f.attr("time", std::vector<double>{info.time});
    f.attr("ranks", info.ranks);
    f.attr("stage", info.stage);
    f.attr("scene_path", info.scene_path);
    f.attr("scene", info.scene);
    f.attr("sizes", std::vector<std::int64_t>{static_cast<std::int64_t>(info.particles),
                                              static_cast<std::int64_t>(info.contacts),
                                              static_cast<std::int64_t>(info.bonds), static_cast<std::int64_t>(nw)});
    f.group("/particles");
    {
      const auto& rows = parts.rows;
      const std::size_t nl = rows.size();
      std::vector<double> st(kStateColumns * nl);
      for_each_field([&](auto fld) {
        using F = decltype(fld);
        if constexpr (in_state_table(F{})) {
          for (std::size_t k = 0; k < nl; ++k) st[kStateColumns * k + F::state_column] = get<F::column>(rows[k]);
        } else if constexpr (own_dataset(F{})) {
          using S = h5::stored_t<typename F::value_type>;
          std::vector<S> v;
          v.reserve(nl);
          for (const auto& r : rows) v.push_back(static_cast<S>(get<F::column>(r)));
          f.write_rows("/particles/" + std::string(F::name), v.data(), nl, parts.offset, parts.total);
        }
      });
      f.write_rows("/particles/state", st.data(), nl, parts.offset, parts.total, kStateColumns);
    }
    f.group("/contacts");
    {
      write_pair_ids(f, "/contacts/id", prow);
      std::vector<double> st;
      std::vector<std::uint8_t> flags;
      for (const auto& r : prow.rows) {
        st.insert(st.end(), r.value.begin(), r.value.end());
        st.insert(st.end(), {r.fn, r.fs});
        flags.push_back(r.flags);
      }
      f.write_rows("/contacts/state", st.data(), prow.rows.size(), prow.offset, prow.total, kPairColumns);
      f.write_rows("/contacts/flags", flags.data(), prow.rows.size(), prow.offset, prow.total);
    }
    f.group("/bonds");
    {
      write_pair_ids(f, "/bonds/id", brow);
      std::vector<std::uint8_t> st;
      for (const auto& r : brow.rows) st.push_back(static_cast<std::uint8_t>(r.state));
      f.write_rows("/bonds/state", st.data(), brow.rows.size(), brow.offset, brow.total);
    }
    f.group("/walls");
    {
      std::vector<double> st;
      std::vector<std::int64_t> words(nw * 2 * ExactSum::kWords);
      for (std::size_t w = 0; w < nw; ++w) {
        const auto& x = e.walls[w];
        st.insert(st.end(), {x.px, x.py, x.vx, x.vy, -neg_gap[w]});
        wf[2 * w].to_words(&words[(2 * w) * ExactSum::kWords]);
        wf[2 * w + 1].to_words(&words[(2 * w + 1) * ExactSum::kWords]);
      }
      f.write_all("/walls/state", st, 5);
      f.write_all("/walls/contacts", wc);
      f.write_all("/walls/force", words, 2 * ExactSum::kWords);
    }
    f.group("/engine");
    f.write_all("/engine/counts", std::vector<std::int64_t>(counts, counts + 5));
    f.group("/driver");
    for (const auto& [name, v] : driver.reals) f.write_all("/driver/real_" + name, v);
    for (const auto& [name, v] : driver.ints) f.write_all("/driver/int_" + name, v);
    for (const auto& [name, v] : driver.strings) f.attr(name, v, "/driver");
    f.close();
  } catch (const h5::Error& err) {
    throw CheckpointError(fmt::format("checkpoint {}: {}", path, err.what()));
  }
  int ok = 1;
  if (comm.root()) {
    sync_path(tmp);
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) ok = 0;
    sync_path(std::filesystem::path(path).parent_path().string());
  }
  ok = comm.broadcast(ok);
  if (!ok) throw CheckpointError(fmt::format("checkpoint {}: cannot rename {} to it", path, tmp));
}

CheckpointInfo read_checkpoint_info(const std::string& path, const Comm& comm) {
  try {
    auto f = h5::File::open(path, comm);
    return read_attributes(f);
  } catch (const h5::Error& err) {
    throw CheckpointError(err.what());
  }
}

Checkpoint read_checkpoint(const std::string& path, const Comm& comm) {
  Checkpoint c;
  try {
    auto f = h5::File::open(path, comm);
    c.info = read_attributes(f);
    std::vector<std::uint64_t> dims;
    const std::size_t np = c.info.particles;
    c.particles.resize(np);
    const auto st = f.read<double>("/particles/state", &dims);
    expect_rows(f, "/particles/state", dims, np, kStateColumns);
    for_each_field([&](auto fld) {
      using F = decltype(fld);
      using T = typename F::value_type;
      if constexpr (in_state_table(F{})) {
        for (std::size_t k = 0; k < np; ++k) get<F::column>(c.particles[k]) = st[kStateColumns * k + F::state_column];
      } else if constexpr (own_dataset(F{})) {
        const std::string name = "/particles/" + std::string(F::name);
        const auto v = f.read<h5::stored_t<T>>(name, &dims);
        expect_rows(f, name, dims, np, 0);
        for (std::size_t k = 0; k < np; ++k) get<F::column>(c.particles[k]) = static_cast<T>(v[k]);
      }
    });
    const auto keys = read_pairs(f, "/contacts/id");
    if (keys.size() != c.info.contacts) throw h5::Error(fmt::format("{}: /contacts/id has the wrong shape", path));
    const auto cs = f.read<double>("/contacts/state", &dims);
    expect_rows(f, "/contacts/state", dims, c.info.contacts, kPairColumns);
    const auto flags = f.read<std::uint8_t>("/contacts/flags", &dims);
    expect_rows(f, "/contacts/flags", dims, c.info.contacts, 0);
    c.history.resize(keys.size());
    c.fn.resize(keys.size());
    c.fs.resize(keys.size());
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const double* row = &cs[kPairColumns * k];
      c.history[k] = {keys[k], {}, flags[k]};
      std::copy_n(row, ContactStore::kHistoryWidth, c.history[k].value.begin());
      c.fn[k] = row[ContactStore::kHistoryWidth];
      c.fs[k] = row[ContactStore::kHistoryWidth + 1];
    }
    c.bond_keys = read_pairs(f, "/bonds/id");
    if (c.bond_keys.size() != c.info.bonds) throw h5::Error(fmt::format("{}: /bonds/id has the wrong shape", path));
    const auto bs = f.read<std::uint8_t>("/bonds/state", &dims);
    expect_rows(f, "/bonds/state", dims, c.info.bonds, 0);
    for (const auto s : bs) c.bond_states.push_back(static_cast<BreakMode>(s));
    const auto ws = f.read<double>("/walls/state", &dims);
    expect_rows(f, "/walls/state", dims, c.info.walls, 5);
    const auto wc = f.read<std::int64_t>("/walls/contacts", &dims);
    expect_rows(f, "/walls/contacts", dims, c.info.walls, 0);
    const auto words = f.read<std::int64_t>("/walls/force", &dims);
    expect_rows(f, "/walls/force", dims, c.info.walls, 2 * ExactSum::kWords);
    for (std::size_t w = 0; w < c.info.walls; ++w) {
      WallRecord r{ws[5 * w], ws[5 * w + 1], ws[5 * w + 2], ws[5 * w + 3], ws[5 * w + 4], wc[w], {}, {}};
      std::copy_n(&words[(2 * w) * ExactSum::kWords], ExactSum::kWords, r.force_x);
      std::copy_n(&words[(2 * w + 1) * ExactSum::kWords], ExactSum::kWords, r.force_y);
      c.walls.push_back(r);
    }
    const auto counts = f.read<std::int64_t>("/engine/counts", &dims);
    expect_rows(f, "/engine/counts", dims, 5, 0);
    c.counts.bonds_formed = counts[0];
    for (int m = 0; m < 4; ++m) c.counts.broken[m] = counts[static_cast<std::size_t>(1 + m)];
    // Driver arrays: every dataset of /driver, by name.
    hid_t g = H5Gopen2(f.id(), "/driver", H5P_DEFAULT);
    if (g < 0) throw h5::Error(fmt::format("{}: no /driver group", path));
    H5G_info_t gi;
    H5Gget_info(g, &gi);
    std::vector<std::string> names;
    for (hsize_t k = 0; k < gi.nlinks; ++k) {
      char buf[256];
      if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) > 0)
        names.emplace_back(buf);
    }
    H5Gclose(g);
    for (const auto& name : names) {
      if (name.rfind("real_", 0) == 0) c.driver.reals[name.substr(5)] = f.read<double>("/driver/" + name);
      if (name.rfind("int_", 0) == 0) c.driver.ints[name.substr(4)] = f.read<std::int64_t>("/driver/" + name);
    }
    const hid_t obj = H5Oopen(f.id(), "/driver", H5P_DEFAULT);
    H5O_info_t oi;
    H5Oget_info(obj, &oi);
    for (hsize_t k = 0; k < oi.num_attrs; ++k) {
      char buf[256];
      if (H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) > 0)
        c.driver.strings[buf] = f.attr_string(buf, "/driver");
    }
    H5Oclose(obj);
  } catch (const h5::Error& err) {
    throw CheckpointError(err.what());
  }
  return c;
}

void restore_particles(const Checkpoint& c, Engine& e, const Comm& comm,
                       const std::function<bool(double, double)>& owns) {
  auto& p = e.particles;
  for (const auto& r : c.particles)
    if (owns(get<&ParticleStore::x>(r), get<&ParticleStore::y>(r))) p.add_owned(r);
  if (c.walls.size() != e.walls.size())
    throw CheckpointError(fmt::format("the checkpoint has {} walls, the scene {}", c.walls.size(), e.walls.size()));
  for (std::size_t w = 0; w < e.walls.size(); ++w) {
    auto& x = e.walls[w];
    const auto& r = c.walls[w];
    x.px = r.px;
    x.py = r.py;
    x.vx = r.vx;
    x.vy = r.vy;
    // The combined results of the last evaluation sit on rank 0; the driver only sums them.
    x.force_x = comm.root() ? ExactSum::from_words(r.force_x) : ExactSum{};
    x.force_y = comm.root() ? ExactSum::from_words(r.force_y) : ExactSum{};
    x.contacts = comm.root() ? r.contacts : 0;
    x.min_gap = comm.root() ? r.min_gap : std::numeric_limits<double>::infinity();
  }
  e.counts = LocalCounts{};
  if (comm.root()) {
    e.counts.bonds_formed = c.counts.bonds_formed;
    for (int m = 0; m < 4; ++m) e.counts.broken[m] = c.counts.broken[m];
  }
}

void restore_pairs(const Checkpoint& c, Engine& e) {
  const auto& p = e.particles;
  std::vector<Gid> owned(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(p.n_owned()));
  std::sort(owned.begin(), owned.end());
  auto mine = [&](const PairKey& k) {
    return std::binary_search(owned.begin(), owned.end(), k.lo) || std::binary_search(owned.begin(), owned.end(), k.hi);
  };
  std::vector<ContactStore::HistoryRow> rows;
  for (const auto& r : c.history)
    if (mine(r.key)) rows.push_back(r);
  // The table the domain rebuild made holds the same pairs without history: start from the
  // checkpoint's rows alone (import_history keeps rows already present).
  // The table keeps the history width the engine's laws set (Engine::configure).
  const std::size_t width = e.contacts.history_width();
  e.contacts = ContactStore{};
  e.contacts.set_history_width(width);
  e.contacts.import_history(std::move(rows));
  std::vector<PairKey> keys;
  std::vector<BreakMode> states;
  for (std::size_t k = 0; k < c.bond_keys.size(); ++k)
    if (mine(c.bond_keys[k])) {
      keys.push_back(c.bond_keys[k]);
      states.push_back(c.bond_states[k]);
    }
  e.bonds.import(keys, states);
  e.rebuild();  // the pair table over the current ghosts, with the imported history merged in
  // The forces of the last evaluation, for outputs (traces, statistics) before the next step.
  auto& t = e.contacts;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const PairKey key = t.key(p, k);
    const auto it = std::lower_bound(c.history.begin(), c.history.end(), key,
                                     [](const ContactStore::HistoryRow& r, const PairKey& q) { return r.key < q; });
    if (it == c.history.end() || it->key != key) continue;
    const auto row = static_cast<std::size_t>(it - c.history.begin());
    t.fn[k] = c.fn[row];
    t.fs[k] = c.fs[row];
    // The force on j, from the same expressions as the force evaluation (Engine::pair_forces).
    const Index i = t.i[k], j = t.j[k];
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
    const double d = std::sqrt(dx * dx + dy * dy);
    const double nx = dx / d, ny = dy / d;
    t.fxj[k] = t.fn[k] * nx + t.fs[k] * ny;
    t.fyj[k] = t.fn[k] * ny - t.fs[k] * nx;
  }
}

}  // namespace bdem
