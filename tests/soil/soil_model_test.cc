// Tests sim/soil/src/soil_model.cc and scripted_dig.cc: the dig physics without MuJoCo.
#include "autodig/soil/soil_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "autodig/core/config.h"
#include "autodig/soil/heightmap_image.h"
#include "autodig/soil/scripted_dig.h"

namespace autodig::soil {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

SoilParams Smooth() {
  SoilParams p = DefaultSoilParams();
  p.reset.roughness_rms = 0.0;
  return p;
}

DigRun Dig(SoilModel* m, double depth, double dt = 0.01, double x = 1.1, double y = 0.25) {
  ScriptedPath path(m->params().bucket, PenetrateDragCurl(*m, x, y, depth));
  return RunPath(m, path, dt);
}

TEST(SoilModel, ReferenceDigFillsNearCapacityShallowDigClearlyLess) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(7);
  const DigRun deep = Dig(&m, 0.10);
  m.ResetLevel(7);
  const DigRun shallow = Dig(&m, 0.02);
  std::printf(
      "deep %.3f kg (max %.3f, spilled %.3f, force max %.1f N), shallow %.3f kg, heaped %.3f kg\n",
      deep.fill_mass, deep.max_fill_mass, deep.spilled_mass, deep.max_cut_force, shallow.fill_mass,
      m.HeapedCapacityMass());
  EXPECT_GE(deep.fill_mass, 6.5);
  EXPECT_LE(deep.fill_mass, m.HeapedCapacityMass() + 1e-9);
  EXPECT_GE(deep.fill_mass / shallow.fill_mass, 2.0);
  EXPECT_GT(shallow.fill_mass, 2.2);  // measured 2.71 kg
  EXPECT_EQ(m.MassBalanceError(), 0.0);
}

TEST(SoilModel, DefaultYamlIsTheStructDefaults) {
  EXPECT_EQ(core::ConfigToYaml(DefaultSoilParams()), core::ConfigToYaml(SoilParams{}));
  EXPECT_THROW(core::LoadConfigFromString<SoilParams>("bucket: {widht: 0.2}\n"), core::ConfigError);
  EXPECT_THROW(core::LoadConfigFromString<SoilParams>("material: {density: 1.0}\n"),
               core::ConfigError);
  SoilParams bad;
  bad.bucket.profile_x = {0.2, 0.05, 0.15, 0.0};  // self-intersecting
  bad.bucket.profile_z = {0.0, 0.1, 0.1, 0.0};
  EXPECT_THROW(ValidateSoilParams(bad), core::ConfigError);
}

TEST(SoilModel, ResetsAreSeededAndShaped) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(3);
  const std::vector<std::int32_t> a = m.terrain().raw();
  double mean = 0, sq = 0;
  for (std::int32_t v : a) mean += v * 1e-4 / a.size();
  for (std::int32_t v : a) sq += std::pow(v * 1e-4 - mean, 2) / a.size();
  EXPECT_NEAR(mean, 0.30, 0.0005);
  EXPECT_NEAR(std::sqrt(sq), 0.003, 0.0005);
  m.ResetLevel(3);
  EXPECT_EQ(m.terrain().raw(), a);
  m.ResetLevel(4);
  EXPECT_NE(m.terrain().raw(), a);
  m.ResetCentralDepression(3);
  EXPECT_NEAR(m.HeightAt(1.05, 0.25), -1.0 + 0.30 - 0.12, 0.01);
  EXPECT_NEAR(m.HeightAt(0.5, -0.6), -0.70, 0.01);
  m.ResetDepression(1.4, 0.9, 0.2, 0.08, 3);
  EXPECT_NEAR(m.HeightAt(1.4, 0.9), -0.78, 0.01);
  EXPECT_NEAR(m.HeightAt(1.05, 0.25), -0.70, 0.01);
  EXPECT_EQ(m.FillMass(), 0.0);
  EXPECT_EQ(m.ScaleReading(), 0.0);
}

