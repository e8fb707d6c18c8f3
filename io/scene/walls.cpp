// The walls: [box] and [[walls]], and a generated [specimen] with its box of four walls.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

namespace {

/// [specimen]: the generation's parameters, and the stiffness of the box it makes.
struct SpecimenKeys {
  SpecimenSpec spec;
  double kn = 0;                              ///< N/m
  double platen_mu = 0, side_mu = 0, ks = 0;  ///< the box's wall friction in the stages, N/m
};

/// [box]: the rectangle and the stiffness of its four walls.
struct BoxKeys {
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;  ///< m
  double kn = 0;                                  ///< N/m
  double mu = 0;                                  ///< friction coefficient of the four walls
  double ks = 0;                                  ///< their shear stiffness, N/m
};

/// [[walls]]: the entry being read, for the wall's default name and the messages.
struct WallContext {
  Loader& l;
  std::size_t index;
};

using KS = Keys<SpecimenKeys, Loader>;
using KB = Keys<BoxKeys, Loader>;
using KW = Keys<WallSpec, WallContext>;

// The parts of the scene that the keys below fill.
constexpr auto spec = [](auto& k) -> auto& { return k.spec; };

/// The default stiffnesses of a wall: the material's.
double material_kn(const Loader& l) { return l.s.model.material.kn; }
double material_ks(const Loader& l) { return l.s.model.material.ks; }
constexpr const char* kWallFriction = "friction coefficient of disk–wall contacts (0: frictionless)";
constexpr const char* kWallKs = "shear stiffness of disk–wall contacts (with friction > 0)";
constexpr const char* kKsFrictionless = "ks applies to a frictional wall: give friction > 0 or remove ks";

const Table<SpecimenKeys, Loader>& specimen_table() {
  static const Table<SpecimenKeys, Loader> t(
      "specimen",
      {KS::integer("count", 1, std::int64_t{1} << 31, "", "number of disks", member_of(spec, &SpecimenSpec::count))
           .required("give the number of disks to generate"),
       KS::word("method", "how the specimen is made",
                {{"undercompaction", SpecimenMethod::Undercompaction}, {"expansion", SpecimenMethod::Expansion}},
                member_of(spec, &SpecimenSpec::method))
           .then_check([](const Tab& t, SpecimenKeys& k, Loader&) {
             const bool expansion = k.spec.method == SpecimenMethod::Expansion;
             if (expansion && t.has("undercompaction"))
               t.fail("undercompaction", "undercompaction applies to method = \"undercompaction\" only");
             if (!expansion && t.has("start_fraction"))
               t.fail("start_fraction", "start_fraction applies to method = \"expansion\" only");
           }),
       KS::number("start_fraction", closed_open(0.05, 0.6), "", "area fraction of the disks as placed",
                  member_of(spec, &SpecimenSpec::start_fraction)),
       KS::number("d_min", kPositive, "m", "smallest diameter", member_of(spec, &SpecimenSpec::d_min))
           .then_check([](const Tab& t, SpecimenKeys& k, Loader& l) {
             if (auto bad = mass_problem(l.s.model.material, 0.5 * k.spec.d_min)) t.fail("d_min", *bad);
           }),
       KS::number("d_max", kPositive, "m", "largest diameter", member_of(spec, &SpecimenSpec::d_max))
           .default_rule(fmt::format("{} (`d_min` if larger)", SpecimenSpec{}.d_max),
                         [](const SpecimenKeys& k, const Loader&) { return std::max(k.spec.d_max, k.spec.d_min); })
           .then_check([](const Tab& t, SpecimenKeys& k, Loader&) {
             if (k.spec.d_max < k.spec.d_min)
               t.fail("d_max", fmt::format("expected d_max >= d_min = {}, got {}", k.spec.d_min, k.spec.d_max));
           }),
       KS::integer("seed", 0, std::numeric_limits<std::int64_t>::max(), "", "random seed",
                   member_of(spec, &SpecimenSpec::seed)),
       KS::number("width", kPositive, "m", "box width", member_of(spec, &SpecimenSpec::width)).default_is("square box"),
       KS::number("void_ratio", closed(0.05, 10.0), "", "target planar void ratio of the box",
                  member_of(spec, &SpecimenSpec::void_ratio)),
       KS::integer("layers", 1, 1000, "", "number of layers", member_of(spec, &SpecimenSpec::layers)),
       KS::number("undercompaction", closed_open(0, 1), "", "undercompaction of the bottom layer",
                  member_of(spec, &SpecimenSpec::undercompaction)),
       KS::number("compaction_speed", kPositive, "m/s", "speed of the compacting top wall",
                  member_of(spec, &SpecimenSpec::compaction_speed)),
       KS::number("friction", closed(0, 1e3), "", "friction coefficient during the generation",
                  member_of(spec, &SpecimenSpec::friction))
           .default_is("`material.mu`"),
       KS::boolean("rotation", "false: disks do not turn during the generation",
                   member_of(spec, &SpecimenSpec::rotation)),
       KS::number("kn", kPositive, "N/m", "stiffness of the box walls", &SpecimenKeys::kn)
           .default_rule("`material.kn`", [](const SpecimenKeys&, const Loader& l) { return material_kn(l); }),
       KS::number("platen_friction", closed(0, 1e3), "",
                  "friction coefficient of the box's bottom and top walls in the stages (0: frictionless)",
                  &SpecimenKeys::platen_mu),
       KS::number("side_friction", closed(0, 1e3), "",
                  "friction coefficient of the box's left and right walls in the stages (0: frictionless)",
                  &SpecimenKeys::side_mu),
       KS::number("wall_ks", kPositive, "N/m", "shear stiffness of the box's frictional walls", &SpecimenKeys::ks)
           .default_rule("`material.ks`", [](const SpecimenKeys&, const Loader& l) { return material_ks(l); })
           .then_check([](const Tab& t, SpecimenKeys& k, Loader&) {
             if (t.has("wall_ks") && !(k.platen_mu > 0) && !(k.side_mu > 0))
               t.fail("wall_ks",
                      "wall_ks applies to frictional walls: give platen_friction or side_friction > 0, or "
                      "remove wall_ks");
           })});
  return t;
}

const Table<BoxKeys, Loader>& box_table() {
  constexpr const char* kNeeds = "a box needs xmin, xmax, ymin and ymax (m)";
  static const Table<BoxKeys, Loader> t(
      "box", {KB::number("xmin", kAnyNumber, "m", "left side", &BoxKeys::xmin).required(kNeeds),
              KB::number("xmax", kAnyNumber, "m", "right side", &BoxKeys::xmax).required(kNeeds),
              KB::number("ymin", kAnyNumber, "m", "bottom side", &BoxKeys::ymin).required(kNeeds),
              // Once the four sides are read, the rectangle they make.
              KB::number("ymax", kAnyNumber, "m", "top side", &BoxKeys::ymax)
                  .required(kNeeds)
                  .then_check([](const Tab& t, BoxKeys& b, Loader&) {
                    if (!(b.xmax > b.xmin))
                      t.fail("xmax", fmt::format("expected xmax > xmin = {}, got {}", b.xmin, b.xmax));
                    if (!(b.ymax > b.ymin))
                      t.fail("ymax", fmt::format("expected ymax > ymin = {}, got {}", b.ymin, b.ymax));
                  }),
              KB::number("kn", kPositive, "N/m", "normal stiffness of the four walls", &BoxKeys::kn)
                  .default_rule("`material.kn`", [](const BoxKeys&, const Loader& l) { return material_kn(l); }),
              KB::number("friction", closed(0, 1e3), "", kWallFriction, &BoxKeys::mu),
              KB::number("ks", kPositive, "N/m", kWallKs, &BoxKeys::ks)
                  .default_rule("`material.ks`", [](const BoxKeys&, const Loader& l) { return material_ks(l); })
                  .then_check([](const Tab& t, BoxKeys& b, Loader&) {
                    if (t.has("ks") && !(b.mu > 0)) t.fail("ks", kKsFrictionless);
                  })});
  return t;
}

/// Refuses a wall that has a disk centre on it or behind it.
void check_encloses(const Tab& t, const WallSpec& w, const Loader& l) {
  for (std::size_t q = 0; q < l.s.particles.size(); ++q) {
    const auto& p = l.s.particles[q];
    const double dist = (p.x - w.px) * w.nx + (p.y - w.py) * w.ny;
    if (!(dist > 0))
      t.fail("normal", fmt::format("wall {}: particle {} ({}) has its centre at ({}, {}), {} m {} the wall (the normal "
                                   "[{}, {}] must point towards every particle centre); fix point or normal, or set "
                                   "encloses = false",
                                   show_str(w.name), p.id, l.origin[q].at, p.x, p.y, std::fabs(dist),
                                   dist == 0 ? "on" : "behind", w.nx, w.ny));
  }
}

const Table<WallSpec, WallContext>& wall_table() {
  static const Table<WallSpec, WallContext> t(
      "walls[]",
      {KW::string("name", "name used in outputs", &WallSpec::name)
           .default_rule("`\"wallK\"`",
                         [](const WallSpec&, const WallContext& c) { return fmt::format("wall{}", c.index); })
           .then_check([](const Tab& t, WallSpec& w, WallContext& c) {
             if (w.name.empty()) t.fail("name", "expected a non-empty wall name");
             if (auto it = c.l.wall_at.find(w.name); it != c.l.wall_at.end())
               t.fail(t.has("name") ? *t.get("name") : t.value(), "name",
                      fmt::format("duplicate wall name {} (also at {})", show_str(w.name), it->second));
           }),
       KW::vec2("point", "m", "a point of the wall", [](auto& w) { return std::tie(w.px, w.py); })
           .required("a wall needs point = [x, y] and normal = [nx, ny]"),
       KW::vec2("normal", "", "points from the wall towards the particles",
                [](auto& w) { return std::tie(w.nx, w.ny); })
           .required("a wall needs point = [x, y] and normal = [nx, ny]")
           .then_check([](const Tab& t, WallSpec& w, WallContext&) {
             const double len = std::hypot(w.nx, w.ny);
             if (!(len > 0) || !std::isfinite(len))
               t.fail("normal", "expected a non-zero normal [nx, ny] (pointing towards the particles)");
             w.nx /= len;
             w.ny /= len;
           }),
       KW::vec2("velocity", "m/s", "constant velocity of the wall", [](auto& w) { return std::tie(w.vx, w.vy); }),
       KW::number("kn", kPositive, "N/m", "normal stiffness of disk–wall contacts", &WallSpec::kn)
           .default_rule("`material.kn`", [](const WallSpec&, const WallContext& c) { return material_kn(c.l); }),
       KW::number("friction", closed(0, 1e3), "", kWallFriction, &WallSpec::mu),
       KW::number("ks", kPositive, "N/m", kWallKs, &WallSpec::ks)
           .default_rule("`material.ks`", [](const WallSpec&, const WallContext& c) { return material_ks(c.l); })
           .then_check([](const Tab& t, WallSpec& w, WallContext&) {
             if (t.has("ks") && !(w.mu > 0)) t.fail("ks", kKsFrictionless);
           }),
       KW::boolean("encloses", "every disk centre must lie strictly on the normal's side of the wall",
                   &WallSpec::encloses)
           .then_check([](const Tab& t, WallSpec& w, WallContext& c) {
             if (w.encloses) check_encloses(t, w, c.l);
           })});
  return t;
}

}  // namespace

