// The Fundamental Earthmoving Equation (McKyes 1985 form of Reece 1964), SOIL-MODEL.md §1:
//   P = w (gamma g d^2 N_gamma + c d N_c + q d N_q + c_a d N_a),
// with the failure-plane angle beta chosen to minimise P. Pure functions, no allocation.
#pragma once

#include <array>

namespace autodig::soil {

// Soil constants of eq. (1). Angles in rad.
struct FeeSoil {
  double density = 1600.0;  // gamma, kg/m^3
  double gravity = 9.81;    // m/s^2
  double phi = 0.0;         // internal friction angle, rad
  double delta = 0.0;       // soil-tool friction angle, rad
  double cohesion = 0.0;    // c, Pa
  double adhesion = 0.0;    // c_a, Pa
};

// Dimensionless factors at one (alpha, beta); valid when denom > 0.
struct FeeFactors {
  double n_gamma = 0, n_c = 0, n_q = 0, n_a = 0;
  double denom = 0;  // D(beta) = cos(alpha+delta) + sin(alpha+delta) cot(beta+phi)
};
FeeFactors FeeFactorsAt(const FeeSoil& s, double alpha, double beta);

// Result of the minimisation over beta.
struct FeeResult {
  double force = 0;  // P, N (>= 0)
  double beta = 0;   // minimising failure-plane angle, rad
  FeeFactors factors;
};

// Eq. (1) summed over lip segments: `sum_d2` = sum_k w_k d_k^2 (m^3) and `sum_d` = sum_k w_k d_k
// (m^2), so a partly engaged lip is handled exactly; for one tool of width w at depth d pass
// w d^2 and w d. alpha: rake angle (rad), q: surcharge (Pa). Scans beta over (0, pi - phi) on
// `scan` points and refines the best bracket by golden-section search to ~1e-7 rad.
FeeResult FeeForceSum(const FeeSoil& s, double alpha, double sum_d2, double sum_d, double q,
                      int scan = 64);

// Convenience: a tool of width w (m) at depth d (m).
inline FeeResult FeeForce(const FeeSoil& s, double alpha, double width, double depth,
                          double q = 0.0) {
  return FeeForceSum(s, alpha, width * depth * depth, width * depth, q);
}

// Tool force components in the cutting plane (SOIL-MODEL.md §1): along the cutting direction
// (negative: against the cut) and along the surface normal (negative: pushes the tool down),
// including the adhesion terms. `width_depth` = sum_k w_k d_k (m^2).
struct FeeComponents {
  double along_cut = 0;  // N
  double normal = 0;     // N
};
FeeComponents FeeToolComponents(const FeeSoil& s, double alpha, double force, double width_depth);

// The same minimisation with the beta grid's trigonometry precomputed once per soil, for the
// control path (about 0.3 us; no allocation): the best of `kGrid` grid points is refined by a
// parabola through its neighbours and P is evaluated there exactly.
class FeeSolver {
 public:
  static constexpr int kGrid = 96;
  explicit FeeSolver(const FeeSoil& s = FeeSoil{});
  FeeResult Solve(double alpha, double sum_d2, double sum_d, double q) const;
  const FeeSoil& soil() const { return soil_; }

 private:
  FeeSoil soil_;
  std::array<double, kGrid> beta_{}, cot_b_{}, cot_bp_{};
};

}  // namespace autodig::soil
