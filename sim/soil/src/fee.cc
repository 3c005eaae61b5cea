#include "autodig/soil/fee.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace autodig::soil {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBig = std::numeric_limits<double>::infinity();

// P(beta) from precomputed cotangents; +inf where the wedge is not admissible.
inline double PAt(const FeeSoil& s, double cot_a, double c_ad, double s_ad, double cot_b,
                  double cot_bp, double sum_d2, double sum_d, double q, FeeFactors* f) {
  const double denom = c_ad + s_ad * cot_bp;
  if (!(denom > 1e-12)) return kBig;
  const double inv = 1.0 / denom;
  const double ng = 0.5 * (cot_a + cot_b) * inv;
  const double nc = (1.0 + cot_b * cot_bp) * inv;
  const double nq = (cot_a + cot_b) * inv;
  const double na = (1.0 - cot_a * cot_bp) * inv;
  const double p =
      sum_d2 * s.density * s.gravity * ng + sum_d * (s.cohesion * nc + q * nq + s.adhesion * na);
  if (!(p > 0.0)) return kBig;
  if (f) *f = FeeFactors{ng, nc, nq, na, denom};
  return p;
}

inline double Cot(double x) { return std::cos(x) / std::sin(x); }

}  // namespace

FeeFactors FeeFactorsAt(const FeeSoil& s, double alpha, double beta) {
  FeeFactors f;
  const double cot_a = Cot(alpha), cot_b = Cot(beta), cot_bp = Cot(beta + s.phi);
  f.denom = std::cos(alpha + s.delta) + std::sin(alpha + s.delta) * cot_bp;
  f.n_gamma = 0.5 * (cot_a + cot_b) / f.denom;
  f.n_c = (1.0 + cot_b * cot_bp) / f.denom;
  f.n_q = (cot_a + cot_b) / f.denom;
  f.n_a = (1.0 - cot_a * cot_bp) / f.denom;
  return f;
}

FeeResult FeeForceSum(const FeeSoil& s, double alpha, double sum_d2, double sum_d, double q,
                      int scan) {
  FeeResult r;
  if (!(sum_d > 0.0) || scan < 3) return r;
  const double cot_a = Cot(alpha), c_ad = std::cos(alpha + s.delta),
               s_ad = std::sin(alpha + s.delta);
  auto p_of = [&](double beta, FeeFactors* f) {
    return PAt(s, cot_a, c_ad, s_ad, Cot(beta), Cot(beta + s.phi), sum_d2, sum_d, q, f);
  };
  const double hi = kPi - s.phi;
  const double step = hi / scan;
  int best = -1;
  double best_p = kBig;
  for (int i = 0; i < scan; ++i) {
    const double p = p_of((i + 0.5) * step, nullptr);
    if (p < best_p) best_p = p, best = i;
  }
  if (best < 0) return r;
  // Golden-section search on the bracket around the best scan point.
  double a = std::max(1e-9, (best - 0.5) * step), b = std::min(hi - 1e-9, (best + 1.5) * step);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = p_of(x1, nullptr), f2 = p_of(x2, nullptr);
  while (b - a > 1e-8) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = p_of(x1, nullptr);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = p_of(x2, nullptr);
    }
  }
  r.beta = 0.5 * (a + b);
  r.force = p_of(r.beta, &r.factors);
  if (!std::isfinite(r.force)) r = FeeResult{};
  return r;
}

FeeComponents FeeToolComponents(const FeeSoil& s, double alpha, double force, double width_depth) {
  FeeComponents c;
  const double adh = s.adhesion * width_depth;
  c.along_cut = -force * std::sin(alpha + s.delta) - adh * Cot(alpha);
  c.normal = -force * std::cos(alpha + s.delta) + adh;
  return c;
}

FeeSolver::FeeSolver(const FeeSoil& s) : soil_(s) {
  const double step = (kPi - s.phi) / kGrid;
  for (int i = 0; i < kGrid; ++i) {
    beta_[i] = (i + 0.5) * step;
    cot_b_[i] = Cot(beta_[i]);
    cot_bp_[i] = Cot(beta_[i] + s.phi);
  }
}

FeeResult FeeSolver::Solve(double alpha, double sum_d2, double sum_d, double q) const {
  FeeResult r;
  if (!(sum_d > 0.0)) return r;
  const FeeSoil& s = soil_;
  const double cot_a = Cot(alpha), c_ad = std::cos(alpha + s.delta),
               s_ad = std::sin(alpha + s.delta);
  std::array<double, kGrid> p;
  int best = -1;
  double best_p = kBig;
  for (int i = 0; i < kGrid; ++i) {
    p[i] = PAt(s, cot_a, c_ad, s_ad, cot_b_[i], cot_bp_[i], sum_d2, sum_d, q, nullptr);
    if (p[i] < best_p) best_p = p[i], best = i;
  }
  if (best < 0) return r;
  double beta = beta_[best];
  if (best > 0 && best < kGrid - 1 && std::isfinite(p[best - 1]) && std::isfinite(p[best + 1])) {
    // Vertex of the parabola through the three grid points (uniform spacing h).
    const double h = beta_[1] - beta_[0];
    const double den = p[best - 1] - 2.0 * p[best] + p[best + 1];
    if (den > 0.0) {
      const double off = 0.5 * h * (p[best - 1] - p[best + 1]) / den;
      if (std::abs(off) <= h) beta += off;
    }
  }
  FeeFactors f;
  double pb = PAt(s, cot_a, c_ad, s_ad, Cot(beta), Cot(beta + s.phi), sum_d2, sum_d, q, &f);
  if (!(pb <= best_p)) {  // the refinement can only help; fall back to the grid point
    beta = beta_[best];
    pb = PAt(s, cot_a, c_ad, s_ad, cot_b_[best], cot_bp_[best], sum_d2, sum_d, q, &f);
  }
  r.force = pb;
  r.beta = beta;
  r.factors = f;
  return r;
}

}  // namespace autodig::soil
