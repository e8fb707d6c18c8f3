// The disks listed in the scene (particles = [...]) or read from a packing ([packing]), and the
// checks of the whole list: no duplicate id, no two disks on one centre or deeply overlapping.
#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <tuple>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

namespace {

using KP = Keys<ParticleSpec, Loader>;
using KS = Keys<Scene, Loader>;

constexpr const char* kParticleNeeds = "every particle needs id, x, y and r";

const Table<ParticleSpec, Loader>& particle_table() {
  static const Table<ParticleSpec, Loader> t(
      "particles[]",
      {KP::id("id", "global particle id", &ParticleSpec::id).required(kParticleNeeds),
       KP::number("x", kAnyNumber, "m", "centre", &ParticleSpec::x).required(kParticleNeeds),
       KP::number("y", kAnyNumber, "m", "centre", &ParticleSpec::y).required(kParticleNeeds),
       KP::number("r", kPositive, "m", "radius", &ParticleSpec::r).required(kParticleNeeds),
       KP::number("vx", kAnyNumber, "m/s", "initial velocity", &ParticleSpec::vx),
       KP::number("vy", kAnyNumber, "m/s", "initial velocity", &ParticleSpec::vy),
       KP::number("omega", kAnyNumber, "rad/s", "initial spin", &ParticleSpec::w),
       KP::word("motion", "`free`: integrated from its forces",
                {{"free", Motion::Free}, {"fixed", Motion::Prescribed}, {"prescribed", Motion::Prescribed}},
                &ParticleSpec::motion)
           .then_check([](const Tab& t, ParticleSpec&, Loader&) {
             if (t.has("motion") && t.get("motion")->as_string().str == "fixed")
               for (const char* v : {"vx", "vy", "omega"})
                 if (t.has(v)) t.fail(v, "a fixed particle cannot have a velocity; use motion = \"prescribed\"");
           }),
       // The mass check takes the density of the particle's own type.
       KP::custom("type", ValueKind::String, "", "the particle's type, a name of [[types]]",
                  [](const Tab& t, ParticleSpec& p, Loader& l) {
                    p.type = particle_type(t, l);
                    if (auto bad = mass_problem(material_of(l.s.model, p.type), p.r)) t.fail("r", *bad);
                  })
           .default_is("the first of [[types]]")});
  return t;
}

/// [packing] file: the CSV file, relative to the scene's folder.
void read_packing_file(const Tab& t, Scene& s, Loader& l) {
  const auto* fv = t.get("file");
  const std::string file = t.string("file", "");
  if (file.empty()) t.fail(*fv, "file", "expected the name of a CSV file, got an empty string");
  const std::filesystem::path fp(file);
  const std::string full = (fp.is_absolute() || l.dir.empty()) ? file : (l.dir / fp).string();
  std::error_code ec;
  if (!std::filesystem::exists(full, ec)) t.fail(*fv, "file", fmt::format("cannot open '{}': no such file", full));
  if (!std::filesystem::is_regular_file(full, ec)) t.fail(*fv, "file", fmt::format("'{}' is not a file", full));
  if (!std::ifstream(full)) t.fail(*fv, "file", fmt::format("cannot open '{}': {}", full, std::strerror(errno)));
  read_particle_csv(full, s.model.material, s.particles, l.origin);
  s.count_at = fmt::format("{}: {}", t.at(*fv), t.key("file"));
}

const Table<Scene, Loader>& packing_table() {
  static const Table<Scene, Loader> t(
      "packing", {KS::custom("file", ValueKind::String, "", "CSV file of disks", read_packing_file)
                      .required("expected file = \"particles.csv\" (relative to the scene's folder)"),
                  KS::custom("type", ValueKind::String, "", "the type of every disk of the file, a name of [[types]]",
                             [](const Tab& t, Scene& s, Loader& l) {
                               const TypeId type = particle_type(t, l);
                               const auto* listed = l.top.array("particles");
                               // The file's rows were checked with the first type's density.
                               const MaterialParams mat = material_of(s.model, type);
                               for (std::size_t k = listed ? listed->size() : 0; k < s.particles.size(); ++k) {
                                 s.particles[k].type = type;
                                 if (type == 0) continue;
                                 if (auto bad = mass_problem(mat, s.particles[k].r))
                                   t.fail("type", fmt::format("disk {}: {}", s.particles[k].id, *bad));
                               }
                             })
                      .default_is("the first of [[types]]")});
  return t;
}

/// Refuses two disks with the same centre, and two disks overlapping by more than half the
/// smaller radius unless both are prescribed (a rough wall of fixed disks may overlap as it
/// likes): the contact law is for small overlaps, and a disk pushed out of a deep one leaves at
/// any speed. The disks go into square cells of side 2 r_max (so that two disks that touch are in
/// the same or adjacent cells), sorted by cell: O(n log n). Of all such pairs the one whose later
/// disk comes first in the scene is reported, at that disk's place.
void check_overlaps(const std::vector<ParticleSpec>& p, const Origins& origin) {
  const std::size_t n = p.size();
  if (n < 2) return;
  double r_max = 0, extent = 0;
  for (const auto& q : p) {
    r_max = std::max(r_max, q.r);
    extent = std::max({extent, std::fabs(q.x), std::fabs(q.y)});
  }
  // Cells no smaller than extent / 2^50, so that every cell index is an exact 64-bit integer.
  const double h = std::max(2.0 * r_max, extent * 0x1p-50);
  struct Entry {
    std::int64_t cy, cx;
    std::size_t k;
  };
  std::vector<Entry> cells(n);
  for (std::size_t k = 0; k < n; ++k)
    cells[k] = {static_cast<std::int64_t>(std::floor(p[k].y / h)), static_cast<std::int64_t>(std::floor(p[k].x / h)),
                k};
  const auto before = [](const Entry& a, const Entry& b) {
    return std::tie(a.cy, a.cx, a.k) < std::tie(b.cy, b.cx, b.k);
  };
  std::sort(cells.begin(), cells.end(), before);
  std::size_t best_a = n, best_b = n;  // the pair to report: later disk b first in scene order, then a
  const auto test = [&](std::size_t a, std::size_t b) {
    if (a > b) std::swap(a, b);
    if (b > best_b || (b == best_b && a >= best_a)) return;
    const auto &u = p[a], &v = p[b];
    const double dx = v.x - u.x, dy = v.y - u.y;
    const bool same = dx == 0.0 && dy == 0.0;
    const bool both_prescribed = u.motion != Motion::Free && v.motion != Motion::Free;
    if (same || (!both_prescribed && std::sqrt(dx * dx + dy * dy) < u.r + v.r - 0.5 * std::min(u.r, v.r))) {
      best_a = a;
      best_b = b;
    }
  };
  for (std::size_t c = 0; c < n;) {
    std::size_t end = c;
    while (end < n && cells[end].cy == cells[c].cy && cells[end].cx == cells[c].cx) ++end;
    for (std::size_t i = c; i < end; ++i)
      for (std::size_t j = i + 1; j < end; ++j) test(cells[i].k, cells[j].k);
    // The neighbour cells after this one in (cy, cx) order: (+1, 0) and the row above.
    const std::int64_t cy = cells[c].cy, cx = cells[c].cx;
    for (const auto& [oy, ox] : {std::pair{0, 1}, std::pair{1, -1}, std::pair{1, 0}, std::pair{1, 1}}) {
      const Entry lo{cy + oy, cx + ox, 0};
      for (auto it = std::lower_bound(cells.begin(), cells.end(), lo, before);
           it != cells.end() && it->cy == lo.cy && it->cx == lo.cx; ++it)
        for (std::size_t i = c; i < end; ++i) test(cells[i].k, it->k);
    }
    c = end;
  }
  if (best_b == n) return;
  const auto &a = p[best_a], &b = p[best_b];
  const Origin at = origin[best_b];
  // The entry's position key: particles[K].x, or the column x of a CSV row.
  const std::string key = at.key == "column id" ? "column x" : at.key.substr(0, at.key.size() - 2) + "x";
  if (a.x == b.x && a.y == b.y)
    throw SceneError(fmt::format(
        "{}: {}: particle {} has the same centre ({}, {}) as particle {} ({}); two disks cannot share a centre", at.at,
        key, b.id, b.x, b.y, a.id, origin[best_a].at));
  const double overlap = a.r + b.r - std::hypot(b.x - a.x, b.y - a.y);
  throw SceneError(fmt::format(
      "{}: {}: particles {} and {} ({}) overlap by {:.6g} m, more than half the smaller radius ({:.6g} m); the "
      "contact law is for small overlaps (a disk pushed out of a deep one leaves at any speed): move the disks "
      "apart, or make both prescribed",
      at.at, key, b.id, a.id, origin[best_a].at, overlap, std::min(a.r, b.r)));
}

}  // namespace