TEST(SoilModel, FluxOfAConstantDepthDragIsWidthTimesDepthTimesLength) {
  SoilModel m(Smooth());
  m.ResetLevel(0);
  const BucketParams& b = m.params().bucket;
  // Teeth down, dragged toward the machine at 45 mm/s, 3 cm deep, 0.2 m: 1.5 L.
  const double d = 0.03, L = 0.2, z = -0.70 - d, dt = 0.01;
  std::vector<DigKeyframe> keys(2);
  keys[0] = DigKeyframe{1.3, 0.25, z, 90 * kDeg, 0.0};
  keys[1] = DigKeyframe{1.3 - L, 0.25, z, 90 * kDeg, 0.0};
  ScriptedPath path(b, keys);
  SoilStepResult out;
  // Start in place (the tool already at depth), then drag.
  const int n = int(std::ceil(path.duration() / dt));
  // The first step takes the soil the body starts in (envelope clamp); the drag adds w d L.
  m.Step(path.At(0), dt, &out);
  const double start = m.FillMass();
  for (int k = 1; k < n; ++k) m.Step(path.At(k * dt), dt, &out);
  const double expected = b.width * d * L * m.params().material.density;  // 2.25 kg
  std::printf("flux: start %.3f kg, drag %.3f kg, expected %.3f kg\n", start, m.FillMass() - start,
              expected);
  // +-1 cell of drag length.
  EXPECT_NEAR(m.FillMass() - start, expected, b.width * d * 0.025 * 1500);
  // The trench left behind has depth ~d.
  EXPECT_NEAR(m.HeightAt(1.2, 0.25), z, 0.004);
  EXPECT_EQ(m.MassBalanceError(), 0.0);
}

TEST(SoilModel, OverfillLandsAheadOfTheLip) {
  SoilModel m(Smooth());
  m.ResetLevel(0);
  // 10 cm deep, 0.5 m long drag: 12.5 L offered, 5 L fit.
  std::vector<DigKeyframe> keys(3);
  keys[0] = DigKeyframe{1.5, 0.25, -0.65, 90 * kDeg, 0.0};
  keys[1] = DigKeyframe{1.5, 0.25, -0.80, 90 * kDeg, 0.0, 0.03};
  keys[2] = DigKeyframe{1.0, 0.25, -0.80, 100 * kDeg, 0.0};
  const DigRun r = RunPath(&m, ScriptedPath(m.params().bucket, keys), 0.01);
  EXPECT_NEAR(r.fill_mass, m.HeapedCapacityMass(), 0.05);
  // Soil above the original level in front of the final lip (toward the machine).
  double ahead = 0, behind_deficit = 0;
  const auto& t = m.terrain();
  for (int iy = 0; iy < t.ny(); ++iy)
    for (int ix = 0; ix < t.nx(); ++ix) {
      const double x = t.CellX(ix), y = t.CellY(iy);
      const double dz = (t.At(ix, iy) - 3000) * t.quantum();
      if (std::abs(y - 0.25) > 0.3) continue;
      if (x < 1.0 && x > 0.6) ahead += std::max(0.0, dz);
      if (x > 1.05) behind_deficit += std::max(0.0, -dz);
    }
  const double a = t.cell() * t.cell() * 1500;
  std::printf("overfill: ahead %.2f kg, removed behind %.2f kg, fill %.2f kg\n", ahead * a,
              behind_deficit * a, r.fill_mass);
  // Measured: 68% of the trench soil not in the bucket lies ahead (the rest went sideways).
  EXPECT_GT(ahead * a, 0.5 * (behind_deficit * a - r.fill_mass));
  EXPECT_EQ(m.MassBalanceError(), 0.0);
}

TEST(SoilModel, NoTerrainInsideTheBucket) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(5);
  ScriptedPath path(m.params().bucket, PenetrateDragCurl(m, 1.1, 0.25, 0.10));
  SoilStepResult out;
  const double dt = 0.01;
  int checked = 0;
  for (int k = 0; k * dt < path.duration(); ++k) {
    const BucketPose pose = path.At(k * dt);
    m.Step(pose, dt, &out);
    const auto& t = m.terrain();
    for (int iy = 0; iy < t.ny(); ++iy)
      for (int ix = 0; ix < t.nx(); ++ix) {
        double lo, hi;
        if (!m.Column(pose, t.CellX(ix), t.CellY(iy), &lo, &hi)) continue;
        ASSERT_LE(t.floor_z() + t.At(ix, iy) * t.quantum(), std::max(lo, t.floor_z()) + 1e-9)
            << "t=" << k * dt;
        ++checked;
      }
  }
  EXPECT_GT(checked, 1000);
}

