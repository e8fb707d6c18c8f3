#include "drivers/specimen.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace bdem {

namespace {

/// Random sequential addition of disks [first, last) into the band [y0, y1] of the box, avoiding
/// every disk already placed (a uniform grid of cells of the largest diameter).
bool place_layer(const SpecimenSpec& spec, const std::vector<double>& r, std::size_t first, std::size_t last,
                 double width, double y0, double y1, std::vector<double>& x, std::vector<double>& y,
                 std::size_t placed_before) {
  const double cell = spec.d_max;
  const auto ncx = static_cast<std::int64_t>(width / cell) + 1;
  const double ymin = 0.0;
  const auto ncy = static_cast<std::int64_t>((y1 - ymin) / cell) + 2;
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(ncx * ncy));
  auto cell_of = [&](double px, double py) {
    const auto cx = std::clamp<std::int64_t>(static_cast<std::int64_t>(px / cell), 0, ncx - 1);
    const auto cy = std::clamp<std::int64_t>(static_cast<std::int64_t>((py - ymin) / cell), 0, ncy - 1);
    return std::pair<std::int64_t, std::int64_t>{cx, cy};
  };
  auto insert = [&](std::size_t k) {
    const auto [cx, cy] = cell_of(x[k], y[k]);
    grid[static_cast<std::size_t>(cy * ncx + cx)].push_back(k);
  };
  for (std::size_t k = 0; k < placed_before; ++k) insert(k);
  for (std::size_t k = first; k < last; ++k) {
    bool ok = false;
    for (std::uint64_t attempt = 0; attempt < 2000 && !ok; ++attempt) {
      const double px = r[k] + (width - 2 * r[k]) * counter_uniform(spec.seed, k, 2 * attempt + 1);
      const double py = y0 + r[k] + (y1 - y0 - 2 * r[k]) * counter_uniform(spec.seed, k, 2 * attempt + 2);
      const auto [cx, cy] = cell_of(px, py);
      ok = true;
      for (std::int64_t oy = cy - 1; oy <= cy + 1 && ok; ++oy)
        for (std::int64_t ox = cx - 1; ox <= cx + 1 && ok; ++ox) {
          if (ox < 0 || oy < 0 || ox >= ncx || oy >= ncy) continue;
          for (const std::size_t q : grid[static_cast<std::size_t>(oy * ncx + ox)]) {
            const double dx = x[q] - px, dy = y[q] - py, rs = r[q] + r[k];
            if (dx * dx + dy * dy < rs * rs) {
              ok = false;
              break;
            }
          }
        }
      if (ok) {
        x[k] = px;
        y[k] = py;
        insert(k);
      }
    }
    if (!ok) return false;
  }
  return true;
}

double unbalanced(const Engine& e) {
  const auto& p = e.particles;
  const auto& c = e.contacts;
  ExactSum net, con;
  std::int64_t n = 0, nc = 0;
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    net.add(std::hypot(p.fx[k], p.fy[k]));
    ++n;
  }
  for (std::size_t k = 0; k < c.size(); ++k)
    if (c.fn[k] != 0.0) {
      con.add(std::hypot(c.fn[k], c.fs[k]));
      ++nc;
    }
  if (nc == 0 || n == 0) return 0.0;
  return (net.value() / static_cast<double>(n)) / (con.value() / static_cast<double>(nc));
}

}  // namespace

ModelParams generation_model(const ModelParams& model_in, const SpecimenSpec& spec) {
  ModelParams model = model_in;
  model.damping = DampingParams{};
  model.damping.local_alpha = 0.7;
  model.gx = model.gy = 0.0;
  if (spec.friction >= 0) model.material.mu = spec.friction;
  model.rotation = spec.rotation;
  // Every generated disk is of the first type ([material]): the generation needs no table.
  model.types = TypeTable{};
  return model;
}

