// sim::SoilSim: the soil model coupled to MuJoCo through SimMachine's physics hook. Bucket frame
// convention against the URDF kinematics and geoms, heightfield mirror (collision/rays see the
// soil grid), digging loads that slow the bucket cylinder, mass conservation, scene checks.
#include "autodig/sim/soil_world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "autodig/core/files.h"
#include "autodig/core/kinematics.h"

namespace autodig::sim {
namespace {

class SoilSimTest : public ::testing::Test {
 protected:
  SoilSimTest()
      : machine_(hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"))),
        linkage_(machine_.linkage) {
    InstallMujocoHandlers();
    warnings0_ = MujocoWarningCount();
  }
  // No MuJoCo warning during the test (other tests in this process may have provoked some).
  void TearDown() override { EXPECT_EQ(MujocoWarningCount(), warnings0_); }
  core::CylArray Strokes(double b, double s, double q) const {
    return {linkage_.Denormalize(core::kBoom, b), linkage_.Denormalize(core::kStick, s),
            linkage_.Denormalize(core::kBucket, q)};
  }
  // Holds one manual action for `seconds`; returns the bucket stroke change [m].
  double HoldManual(SoilSim* sim, const core::AxisArray& action, double seconds) {
    SimMachine& m = sim->machine();
    EXPECT_TRUE(m.Activate(core::CommandMode::kNormalized));
    const double x0 = m.truth().cyl_pos_m[core::kBucket];
    for (int c = 0; c < int(std::lround(seconds / m.control_period_s())); ++c) {
      EXPECT_TRUE(m.Write(core::Command{core::CommandMode::kNormalized, action, 0}));
      m.Cycle();
      max_load_ = std::max(max_load_, m.truth().load_fraction[core::kBucket]);
      const mjtNum* f = m.data()->xfrc_applied + 6 * m.index().body_bucket;
      max_wrench_ = std::max(max_wrench_, std::hypot(f[0], f[1], f[2]));
    }
    EXPECT_EQ(DataWarnings(m.data()), "");
    return m.truth().cyl_pos_m[core::kBucket] - x0;
  }
  hydraulics::MachineParams machine_;
  hydraulics::Linkage linkage_;
  double max_load_ = 0, max_wrench_ = 0;
  long warnings0_ = 0;
};

TEST_F(SoilSimTest, BucketFrameAgreesWithUrdfKinematicsAndTheSoilProfile) {
  SoilSim sim(SimWorld::Default(), machine_, soil::DefaultSoilParams());
  const core::Kinematics& kin = core::Kinematics::Default();
  const soil::BucketParams& bp = sim.soil().params().bucket;
  for (const auto& n : {std::array<double, 4>{0.26, 0.07, 0.90, 0.2},
                        std::array<double, 4>{-0.30, -0.20, -0.89, -0.4},
                        std::array<double, 4>{0.0, 0.5, 0.0, 1.0}}) {
    sim.machine().Reset(Strokes(n[0], n[1], n[2]), n[3]);
    const core::FkResult fk = kin.Fk(sim.machine().truth().q);
    const soil::BucketPose p = sim.BucketPoseNow();
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(p.pos[i], fk.bucket_pivot[i], 1e-9);
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.rot[3 * i + j], fk.bucket_rot(i, j), 1e-9);
      // The profile's teeth T in bucket_link = the URDF tooth tip = MuJoCo's tip site.
      const double tip =
          p.pos[i] + p.rot[3 * i] * bp.profile_x[0] + p.rot[3 * i + 2] * bp.profile_z[0];
      EXPECT_NEAR(tip, fk.tip[i], 1e-9);
      EXPECT_NEAR(tip, sim.machine().truth().tip[i], 1e-9);
    }
  }
  // Cavity on +z, mouth level at the real machine's full curl: at the runtime's own test pose
  // (MACHINE-FACTS: bucket 2.00713 rad, kinematic pitch ~140 deg, soil theta = pitch + 90 deg)
  // the bucket holds nearly its heaped capacity, opened (Fixed Dump's pose) nothing.
  const double heaped = sim.soil().capacity().MaxVolume();
  sim.machine().ResetJoints({0.85172, 1.82963, 2.00713, 0.3473});
  const double theta = soil::SoilModel::Pitch(sim.BucketPoseNow());
  EXPECT_NEAR(
      std::remainder(theta - kin.Pitch(sim.machine().truth().q) - core::kPi / 2, 2 * core::kPi),
      0.0, 1e-9);
  EXPECT_NEAR(kin.Pitch(sim.machine().truth().q), core::DegToRad(140), core::DegToRad(2));
  EXPECT_GT(sim.soil().capacity().Volume(theta), 0.95 * heaped);
  sim.machine().Reset(Strokes(-0.30, -0.20, 0.95), 0.0);
  EXPECT_LT(sim.soil().capacity().Volume(soil::SoilModel::Pitch(sim.BucketPoseNow())),
            0.05 * heaped);
  // The URDF's bucket shell geoms lie on the same (+z) side of the pivot-teeth line, between
  // pivot and teeth (their exact V shape differs from the soil profile; see the closing note).
  const mjModel* m = sim.model();
  int shell = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] != sim.machine().index().body_bucket) continue;
    ++shell;
    EXPECT_GT(m->geom_pos[3 * g + 2], 0.0);
    EXPECT_GT(m->geom_pos[3 * g + 0], 0.0);
    EXPECT_LT(m->geom_pos[3 * g + 0], bp.profile_x[0]);
    EXPECT_EQ(m->geom_contype[g], 0);  // no rigid contact with the terrain it cuts
    EXPECT_EQ(m->geom_conaffinity[g], 0);
  }
  EXPECT_GE(shell, 2);
}

