/// \file make_packing.cpp
/// Dense random polydisperse disk packings for the throughput benchmark (benchmarks/README.md).
///
///   bdem_make_packing tile OUT.csv [--n 5000] [--dmin 0.006] [--dmax 0.009] [--phi 0.8] [--z 3.5] [--seed 1]
///   bdem_make_packing replicate TILE.csv OUT.csv --nx NX --ny NY [--shuffle SEED]
///
/// `tile` places n disks (diameters uniform in [dmin, dmax]) at random without overlap in a
/// square box at a loose area fraction, then grows their radii at a constant rate with bdem's
/// own engine (walls of the box fixed, local damping 0.7, friction of the default material)
/// until the area fraction reaches `phi`; if the packing is not jammed by then (with the default
/// friction 0.2 it jams near 0.82-0.83), the growth goes on until the coordination number (2 x
/// touching pairs / disks, rattlers included) reaches `z`. The packing then settles with the
/// radii held, and the whole packing is scaled back so that the radii are the nominal ones.
/// The disks are written in a spatial order (horizontal bands of one largest diameter, by x in
/// each band) with ids 1..n, as a bdem packing CSV (`id,x,y,r`) whose first line is a comment
/// `# box XMIN YMIN XMAX YMAX` giving the box of walls the tile was compressed in.
///
/// `replicate` lays NX x NY copies of a tile side by side (copy t gets ids shifted by t times
/// the tile's largest id), so that adjacent copies touch along their former wall lines, and
/// writes the box of the whole block in the same comment. `--shuffle SEED` permutes the ids
/// and the file order at random (a spatially unordered packing, to measure cache effects).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "core/timestep.hpp"

namespace {

struct Disk {
  std::uint64_t id;
  double x, y, r;
};

struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

[[noreturn]] void usage(const std::string& msg) {
  std::fprintf(stderr,
               "bdem_make_packing: %s\n"
               "usage: bdem_make_packing tile OUT.csv [--n N] [--dmin D] [--dmax D] [--phi PHI] [--z Z] [--seed S]\n"
               "       bdem_make_packing replicate TILE.csv OUT.csv --nx NX --ny NY [--shuffle SEED]\n",
               msg.c_str());
  std::exit(2);
}

void write_csv(const std::string& path, const std::vector<Disk>& d, const Box& b) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  fmt::print(f, "# box {} {} {} {}\nid,x,y,r\n", b.x0, b.y0, b.x1, b.y1);
  for (const auto& q : d) fmt::print(f, "{},{},{},{}\n", q.id, q.x, q.y, q.r);
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path);
}

std::vector<Disk> read_csv(const std::string& path, Box& b) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::vector<Disk> out;
  bool have_box = false, header = false;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (std::sscanf(line.c_str(), "# box %lf %lf %lf %lf", &b.x0, &b.y0, &b.x1, &b.y1) == 4) have_box = true;
      continue;
    }
    if (!header) {
      if (line.rfind("id,x,y,r", 0) != 0) throw std::runtime_error(path + ": expected the header id,x,y,r");
      header = true;
      continue;
    }
    Disk q{};
    unsigned long long id = 0;
    if (std::sscanf(line.c_str(), "%llu,%lf,%lf,%lf", &id, &q.x, &q.y, &q.r) != 4)
      throw std::runtime_error(path + ": bad line '" + line + "'");
    q.id = id;
    out.push_back(q);
  }
  if (!have_box) throw std::runtime_error(path + ": no '# box XMIN YMIN XMAX YMAX' line (not a tile?)");
  return out;
}

/// Random sequential addition without overlap in [0, L]^2 (disks inside the box).
std::vector<Disk> random_placement(std::vector<double> radii, double L, std::mt19937_64& rng) {
  // Largest first: the usual way to reach a loose but not dilute polydisperse state quickly.
  std::sort(radii.begin(), radii.end(), std::greater<>());
  const double rmax = radii.front();
  const double h = 2.0 * rmax;
  const int nc = std::max(1, static_cast<int>(L / h));
  const double hc = L / nc;
  std::vector<std::vector<int>> cell(static_cast<std::size_t>(nc) * nc);
  std::vector<Disk> out;
  out.reserve(radii.size());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const double r : radii) {
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const double x = r + (L - 2 * r) * u(rng), y = r + (L - 2 * r) * u(rng);
      const int cx = std::min(nc - 1, static_cast<int>(x / hc)), cy = std::min(nc - 1, static_cast<int>(y / hc));
      bool ok = true;
      for (int oy = std::max(0, cy - 1); ok && oy <= std::min(nc - 1, cy + 1); ++oy)
        for (int ox = std::max(0, cx - 1); ok && ox <= std::min(nc - 1, cx + 1); ++ox)
          for (const int k : cell[static_cast<std::size_t>(oy) * nc + ox]) {
            const double dx = out[k].x - x, dy = out[k].y - y, rs = out[k].r + r;
            if (dx * dx + dy * dy < rs * rs) {
              ok = false;
              break;
            }
          }
      if (!ok) continue;
      cell[static_cast<std::size_t>(cy) * nc + cx].push_back(static_cast<int>(out.size()));
      out.push_back({0, x, y, r});
      placed = true;
    }
    if (!placed) throw std::runtime_error("random placement failed: the initial area fraction is too high");
  }
  return out;
}

