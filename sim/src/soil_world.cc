#include "autodig/sim/soil_world.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace autodig::sim {
namespace {

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

}  // namespace

SoilSim::SoilSim(std::shared_ptr<const SimWorld> world, hydraulics::MachineParams machine,
                 soil::SoilParams soil, SimConfig sim)
    : soil_(soil), model_(world->CopyModel()) {
  if (sim.payload_kg != 0.0)
    throw std::invalid_argument(
        "sim: SoilSim needs SimConfig.payload_kg = 0 (the soil model's fill is the payload)");
  const SceneIndex idx = IndexScene(model_.get());
  bucket_body_ = idx.body_bucket;
  hfield_ = idx.hfield_soil;
  if (bucket_body_ < 0 || hfield_ < 0 || idx.geom_soil < 0)
    throw std::invalid_argument("sim: the scene has no bucket_link body or soil heightfield");
  // The soil's truck is where the scene shows and weighs it.
  const int scale = mj_name2id(model_.get(), mjOBJ_BODY, "scale");
  if (scale < 0) throw std::invalid_argument("sim: the scene has no 'scale' body (truck)");
  model_->body_pos[3 * scale + 0] = soil.truck.center_x;
  model_->body_pos[3 * scale + 1] = soil.truck.center_y;
  machine_ = std::make_unique<SimMachine>(std::move(world), model_.get(), std::move(machine), sim);
  CheckScene();
  MirrorAll();
  machine_->set_physics_hook([this](const mjModel* m, mjData* d, double dt) { Hook(m, d, dt); });
}

SoilSim::~SoilSim() = default;

void SoilSim::CheckScene() const {
  const mjModel* m = model_.get();
  const soil::TerrainGrid& t = soil_.terrain();
  const int h = hfield_;
  const std::string where = "sim: scene heightfield 'soil' vs soil grid: ";
  if (m->hfield_nrow[h] != t.ny() || m->hfield_ncol[h] != t.nx())
    throw std::invalid_argument(where + "nrow x ncol " + std::to_string(m->hfield_nrow[h]) + " x " +
                                std::to_string(m->hfield_ncol[h]) + " but the grid has ny x nx " +
                                std::to_string(t.ny()) + " x " + std::to_string(t.nx()));
  const mjtNum* size = m->hfield_size + 4 * h;
  const double dx = 2 * size[0] / (t.nx() - 1), dy = 2 * size[1] / (t.ny() - 1);
  if (std::abs(dx - t.cell()) > 1e-6 || std::abs(dy - t.cell()) > 1e-6)
    throw std::invalid_argument(where + "vertex spacing " + Num(dx) + " x " + Num(dy) +
                                " m but cell_size " + Num(t.cell()) + " m");
  if (std::abs(size[2] - soil_.params().pool.max_height) > 1e-9)
    throw std::invalid_argument(where + "elevation size " + Num(size[2]) +
                                " m but pool.max_height " + Num(soil_.params().pool.max_height));
  const mjData* d = machine_->data();
  const mjtNum* gp = d->geom_xpos + 3 * machine_->index().geom_soil;
  const double x0 = gp[0] - size[0], y0 = gp[1] - size[1];
  if (std::abs(x0 - t.CellX(0)) > 1e-6 || std::abs(y0 - t.CellY(0)) > 1e-6 ||
      std::abs(gp[2] - t.floor_z()) > 1e-6)
    throw std::invalid_argument(where + "first vertex at (" + Num(x0) + ", " + Num(y0) + ", " +
                                Num(gp[2]) + ") but the first cell centre is at (" +
                                Num(t.CellX(0)) + ", " + Num(t.CellY(0)) + ", " + Num(t.floor_z()) +
                                ")");
}

void SoilSim::MirrorAll() {
  const soil::TerrainGrid& t = soil_.terrain();
  soil_.TakeDirtyRect();
  t.WriteNormalized(model_->hfield_data + model_->hfield_adr[hfield_],
                    soil::CellRect{0, 0, t.nx(), t.ny()}, model_->hfield_size[4 * hfield_ + 2]);
  ++hfield_version_;
}

double SoilSim::HfieldHeight(int ix, int iy) const {
  const mjModel* m = model_.get();
  const float v = m->hfield_data[m->hfield_adr[hfield_] + iy * m->hfield_ncol[hfield_] + ix];
  return machine_->data()->geom_xpos[3 * machine_->index().geom_soil + 2] +
         v * m->hfield_size[4 * hfield_ + 2];
}

void SoilSim::ResetLevel(std::uint64_t seed) {
  soil_.ResetLevel(seed);
  MirrorAll();
}
void SoilSim::ResetCentralDepression(std::uint64_t seed) {
  soil_.ResetCentralDepression(seed);
  MirrorAll();
}
void SoilSim::ResetDepression(double x, double y, double radius, double depth, std::uint64_t seed) {
  soil_.ResetDepression(x, y, radius, depth, seed);
  MirrorAll();
}

soil::BucketPose SoilSim::BucketPoseNow() const {
  const mjModel* m = model_.get();
  const mjData* d = machine_->data();
  const int b = bucket_body_;
  soil::BucketPose p;
  for (int i = 0; i < 9; ++i) p.rot[i] = d->xmat[9 * b + i];
  for (int i = 0; i < 3; ++i) p.pos[i] = d->xpos[3 * b + i];
  mjtNum v[6];  // [angular, linear] at the body frame origin, world axes
  mj_objectVelocity(m, d, mjOBJ_XBODY, b, v, 0);
  for (int i = 0; i < 3; ++i) {
    p.ang_vel[i] = v[i];
    p.lin_vel[i] = v[3 + i];
  }
  return p;
}

void SoilSim::Hook(const mjModel* /*m*/, mjData* d, double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  soil_.Step(BucketPoseNow(), dt, &last_);
  // One wrench at the centre of mass: forces add, torques about xipos.
  const int b = bucket_body_;
  mjtNum* f = d->xfrc_applied + 6 * b;
  const mjtNum* com = d->xipos + 3 * b;
  auto apply = [&](const std::array<double, 3>& force, const std::array<double, 3>& point) {
    const double r[3] = {point[0] - com[0], point[1] - com[1], point[2] - com[2]};
    f[0] += force[0];
    f[1] += force[1];
    f[2] += force[2];
    f[3] += r[1] * force[2] - r[2] * force[1];
    f[4] += r[2] * force[0] - r[0] * force[2];
    f[5] += r[0] * force[1] - r[1] * force[0];
  };
  apply(last_.cut_force, last_.cut_point);
  apply(last_.payload_force, last_.payload_point);
  // Mirror the changed cells (collision and rays see them at once).
  const soil::CellRect rect = soil_.TakeDirtyRect();
  if (!rect.Empty()) {
    soil_.terrain().WriteNormalized(model_->hfield_data + model_->hfield_adr[hfield_], rect,
                                    model_->hfield_size[4 * hfield_ + 2]);
    ++hfield_version_;
  }
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  ++timing_.steps;
  timing_.total_us += us;
  if (us > timing_.max_us) timing_.max_us = us;
  if (last_.footprint_cells > 0 || last_.cut_depth > 0 || last_.inflow_mass > 0) {
    ++timing_.contact_steps;
    timing_.contact_total_us += us;
  }
  if (samples_ && samples_->size() < samples_->capacity()) samples_->push_back(float(us));
}

}  // namespace autodig::sim