GeneratedSpecimen place_expansion(const SpecimenSpec& spec) {
  GeneratedSpecimen g;
  const auto r = specimen_radii(spec);
  specimen_box(spec, r, g.width, g.height);
  g.start_scale = expansion_start_scale(spec);
  const std::size_t n = r.size();
  // Placed largest first (random sequential addition fills more of the box that way), the disk
  // of grading index k at placement index k's place in this order.
  std::vector<std::size_t> by_size(n);
  for (std::size_t k = 0; k < n; ++k) by_size[k] = k;
  std::stable_sort(by_size.begin(), by_size.end(), [&](std::size_t a, std::size_t b) { return r[a] > r[b]; });
  std::vector<double> rs(n), x(n, 0.0), y(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) rs[k] = g.start_scale * r[by_size[k]];
  if (!place_layer(spec, rs, 0, n, g.width, 0.0, g.height, x, y, 0))
    throw SceneError(fmt::format(
        "specimen: the {} disks cannot be placed without overlap at an area fraction of {} (random sequential "
        "addition fills about 0.5 at most); choose a lower start_fraction",
        n, spec.start_fraction));
  // Spatial order: bands of one largest diameter from the bottom, by x within a band.
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  const double band = spec.d_max;
  auto band_of = [&](std::size_t k) { return static_cast<std::int64_t>(std::floor(y[k] / band)); };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto ba = band_of(a), bb = band_of(b);
    return ba != bb ? ba < bb : (x[a] != x[b] ? x[a] < x[b] : a < b);
  });
  g.particles.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    auto& q = g.particles[k];
    q.id = static_cast<Gid>(k + 1);
    q.x = x[order[k]];
    q.y = y[order[k]];
    q.r = r[by_size[order[k]]];
  }
  return g;
}

namespace {
/// The top wall's stress (Pa) above which a packing compacted to its target height has jammed.
constexpr double kJamStress = 5e6;
/// How many times the last layer is compacted again, each at a friction lower by a fifth.
constexpr int kJamRetries = 5;
}  // namespace