const TableInfo& specimen_info() { return specimen_table().info(); }
const TableInfo& box_info() { return box_table().info(); }
const TableInfo& walls_info() { return wall_table().info(); }

std::vector<WallSpec> box_walls(double x0, double y0, double x1, double y1, double kn, double mu, double ks) {
  return {{"bottom", x0, y0, 0, 1, 0, 0, kn, true, mu, ks},
          {"top", x0, y1, 0, -1, 0, 0, kn, true, mu, ks},
          {"left", x0, y0, 1, 0, 0, 0, kn, true, mu, ks},
          {"right", x1, y0, -1, 0, 0, 0, kn, true, mu, ks}};
}

void read_specimen(Loader& l) {
  const auto t = l.top.table("specimen");
  if (!t) return;
  for (const char* other : {"particles", "packing", "box", "walls"})
    if (l.top.has(other))
      t->fail(t->value(), "count",
              fmt::format("a generated specimen makes its own disks and box; remove '{}' from the scene", other));
  SpecimenKeys k;
  specimen_table().read(*t, k, l);
  double w = 0, h = 0;
  specimen_box(k.spec, w, h, l.specimen_rmin);
  l.s.count_at = fmt::format("{}: {}", t->at(*t->get("count")), t->key("count"));
  l.s.walls = box_walls(0, 0, w, h, k.kn);
  // The generation's box is frictionless (drivers/specimen.cpp); the stages' walls take the
  // friction given here.
  for (auto& wall : l.s.walls) {
    wall.mu = wall.ny != 0 ? k.platen_mu : k.side_mu;
    wall.ks = wall.mu > 0 ? k.ks : 0;
  }
  l.s.specimen = k.spec;
}