/// Spatial order: bands of height `band` from the bottom, by x within a band.
void spatial_sort(std::vector<Disk>& d, double y0, double band) {
  std::sort(d.begin(), d.end(), [&](const Disk& a, const Disk& b) {
    const auto ba = static_cast<long>((a.y - y0) / band), bb = static_cast<long>((b.y - y0) / band);
    return ba != bb ? ba < bb : a.x < b.x;
  });
}

int cmd_tile(const std::string& out, int n, double dmin, double dmax, double phi, double z_target, unsigned seed) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ud(dmin, dmax);
  std::vector<double> radii(static_cast<std::size_t>(n));
  double area = 0;
  for (auto& r : radii) {
    r = 0.5 * ud(rng);
    area += M_PI * r * r;
  }
  const double L = std::sqrt(area / phi);  // final box side
  // Start with radii shrunk so that the area fraction is phi0; grow them back in the box.
  const double phi0 = 0.5;
  const double s0 = std::sqrt(phi0 / phi);
  std::vector<double> small(radii);
  for (auto& r : small) r *= s0;
  auto disks = random_placement(small, L, rng);
  for (auto& q : disks) q.r /= s0;  // nominal radius; the engine starts with q.r * s0

  bdem::Engine e;
  bdem::ModelParams m;  // default material (kn 2.1e8, ks 6e7, mu 0.2), density 2650, unit thickness
  m.damping.local_alpha = 0.7;
  const double rmin_nom = 0.5 * dmin;
  const double mmin = m.material.density * M_PI * rmin_nom * rmin_nom * m.material.thickness;
  m.dt = 0.3 * bdem::critical_step(mmin, m.material.kn, m.material.ks, m.material.kn).dt;
  m.skin = 0.2 * rmin_nom;
  e.configure(m);
  // Masses and inertias are those of the nominal disks throughout; only the radii grow.
  for (std::size_t k = 0; k < disks.size(); ++k) {
    const auto& q = disks[k];
    const double mass = m.material.density * M_PI * q.r * q.r * m.material.thickness;
    e.particles.add_owned(k + 1, q.x, q.y, q.r * s0, mass, bdem::Motion::Free);
  }
  auto wall = [&](const char* name, double px, double py, double nx, double ny) {
    bdem::Wall w;
    w.name = name;
    w.px = px;
    w.py = py;
    w.nx = nx;
    w.ny = ny;
    w.kn = m.material.kn;
    e.walls.push_back(w);
  };
  wall("bottom", 0, 0, 0, 1);
  wall("top", 0, L, 0, -1);
  wall("left", 0, 0, 1, 0);
  wall("right", L, 0, -1, 0);

  auto& p = e.particles;
  const std::size_t np = p.n_owned();
  // Growth: the scale goes from s0 to 1 in `grow_steps`; the radius change per step is far
  // below the overlaps of the final packing, so the packing stays quasi-static.
  const std::int64_t grow_steps = 20000;
  const std::int64_t settle_steps = 10000;
  const double rmax_nom = 0.5 * dmax;
  e.rebuild();
  double grown_since_rebuild = 0.0;  // largest radius increase since the last rebuild
  e.compute_forces(0.0, 0);
  std::int64_t step = 0;
  auto advance = [&](double scale_new, double scale_old) {
    ++step;
    const double d2 = e.kick_drift();
    if (scale_new != scale_old) {
      for (std::size_t k = 0; k < np; ++k) p.r[k] = disks[k].r * scale_new;
      grown_since_rebuild += rmax_nom * (scale_new - scale_old);
    }
    // Rebuild early enough that displacement plus growth never exceed the skin.
    if (std::sqrt(d2) + grown_since_rebuild > 0.5 * m.skin || e.needs_rebuild(d2)) {
      e.rebuild();
      grown_since_rebuild = 0.0;
    }
    e.compute_forces(m.dt, step);
    e.kick();
  };
  double scale = s0;
  for (std::int64_t s = 1; s <= grow_steps; ++s) {
    const double next = s0 + (1.0 - s0) * static_cast<double>(s) / static_cast<double>(grow_steps);
    advance(next, scale);
    scale = next;
  }
  // Below jamming the grown packing has almost no contacts: keep growing at the same rate
  // until the coordination number reaches z_target, then hold the radii and let it settle.
  const double ds = (1.0 - s0) / static_cast<double>(grow_steps);
  auto coordination = [&] {
    const auto& c = e.contacts;
    std::int64_t t = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
      const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
      const double rs = p.r[c.i[k]] + p.r[c.j[k]];
      t += dx * dx + dy * dy < rs * rs;
    }
    return 2.0 * static_cast<double>(t) / static_cast<double>(np);
  };
  std::int64_t press_steps = 0;
  while (coordination() < z_target) {
    for (int s = 0; s < 100; ++s, ++press_steps) {
      const double next = scale + ds;
      advance(next, scale);
      scale = next;
    }
    if (press_steps > 50 * grow_steps) throw std::runtime_error("the packing does not reach the coordination asked");
  }
  for (std::int64_t s = 0; s < settle_steps; ++s) advance(scale, scale);

  // Statistics of the final state.
  double ke = 0, ov_sum = 0, ov_max = 0;
  std::int64_t touching = 0;
  for (std::size_t k = 0; k < np; ++k) ke += 0.5 * p.m[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]);
  const auto& c = e.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
    const double ov = p.r[c.i[k]] + p.r[c.j[k]] - std::sqrt(dx * dx + dy * dy);
    if (ov > 0) {
      ++touching;
      ov_sum += ov;
      ov_max = std::max(ov_max, ov);
    }
  }
  std::vector<Disk> res(np);
  // Radii back to nominal by scaling the whole packing (positions, box) by 1/scale: the same
  // geometry, with the diameters in [dmin, dmax].
  for (std::size_t k = 0; k < np; ++k) res[k] = {0, p.x[k] / scale, p.y[k] / scale, disks[k].r};
  const double Lf = L / scale;
  spatial_sort(res, 0.0, dmax);
  for (std::size_t k = 0; k < np; ++k) res[k].id = k + 1;
  write_csv(out, res, Box{0, 0, Lf, Lf});
  const double secs = std::chrono::duration<double>(clock::now() - t0).count();
  const double dmean = 0.5 * (dmin + dmax);
  std::fprintf(stderr,
               "bdem_make_packing: %zu disks in a %.6g m box, area fraction %.4f, %lld steps (%lld rebuilds), "
               "coordination %.3f (touching pairs %lld), mean overlap %.3g d, max overlap %.3g d, "
               "kinetic energy %.3g J, %.1f s -> %s\n",
               np, Lf, area / (Lf * Lf), static_cast<long long>(step), static_cast<long long>(e.rebuilds()),
               2.0 * static_cast<double>(touching) / static_cast<double>(np), static_cast<long long>(touching),
               touching ? ov_sum / static_cast<double>(touching) / dmean : 0.0, ov_max / dmean, ke, secs, out.c_str());
  return 0;
}