TEST(SoilModel, CurlingOutOverTheTruckFillsItAndTheScaleReadsIt) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(11);
  std::vector<DigKeyframe> keys = PenetrateDragCurl(m, 1.1, 0.25, 0.10);
  RunPath(&m, ScriptedPath(m.params().bucket, keys), 0.01);
  const double payload = m.FillMass();
  ASSERT_GT(payload, 6.0);
  const DigRun dump =
      RunPath(&m, ScriptedPath(m.params().bucket, CarryAndDump(m, keys.back())), 0.01);
  std::printf("dump: payload %.3f kg, truck %.3f kg, scale %.2f kg, left %.3f kg\n", payload,
              dump.truck_mass, dump.scale_reading, dump.fill_mass);
  EXPECT_LT(dump.fill_mass, 0.01 * payload);              // empty within the 2 s hold
  EXPECT_NEAR(dump.truck_mass, payload, 0.02 * payload);  // what was carried lands in the truck
  EXPECT_NEAR(dump.scale_reading, dump.truck_mass, 0.025 + 1e-9);
  EXPECT_NEAR(std::remainder(dump.scale_reading, 0.05), 0.0, 1e-9);
  m.Tare();
  EXPECT_EQ(m.ScaleReading(), 0.0);
  m.EmptyTruck();
  EXPECT_NEAR(m.ScaleReading(), -std::round(dump.truck_mass / 0.05) * 0.05, 0.05);
  EXPECT_EQ(m.MassBalanceError(), 0.0);
}

TEST(SoilModel, ScaleTaresTheTruckAndSaturatesAtCapacity) {
  SoilParams p = DefaultSoilParams();
  p.truck.tare_mass = 5.0;
  p.scale.capacity = 10.0;
  SoilModel m(p);
  EXPECT_EQ(m.ScaleReading(), 0.0);  // reset re-tares with the empty truck on the scale
  std::vector<DigKeyframe> keys = PenetrateDragCurl(m, 1.1, 0.25, 0.10);
  RunPath(&m, ScriptedPath(p.bucket, keys), 0.01);
  RunPath(&m, ScriptedPath(p.bucket, CarryAndDump(m, keys.back())), 0.01);
  ASSERT_GT(m.TruckMass(), 6.0);
  EXPECT_NEAR(m.ScaleGross(), 5.0 + m.TruckMass(), 1e-12);
  EXPECT_TRUE(m.ScaleOverloaded());
  EXPECT_NEAR(m.ScaleReading(), 5.0, 1e-12);  // shows capacity - tare
}

TEST(SoilModel, MassIsConservedExactlyOverRandomMotion) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(1);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1, 1);
  const BucketParams& b = m.params().bucket;
  double x = 1.1, y = 0.25, z = -0.72, ang = 100 * kDeg, yaw = 0.2;
  double spilled = 0, inflow = 0;
  SoilStepResult out;
  const std::int64_t initial = m.InitialQuanta();
  for (int k = 0; k < 10000; ++k) {
    // Random walk of the tip through and around the pile (also over its edges), random speeds.
    const double dt = 0.005 + 0.01 * (0.5 + 0.5 * u(rng));
    const double vx = 0.1 * u(rng), vy = 0.1 * u(rng), vz = 0.08 * u(rng) - 0.3 * (z + 0.75);
    const double wa = 1.5 * u(rng), wy = 0.3 * u(rng);
    x = std::clamp(x + vx * dt, 0.2, 1.9), y = std::clamp(y + vy * dt, -1.0, 1.5);
    z = std::clamp(z + vz * dt, -1.05, -0.4), ang += wa * dt, yaw += wy * dt;
    BucketPose p = PoseFromTip(b, x, y, z, ang, yaw);
    p.lin_vel = {vx, vy, vz};
    p.ang_vel = {wa * p.rot[1], wa * p.rot[4], wa * p.rot[7] + wy};
    m.Step(p, dt, &out);
    spilled += out.spilled_mass, inflow += out.inflow_mass;
    if (k % 997 == 0) {
      ASSERT_EQ(m.Balance().total(), initial) << k;
    }
  }
  std::printf("random: inflow %.2f kg spilled %.2f kg fill %.2f kg out-of-grid %lld quanta\n",
              inflow, spilled, m.FillMass(), (long long)m.Balance().out_of_grid);
  EXPECT_GT(inflow, 66.0);  // the walk did dig: measured 83.1 kg
  EXPECT_EQ(m.Balance().total(), initial);
  EXPECT_LT(m.MassBalanceError(), 1e-9);
}

