#include "io/snapshot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "bdem/version.hpp"
#include "io/checkpoint.hpp"
#include "io/global_order.hpp"
#include "io/h5.hpp"

namespace bdem {

namespace {

struct PartRow {
  Gid id;
  double x, y, r, vx, vy, w, theta, fx, fy, tq;
  std::int32_t bonds;
};

struct ContactRow {
  PairKey key;
  double fn, fs;
  std::int8_t bonded, mode;
};

/// Every rank's block of a globally ordered id list, concatenated on every rank.
std::vector<Gid> all_ids(const GlobalBlock<PartRow>& b, const Comm& comm) {
  std::vector<Gid> mine;
  mine.reserve(b.rows.size());
  for (const auto& r : b.rows) mine.push_back(r.id);
  auto all = comm.gather(mine);
  comm.broadcast(all);
  return all;
}

}  // namespace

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
    parts.push_back(
        {p.id[k], p.x[k], p.y[k], p.r[k], p.vx[k], p.vy[k], p.w[k], p.theta[k], p.fx[k], p.fy[k], p.tq[k], bonded});
  }
  const auto pb = to_global_order(
      std::move(parts), comm, [](const PartRow& r) { return r.id; },
      [](const PartRow& a, const PartRow& b) { return a.id < b.id; });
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

  const std::string tmp = path + ".tmp";
  {
    auto f = h5::File::create(tmp, comm.raw());
    f.attr("schema", std::string("bdem-snapshot"));
    f.attr("schema_version", std::int64_t{1});
    f.attr("bdem_version", std::string(kVersion));
    f.attr("step", m.step);
    f.attr("time", std::vector<double>{m.time});
    f.attr("ranks", static_cast<std::int64_t>(comm.size()));
    f.attr("stage", m.stage);
    f.attr("sizes", std::vector<std::int64_t>{static_cast<std::int64_t>(pb.total), static_cast<std::int64_t>(cb.total),
                                              static_cast<std::int64_t>(bb.total)});
    if (m.has_box) {
      for (const auto& [name, v] : std::vector<std::pair<const char*, double>>{
               {"eps_a", m.eps_a}, {"eps_v", m.eps_v}, {"e", m.e}, {"p", m.p}, {"q", m.q}})
        f.attr(name, std::vector<double>{v});
      f.attr("box", std::vector<double>(m.box, m.box + 4));
    }
    const auto nl = pb.rows.size();
    f.group("/particles");
    {
      std::vector<std::int64_t> id;
      std::vector<double> pos, vel, force, r, w, th, tq;
      std::vector<std::int32_t> nb;
      for (const auto& q : pb.rows) {
        id.push_back(static_cast<std::int64_t>(q.id));
        pos.insert(pos.end(), {q.x, q.y});
        vel.insert(vel.end(), {q.vx, q.vy, 0.0});
        force.insert(force.end(), {q.fx, q.fy, 0.0});
        r.push_back(q.r);
        w.push_back(q.w);
        th.push_back(q.theta);
        tq.push_back(q.tq);
        nb.push_back(q.bonds);
      }
      f.write_rows("/particles/id", id.data(), nl, pb.offset, pb.total);
      f.write_rows("/particles/position", pos.data(), nl, pb.offset, pb.total, 2);
      f.write_rows("/particles/radius", r.data(), nl, pb.offset, pb.total);
      f.write_rows("/particles/velocity", vel.data(), nl, pb.offset, pb.total, 3);
      f.write_rows("/particles/omega", w.data(), nl, pb.offset, pb.total);
      f.write_rows("/particles/theta", th.data(), nl, pb.offset, pb.total);
      f.write_rows("/particles/force", force.data(), nl, pb.offset, pb.total, 3);
      f.write_rows("/particles/torque", tq.data(), nl, pb.offset, pb.total);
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
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm.raw());
  if (!ok) throw h5::Error(fmt::format("cannot rename {} to {}", tmp, path));
  return {std::filesystem::path(path).filename().string(), m.step, m.time, pb.total, cb.total};
}

