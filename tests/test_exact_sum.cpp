// ExactSum: associativity (any order, any split) and agreement with a long-double reference.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "core/exact_sum.hpp"

using bdem::ExactSum;

TEST_CASE("ExactSum is independent of order and of how the terms are split", "[exact]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-40, 40);
  std::vector<double> v(20000);
  for (auto& x : v) x = std::ldexp(mant(rng), expo(rng));
  ExactSum a;
  for (double x : v) a.add(x);
  const double ref = a.value();
  // Plain double summation in two orders disagrees; the exact sum does not.
  std::shuffle(v.begin(), v.end(), rng);
  ExactSum b;
  for (double x : v) b.add(x);
  CHECK(b.value() == ref);
  // Split into 3 partial sums combined in another order, as ranks would.
  ExactSum p[3];
  for (std::size_t k = 0; k < v.size(); ++k) p[k % 3].add(v[k]);
  ExactSum c = p[2];
  c += p[0];
  c += p[1];
  CHECK(c.value() == ref);
  // Through the integer words used by the MPI reduction.
  std::int64_t w[3][ExactSum::kWords];
  for (int k = 0; k < 3; ++k) p[k].to_words(w[k]);
  std::int64_t s[ExactSum::kWords] = {};
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < ExactSum::kWords; ++i) s[i] += w[k][i];
  CHECK(ExactSum::from_words(s).value() == ref);
  // And it is the correctly rounded sum to within the long-double reference's own error.
  long double ld = 0;
  std::sort(v.begin(), v.end(), [](double x, double y) { return std::fabs(x) < std::fabs(y); });
  for (double x : v) ld += x;
  CHECK(std::fabs(ref - static_cast<double>(ld)) <= 1e-12 * std::fabs(ref) + 1e-30);
}

TEST_CASE("ExactSum cancels exactly and flags NaN", "[exact]") {
  ExactSum s;
  s.add(1e20);
  s.add(3.5);
  s.add(-1e20);
  CHECK(s.value() == 3.5);  // plain doubles give 0 or 4 here
  s.add(std::nan(""));
  CHECK(std::isnan(s.value()));
  CHECK(s.poisoned());
}