GeneratedSpecimen generate_ucm(const SpecimenSpec& spec, const ModelParams& model_in, double wall_kn,
                               const std::function<void(const std::string& where)>& poll) {
  GeneratedSpecimen g;
  const auto r = specimen_radii(spec);
  specimen_box(spec, r, g.width, g.height);
  const std::size_t n = r.size();
  const int layers = spec.layers;

  ModelParams model = generation_model(model_in, spec);
  Engine e;
  e.configure(model);
  auto wall = [&](const char* name, double px, double py, double nx, double ny) {
    e.walls.push_back(plane_wall(name, px, py, nx, ny, 0.0, 0.0, wall_kn));
  };
  wall("bottom", 0, 0, 0, 1);
  wall("top", 0, g.height, 0, -1);
  wall("left", 0, 0, 1, 0);
  wall("right", g.width, 0, -1, 0);

  std::vector<double> x(n, 0.0), y(n, 0.0);
  std::size_t placed = 0;
  const double dt = model.dt;
  double floor = 0.0;  // top of the compacted layers below
  for (int i = 1; i <= layers; ++i) {
    const std::size_t first = n * static_cast<std::size_t>(i - 1) / static_cast<std::size_t>(layers);
    const std::size_t last = n * static_cast<std::size_t>(i) / static_cast<std::size_t>(layers);
    double solid = 0;
    for (std::size_t k = first; k < last; ++k) solid += M_PI * r[k] * r[k];
    // A loose band (area fraction 0.4) above the layers already compacted.
    double band = solid / (0.4 * g.width);
    while (!place_layer(spec, r, first, last, g.width, floor, floor + band, x, y, placed)) band *= 1.25;
    e.particles.drop_ghosts();
    for (std::size_t k = first; k < last; ++k) {
      e.particles.add_owned(static_cast<Gid>(k + 1), x[k], y[k], r[k], model.disk_mass(0, r[k]), Motion::Free);
    }
    placed = last;
    e.walls[1].py = floor + band;
    e.walls[1].vx = e.walls[1].vy = 0;
    e.rebuild();
    e.compute_forces(0.0, g.steps);
    // Compact the new layer (and, through it, the ones below) to h_i.
    const double target = (g.height / layers) * (i + undercompaction(spec, i));
    auto poll_stop = [&] {
      if (poll && g.steps % 1000 == 0) poll(fmt::format("layer {} of {}, generation step {}", i, layers, g.steps));
    };
    // The last layer brings the packing to the target void ratio. Where the generation's friction
    // holds it too open to get there (it jams: the top wall meets a rigid skeleton), the layer is
    // compacted again from where it began at a friction lower by a fifth, until it fits; a
    // packing that does not jam never takes this path.
    const bool last_layer = i == layers;
    const Engine before = last_layer ? e : Engine{};
    for (int attempt = 0;; ++attempt) {
      Wall& top = e.walls[1];
      while (top.py > target) {
        top.vy = -std::min(spec.compaction_speed, (top.py - target) / dt);
        e.step_serial(++g.steps);
        poll_stop();
      }
      top.vy = 0;
      top.py = target;
      // Relax at rest until the packing is in equilibrium.
      for (int s = 1; s <= 200000; ++s) {
        e.step_serial(++g.steps);
        poll_stop();
        if (s % 500 == 0 && unbalanced(e) < 0.01) break;
      }
      // A jammed packing pushes the wall to stresses far above any consolidation stress.
      const double sigma_top = e.walls[1].force_y.value() / (g.width * model.material.thickness);
      if (!last_layer || std::fabs(sigma_top) <= kJamStress) break;
      if (attempt == kJamRetries)
        throw SceneError(fmt::format(
            "specimen: the target void ratio {} is too dense for these {} disks: the packing jams even at a "
            "last-layer friction of {:.3g} (top-wall stress {:.3g} Pa at the target height); choose a lower "
            "specimen.friction or a larger void_ratio (a packing of fewer disks jams looser: "
            "docs/scene-format.md, \"Preparing loose specimens\")",
            spec.void_ratio, n, model.material.mu, std::fabs(sigma_top)));
      model.material.mu *= 0.8;
      g.last_layer_friction = model.material.mu;
      e = before;
      e.configure(model);
    }
    floor = target;
    // Read back positions of every disk (the engine keeps them in insertion order).
    for (std::size_t k = 0; k < e.particles.n_owned(); ++k) {
      x[k] = e.particles.x[k];
      y[k] = e.particles.y[k];
    }
  }
  // The final state, at rest.
  const auto& p = e.particles;
  std::int64_t contacts = 0;
  for (std::size_t k = 0; k < e.contacts.size(); ++k)
    if (e.contacts.fn[k] > 0.0) ++contacts;
  g.coordination = 2.0 * static_cast<double>(contacts) / static_cast<double>(n);
  g.particles.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    auto& q = g.particles[k];
    q.id = p.id[k];
    q.x = p.x[k];
    q.y = p.y[k];
    q.r = p.r[k];
  }
  // Uniformity: void ratio of n horizontal bands of equal height (solid area by exact segments).
  std::vector<double> solid(static_cast<std::size_t>(layers), 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for_each_band_area(p.y[k], p.r[k], g.height, layers,
                       [&](int b, double area) { solid[static_cast<std::size_t>(b)] += area; });
  g.void_ratio = band_void_ratios(g.width, g.height, solid, g.layer_void_ratio);
  g.interior_trim = 2.0 * spec.d_max;
  std::vector<double> inner(static_cast<std::size_t>(layers), 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for_each_interior_band_area(p.x[k], p.y[k], p.r[k], g.width, g.height, g.interior_trim, layers,
                                [&](int b, double area) { inner[static_cast<std::size_t>(b)] += area; });
  g.interior_void_ratio = interior_void_ratios(g.width, g.height, g.interior_trim, inner);
  return g;
}

}  // namespace bdem