void read_walls(Loader& l) {
  Scene& s = l.s;
  if (const auto t = l.top.table("box")) {
    BoxKeys b;
    box_table().read(*t, b, l);
    for (std::size_t k = 0; k < s.particles.size(); ++k) {
      const auto& p = s.particles[k];
      const char* side = p.x <= b.xmin   ? "xmin"
                         : p.x >= b.xmax ? "xmax"
                         : p.y <= b.ymin ? "ymin"
                         : p.y >= b.ymax ? "ymax"
                                         : nullptr;
      if (side)
        t->fail(side, fmt::format("particle {} ({}) has its centre at ({}, {}), outside the box [{}, {}] x [{}, {}]",
                                  p.id, l.origin[k].at, p.x, p.y, b.xmin, b.xmax, b.ymin, b.ymax));
    }
    for (auto& w : box_walls(b.xmin, b.ymin, b.xmax, b.ymax, b.kn, b.mu, b.ks)) {
      l.wall_at[w.name] = t->at() + " ([box])";
      s.walls.push_back(std::move(w));
    }
  }
  if (const auto* arr = l.top.array("walls")) {
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const Tab t(l.src, e, fmt::format("walls[{}]", k));
      WallContext c{l, k};
      WallSpec w;
      wall_table().read(t, w, c);
      l.wall_at[w.name] = t.at();
      s.walls.push_back(w);
      ++k;
      if (s.walls.size() > kMaxWalls) t.fail(t.value(), "name", fmt::format("a scene has at most {} walls", kMaxWalls));
    }
  }
}

}  // namespace bdem::scene_io
