#pragma once
/// \file grading.hpp
/// Parameters and grading of a generated specimen: by multi-layer undercompaction (UCM), or by
/// radius expansion in the final box.
///
/// Undercompaction reference: M. J. Jiang, J. M. Konrad and S. Leroueil (2003), "An efficient technique for
/// generating homogeneous specimens for DEM studies", Computers and Geotechnics 30, 579-597.
/// The box of width W is filled in n layers; layer i (1 = bottom) is compacted to the height
/// h_i = (H/n) (i + U_i), where H is the final height and the undercompaction U_i falls linearly
/// from U_1 at the bottom to 0 at the top, so that compacting the layers above brings the lower
/// ones to the same final density. H follows from the target planar void ratio e:
/// W H = (1 + e) sum(pi r^2).
///
/// Radius expansion (a standard DEM preparation, e.g. PFC's radius expansion; see also
/// Jiang et al. 2003 for its comparison with undercompaction): the disks are placed by random
/// sequential addition in the final box at a fraction s0 of their radii, then grow together at a
/// uniform rate to their full size. No wall moves, so the steps it takes do not grow with the
/// specimen, and the decomposed step loop runs it on every rank.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace bdem {

/// How a specimen is generated.
enum class SpecimenMethod : std::uint8_t {
  Undercompaction = 0,  ///< layer by layer, compacted by the top wall (serial, every rank)
  Expansion = 1,        ///< all disks grown in the final box (decomposed over the ranks)
};

struct SpecimenSpec {
  SpecimenMethod method = SpecimenMethod::Undercompaction;
  std::int64_t count = 0;         ///< number of disks
  double d_min = 0.006;           ///< smallest diameter, m
  double d_max = 0.009;           ///< largest diameter, m (diameters uniform in [d_min, d_max])
  std::uint64_t seed = 1;         ///< random seed (counter-based: the same specimen on any rank count)
  double width = 0;               ///< box width W, m (0: a square specimen)
  double void_ratio = 0.28;       ///< target planar void ratio e
  int layers = 5;                 ///< n
  double undercompaction = 0.0;   ///< U_1 of the bottom layer (see docs/scene-format.md for the default)
  double compaction_speed = 0.2;  ///< speed of the compacting top wall, or (expansion) growth rate of d_max, m/s
  double start_fraction = 0.40;   ///< expansion: area fraction of the disks as placed, before they grow
  double friction = -1;           ///< friction during generation (< 0: the material's)
  bool rotation = true;           ///< whether disks turn during generation
};

/// Counter-based random number in [0, 1) from (seed, k, salt): splitmix64 of the three.
inline double counter_uniform(std::uint64_t seed, std::uint64_t k, std::uint64_t salt) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + k * 0xBF58476D1CE4E5B9ull + salt * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

/// Radius of the specimen's disk of grading index k (id k+1).
inline double specimen_radius(const SpecimenSpec& s, std::uint64_t k) {
  return 0.5 * (s.d_min + (s.d_max - s.d_min) * counter_uniform(s.seed, k, 0));
}

/// Radii of the specimen's disks, id k+1 for index k.
inline std::vector<double> specimen_radii(const SpecimenSpec& s) {
  std::vector<double> r(static_cast<std::size_t>(s.count));
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = specimen_radius(s, k);
  return r;
}

/// Width and final height of the box for the given radii.
inline void specimen_box(const SpecimenSpec& s, const std::vector<double>& r, double& width, double& height) {
  double area = 0;
  for (double x : r) area += M_PI * x * x;
  const double total = (1.0 + s.void_ratio) * area;
  width = s.width > 0 ? s.width : std::sqrt(total);
  height = total / width;
}

/// The box of specimen_box(s, specimen_radii(s), ...), to the bit, and the smallest radius,
/// computed disk by disk without holding the radii (a scene is checked before any memory for
/// its disks is taken).
inline void specimen_box(const SpecimenSpec& s, double& width, double& height, double& r_min) {
  double area = 0;
  r_min = std::numeric_limits<double>::infinity();
  for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(s.count); ++k) {
    const double x = specimen_radius(s, k);
    area += M_PI * x * x;
    r_min = std::min(r_min, x);
  }
  const double total = (1.0 + s.void_ratio) * area;
  width = s.width > 0 ? s.width : std::sqrt(total);
  height = total / width;
}

/// Expansion: the fraction s0 of the full radii at which the disks are placed, so that they
/// cover `start_fraction` of the final box, whose area fraction is 1 / (1 + e).
inline double expansion_start_scale(const SpecimenSpec& s) {
  return std::min(1.0, std::sqrt(s.start_fraction * (1.0 + s.void_ratio)));
}

