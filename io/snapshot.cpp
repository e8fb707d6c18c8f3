#include "io/snapshot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string_view>
#include <type_traits>

#include "bdem/version.hpp"
#include "core/walls.hpp"
#include "io/checkpoint.hpp"
#include "io/global_order.hpp"
#include "io/h5.hpp"
#include "io/output.hpp"

namespace bdem {

namespace {

/// A disk's output fields and its number of intact bonds.
struct PartRow {
  Record<kOutput> fields;
  std::int32_t bonds;
  [[nodiscard]] Gid id() const { return get<&ParticleStore::id>(fields); }
};

/// The dataset of the disks' centres (x, y), the particles' geometry; every other vector has three
/// components, z 0, as ParaView's vectors do.
constexpr std::string_view kGeometry = "position";

/// The path of the snapshot's particle dataset `name`.
std::string particle_path(std::string_view name) { return "/particles/" + std::string(name); }

/// Components of the snapshot dataset `name` of the output fields (core/particle_fields.hpp).
constexpr std::size_t dataset_width(std::string_view name) {
  std::size_t n = 0;
  for_each_field([&](auto f) {
    if ((f.roles & kOutput) && f.snapshot == name) n = std::max(n, static_cast<std::size_t>(f.component) + 1);
  });
  return n == 1 || name == kGeometry ? n : 3;
}

/// XDMF's NumberType of a stored element type (its Precision is the type's size).
template <class S>
constexpr const char* xdmf_number_type() {
  if constexpr (std::is_floating_point_v<S>)
    return "Float";
  else if constexpr (sizeof(S) == 1)
    return std::is_signed_v<S> ? "Char" : "UChar";
  else
    return std::is_signed_v<S> ? "Int" : "UInt";
}

/// A particle dataset of a snapshot: the output fields of one snapshot name, H the FieldAt of its
/// first component.
template <class H>
struct ParticleDataset {
  using Stored = h5::stored_t<typename H::value_type>;
  static constexpr std::string_view name = H::snapshot;
  static constexpr std::size_t width = dataset_width(name);
  static std::string path() { return particle_path(name); }
};

/// Calls f(ParticleDataset<H>{}) for each particle dataset of a snapshot, in the fields' order.
template <class F>
void for_each_particle_dataset(F&& f) {
  for_each_field([&](auto head) {
    using H = decltype(head);
    if constexpr ((H::roles & kOutput) && H::component == 0) f(ParticleDataset<H>{});
  });
}

struct ContactRow {
  PairKey key;
  double fn, fs;
  std::int8_t bonded, mode;
};

/// Every rank's block of a globally ordered id list, concatenated on every rank.
std::vector<Gid> all_ids(const GlobalBlock<PartRow>& b, const Comm& comm) {
  std::vector<Gid> mine;
  mine.reserve(b.rows.size());
  for (const auto& r : b.rows) mine.push_back(r.id());
  auto all = comm.gather(mine);
  comm.broadcast(all);
  return all;
}

/// The rectangle the walls' segments span: the box of four walls when the scene has one, else the
/// disks' bounding rectangle widened to hold every wall's point. xmin, ymin, xmax, ymax, m.
/// Collective.
std::array<double, 4> wall_frame(const Engine& e, const Comm& comm) {
  const auto& W = e.walls;
  const WallBox b = find_wall_box(W);
  if (b.complete())
    return {W[static_cast<std::size_t>(b.left)].px, W[static_cast<std::size_t>(b.bottom)].py,
            W[static_cast<std::size_t>(b.right)].px, W[static_cast<std::size_t>(b.top)].py};
  const double inf = std::numeric_limits<double>::infinity();
  double m[4] = {-inf, -inf, -inf, -inf};  // -xmin, -ymin, xmax, ymax
  const auto& p = e.particles;
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    m[0] = std::max(m[0], p.r[k] - p.x[k]);
    m[1] = std::max(m[1], p.r[k] - p.y[k]);
    m[2] = std::max(m[2], p.x[k] + p.r[k]);
    m[3] = std::max(m[3], p.y[k] + p.r[k]);
  }
  comm.max(m, 4);
  for (const auto& w : W) {
    m[0] = std::max(m[0], -w.px);
    m[1] = std::max(m[1], -w.py);
    m[2] = std::max(m[2], w.px);
    m[3] = std::max(m[3], w.py);
  }
  return {-m[0], -m[1], m[2], m[3]};
}

/// The segment of the line of `w` inside `frame` (which holds the wall's point): its two ends
/// x0, y0, x1, y1, m, in the direction (-ny, nx) along the wall.
std::array<double, 4> wall_segment(const Wall& w, const std::array<double, 4>& frame) {
  const double tx = -w.ny, ty = w.nx;
  double s0 = -std::numeric_limits<double>::infinity(), s1 = std::numeric_limits<double>::infinity();
  auto clip = [&](double p, double t, double lo, double hi) {
    if (t == 0.0) return;
    const double a = (lo - p) / t, b = (hi - p) / t;
    s0 = std::max(s0, std::min(a, b));
    s1 = std::min(s1, std::max(a, b));
  };
  clip(w.px, tx, frame[0], frame[2]);
  clip(w.py, ty, frame[1], frame[3]);
  if (!(s0 <= s1)) s0 = s1 = 0.0;  // an inclined wall outside the box of four: its point alone
  // An axis-aligned wall takes the frame's coordinates as they are (no rounding in p + s t).
  auto end = [&](double s, int side) -> std::array<double, 2> {
    if (tx == 0.0) return {w.px, ty > 0 ? frame[side ? 3 : 1] : frame[side ? 1 : 3]};
    if (ty == 0.0) return {tx > 0 ? frame[side ? 2 : 0] : frame[side ? 0 : 2], w.py};
    return {w.px + s * tx, w.py + s * ty};
  };
  const auto a = end(s0, 0), b = end(s1, 1);
  return {a[0], a[1], b[0], b[1]};
}

}  // namespace

