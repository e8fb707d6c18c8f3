// bdem check's listing of a scene's resolved parameters.
#include <fmt/format.h>

#include "io/scene.hpp"
#include "io/scene/loader.hpp"

namespace bdem {

namespace {

/// Width and height of the scene's box of four walls (the specimen's box).
std::pair<double, double> box_size(const Scene& s) {
  std::vector<Wall> walls;
  for (const auto& w : s.walls) walls.push_back(to_wall(w));
  const WallBox b = find_wall_box(walls);
  const auto at = [&](int k) -> const Wall& { return walls[static_cast<std::size_t>(k)]; };
  return {at(b.right).px - at(b.left).px, at(b.top).py - at(b.bottom).py};
}

std::string specimen_line(const Scene& s) {
  const auto& g = *s.specimen;
  const auto [w, h] = box_size(s);
  if (g.method == SpecimenMethod::Expansion)
    return fmt::format(
        "specimen         radius expansion: {} disks, d {}-{} m, e {}, placed at area fraction {}, seed {}, box {:.6g} "
        "x {:.6g} m",
        g.count, g.d_min, g.d_max, g.void_ratio, g.start_fraction, g.seed, w, h);
  return fmt::format(
      "specimen         undercompaction: {} disks, d {}-{} m, e {}, {} layers, U1 {}, seed {}, box {:.6g} x {:.6g} m",
      g.count, g.d_min, g.d_max, g.void_ratio, g.layers, g.undercompaction, g.seed, w, h);
}

}  // namespace

std::string describe(const Scene& s) {
  using namespace scene_io;
  const auto& m = s.model;
  std::string o;
  auto line = [&](const std::string& t) { o += t + "\n"; };
  line(fmt::format("scene            {}", s.path));
  line(fmt::format("particles        {}", s.particle_count()));
  if (s.specimen) line(specimen_line(s));
  std::vector<std::string> names;
  for (const auto& w : s.walls)
    names.push_back(w.mu > 0 ? fmt::format("{} with friction {} and ks {:g} N/m", w.name, w.mu, w.ks) : w.name);
  line(fmt::format("walls            {}{}", s.walls.size(),
                   names.empty() ? "" : fmt::format(" ({})", fmt::join(names, ", "))));
  line(fmt::format("material         {}{}", material_table().listing(s),
                   m.material.rolling() ? fmt::format(", rolling resistance mu_r {} with k_r = {} k_s R_r^2",
                                                      m.material.mu_roll, m.material.beta_roll)
                                        : std::string()));
  line(fmt::format("bond             {}", s.bonds_possible ? bond_table().listing(s) : "none"));
  if (s.bonds_possible)
    line(fmt::format("bonds to form    {} listed{}", s.bond_pairs.size(),
                     s.bond_all_contacts ? ", plus every initial contact" : ""));
  if (m.types.several()) {
    const auto& n = s.type_names;
    std::vector<std::string> types, pairs;
    for (std::size_t a = 0; a < n.size(); ++a) {
      types.push_back(fmt::format("{} (density {:.6g} kg/m^3)", n[a], m.types.density[a]));
      for (std::size_t b = a; b < n.size(); ++b) {
        const PairParams q = m.types.pairs(a, b);
        pairs.push_back(fmt::format("{}-{}: kn {:.4g}, ks {:.4g}, mu {:.4g}, knc {:.4g}, knt {:.4g}, ks_bond {:.4g}",
                                    n[a], n[b], q.kn, q.ks, q.mu, q.bond.knc, q.bond.knt, q.bond.ks));
      }
    }
    line(fmt::format("types            {}", fmt::join(types, ", ")));
    line(fmt::format("type pairs       {} (N/m)", fmt::join(pairs, "; ")));
  }
  line(fmt::format("damping          {}", damping_table().listing(s)));
  line(fmt::format("gravity          [{}, {}] m/s^2", m.gx, m.gy));
  line(fmt::format("critical dt      {:.6g} s ({})", s.critical.dt, s.critical.mode));
  line(fmt::format("dt               {:.6g} s ({})", m.dt,
                   s.dt_given ? fmt::format("given, {:.3f} of critical", m.dt / s.critical.dt)
                              : fmt::format("dt_factor {}", s.dt_factor)));
  if (s.stages.empty()) {
    line(fmt::format("steps            {} ({:.6g} s)", s.steps, static_cast<double>(s.steps) * m.dt));
  } else {
    for (std::size_t k = 0; k < s.stages.size(); ++k) {
      const auto& g = s.stages[k];
      line(fmt::format("stage {:<10} {} '{}': {}", k + 1, g.kind_name(), g.name, stage_summary(g)));
    }
  }
  line(fmt::format("skin             {:.6g} m", m.skin));
  line(fmt::format("rebuild frame    {}", s.rebuild_box ? "box" : "absolute"));
  line(fmt::format("simd             {}", !s.parallel.simd           ? "off: one contact and one disk at a time"
                                          : Engine::simd_available() ? "eight contacts and eight disks at a time"
                                                                     : "none in this build (no AVX-512)"));
  line(fmt::format("output           every {} steps; traces of {} particles, {} pairs every {} steps{}", s.output_every,
                   s.trace_particles.size(), s.trace_pairs.size(), s.trace_every,
                   s.final_state ? "; final state" : ""));
  line(fmt::format("parallel         {}", parallel_table().listing(s)));
  return o;
}

}  // namespace bdem