SnapshotEntry read_snapshot_entry(const std::string& path, const Comm& comm) {
  auto f = h5::File::open(path, comm.raw());
  if (!f.has_attr("schema") || f.attr_string("schema") != "bdem-snapshot")
    throw h5::Error(fmt::format("{}: not a bdem snapshot", path));
  const auto sizes = f.attr_ints("sizes");
  if (sizes.size() != 3) throw h5::Error(fmt::format("{}: attribute sizes is damaged", path));
  return {std::filesystem::path(path).filename().string(), f.attr_int("step"), f.attr_doubles("time").at(0),
          static_cast<std::uint64_t>(sizes[0]), static_cast<std::uint64_t>(sizes[1])};
}

std::string snapshots_xdmf(const std::vector<SnapshotEntry>& entries, const std::string& dir) {
  std::string x =
      "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
      "  <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : entries) {
    const std::string h5 = dir + "/" + s.file;
    auto item = [&](const std::string& path, const std::string& dims, const char* type, int prec) {
      return fmt::format(
          "       <DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{}:{}</DataItem>\n",
          dims, type, prec, h5, path);
    };
    const std::string n = std::to_string(s.particles), mc = std::to_string(s.contacts);
    x += fmt::format("   <Grid Name=\"step {}\" GridType=\"Collection\" CollectionType=\"Spatial\">\n", s.step);
    x += fmt::format("    <Time Value=\"{}\"/>\n", s.time);
    // Particles: one vertex per disk.
    x += fmt::format(
        "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
        "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\"/>\n",
        n);
    x += "     <Geometry GeometryType=\"XY\">\n" + item("/particles/position", n + " 2", "Float", 8) +
         "     </Geometry>\n";
    auto attribute = [&](const char* name, const char* type, const char* center, const std::string& path,
                         const std::string& dims, const char* nt, int prec) {
      return fmt::format("     <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">\n", name, type, center) +
             item(path, dims, nt, prec) + "     </Attribute>\n";
    };
    x += attribute("id", "Scalar", "Node", "/particles/id", n, "Int", 8);
    x += attribute("radius", "Scalar", "Node", "/particles/radius", n, "Float", 8);
    x += attribute("velocity", "Vector", "Node", "/particles/velocity", n + " 3", "Float", 8);
    x += attribute("omega", "Scalar", "Node", "/particles/omega", n, "Float", 8);
    x += attribute("theta", "Scalar", "Node", "/particles/theta", n, "Float", 8);
    x += attribute("force", "Vector", "Node", "/particles/force", n + " 3", "Float", 8);
    x += attribute("torque", "Scalar", "Node", "/particles/torque", n, "Float", 8);
    x += attribute("bonds", "Scalar", "Node", "/particles/bonds", n, "Int", 4);
    x += "    </Grid>\n";
    // Contacts: a two-node polyline between the centres of each pair.
    x += fmt::format(
        "    <Grid Name=\"contacts\" GridType=\"Uniform\">\n"
        "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"{}\" NodesPerElement=\"2\">\n",
        mc);
    x += item("/contacts/index", mc + " 2", "Int", 8) + "     </Topology>\n";
    x += "     <Geometry GeometryType=\"XY\">\n" + item("/particles/position", n + " 2", "Float", 8) +
         "     </Geometry>\n";
    x += attribute("fn", "Scalar", "Cell", "/contacts/fn", mc, "Float", 8);
    x += attribute("fs", "Scalar", "Cell", "/contacts/fs", mc, "Float", 8);
    x += attribute("bonded", "Scalar", "Cell", "/contacts/bonded", mc, "Char", 1);
    x += attribute("mode", "Scalar", "Cell", "/contacts/mode", mc, "Char", 1);
    x += "    </Grid>\n   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x;
}

}  // namespace bdem
