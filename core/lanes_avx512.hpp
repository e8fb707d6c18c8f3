#pragma once
/// \file lanes_avx512.hpp
/// The eight-lane type in an AVX-512 register (core/lanes.hpp), where the build has AVX-512
/// (BDEM_PAIR_SIMD). Each operation is one instruction whose IEEE result is that of the scalar
/// C++ operation lane by lane (add, sub, mul, div and sqrt are correctly rounded as the scalar
/// SSE2 instructions are). The ones whose equivalence is not obvious:
///  - unary minus flips the sign bit (xor with -0.0), as the compiler's scalar negation does;
///  - abs clears the sign bit (andnot with -0.0), as fabs does (NaN payloads pass);
///  - copysign is (|mag|) or (sign bit of s): std::copysign for every input;
///  - comparisons use the ordered predicates (_CMP_LT_OQ ...), false on a NaN as C++'s `<` is,
///    and != the unordered _CMP_NEQ_UQ, true on a NaN as C++'s `!=` is;
///  - select is a blend: the chosen operand's bits, a -0 or a NaN unchanged;
///  - max(a, b) is _mm512_max_pd(b, a), which returns its first operand if it is greater and
///    its second otherwise (both zeros or a NaN: the second): b if a < b, else a, which is
///    std::max(a, b); min likewise with _mm512_min_pd(b, a), std::min(a, b);
///  - sign blends +1 where v > 0 and -1 where v < 0 over 0, as lane::sign(double) does;
///  - gathers use signed 32-bit indices: a loop gathers only from arrays of at most 2^31 - 1
///    elements.
#include <immintrin.h>

#include "core/lanes.hpp"

#if !BDEM_PAIR_SIMD
#error "core/lanes_avx512.hpp needs a build for a CPU with AVX-512 (F, BW, DQ, VL)"
#endif

namespace bdem::lane {

/// Eight doubles in a __m512d.
struct Avx8 {
  __m512d v;
  Avx8() = default;
  Avx8(__m512d a) : v(a) {}                 // NOLINT(google-explicit-constructor)
  Avx8(double a) : v(_mm512_set1_pd(a)) {}  // NOLINT(google-explicit-constructor)
  friend Avx8 operator+(Avx8 a, Avx8 b) { return _mm512_add_pd(a.v, b.v); }
  friend Avx8 operator-(Avx8 a, Avx8 b) { return _mm512_sub_pd(a.v, b.v); }
  friend Avx8 operator*(Avx8 a, Avx8 b) { return _mm512_mul_pd(a.v, b.v); }
  friend Avx8 operator/(Avx8 a, Avx8 b) { return _mm512_div_pd(a.v, b.v); }
  friend Avx8 operator-(Avx8 a) { return _mm512_xor_pd(a.v, _mm512_set1_pd(-0.0)); }
  friend Mask8 operator<(Avx8 a, Avx8 b) { return Mask8(_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ)); }
  friend Mask8 operator<=(Avx8 a, Avx8 b) { return Mask8(_mm512_cmp_pd_mask(a.v, b.v, _CMP_LE_OQ)); }
  friend Mask8 operator>(Avx8 a, Avx8 b) { return Mask8(_mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ)); }
  friend Mask8 operator>=(Avx8 a, Avx8 b) { return Mask8(_mm512_cmp_pd_mask(a.v, b.v, _CMP_GE_OQ)); }
  friend Mask8 operator==(Avx8 a, Avx8 b) { return Mask8(_mm512_cmp_pd_mask(a.v, b.v, _CMP_EQ_OQ)); }
  friend Mask8 operator!=(Avx8 a, Avx8 b) { return Mask8(_mm512_cmp_pd_mask(a.v, b.v, _CMP_NEQ_UQ)); }
};

/// Eight local indices (signed 32-bit for the gathers).
struct AvxIndex8 {
  __m256i v;
};

inline Avx8 select(Mask8 m, Avx8 a, Avx8 b) { return _mm512_mask_blend_pd(m.bits, b.v, a.v); }
inline Avx8 abs(Avx8 a) { return _mm512_andnot_pd(_mm512_set1_pd(-0.0), a.v); }
inline Avx8 copysign(Avx8 mag, Avx8 s) {
  const __m512d sign = _mm512_set1_pd(-0.0);
  return _mm512_or_pd(_mm512_andnot_pd(sign, mag.v), _mm512_and_pd(sign, s.v));
}
inline Avx8 sqrt(Avx8 a) { return _mm512_sqrt_pd(a.v); }
inline Avx8 max(Avx8 a, Avx8 b) { return _mm512_max_pd(b.v, a.v); }
inline Avx8 min(Avx8 a, Avx8 b) { return _mm512_min_pd(b.v, a.v); }
inline Avx8 sign(Avx8 a) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d neg = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a.v, zero, _CMP_LT_OQ), zero, _mm512_set1_pd(-1.0));
  return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a.v, zero, _CMP_GT_OQ), neg, _mm512_set1_pd(1.0));
}

template <>
struct Lanes<Avx8> : EightLanes {
  using Idx = AvxIndex8;
  static Avx8 load(const double* p, Mask m) { return _mm512_maskz_loadu_pd(m.bits, p); }
  static Idx load_index(const Index* p, Mask m) { return {_mm256_maskz_loadu_epi32(m.bits, p)}; }
  static Avx8 gather(const double* base, Idx i, Mask m) {
    return _mm512_mask_i32gather_pd(_mm512_setzero_pd(), m.bits, i.v, base, 8);
  }
  static void store(double* p, Mask m, Avx8 v) { _mm512_mask_storeu_pd(p, m.bits, v.v); }
  static Mask test_bits(const std::uint8_t* p, Mask m, std::uint8_t bits) {
    return Mask8(static_cast<std::uint8_t>(
        _mm_mask_test_epi8_mask(m.bits, _mm_maskz_loadu_epi8(m.bits, p), _mm_set1_epi8(static_cast<char>(bits)))));
  }
  static Mask equal_byte(const std::uint8_t* p, Mask m, std::uint8_t value) {
    return Mask8(static_cast<std::uint8_t>(
        _mm_mask_cmpeq_epi8_mask(m.bits, _mm_maskz_loadu_epi8(m.bits, p), _mm_set1_epi8(static_cast<char>(value)))));
  }
  static double reduce_max(Avx8 v) {
    alignas(64) double l[8];
    _mm512_store_pd(l, v.v);
    return max_in_order(l);
  }
  static double reduce_sum(Avx8 v) {
    alignas(64) double l[8];
    _mm512_store_pd(l, v.v);
    return sum_in_order(l);
  }
  static std::size_t append(std::uint32_t* out, Mask m, std::uint32_t first) {
    const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    _mm256_mask_compressstoreu_epi32(out, m.bits, _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(first)), lanes));
    return static_cast<std::size_t>(std::popcount(static_cast<unsigned>(m.bits)));
  }
};

}  // namespace bdem::lane
