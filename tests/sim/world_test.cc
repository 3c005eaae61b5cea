// The compiled site: URDF kinematics and MuJoCo agree, the scene has every mount.
#include "autodig/sim/world.h"

#include <gtest/gtest.h>

#include <random>

#include "autodig/core/kinematics.h"

namespace autodig::sim {
namespace {

TEST(SimWorldTest, LoadsSceneWithMountsAndNoWarnings) {
  auto world = SimWorld::Default();
  const mjModel* m = world->model();
  const SceneIndex& ix = world->index();
  EXPECT_EQ(m->nu, 4);
  EXPECT_EQ(m->nv, 4);
  EXPECT_GE(ix.cam_front, 0);
  EXPECT_GE(ix.site_lidar, 0);
  EXPECT_NEAR(m->site_pos[3 * ix.site_lidar + 1], -1.82, 1e-12);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(MujocoWarningCount(), 0);
}

TEST(SimWorldTest, UrdfForwardKinematicsEqualsMujocoTipSite) {
  auto world = SimWorld::Default();
  const mjModel* m = world->model();
  const SceneIndex& ix = world->index();
  DataPtr d(mj_makeData(m));
  const core::Kinematics& kin = core::Kinematics::Default();
  std::mt19937_64 rng(7);
  double worst = 0.0, worst_pitch = 0.0;
  for (int n = 0; n < 200; ++n) {
    core::JointArray q;
    for (int a = 0; a < 4; ++a)
      q[a] = std::uniform_real_distribution<double>(kin.lower()[a], kin.upper()[a])(rng);
    for (int a = 0; a < 3; ++a) d->qpos[ix.qpos[a]] = q[a];
    d->qpos[ix.qpos[core::kSwing]] = -q[core::kSwing];  // URDF swing axis is -Z
    mj_kinematics(m, d.get());
    core::FkResult fk = kin.Fk(q);
    Eigen::Vector3d site(d->site_xpos + 3 * ix.site_tip);
    worst = std::max(worst, (site - fk.tip).norm());
    Eigen::Matrix3d rot;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rot(r, c) = d->xmat[9 * ix.body_bucket + 3 * r + c];
    worst_pitch = std::max(
        worst_pitch, std::abs(core::AngleDiff(
                         core::Kinematics::PitchFromRotation(rot, q[core::kSwing]), fk.pitch)));
  }
  EXPECT_LT(worst, 1e-9) << "max |URDF FK - MuJoCo site| = " << worst;
  EXPECT_LT(worst_pitch, 1e-9);
}

}  // namespace
}  // namespace autodig::sim