int cmd_replicate(const std::string& tile, const std::string& out, int nx, int ny, long long shuffle_seed) {
  Box b;
  const auto t = read_csv(tile, b);
  if (t.empty()) throw std::runtime_error(tile + ": no disks");
  std::uint64_t idmax = 0;
  for (const auto& q : t) idmax = std::max(idmax, q.id);
  const double wx = b.x1 - b.x0, wy = b.y1 - b.y0;
  std::vector<Disk> all;
  all.reserve(t.size() * static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const auto copy = static_cast<std::uint64_t>(j * nx + i);
      for (const auto& q : t) all.push_back({q.id + copy * idmax, q.x + i * wx, q.y + j * wy, q.r});
    }
  if (shuffle_seed >= 0) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(shuffle_seed));
    std::vector<std::uint64_t> ids(all.size());
    std::iota(ids.begin(), ids.end(), 1);
    std::shuffle(ids.begin(), ids.end(), rng);
    for (std::size_t k = 0; k < all.size(); ++k) all[k].id = ids[k];
    std::sort(all.begin(), all.end(), [](const Disk& a, const Disk& c) { return a.id < c.id; });
  }
  write_csv(out, all, Box{b.x0, b.y0, b.x0 + nx * wx, b.y0 + ny * wy});
  std::fprintf(stderr, "bdem_make_packing: %zu disks (%d x %d tiles of %zu) in [%g, %g] x [%g, %g] -> %s\n", all.size(),
               nx, ny, t.size(), b.x0, b.x0 + nx * wx, b.y0, b.y0 + ny * wy, out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  if (a.empty()) usage("missing command");
  auto opt = [&](const std::string& name, const std::string& def) {
    for (std::size_t k = 0; k + 1 < a.size(); ++k)
      if (a[k] == name) return a[k + 1];
    return def;
  };
  try {
    if (a[0] == "tile") {
      if (a.size() < 2) usage("tile: missing OUT.csv");
      return cmd_tile(a[1], std::stoi(opt("--n", "5000")), std::stod(opt("--dmin", "0.006")),
                      std::stod(opt("--dmax", "0.009")), std::stod(opt("--phi", "0.8")), std::stod(opt("--z", "3.5")),
                      static_cast<unsigned>(std::stoul(opt("--seed", "1"))));
    }
    if (a[0] == "replicate") {
      if (a.size() < 3) usage("replicate: missing TILE.csv OUT.csv");
      return cmd_replicate(a[1], a[2], std::stoi(opt("--nx", "1")), std::stoi(opt("--ny", "1")),
                           std::stoll(opt("--shuffle", "-1")));
    }
    usage("unknown command '" + a[0] + "'");
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bdem_make_packing: %s\n", ex.what());
    return 1;
  }
}
