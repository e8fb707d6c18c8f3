#pragma once
/// \file lanes.hpp
/// Lane types: the number types that the contact laws, the pair kinematics and the half kick
/// are written over, so that each is written once and evaluated one row (or disk) at a time or
/// eight at a time with the same IEEE operations in the same order.
///
/// A lane type V is one of
///  - `double`: one lane; its mask is `bool`, its index `Index`;
///  - `lane::Portable8`: eight lanes as `std::array<double, 8>`, each operation lane by lane
///    (every build: it is what tests/test_pair_simd.cpp compares with one lane on any CPU);
///  - `lane::Avx8`: eight lanes in an AVX-512 register (core/lanes_avx512.hpp, where the build
///    targets a CPU with AVX-512: BDEM_PAIR_SIMD).
/// The eight-lane types share the mask type `lane::Mask8` (bit l: lane l).
///
/// Values: `+ - * /` and unary `-` (with a `double` on either side, broadcast), comparisons giving
/// a mask, and the functions of namespace `lane`: select, abs, copysign, sqrt, min, max, sign.
/// Each is the C++ scalar operation lane by lane, bit for bit: correctly rounded IEEE
/// arithmetic (bdem builds with -ffp-contract=off, so no operation is fused with another; of
/// two NaN operands of + or *, which one's payload and sign the result carries is the
/// compiler's choice, in the scalar code as in the lanes);
/// `<`, `<=`, `>`, `>=`, `==` are false on a NaN (ordered) and `!=` true (unordered), as in C++;
/// select returns the chosen operand's bits (a -0 or a NaN passes unchanged).
/// Masks: `&`, `|`, `!` (the complement over every lane: combine it with the lanes that exist),
/// and any, none.
/// Memory (`lane::Lanes<V>`): masked loads (lanes off the mask read 0 and touch no memory),
/// gathers by index, masked stores, byte tests, reductions and the compressed store of the
/// numbers of the lanes of a mask. The one-lane type's loads and gathers ignore the mask: the
/// loops load only from rows and disks that exist.
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/types.hpp"

/// 1 where the build targets a CPU with AVX-512 (F, BW, DQ, VL; the default build compiles for
/// the build machine, CMake option BDEM_NATIVE): the pair loop then evaluates eight rows at a
/// time, and the kicks and the drift take eight disks at a time (Engine::simd), with lane::Avx8.
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#define BDEM_PAIR_SIMD 1
#else
#define BDEM_PAIR_SIMD 0
#endif

namespace bdem {

/// The eight-lane type of the engine's eight-at-a-time loops (Engine::lane_backend).
enum class LaneBackend : std::uint8_t {
  /// AVX-512 (lane::Avx8) where the build has it (BDEM_PAIR_SIMD); elsewhere the loops take one
  /// row and one disk at a time.
  Native,
  /// lane::Portable8, in every build: slower, the same bits (tests/test_pair_simd.cpp).
  Portable,
};

}  // namespace bdem

namespace bdem::lane {

// ---- One lane: double, bool, Index --------------------------------------------------------

inline double select(bool m, double a, double b) { return m ? a : b; }
inline double abs(double a) { return std::fabs(a); }
/// |mag| with the sign bit of s (for any s, a NaN or a zero too).
inline double copysign(double mag, double s) { return std::copysign(mag, s); }
inline double sqrt(double a) { return std::sqrt(a); }
/// std::max: b if a < b, else a (so a when either is NaN, and a of max(+0, -0)).
inline double max(double a, double b) { return a < b ? b : a; }
/// std::min: b if b < a, else a (so a when either is NaN, and a of min(+0, -0)).
inline double min(double a, double b) { return b < a ? b : a; }
/// +1, -1 or 0 (0 for a zero of either sign and for NaN), without a branch: in a packing the
/// signs of the velocities are random, and a branch on each mispredicts about half the time.
inline double sign(double v) { return static_cast<double>((v > 0.0) - (v < 0.0)); }
inline bool any(bool m) { return m; }
inline bool none(bool m) { return !m; }

// ---- Eight lanes ---------------------------------------------------------------------------

/// Mask of eight lanes, bit l for lane l.
struct Mask8 {
  std::uint8_t bits = 0;
  Mask8() = default;
  constexpr explicit Mask8(std::uint8_t b) : bits(b) {}
  /// Every lane if m, none otherwise.
  constexpr Mask8(bool m) : bits(m ? 0xFFu : 0u) {}  // NOLINT(google-explicit-constructor)
  friend constexpr Mask8 operator&(Mask8 a, Mask8 b) { return Mask8(static_cast<std::uint8_t>(a.bits & b.bits)); }
  friend constexpr Mask8 operator|(Mask8 a, Mask8 b) { return Mask8(static_cast<std::uint8_t>(a.bits | b.bits)); }
  friend constexpr Mask8 operator!(Mask8 a) { return Mask8(static_cast<std::uint8_t>(~a.bits)); }
  /// The first n lanes (all eight for n >= 8).
  static constexpr Mask8 first(std::size_t n) {
    return Mask8(static_cast<std::uint8_t>(n >= 8 ? 0xFFu : (1u << n) - 1u));
  }
};
inline bool any(Mask8 m) { return m.bits != 0; }
inline bool none(Mask8 m) { return m.bits == 0; }

/// Eight doubles, each operation the scalar one lane by lane.
struct Portable8 {
  std::array<double, 8> v;
  Portable8() = default;
  /// Every lane a (a broadcast).
  Portable8(double a) { v.fill(a); }  // NOLINT(google-explicit-constructor)