// The velocity passed to the soil model (cvel at bucket_link's origin) is the derivative of the
// pose passed with it: central differences over the control period agree.
TEST_F(SoilSimTest, BucketVelocityIsTheDerivativeOfItsPose) {
  SoilSim sim(SimWorld::Default(), machine_, soil::DefaultSoilParams());
  sim.machine().Reset(Strokes(-0.3, 0.0, 0.0), 0.0);
  SimMachine& m = sim.machine();
  ASSERT_TRUE(m.Activate(core::CommandMode::kNormalized));
  std::vector<soil::BucketPose> poses;
  // 1.5 s of motion on every axis, all well inside their strokes (an end stop would make the
  // differences straddle a velocity jump).
  for (int c = 0; c < 30; ++c) {
    m.Write(core::Command{core::CommandMode::kNormalized, {0.5, 0.5, -0.5, 0.6}, 0});
    m.Cycle();
    poses.push_back(sim.BucketPoseNow());
  }
  const double h = m.control_period_s();
  double worst_lin = 0, worst_ang = 0, speed = 0;
  for (std::size_t k = 10; k + 1 < poses.size(); ++k) {  // after the valve lags settled
    const auto &a = poses[k - 1], &p = poses[k], &b = poses[k + 1];
    for (int i = 0; i < 3; ++i)
      worst_lin = std::max(worst_lin, std::abs((b.pos[i] - a.pos[i]) / (2 * h) - p.lin_vel[i]));
    speed = std::max(speed, std::hypot(p.lin_vel[0], p.lin_vel[1], p.lin_vel[2]));
    // Angular velocity: R' R^T = [w]x; its (2,1), (0,2), (1,0) entries are wx, wy, wz.
    double dR[9];
    for (int i = 0; i < 9; ++i) dR[i] = (b.rot[i] - a.rot[i]) / (2 * h);
    auto W = [&](int r, int c) {
      double v = 0;
      for (int k2 = 0; k2 < 3; ++k2) v += dR[3 * r + k2] * p.rot[3 * c + k2];
      return v;
    };
    const double w[3] = {W(2, 1), W(0, 2), W(1, 0)};
    for (int i = 0; i < 3; ++i) worst_ang = std::max(worst_ang, std::abs(w[i] - p.ang_vel[i]));
  }
  // Measured: pivot speed up to 0.23 m/s, worst differences 0.0004 m/s and 0.0003 rad/s (the
  // O(h^2) error of central differences); a frame or sign mistake would be of order the speed.
  EXPECT_GT(speed, 0.1);
  EXPECT_LT(worst_lin, 0.002);
  EXPECT_LT(worst_ang, 0.002);
}