const TableInfo& particles_info() { return particle_table().info(); }
const TableInfo& packing_info() { return packing_table().info(); }

Origin Origins::operator[](std::size_t k) const {
  if (k < listed_.size()) return listed_[k];
  return {fmt::format("{}:{}", csv_file_, csv_line_.at(k - listed_.size())), "column id"};
}

std::optional<std::size_t> Loader::index_of(Gid g) const {
  if (s.specimen) {
    if (g < 1 || g > static_cast<Gid>(s.specimen->count)) return std::nullopt;
    return static_cast<std::size_t>(g - 1);
  }
  const auto it =
      std::lower_bound(by_id.begin(), by_id.end(), g, [&](std::size_t k, Gid v) { return s.particles[k].id < v; });
  if (it == by_id.end() || s.particles[*it].id != g) return std::nullopt;
  return *it;
}

void read_particles(Loader& l) {
  Scene& s = l.s;
  if (const auto* arr = l.top.array("particles")) {
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const Tab t(l.src, e, fmt::format("particles[{}]", k++));
      ParticleSpec p;
      particle_table().read(t, p, l);
      s.particles.push_back(p);
      l.origin.add_listed({l.src.at(*t.get("id")), t.key("id")});
    }
    s.count_at = fmt::format("{}: particles", l.src.at(*l.top.get("particles")));
  }
  if (const auto t = l.top.table("packing")) packing_table().read(*t, s, l);
}

void check_particles(Loader& l) {
  Scene& s = l.s;
  if (s.particles.empty() && !s.specimen)
    throw SceneError(
        fmt::format("{}: particles: the scene has no particles; give particles = [...] above the first [table] header, "
                    "or a [packing] file",
                    s.path));
  // Particles by id: for the duplicate check and the look-up of bonded pairs.
  l.by_id.resize(s.particles.size());
  for (std::size_t k = 0; k < l.by_id.size(); ++k) l.by_id[k] = k;
  std::stable_sort(l.by_id.begin(), l.by_id.end(),
                   [&](std::size_t a, std::size_t b) { return s.particles[a].id < s.particles[b].id; });
  for (std::size_t k = 1; k < l.by_id.size(); ++k) {
    const std::size_t a = l.by_id[k - 1], b = l.by_id[k];
    if (s.particles[a].id == s.particles[b].id)
      throw SceneError(fmt::format("{}: {}: duplicate particle id {} (also at {})", l.origin[b].at, l.origin[b].key,
                                   s.particles[b].id, l.origin[a].at));
  }
  check_overlaps(s.particles, l.origin);
}

}  // namespace bdem::scene_io