  template <class F>
  static Portable8 map(F f) {
    Portable8 r;
    for (std::size_t l = 0; l < 8; ++l) r.v[l] = f(l);
    return r;
  }
  template <class F>
  static Mask8 test(F f) {
    unsigned m = 0;
    for (std::size_t l = 0; l < 8; ++l) m |= f(l) ? 1u << l : 0u;
    return Mask8(static_cast<std::uint8_t>(m));
  }

  friend Portable8 operator+(const Portable8& a, const Portable8& b) {
    return map([&](std::size_t l) { return a.v[l] + b.v[l]; });
  }
  friend Portable8 operator-(const Portable8& a, const Portable8& b) {
    return map([&](std::size_t l) { return a.v[l] - b.v[l]; });
  }
  friend Portable8 operator*(const Portable8& a, const Portable8& b) {
    return map([&](std::size_t l) { return a.v[l] * b.v[l]; });
  }
  friend Portable8 operator/(const Portable8& a, const Portable8& b) {
    return map([&](std::size_t l) { return a.v[l] / b.v[l]; });
  }
  friend Portable8 operator-(const Portable8& a) {
    return map([&](std::size_t l) { return -a.v[l]; });
  }
  friend Mask8 operator<(const Portable8& a, const Portable8& b) {
    return test([&](std::size_t l) { return a.v[l] < b.v[l]; });
  }
  friend Mask8 operator<=(const Portable8& a, const Portable8& b) {
    return test([&](std::size_t l) { return a.v[l] <= b.v[l]; });
  }
  friend Mask8 operator>(const Portable8& a, const Portable8& b) {
    return test([&](std::size_t l) { return a.v[l] > b.v[l]; });
  }
  friend Mask8 operator>=(const Portable8& a, const Portable8& b) {
    return test([&](std::size_t l) { return a.v[l] >= b.v[l]; });
  }
  friend Mask8 operator==(const Portable8& a, const Portable8& b) {
    return test([&](std::size_t l) { return a.v[l] == b.v[l]; });
  }
  friend Mask8 operator!=(const Portable8& a, const Portable8& b) {
    return test([&](std::size_t l) { return a.v[l] != b.v[l]; });
  }
};

/// Eight local indices.
struct PortableIndex8 {
  std::array<Index, 8> v;
};

inline bool lane_on(Mask8 m, std::size_t l) { return ((m.bits >> l) & 1u) != 0; }

inline Portable8 select(Mask8 m, const Portable8& a, const Portable8& b) {
  return Portable8::map([&](std::size_t l) { return lane_on(m, l) ? a.v[l] : b.v[l]; });
}
inline Portable8 abs(const Portable8& a) {
  return Portable8::map([&](std::size_t l) { return lane::abs(a.v[l]); });
}
inline Portable8 copysign(const Portable8& mag, const Portable8& s) {
  return Portable8::map([&](std::size_t l) { return lane::copysign(mag.v[l], s.v[l]); });
}
inline Portable8 sqrt(const Portable8& a) {
  return Portable8::map([&](std::size_t l) { return lane::sqrt(a.v[l]); });
}
inline Portable8 max(const Portable8& a, const Portable8& b) {
  return Portable8::map([&](std::size_t l) { return lane::max(a.v[l], b.v[l]); });
}
inline Portable8 min(const Portable8& a, const Portable8& b) {
  return Portable8::map([&](std::size_t l) { return lane::min(a.v[l], b.v[l]); });
}
inline Portable8 sign(const Portable8& a) {
  return Portable8::map([&](std::size_t l) { return lane::sign(a.v[l]); });
}

// ---- Memory --------------------------------------------------------------------------------

/// Memory operations and properties of lane type V.
template <class V>
struct Lanes;

template <>
struct Lanes<double> {
  using Mask = bool;
  using Idx = Index;
  static constexpr std::size_t width = 1;
  /// The lanes that exist of `n` rows left.
  static Mask first(std::size_t n) { return n > 0; }
  static double load(const double* p, Mask) { return *p; }
  static Idx load_index(const Index* p, Mask) { return *p; }
  static double gather(const double* base, Idx i, Mask) { return base[i]; }
  static void store(double* p, Mask m, double v) {
    if (m) *p = v;
  }
  /// Lanes whose byte has one of `bits` set.
  static Mask test_bits(const std::uint8_t* p, Mask m, std::uint8_t bits) { return m && (*p & bits) != 0; }
  /// Lanes whose byte equals `value`.
  static Mask equal_byte(const std::uint8_t* p, Mask m, std::uint8_t value) { return m && *p == value; }
  /// The largest lane, lanes compared in order with lane::max.
  static double reduce_max(double v) { return v; }
  /// The sum of the lanes, added in order.
  static double reduce_sum(double v) { return v; }
  /// Stores first + l for each lane l of m, in lane order, at out; returns how many.
  static std::size_t append(std::uint32_t* out, Mask m, std::uint32_t first) {
    *out = first;
    return m ? 1 : 0;
  }
};

/// What the eight-lane types' memory operations share: the mask, the width, the lanes that
/// exist, and the reductions over the lanes in lane order.
struct EightLanes {
  using Mask = Mask8;
  static constexpr std::size_t width = 8;
  static Mask first(std::size_t n) { return Mask8::first(n); }
  /// The largest of eight values, compared in order with lane::max.
  static double max_in_order(const double* l) {
    double r = l[0];
    for (std::size_t k = 1; k < 8; ++k) r = lane::max(r, l[k]);
    return r;
  }
  /// The sum of eight values, added in order.
  static double sum_in_order(const double* l) {
    double r = l[0];
    for (std::size_t k = 1; k < 8; ++k) r += l[k];
    return r;
  }
};

template <>
struct Lanes<Portable8> : EightLanes {
  using Idx = PortableIndex8;
  static Portable8 load(const double* p, Mask m) {
    return Portable8::map([&](std::size_t l) { return lane_on(m, l) ? p[l] : 0.0; });
  }
  static Idx load_index(const Index* p, Mask m) {
    Idx r;
    for (std::size_t l = 0; l < 8; ++l) r.v[l] = lane_on(m, l) ? p[l] : 0;
    return r;
  }
  static Portable8 gather(const double* base, const Idx& i, Mask m) {
    return Portable8::map([&](std::size_t l) { return lane_on(m, l) ? base[i.v[l]] : 0.0; });
  }
  static void store(double* p, Mask m, const Portable8& v) {
    for (std::size_t l = 0; l < 8; ++l)
      if (lane_on(m, l)) p[l] = v.v[l];
  }
  static Mask test_bits(const std::uint8_t* p, Mask m, std::uint8_t bits) {
    return Portable8::test([&](std::size_t l) { return lane_on(m, l) && (p[l] & bits) != 0; });
  }
  static Mask equal_byte(const std::uint8_t* p, Mask m, std::uint8_t value) {
    return Portable8::test([&](std::size_t l) { return lane_on(m, l) && p[l] == value; });
  }
  static double reduce_max(const Portable8& v) { return max_in_order(v.v.data()); }
  static double reduce_sum(const Portable8& v) { return sum_in_order(v.v.data()); }
  static std::size_t append(std::uint32_t* out, Mask m, std::uint32_t first) {
    std::size_t n = 0;
    for (std::uint32_t l = 0; l < 8; ++l)
      if (lane_on(m, l)) out[n++] = first + l;
    return n;
  }
};

template <class V>
using MaskOf = typename Lanes<V>::Mask;

/// Calls f(l) for each lane l of mask m, in increasing order.
template <class F>
void for_each_lane(Mask8 m, F&& f) {
  for (unsigned b = m.bits; b != 0; b &= b - 1) f(static_cast<std::size_t>(std::countr_zero(b)));
}
template <class F>
void for_each_lane(bool m, F&& f) {
  if (m) f(std::size_t{0});
}

}  // namespace bdem::lane

// The AVX-512 type, declared with the others so that the templates written over a lane type
// (laws, kinematics, the half kick) find its operations where they name them (lane::sqrt ...).
#if BDEM_PAIR_SIMD
#include "core/lanes_avx512.hpp"
#endif