/// Undercompaction of layer i (1-based) of n.
inline double undercompaction(const SpecimenSpec& s, int i) {
  return s.layers > 1 ? s.undercompaction * static_cast<double>(s.layers - i) / static_cast<double>(s.layers - 1) : 0.0;
}

/// Area of the part of a disk (centre height yc, radius r) between the lines y = a and y = b.
inline double disk_area_between(double yc, double r, double a, double b) {
  // Area of the disk below the line y = t.
  auto below = [&](double t) {
    const double h = std::clamp(t - yc, -r, r);  // signed distance of the line from the centre
    return r * r * (std::acos(-h / r)) + h * std::sqrt(r * r - h * h);
  };
  return below(b) - below(a);
}

/// Area of the disk (xc, yc, r) inside the rectangle [x0, x1] x [y0, y1], m^2: exact circle
/// segments where the disk lies between x0 and x1, else the chords of 64 equal slices in x, each
/// exact (the quadrature of tools/bands.py's disk_in_box, within 1e-4 of the disk's area).
inline double disk_area_in_box(double xc, double yc, double r, double x0, double x1, double y0, double y1) {
  if (xc + r <= x0 || xc - r >= x1 || yc + r <= y0 || yc - r >= y1) return 0.0;
  if (xc - r >= x0 && xc + r <= x1) return disk_area_between(yc, r, y0, y1);
  const double lo = std::max(xc - r, x0), hi = std::min(xc + r, x1);
  constexpr int n = 64;
  const double h = (hi - lo) / n;
  double s = 0.0;
  for (int k = 0; k < n; ++k) {
    const double u = lo + (k + 0.5) * h - xc;
    const double c = std::sqrt(std::max(0.0, r * r - u * u));
    s += std::max(0.0, std::min(yc + c, y1) - std::max(yc - c, y0)) * h;
  }
  return s;
}

/// The interior of a specimen's box of width x height: the box shrunk by `trim` on every side
/// (two largest diameters: the disks along a flat wall pack worse than inside), cut into `bands`
/// bands of equal height. Calls add(b, area) with the disk's area inside interior band b.
template <class Add>
void for_each_interior_band_area(double xc, double yc, double r, double width, double height, double trim, int bands,
                                 Add&& add) {
  const double h = (height - 2.0 * trim) / bands;
  for (int b = 0; b < bands; ++b) {
    const double lo = trim + h * b, hi = trim + h * (b + 1);
    if (yc + r > lo && yc - r < hi) add(b, disk_area_in_box(xc, yc, r, trim, width - trim, lo, hi));
  }
}

/// Whether a box of width x height has an interior at `trim` from its sides.
inline bool has_interior(double width, double height, double trim) { return width > 2.0 * trim && height > 2.0 * trim; }

/// The void ratio of each interior band (for_each_interior_band_area's) from its solid area: NaN
/// for a band that holds no disk, every band NaN for a box without an interior (has_interior).
inline std::vector<double> interior_void_ratios(double width, double height, double trim,
                                                const std::vector<double>& solid) {
  const double h = (height - 2.0 * trim) / static_cast<double>(solid.size());
  std::vector<double> e;
  for (const double v : solid)
    e.push_back(has_interior(width, height, trim) && v > 0 ? ((width - 2.0 * trim) * h - v) / v
                                                           : std::numeric_limits<double>::quiet_NaN());
  return e;
}

/// Calls add(b, area) with the area of the disk (centre height yc, radius r) inside band b, for
/// each of `bands` horizontal bands of equal height over [0, height] that the disk reaches.
template <class Add>
void for_each_band_area(double yc, double r, double height, int bands, Add&& add) {
  for (int b = 0; b < bands; ++b) {
    const double lo = height * b / bands, hi = height * (b + 1) / bands;
    if (yc + r > lo && yc - r < hi) add(b, disk_area_between(yc, r, lo, hi));
  }
}

/// The void ratio of each band (into `e`) and of the whole box of width x height, from the solid
/// area of each band (bands as for_each_band_area's).
inline double band_void_ratios(double width, double height, const std::vector<double>& solid, std::vector<double>& e) {
  const int bands = static_cast<int>(solid.size());
  e.assign(solid.size(), 0.0);
  double total = 0;
  for (int b = 0; b < bands; ++b) {
    const double lo = height * b / bands, hi = height * (b + 1) / bands;
    const double v = solid[static_cast<std::size_t>(b)];
    e[static_cast<std::size_t>(b)] = (width * (hi - lo) - v) / v;
    total += v;
  }
  return (width * height - total) / total;
}

}  // namespace bdem
