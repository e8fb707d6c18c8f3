#pragma once
/// \file exact_sum.hpp
/// Order-independent summation of doubles in wide fixed point.
///
/// Each term is rounded toward zero onto the grid 2^kLsbExp (a per-term, order-free step) and
/// added as integers into 32-bit limbs held in int64, so the sum is associative: any order of
/// additions, and any split across MPI ranks followed by an integer reduction of the limbs, gives
/// the same bits (docs/determinism.md, point 4). Range: |sum| < 2^(kLsbExp + 32 kLimbs - 1), i.e.
/// about 1e57 with the grid at 2^-200 (about 6e-61); smaller terms are dropped.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace bdem {

class ExactSum {
 public:
  static constexpr int kLimbs = 13;
  static constexpr int kLsbExp = -224;  ///< value of bit 0 of limb 0 is 2^kLsbExp

  ExactSum() = default;
  explicit ExactSum(double v) { add(v); }

  /// Adds one term. A NaN or infinite term, or one beyond the range, poisons the sum.
  void add(double v) {
    if (v == 0.0) return;
    if (!std::isfinite(v)) {
      bad_ = 1;
      return;
    }
    int e = 0;
    const double f = std::frexp(std::fabs(v), &e);  // |v| = f 2^e, f in [0.5, 1)
    // Integer mantissa M = f 2^53, |v| = M 2^(e-53); bit position of M's lsb on our grid:
    int pos = e - 53 - kLsbExp;
    auto mant = static_cast<std::uint64_t>(std::ldexp(f, 53));
    if (pos < 0) {
      if (pos <= -64) return;
      mant >>= -pos;
      pos = 0;
    }
    const int limb = pos / 32;
    const int shift = pos % 32;
    if (limb + 2 >= kLimbs) {
      bad_ = 1;
      return;
    }
    // mant < 2^53, shifted < 2^85: spans three limbs.
    __extension__ using u128 = unsigned __int128;
    const u128 wide = static_cast<u128>(mant) << shift;
    const auto p0 = static_cast<std::int64_t>(static_cast<std::uint32_t>(wide));
    const auto p1 = static_cast<std::int64_t>(static_cast<std::uint32_t>(wide >> 32));
    const auto p2 = static_cast<std::int64_t>(static_cast<std::uint64_t>(wide >> 64));
    if (v > 0) {
      l_[limb] += p0, l_[limb + 1] += p1, l_[limb + 2] += p2;
    } else {
      l_[limb] -= p0, l_[limb + 1] -= p1, l_[limb + 2] -= p2;
    }
    if (++pending_ >= kNormaliseEvery) normalise();
  }

  ExactSum& operator+=(const ExactSum& o) {
    normalise();
    ExactSum t = o;
    t.normalise();
    for (int k = 0; k < kLimbs; ++k) l_[k] += t.l_[k];
    bad_ |= t.bad_;
    pending_ = 1;
    normalise();
    return *this;
  }

  /// Carries so that limbs 0..kLimbs-2 are in [0, 2^32) and the top limb holds the sign.
  void normalise() {
    for (int k = 0; k + 1 < kLimbs; ++k) {
      const std::int64_t carry = l_[k] >> 32;  // arithmetic shift: floor division
      l_[k] -= carry * (std::int64_t{1} << 32);
      l_[k + 1] += carry;
    }
    if (l_[kLimbs - 1] > (std::int64_t{1} << 30) || l_[kLimbs - 1] < -(std::int64_t{1} << 30)) bad_ = 1;
    pending_ = 0;
  }

  /// The sum rounded to double (NaN if poisoned). Deterministic: depends only on the limbs.
  [[nodiscard]] double value() const {
    ExactSum t = *this;
    t.normalise();
    if (t.bad_) return std::nan("");
    // Accumulate from the top limb down in long double; the limbs are canonical, so the
    // result is a fixed function of the exact sum.
    long double acc = 0.0L;
    for (int k = kLimbs - 1; k >= 0; --k) acc = acc * 4294967296.0L + static_cast<long double>(t.l_[k]);
    return static_cast<double>(std::ldexp(acc, kLsbExp));
  }

  [[nodiscard]] bool poisoned() const { return bad_ != 0; }

  /// Raw limbs for an integer reduction over ranks (normalised first). Layout: kLimbs int64
  /// limbs then one int64 poison flag.
  static constexpr int kWords = kLimbs + 1;
  void to_words(std::int64_t* out) {
    normalise();
    std::memcpy(out, l_.data(), sizeof(l_));
    out[kLimbs] = bad_;
  }
  static ExactSum from_words(const std::int64_t* in) {
    ExactSum s;
    std::memcpy(s.l_.data(), in, sizeof(s.l_));
    s.bad_ = in[kLimbs] != 0;
    s.pending_ = 1;
    s.normalise();
    return s;
  }

 private:
  static constexpr int kNormaliseEvery = 1 << 29;
  std::array<std::int64_t, kLimbs> l_{};
  std::int64_t bad_ = 0;
  int pending_ = 0;
};

}  // namespace bdem