TEST(SoilModel, PayloadIsTimeStepIndependent) {
  SoilModel a(DefaultSoilParams()), b(DefaultSoilParams());
  a.ResetLevel(9);
  b.ResetLevel(9);
  for (double depth : {0.10, 0.03}) {
    a.ResetLevel(9);
    b.ResetLevel(9);
    const DigRun r10 = Dig(&a, depth, 0.01), r5 = Dig(&b, depth, 0.005);
    std::printf("dt: depth %.2f: 10 ms %.3f kg, 5 ms %.3f kg\n", depth, r10.fill_mass,
                r5.fill_mass);
    EXPECT_NEAR(r5.fill_mass, r10.fill_mass, 0.03 * r10.fill_mass);
  }
}

TEST(SoilModel, ForceOpposesTheCutAndFadesWhenStopped) {
  SoilModel m(Smooth());
  m.ResetLevel(0);
  const BucketParams& b = m.params().bucket;
  SoilStepResult out;
  BucketPose p = PoseFromTip(b, 1.3, 0.25, -0.75, 90 * kDeg, 0.0);
  p.lin_vel = {-0.045, 0, 0};
  for (int k = 0; k < 40; ++k) {
    m.Step(p, 0.01, &out);
    for (int i = 0; i < 3; ++i) p.pos[i] += p.lin_vel[i] * 0.01;
  }
  EXPECT_GT(out.fee_force, 5.0);
  EXPECT_GT(out.cut_force[0], 0.0);  // against the -x cut
  EXPECT_LT(out.cut_force[2], 0.0);  // pulls the tool down (alpha + delta < 90 deg)
  EXPECT_NEAR(out.cut_point[0], 1.3 - 39 * 0.01 * 0.045, 1e-9);  // lip of the last pose
  p.lin_vel = {0, 0, 0};
  for (int k = 0; k < 40; ++k) m.Step(p, 0.01, &out);
  EXPECT_LT(std::hypot(out.cut_force[0], out.cut_force[2]), 0.05);
}

TEST(SoilModel, DiggingReshapesThePileImage) {
  SoilModel m(DefaultSoilParams());
  m.ResetLevel(2);
  std::vector<float> before, after;
  m.HeightImage(&before);
  Dig(&m, 0.10);
  m.HeightImage(&after);
  double changed = 0;
  for (std::size_t i = 0; i < before.size(); ++i) changed += std::abs(after[i] - before[i]) > 0.01;
  EXPECT_GT(changed, 30);
  const std::string path = ::testing::TempDir() + "soil_before_after.png";
  WriteHeightPng(path, {before, after}, m.terrain().nx(), m.terrain().ny(), -0.85, -0.6);
  FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  unsigned char sig[8] = {0};
  EXPECT_EQ(std::fread(sig, 1, 8, f), 8u);
  std::fclose(f);
  EXPECT_EQ(sig[1], 'P');
}

TEST(SoilModel, StepCostIsSmall) {
  double p99 = 0;
  const double mean = MeasureSoilStepMicros(DefaultSoilParams(), 1, 1, &p99);
  std::printf("soil step while digging: mean %.2f us, p99 %.2f us\n", mean, p99);
  EXPECT_GT(mean, 0.0);
  EXPECT_LT(mean, 100.0);  // generous: shared CI cores; the target (< 10 us) is reported
}
}  // namespace
}  // namespace autodig::soil