const char* snapshot_grid_name(SnapshotGrid g) {
  switch (g) {
    case SnapshotGrid::particles:
      return "particles";
    case SnapshotGrid::contacts:
      return "contacts";
    case SnapshotGrid::walls:
      return "walls";
  }
  return "";
}

SnapshotEntry write_snapshot(const std::string& path, const Engine& e, const Comm& comm, const SnapshotMeta& m) {
  const auto& p = e.particles;
  const auto& c = e.contacts;
  const std::size_t n = p.n_owned();
  std::vector<PartRow> parts;
  parts.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    std::int32_t bonded = 0;
    for (std::uint32_t a = c.adj_start[k]; a < c.adj_start[k + 1]; ++a)
      if (c.flags[c.adj[a] >> 1] & ContactStore::kBonded) ++bonded;
    parts.push_back({p.record<kOutput>(k), bonded});
  }
  const auto pb = to_global_order(
      std::move(parts), comm, [](const PartRow& r) { return r.id(); },
      [](const PartRow& a, const PartRow& b) { return a.id() < b.id(); });
  std::vector<ContactRow> rows;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.i[k] >= n) continue;  // each pair once: on the owner of its lower id
    const bool bonded = (c.flags[k] & ContactStore::kBonded) != 0;
    if (!bonded && c.fn[k] == 0.0 && c.fs[k] == 0.0) continue;
    const PairKey key = c.key(p, k);
    std::int8_t mode = 0;
    if (!bonded && e.bonds.size() > 0) {
      const auto it = std::lower_bound(e.bonds.key.begin(), e.bonds.key.end(), key);
      if (it != e.bonds.key.end() && *it == key)
        mode = static_cast<std::int8_t>(e.bonds.state[static_cast<std::size_t>(it - e.bonds.key.begin())]);
    }
    rows.push_back({key, c.fn[k], c.fs[k], static_cast<std::int8_t>(bonded ? 1 : 0), mode});
  }
  const auto cb = to_global_order(
      std::move(rows), comm, [](const ContactRow& r) { return r.key.lo; },
      [](const ContactRow& a, const ContactRow& b) { return a.key < b.key; });
  std::int64_t any_bonds = e.bonds.size() > 0 ? 1 : 0;
  comm.sum(&any_bonds, 1);
  const auto bb = bonds_in_global_order(e, comm);
  const auto ids = all_ids(pb, comm);
  // Walls: their segments across the specimen and the sums of all ranks' forces on them.
  const std::size_t nw = e.walls.size();
  const auto frame = wall_frame(e, comm);
  std::vector<ExactSum> wf(2 * nw);
  std::vector<std::int64_t> wc(nw);
  for (std::size_t w = 0; w < nw; ++w) {
    wf[2 * w] = e.walls[w].force_x;
    wf[2 * w + 1] = e.walls[w].force_y;
    wc[w] = e.walls[w].contacts;
  }
  if (nw) {
    comm.sum(wf.data(), static_cast<int>(2 * nw));
    comm.sum(wc.data(), static_cast<int>(nw));
  }

  const std::string tmp = path + ".tmp";
  {
    auto f = h5::File::create(tmp, comm);
    f.attr("schema", std::string("bdem-snapshot"));
    f.attr("schema_version", kSnapshotSchemaVersion);
    f.attr("bdem_version", std::string(kVersion));
    f.attr("step", m.step);
    f.attr("time", std::vector<double>{m.time});
    f.attr("ranks", static_cast<std::int64_t>(comm.size()));
    f.attr("stage", m.stage);
    f.attr("sizes", std::vector<std::int64_t>{static_cast<std::int64_t>(pb.total), static_cast<std::int64_t>(cb.total),
                                              static_cast<std::int64_t>(bb.total), static_cast<std::int64_t>(nw)});
    if (m.has_box) {
      for (const auto& [name, v] : std::vector<std::pair<const char*, double>>{
               {"eps_a", m.eps_a}, {"eps_v", m.eps_v}, {"e", m.e}, {"p", m.p}, {"q", m.q}})
        f.attr(name, std::vector<double>{v});
      f.attr("box", std::vector<double>(m.box, m.box + 4));
    }
    const auto nl = pb.rows.size();
    f.group("/particles");
    {
      for_each_particle_dataset([&](auto d) {
        using D = decltype(d);
        using S = typename D::Stored;
        std::vector<S> v(D::width * nl, S{});
        for_each_field([&](auto g) {
          using G = decltype(g);
          if constexpr ((G::roles & kOutput) && G::snapshot == D::name)
            for (std::size_t k = 0; k < nl; ++k)
              v[D::width * k + G::component] = static_cast<S>(get<G::column>(pb.rows[k].fields));
        });
        f.write_rows(D::path(), v.data(), nl, pb.offset, pb.total, D::width == 1 ? 0 : D::width);
      });
      std::vector<std::int64_t> row;
      std::vector<std::int32_t> nb;
      for (const auto& q : pb.rows) {
        row.push_back(static_cast<std::int64_t>(pb.offset + row.size()));
        nb.push_back(q.bonds);
      }
      f.write_rows("/particles/index", row.data(), nl, pb.offset, pb.total);
      f.write_rows("/particles/bonds", nb.data(), nl, pb.offset, pb.total);
    }
    f.group("/contacts");
    {
      const auto ml = cb.rows.size();
      std::vector<std::int64_t> index;
      std::vector<double> fn, fs;
      std::vector<std::int8_t> bonded, mode;
      auto row_of = [&](Gid g) {
        return static_cast<std::int64_t>(std::lower_bound(ids.begin(), ids.end(), g) - ids.begin());
      };
      for (const auto& q : cb.rows) {
        index.insert(index.end(), {row_of(q.key.lo), row_of(q.key.hi)});
        fn.push_back(q.fn);
        fs.push_back(q.fs);
        bonded.push_back(q.bonded);
        mode.push_back(q.mode);
      }
      write_pair_ids(f, "/contacts/id", cb);
      f.write_rows("/contacts/index", index.data(), ml, cb.offset, cb.total, 2);
      f.write_rows("/contacts/fn", fn.data(), ml, cb.offset, cb.total);
      f.write_rows("/contacts/fs", fs.data(), ml, cb.offset, cb.total);
      f.write_rows("/contacts/bonded", bonded.data(), ml, cb.offset, cb.total);
      f.write_rows("/contacts/mode", mode.data(), ml, cb.offset, cb.total);
    }
    f.group("/walls");
    {
      std::vector<double> point, normal, vel, force, ends;
      std::vector<std::int64_t> index;
      for (std::size_t w = 0; w < nw; ++w) {
        const auto& x = e.walls[w];
        point.insert(point.end(), {x.px, x.py});
        normal.insert(normal.end(), {x.nx, x.ny, 0.0});
        vel.insert(vel.end(), {x.vx, x.vy, 0.0});
        force.insert(force.end(), {wf[2 * w].value(), wf[2 * w + 1].value(), 0.0});
        const auto seg = wall_segment(x, frame);
        ends.insert(ends.end(), seg.begin(), seg.end());
        index.insert(index.end(), {static_cast<std::int64_t>(2 * w), static_cast<std::int64_t>(2 * w + 1)});
      }
      f.write_all("/walls/point", point, 2);
      f.write_all("/walls/normal", normal, 3);
      f.write_all("/walls/velocity", vel, 3);
      f.write_all("/walls/force", force, 3);
      f.write_all("/walls/contacts", wc);
      f.write_all("/walls/ends", ends, 2);
      f.write_all("/walls/index", index, 2);
    }
    if (any_bonds > 0) {
      f.group("/bonds");
      std::vector<std::int8_t> st;
      for (const auto& q : bb.rows) st.push_back(static_cast<std::int8_t>(q.state));
      write_pair_ids(f, "/bonds/id", bb);
      f.write_rows("/bonds/state", st.data(), bb.rows.size(), bb.offset, bb.total);
    }
    f.close();
  }
  int ok = 1;
  if (comm.root()) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    ok = ec ? 0 : 1;
  }
  ok = comm.broadcast(ok);
  if (!ok) throw h5::Error(fmt::format("cannot rename {} to {}", tmp, path));
  return {std::filesystem::path(path).filename().string(), m.step, m.time, pb.total, cb.total, nw};
}

