// Tests sim/soil/src/fee.cc against the magnitude table of SOIL-MODEL.md §1.
#include "autodig/soil/fee.h"

#include <gtest/gtest.h>

#include <cmath>

namespace autodig::soil {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

FeeSoil DrySand() { return FeeSoil{1600, 9.81, 35 * kDeg, 22 * kDeg, 0, 0}; }
FeeSoil LooseSand() { return FeeSoil{1500, 9.81, 30 * kDeg, 20 * kDeg, 0, 0}; }
FeeSoil MoistSand() { return FeeSoil{1700, 9.81, 35 * kDeg, 22 * kDeg, 1000, 0}; }
FeeSoil SandyLoam() { return FeeSoil{1530, 9.81, 35 * kDeg, 22 * kDeg, 10000, 0}; }

TEST(Fee, DrySandFiveCentimetresMatchesTable) {
  const FeeResult r = FeeForce(DrySand(), 45 * kDeg, 0.25, 0.05);
  EXPECT_NEAR(r.force, 16.3, 0.163);  // ±1%
  EXPECT_NEAR(r.beta / kDeg, 31.5, 0.5);
  EXPECT_NEAR(r.factors.n_gamma, 1.66, 0.01);
}

// The design note's table is printed to 2 significant digits: allow half a unit of the last
// printed digit (1 N for 182 N: that table came from a 0.5-deg beta scan, whose minimum sits up
// to ~0.3% above the exact one found here: 181.5 N).
struct Row {
  const char* name;
  FeeSoil soil;
  double alpha_deg, d, expected, tol;
};

TEST(Fee, MatchesDesignTable) {
  const Row rows[] = {
      {"dry 45 3cm", DrySand(), 45, 0.03, 5.9, 0.05},
      {"dry 45 10cm", DrySand(), 45, 0.10, 65, 0.5},
      {"dry 30 3cm", DrySand(), 30, 0.03, 6.2, 0.05},
      {"dry 60 3cm", DrySand(), 60, 0.03, 6.7, 0.05},
      {"dry 90 3cm", DrySand(), 90, 0.03, 16, 0.5},
      {"dry 30 5cm", DrySand(), 30, 0.05, 17, 0.5},
      {"dry 60 5cm", DrySand(), 60, 0.05, 19, 0.5},
      {"dry 90 5cm", DrySand(), 90, 0.05, 45, 0.5},
      {"dry 30 10cm", DrySand(), 30, 0.10, 69, 0.5},
      {"dry 60 10cm", DrySand(), 60, 0.10, 75, 0.5},
      {"dry 90 10cm", DrySand(), 90, 0.10, 182, 1.0},
      {"loose 3cm", LooseSand(), 45, 0.03, 4.8, 0.05},
      {"loose 5cm", LooseSand(), 45, 0.05, 13, 0.5},
      {"loose 10cm", LooseSand(), 45, 0.10, 53, 0.5},
      {"moist 3cm", MoistSand(), 45, 0.03, 22, 0.5},
      {"moist 5cm", MoistSand(), 45, 0.05, 44, 0.5},
      {"moist 10cm", MoistSand(), 45, 0.10, 122, 0.5},
      {"loam 3cm", SandyLoam(), 45, 0.03, 161, 0.5},
      {"loam 5cm", SandyLoam(), 45, 0.05, 275, 0.5},
      {"loam 10cm", SandyLoam(), 45, 0.10, 581, 0.5},
  };
  for (const Row& r : rows) {
    const double p = FeeForce(r.soil, r.alpha_deg * kDeg, 0.25, r.d).force;
    EXPECT_NEAR(p, r.expected, r.tol) << r.name;
  }
  // Failure-plane angles quoted in the table.
  EXPECT_NEAR(FeeForce(DrySand(), 30 * kDeg, 0.25, 0.05).beta / kDeg, 34.5, 0.5);
  EXPECT_NEAR(FeeForce(DrySand(), 60 * kDeg, 0.25, 0.05).beta / kDeg, 27.0, 0.5);
  EXPECT_NEAR(FeeForce(DrySand(), 90 * kDeg, 0.25, 0.05).beta / kDeg, 15.0, 0.5);
  EXPECT_NEAR(FeeForce(LooseSand(), 45 * kDeg, 0.25, 0.05).beta / kDeg, 34.0, 0.5);
}

TEST(Fee, SurchargeRaisesForceAsInDesignNote) {
  // 7 kg over the 0.2 x 0.25 m mouth: q ~ 1.4 kPa raises P at 5 cm from 16 N to ~73 N.
  const double q = 7.0 * 9.81 / (0.2 * 0.25);
  const double p = FeeForce(DrySand(), 45 * kDeg, 0.25, 0.05, q).force;
  EXPECT_NEAR(p, 73.0, 3.0);
}

TEST(Fee, ZeroAtZeroDepthAndMonotoneInDepth) {
  EXPECT_EQ(FeeForce(DrySand(), 45 * kDeg, 0.25, 0.0).force, 0.0);
  EXPECT_EQ(FeeForce(MoistSand(), 45 * kDeg, 0.25, 0.0).force, 0.0);
  for (const FeeSoil& s : {DrySand(), MoistSand(), SandyLoam()}) {
    double prev = 0;
    for (int i = 1; i <= 40; ++i) {
      const double p = FeeForce(s, 50 * kDeg, 0.25, 0.005 * i).force;
      EXPECT_GT(p, prev);
      prev = p;
    }
  }
}

TEST(Fee, BetaIsTheBruteForceMinimum) {
  for (const FeeSoil& s : {DrySand(), LooseSand(), MoistSand(), SandyLoam()}) {
    for (double a : {15.0, 30.0, 45.0, 60.0, 75.0, 90.0}) {
      const double alpha = a * kDeg, d = 0.06, w = 0.25;
      const FeeResult r = FeeForce(s, alpha, w, d, 500.0);
      double best = 1e300, best_b = 0;
      for (double b = 0.01; b < 180 - s.phi / kDeg; b += 0.01) {
        const FeeFactors f = FeeFactorsAt(s, alpha, b * kDeg);
        if (!(f.denom > 0)) continue;
        const double p = w * (s.density * s.gravity * d * d * f.n_gamma + s.cohesion * d * f.n_c +
                              500.0 * d * f.n_q + s.adhesion * d * f.n_a);
        if (p > 0 && p < best) best = p, best_b = b;
      }
      EXPECT_NEAR(r.force, best, 1e-6 * best) << a;
      EXPECT_NEAR(r.beta / kDeg, best_b, 0.05) << a;
      // The control-path solver agrees with the reference minimisation.
      const FeeSolver solver(s);
      const FeeResult fast = solver.Solve(alpha, w * d * d, w * d, 500.0);
      EXPECT_NEAR(fast.force, r.force, 1e-4 * r.force) << a;
    }
  }
}

TEST(Fee, ForceOpposesTheCutAndPushesDown) {
  const FeeSoil s = DrySand();
  for (double a : {20.0, 45.0, 60.0}) {
    const double p = FeeForce(s, a * kDeg, 0.25, 0.05).force;
    const FeeComponents c = FeeToolComponents(s, a * kDeg, p, 0.25 * 0.05);
    EXPECT_LT(c.along_cut, 0.0);
    EXPECT_LT(c.normal, 0.0);  // alpha + delta < 90 deg
    EXPECT_NEAR(std::hypot(c.along_cut, c.normal), p, 1e-9 * p);
  }
  // Dry sand, 10 cm, 45 deg: H ~ 60 N, V ~ 26 N down (design note).
  const double p = FeeForce(s, 45 * kDeg, 0.25, 0.10).force;
  const FeeComponents c = FeeToolComponents(s, 45 * kDeg, p, 0.025);
  EXPECT_NEAR(-c.along_cut, 60, 1.5);
  EXPECT_NEAR(-c.normal, 26, 1.5);
}

}  // namespace
}  // namespace autodig::soil
