// Gershgorin bound on the highest frequency of the linearised contact network
// (Engine::network_bound, docs/model.md "Integration and time step").
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/engine.hpp"
#include "core/geometry.hpp"
#include "core/laws/wall.hpp"

namespace bdem {

NetworkBound Engine::network_bound() const {
  // Each contact adds k b b^T to the stiffness matrix K over (x, y, theta) of its two disks, with
  // b = (-n, 0 | n, 0) for the normal spring and b = (-t, -r_i | t, -r_j) for the shear spring,
  // t = (-n_y, n_x) (the shear sense of core/geometry.hpp). In A = M^-1/2 K M^-1/2 the term is
  // k c c^T with c = M^-1/2 b, whose row r has absolute sum k |c_r| |c|_1; Gershgorin bounds the
  // largest eigenvalue of A by the largest row sum of |A|, and |A| by the sum of the terms.
  const auto& p = particles;
  const auto& c = contacts;
  const std::size_t n = p.n_owned();
  // Per pair of types [n a + b]: the unbonded and the bonded stiffnesses.
  struct Stiff {
    double kn, ks, kn_bond, ks_bond;
  };
  const std::size_t nt = model.n_types();
  std::vector<Stiff> stiff;
  for (std::size_t a = 0; a < nt; ++a)
    for (std::size_t b = 0; b < nt; ++b) {
      const PairParams q = model.pair(static_cast<TypeId>(a), static_cast<TypeId>(b));
      stiff.push_back({q.kn, q.ks, std::max(q.bond.knc, q.bond.knt), q.bond.ks});
    }
  std::vector<std::vector<Index>> cand;  // the walls' candidates in storage order
  for (const auto& w : walls) {
    cand.push_back(w.candidates);
    std::sort(cand.back().begin(), cand.back().end());
  }
  std::vector<std::size_t> at(walls.size(), 0);
  NetworkBound best;
  for (std::size_t k = 0; k < n; ++k) {
    const double smk = std::sqrt(p.inv_m[k]), sik = model.rotation ? std::sqrt(p.inv_I[k]) : 0.0;
    double rx = 0.0, ry = 0.0, rt = 0.0;
    for (std::uint32_t e = c.adj_start[k]; e < c.adj_start[k + 1]; ++e) {
      const std::uint32_t row = c.adj[e] >> 1;
      const Index o = (c.adj[e] & 1u) ? c.i[row] : c.j[row];
      const double rs = p.r[k] + p.r[o];
      const SeparationOf<double> sep = separation(p.x[k], p.y[k], p.x[o], p.y[o]);
      const bool bonded = (c.flags[row] & ContactStore::kBonded) != 0;
      if (!bonded && !touching(sep, rs)) continue;
      const ContactFrameOf<double> fr = contact_frame(sep, rs);
      if (!(fr.d > 0.0)) continue;
      const double ax = std::fabs(fr.nx), ay = std::fabs(fr.ny);
      const Stiff& st = stiff[nt * p.type[k] + p.type[o]];
      const double kn = bonded ? st.kn_bond : st.kn, ks = bonded ? st.ks_bond : st.ks;
      const double smo = std::sqrt(p.inv_m[o]), sio = model.rotation ? std::sqrt(p.inv_I[o]) : 0.0;
      const double ln = (ax + ay) * (smk + smo);           // |c|_1, normal spring
      const double ls = ln + p.r[k] * sik + p.r[o] * sio;  // |c|_1, shear spring
      rx += kn * ax * smk * ln + ks * ay * smk * ls;
      ry += kn * ay * smk * ln + ks * ax * smk * ls;
      rt += ks * p.r[k] * sik * ls;
      // The rolling spring, b = (0, 0, -1 | 0, 0, 1): on the spins alone.
      if (!bonded && model.material.rolling() && model.rotation) {
        const double rr = p.r[k] * p.r[o] / rs;
        rt += model.material.beta_roll * ks * rr * rr * sik * (sik + sio);
      }
    }
    for (std::size_t w = 0; w < walls.size(); ++w) {
      auto& a = at[w];
      while (a < cand[w].size() && cand[w][a] < k) ++a;
      if (a == cand[w].size() || cand[w][a] != k) continue;
      const Wall& W = walls[w];
      if (!(wall_overlap(W, p.x[k], p.y[k], p.r[k]) > 0.0)) continue;
      const WallLaw law(W, model.damping);
      const double kw = law.kn;
      const double ax = std::fabs(W.nx), ay = std::fabs(W.ny);
      rx += kw * ax * (ax + ay) * p.inv_m[k];
      ry += kw * ay * (ax + ay) * p.inv_m[k];
      if (law.mu > 0.0) {
        // The shear spring along s = (-n_y, n_x), on the disk alone (the wall does not move).
        const double ls = (ax + ay) * smk + p.r[k] * sik;
        rx += law.ks * ay * smk * ls;
        ry += law.ks * ax * smk * ls;
        rt += law.ks * p.r[k] * sik * ls;
      }
    }
    const double row = std::max({rx, ry, rt});
    if (row > best.omega2 || (row == best.omega2 && row > 0.0 && p.id[k] < best.disk)) best = {row, p.id[k]};
  }
  return best;
}

}  // namespace bdem