SnapshotEntry read_snapshot_entry(const std::string& path, const Comm& comm) {
  auto f = h5::File::open(path, comm);
  if (!f.has_attr("schema") || f.attr_string("schema") != "bdem-snapshot")
    throw h5::Error(fmt::format("{}: not a bdem snapshot", path));
  const std::int64_t version = f.attr_int("schema_version");
  const auto sizes = f.attr_ints("sizes");
  // Layout 1 has no walls: sizes N, M, B; layout 2 adds W.
  if (sizes.size() != (version < 2 ? 3U : 4U)) throw h5::Error(fmt::format("{}: attribute sizes is damaged", path));
  return {std::filesystem::path(path).filename().string(),
          f.attr_int("step"),
          f.attr_doubles("time").at(0),
          static_cast<std::uint64_t>(sizes[0]),
          static_cast<std::uint64_t>(sizes[1]),
          version < 2 ? 0U : static_cast<std::uint64_t>(sizes[3]),
          version};
}

std::string snapshots_xdmf(const std::vector<SnapshotEntry>& entries, SnapshotGrid g) {
  const char* name = snapshot_grid_name(g);
  std::string x = fmt::format(
      "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
      "  <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
      name);
  for (const auto& s : entries) {
    if (s.schema_version != kSnapshotSchemaVersion) continue;
    auto item = [&](const char* path, const std::string& dims, const char* type, int prec) {
      return fmt::format(
          "      <DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{}:{}</DataItem>\n",
          dims, type, prec, s.file, path);
    };
    auto attribute = [&](const char* aname, const char* type, const char* center, const char* path,
                         const std::string& dims, const char* nt, int prec) {
      return fmt::format("    <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">\n", aname, type, center) +
             item(path, dims, nt, prec) + "    </Attribute>\n";
    };
    // The cells: a connectivity table of `cells` rows of `nodes` point indices each.
    auto topology = [&](const char* type, std::uint64_t cells, int nodes, const char* path) {
      const std::string dims = nodes == 1 ? std::to_string(cells) : fmt::format("{} {}", cells, nodes);
      return fmt::format("    <Topology TopologyType=\"{}\" NumberOfElements=\"{}\" NodesPerElement=\"{}\">\n", type,
                         cells, nodes) +
             item(path, dims, "Int", 8) + "    </Topology>\n";
    };
    auto geometry = [&](const char* path, std::uint64_t points) {
      return "    <Geometry GeometryType=\"XY\">\n" + item(path, fmt::format("{} 2", points), "Float", 8) +
             "    </Geometry>\n";
    };
    const std::string centres = particle_path(kGeometry);
    const std::string n = std::to_string(s.particles), mc = std::to_string(s.contacts), nw = std::to_string(s.walls);
    x += fmt::format("   <Grid Name=\"{}\" GridType=\"Uniform\">\n    <Time Value=\"{}\"/>\n", name, s.time);
    switch (g) {
      case SnapshotGrid::particles:  // a vertex per disk, at its centre
        x += topology("Polyvertex", s.particles, 1, "/particles/index") + geometry(centres.c_str(), s.particles);
        for_each_particle_dataset([&](auto d) {
          using D = decltype(d);
          using S = typename D::Stored;
          if constexpr (D::name != kGeometry)
            x += attribute(std::string(D::name).c_str(), D::width == 1 ? "Scalar" : "Vector", "Node", D::path().c_str(),
                           D::width == 1 ? n : fmt::format("{} {}", n, D::width), xdmf_number_type<S>(),
                           static_cast<int>(sizeof(S)));
        });
        x += attribute("bonds", "Scalar", "Node", "/particles/bonds", n, "Int", 4);
        break;
      case SnapshotGrid::contacts:  // a line between the centres of each pair
        x += topology("Polyline", s.contacts, 2, "/contacts/index") + geometry(centres.c_str(), s.particles);
        x += attribute("fn", "Scalar", "Cell", "/contacts/fn", mc, "Float", 8);
        x += attribute("fs", "Scalar", "Cell", "/contacts/fs", mc, "Float", 8);
        x += attribute("bonded", "Scalar", "Cell", "/contacts/bonded", mc, "Char", 1);
        x += attribute("mode", "Scalar", "Cell", "/contacts/mode", mc, "Char", 1);
        break;
      case SnapshotGrid::walls:  // a line per wall, between its two ends
        x += topology("Polyline", s.walls, 2, "/walls/index") + geometry("/walls/ends", 2 * s.walls);
        x += attribute("normal", "Vector", "Cell", "/walls/normal", nw + " 3", "Float", 8);
        x += attribute("velocity", "Vector", "Cell", "/walls/velocity", nw + " 3", "Float", 8);
        x += attribute("force", "Vector", "Cell", "/walls/force", nw + " 3", "Float", 8);
        x += attribute("contacts", "Scalar", "Cell", "/walls/contacts", nw, "Int", 8);
        break;
    }
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x;
}

void write_snapshot_index(const std::string& dir, const std::vector<SnapshotEntry>& entries) {
  for (const auto g : {SnapshotGrid::particles, SnapshotGrid::contacts, SnapshotGrid::walls})
    write_file_atomic((std::filesystem::path(dir) / (std::string(snapshot_grid_name(g)) + ".xdmf")).string(),
                      snapshots_xdmf(entries, g));
}

}  // namespace bdem