TEST_F(SoilSimTest, HeightfieldMirrorsTheSoilGridForCollisionAndRays) {
  SoilSim sim(SimWorld::Default(), machine_, soil::DefaultSoilParams());
  sim.ResetDepression(1.2, 0.6, 0.25, 0.12, 7);
  const soil::TerrainGrid& t = sim.soil().terrain();
  double worst = 0;
  for (int iy = 0; iy < t.ny(); ++iy)
    for (int ix = 0; ix < t.nx(); ++ix)
      worst = std::max(
          worst, std::abs(sim.HfieldHeight(ix, iy) - (t.floor_z() + t.At(ix, iy) * t.quantum())));
  EXPECT_LT(worst, 1e-6);  // float storage of heights up to 0.6 m
  // A ray straight down at cell centres hits the soil geom at the grid's height.
  const mjModel* m = sim.model();
  const mjData* d = sim.data();
  for (const auto& xy : {std::array<double, 2>{1.2, 0.6}, std::array<double, 2>{1.5, -0.5}}) {
    int ix, iy;
    ASSERT_TRUE(t.CellOf(xy[0], xy[1], &ix, &iy));
    const mjtNum pnt[3] = {t.CellX(ix), t.CellY(iy), 0.5}, vec[3] = {0, 0, -1};
    int geom = -1;
    const mjtNum dist = mj_ray(m, d, pnt, vec, nullptr, 1, -1, &geom);
    EXPECT_EQ(geom, sim.machine().index().geom_soil);
    EXPECT_NEAR(0.5 - dist, sim.soil().HeightAt(t.CellX(ix), t.CellY(iy)), 1e-5);
  }
  EXPECT_LT(sim.soil().HeightAt(1.2, 0.6), sim.soil().HeightAt(1.5, -0.5) - 0.08);
}

TEST_F(SoilSimTest, CuttingLoadsTheBucketAndSlowsItsCylinder) {
  // Curl from Fixed Dig's entry pose with the boom lowered to n = 0.55 (teeth ~8 cm in the
  // pile; Fixed Dig's own entry leaves them ~10 cm above this 0.30-m pile) with and without soil.
  soil::SoilParams no_soil = soil::DefaultSoilParams();
  no_soil.reset.level_height = 0.0;
  no_soil.reset.roughness_rms = 0.0;
  SoilSim empty(SimWorld::Default(), machine_, no_soil);
  empty.ResetLevel(1);
  empty.machine().Reset(Strokes(0.55, 0.07, 0.90), 0.2);
  const double free_stroke = HoldManual(&empty, {0, 0, -0.5, 0}, 2.5);
  EXPECT_EQ(max_load_, 0.0);
  EXPECT_EQ(empty.soil().FillMass(), 0.0);

  max_load_ = max_wrench_ = 0;
  SoilSim sim(SimWorld::Default(), machine_, soil::DefaultSoilParams());
  sim.ResetLevel(1);
  sim.machine().Reset(Strokes(0.55, 0.07, 0.90), 0.2);
  const std::int64_t total0 = sim.soil().Balance().total();
  const double dug_stroke = HoldManual(&sim, {0, 0, -0.5, 0}, 2.5);
  // Bounds at ~80 % of the measured values.
  EXPECT_GT(sim.soil().FillMass(), 6.0);  // measured 7.5 kg
  EXPECT_GT(max_wrench_, 150.0);          // measured 194 N
  EXPECT_GT(max_load_, 0.045);            // measured 0.057 of the bucket's stall load
  // A negative bucket action lengthens the cylinder (curls the bucket); the soil makes it
  // lengthen less (dry loose sand): measured 0.85 % less over the 2.5 s (35.8 vs 36.1 mm). The
  // earlier triangular profile (mouth on bucket_link's x axis) gave 1.5 % less with 7.0 kg and
  // 126 N; this cavity lies further from the pivot, so the rake and the payload's moment at this
  // pose differ.
  ASSERT_GT(free_stroke, 0.0);
  EXPECT_LT(std::abs(dug_stroke), 0.995 * std::abs(free_stroke));
  EXPECT_EQ(sim.soil().Balance().total(), total0);
  EXPECT_GE(sim.timing().steps, 250);
  EXPECT_GT(sim.timing().contact_steps, 0);
}

