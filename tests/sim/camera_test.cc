// sim::CameraRenderer: offscreen OSMesa frames of the front and overview cameras, with the
// heightfield re-uploaded after the soil changes; one context per thread.
#include "autodig/sim/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "autodig/sim/world.h"
#include "autodig/soil/soil_model.h"

namespace autodig::sim {
namespace {

double MeanAbsDiff(const RgbImage& a, const RgbImage& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i) s += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
  return s / a.rgb.size();
}

double StdDev(const RgbImage& a) {
  double s = 0, s2 = 0;
  for (auto v : a.rgb) s += v, s2 += double(v) * v;
  const double n = a.rgb.size(), m = s / n;
  return std::sqrt(s2 / n - m * m);
}

class CameraTest : public ::testing::Test {
 protected:
  CameraTest()
      : world_(SimWorld::Default()), model_(world_->CopyModel()), data_(mj_makeData(model_.get())) {
    soil::SoilModel soil(soil::DefaultSoilParams());
    soil.ResetLevel(1);
    Mirror(soil);
    const SceneIndex& ix = world_->index();
    const double q[3] = {0.5, 1.7, 3.0};
    for (int a = 0; a < 3; ++a) data_->qpos[ix.qpos[a]] = q[a];
    mj_forward(model_.get(), data_.get());
  }
  void Mirror(const soil::SoilModel& soil) {
    const int id = world_->index().hfield_soil;
    const auto& t = soil.terrain();
    t.WriteNormalized(model_->hfield_data + model_->hfield_adr[id],
                      soil::CellRect{0, 0, t.nx(), t.ny()}, model_->hfield_size[4 * id + 2]);
  }
  std::shared_ptr<const SimWorld> world_;
  ModelPtr model_;
  DataPtr data_;
};

TEST_F(CameraTest, RendersFrontAndOverviewAtBothSizes) {
  for (const auto& size : {std::pair{640, 480}, std::pair{160, 120}}) {
    CameraConfig c;
    c.width = size.first;
    c.height = size.second;
    CameraRenderer r(model_.get(), c);
    RgbImage front, overview;
    r.Render(data_.get(), world_->index().cam_front, &front);
    r.Render(data_.get(), world_->index().cam_overview, &overview);
    ASSERT_EQ(front.width, size.first);
    ASSERT_EQ(front.height, size.second);
    ASSERT_EQ(front.rgb.size(), std::size_t(size.first) * size.second * 3);
    // A real picture: not blank, not one colour, and the two views differ.
    EXPECT_GT(StdDev(front), 10.0);
    EXPECT_GT(StdDev(overview), 10.0);
    EXPECT_GT(MeanAbsDiff(front, overview), 10.0);
    // Soil-coloured pixels (material rgba 0.58 0.45 0.30, shaded): red > green > blue.
    int soil = 0;
    for (std::size_t i = 0; i < front.rgb.size(); i += 3) {
      const int r8 = front.rgb[i], g8 = front.rgb[i + 1], b8 = front.rgb[i + 2];
      soil += r8 > g8 + 10 && g8 > b8 + 10;
    }
    EXPECT_GT(soil, front.width * front.height / 10) << "the front camera must see the pile";
  }
}

TEST_F(CameraTest, HeightfieldUploadShowsTheChangedSoil) {
  CameraConfig c;
  c.width = 160;
  c.height = 120;
  CameraRenderer r(model_.get(), c);
  RgbImage before, stale, after;
  const int cam = world_->index().cam_overview;
  r.Render(data_.get(), cam, &before);
  soil::SoilModel soil(soil::DefaultSoilParams());
  soil.ResetDepression(1.05, 0.25, 0.5, 0.25, 1);
  Mirror(soil);
  r.Render(data_.get(), cam, &stale);
  EXPECT_LT(MeanAbsDiff(before, stale), 0.01) << "not uploaded yet: the GPU copy is unchanged";
  r.UploadHField(world_->index().hfield_soil);
  r.Render(data_.get(), cam, &after);
  EXPECT_GT(MeanAbsDiff(before, after), 0.5);
}

TEST_F(CameraTest, OneContextPerThreadGivesTheSameImage) {
  CameraConfig c;
  c.width = 160;
  c.height = 120;
  RgbImage here, there;
  CameraRenderer r(model_.get(), c);
  r.Render(data_.get(), world_->index().cam_front, &here);
  std::thread t([&] {
    CameraRenderer r2(model_.get(), c);
    r2.Render(data_.get(), world_->index().cam_front, &there);
  });
  t.join();
  EXPECT_EQ(here.rgb, there.rgb);
}

TEST_F(CameraTest, RejectsSizesBeyondTheOffscreenBuffer) {
  CameraConfig c;
  c.width = 1280;
  EXPECT_THROW(CameraRenderer(model_.get(), c), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::sim