TEST_F(SoilSimTest, MassIsConservedThroughRandomDigging) {
  SoilSim sim(SimWorld::Default(), machine_, soil::DefaultSoilParams());
  sim.ResetLevel(2);
  sim.machine().Reset(Strokes(0.47, 0.07, 0.90), 0.1);
  const std::int64_t total0 = sim.soil().Balance().total();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  SimMachine& m = sim.machine();
  ASSERT_TRUE(m.Activate(core::CommandMode::kNormalized));
  double max_fill = 0;
  core::AxisArray a{};
  for (int c = 0; c < 1200; ++c) {
    if (c % 20 == 0) a = {0.6 * u(rng), 0.6 * u(rng), 0.8 * u(rng), 0.3 * u(rng)};
    m.Write(core::Command{core::CommandMode::kNormalized, a, 0});
    m.Cycle();
    max_fill = std::max(max_fill, sim.soil().FillMass());
  }
  EXPECT_GT(sim.timing().contact_steps, 4400);  // measured 5499 of 6000
  EXPECT_EQ(sim.soil().Balance().total(), total0);
  EXPECT_EQ(sim.soil().MassBalanceError(), 0.0);
  EXPECT_EQ(DataWarnings(m.data()), "");
}

TEST_F(SoilSimTest, TheSceneTruckFollowsTheSoilParameters) {
  SoilSim def(SimWorld::Default(), machine_, soil::DefaultSoilParams());
  const int b = mj_name2id(def.model(), mjOBJ_BODY, "scale");
  ASSERT_GE(b, 0);
  EXPECT_NEAR(def.data()->xpos[3 * b + 0], -0.2, 1e-12);
  EXPECT_NEAR(def.data()->xpos[3 * b + 1], -0.9, 1e-12);
  soil::SoilParams near = soil::DefaultSoilParams();
  near.truck.center_x = 0.1;
  near.truck.center_y = -1.2;
  SoilSim moved(SimWorld::Default(), machine_, near);
  EXPECT_NEAR(moved.data()->xpos[3 * b + 0], near.truck.center_x, 1e-12);
  EXPECT_NEAR(moved.data()->xpos[3 * b + 1], near.truck.center_y, 1e-12);
  // The shared world is untouched.
  EXPECT_NEAR(SimWorld::Default()->model()->body_pos[3 * b + 1], -0.9, 1e-12);
}

TEST_F(SoilSimTest, MismatchedGridOrPayloadIsRefused) {
  soil::SoilParams coarse = soil::DefaultSoilParams();
  coarse.pool.cell_size = 0.05;
  try {
    SoilSim s(SimWorld::Default(), machine_, coarse);
    FAIL() << "a 5-cm grid on the 2.5-cm heightfield was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nrow"), std::string::npos) << e.what();
  }
  SimConfig cfg;
  cfg.payload_kg = 2.0;
  EXPECT_THROW(SoilSim(SimWorld::Default(), machine_, soil::DefaultSoilParams(), cfg),
               std::invalid_argument);
}

}  // namespace
}  // namespace autodig::sim
