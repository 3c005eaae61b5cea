#include "autodig/sim/sim_machine.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace autodig::sim {
namespace {

using core::kBoom;
using core::kBucket;
using core::kNumAxes;
using core::kNumCylinders;
using core::kStick;
using core::kSwing;

bool AllFinite(const core::AxisArray& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// Where the payload's weight acts, in the bucket_link frame [m] (centroid of the cavity).
constexpr double kPayloadPoint[3] = {0.11, 0.0, 0.06};

}  // namespace

SimMachine::SimMachine(std::shared_ptr<const SimWorld> world, hydraulics::MachineParams params,
                       SimConfig config)
    : SimMachine(world, world->model(), std::move(params), config) {}

SimMachine::SimMachine(std::shared_ptr<const SimWorld> world, const mjModel* model,
                       hydraulics::MachineParams params, SimConfig config)
    : world_(std::move(world)),
      model_(model),
      index_(IndexScene(model)),
      data_(mj_makeData(model)),
      params_(std::move(params)),
      linkage_(params_.linkage),
      config_(config),
      kin_(core::Kinematics::Default()),
      jac_(6 * model->nv) {
  substeps_ = std::max(1, int(std::lround(config_.control_period_s / config_.timestep_s)));
  if (std::abs(substeps_ * config_.timestep_s - config_.control_period_s) > 1e-9)
    throw std::invalid_argument("sim: control_period_s must be a multiple of timestep_s");
  // The model's timestep is shared; this machine's own step size goes into its own mjData-side
  // option copy is not possible in MuJoCo 2.2.2, so it must match.
  if (std::abs(model_->opt.timestep - config_.timestep_s) > 1e-12)
    throw std::invalid_argument("sim: timestep_s must equal the scene's option timestep (" +
                                std::to_string(model_->opt.timestep) + " s)");
  Reset({0.135, 0.14, 0.11}, 0.0);
}

SimMachine::~SimMachine() = default;

void SimMachine::set_params(const hydraulics::MachineParams& params) {
  params_ = params;
  linkage_ = hydraulics::Linkage(params_.linkage);
}

void SimMachine::set_hydraulics(const hydraulics::HydraulicParams& hydraulics,
                                const hydraulics::ControllerParams& controller) {
  params_.hydraulics = hydraulics;
  params_.controller = controller;
}

void SimMachine::Reset(const core::CylArray& cyl_pos_m, double yaw_rad) {
  // The state MuJoCo integrates from, reset by hand: mj_resetData also clears the whole
  // arena, which cost ~0.4 ms per episode in the env pool.
  mjData* d0 = data_.get();
  d0->time = 0;
  mju_copy(d0->qpos, model_->qpos0, model_->nq);
  mju_zero(d0->qvel, model_->nv);
  mju_zero(d0->qacc_warmstart, model_->nv);
  mju_zero(d0->qfrc_applied, model_->nv);
  mju_zero(d0->xfrc_applied, 6 * model_->nbody);
  if (model_->na) mju_zero(d0->act, model_->na);
  mju_zero(d0->ctrl, model_->nu);
  for (auto& w : d0->warning) w = mjWarningStat{};
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    const auto ax = core::Axis(a);
    stroke_[a] = std::clamp(cyl_pos_m[a], linkage_.StrokeMin(ax), linkage_.StrokeMax(ax));
    data_->qpos[index_.qpos[a]] = linkage_.JointFromCylinder(ax, stroke_[a]);
  }
  stroke_[kSwing] = std::clamp(yaw_rad, linkage_.StrokeMin(kSwing), linkage_.StrokeMax(kSwing));
  data_->qpos[index_.qpos[kSwing]] = -stroke_[kSwing];
  for (std::size_t a = 0; a < kNumAxes; ++a)
    data_->ctrl[index_.actuator[a]] = data_->qpos[index_.qpos[a]];
  mj_forward(model_, data_.get());
  ctrl_ = hydraulics::ControllerState{};
  act_ = hydraulics::ActuatorState{};
  has_pending_ = false;
  lifecycle_ = core::Lifecycle::kInactive;
  truth_ = SimTruth{};
  UpdateTruth();
  report_valid_ = false;
  UpdateReport();
}

void SimMachine::ResetJoints(const core::JointArray& q) {
  core::CylArray cyl;
  for (std::size_t a = 0; a < kNumCylinders; ++a)
    cyl[a] = linkage_.CylinderFromJoint(core::Axis(a), q[a]);
  Reset(cyl, q[kSwing]);
}

bool SimMachine::Activate(core::CommandMode mode, std::string* why) {
  // A mode is claimed by an all-zero command of that mode (STM32-LINK.md).
  // The claim reaches the controller at once, so that a command written right after it is of
  // the claimed mode.
  core::Command claim = core::Command::Zero(mode);
  claim.seq = ++seq_;
  has_pending_ = false;
  hydraulics::ControllerStep(params_.controller, &ctrl_, &claim, act_.velocity, 0.0);
  const bool ok =
      ctrl_.mode == (mode == core::CommandMode::kNormalized ? hydraulics::ControlMode::kManual
                                                            : hydraulics::ControlMode::kVelocity);
  lifecycle_ = ok ? core::Lifecycle::kActive : core::Lifecycle::kSafeZero;
  if (!ok && why) *why = "the controller rejected the mode claim";
  report_.lifecycle = lifecycle_;
  return ok;
}

void SimMachine::Deactivate() {
  lifecycle_ = core::Lifecycle::kInactive;
  has_pending_ = false;
  hydraulics::ControllerSafeZero(&ctrl_);
}

void SimMachine::SafeZero() {
  lifecycle_ = core::Lifecycle::kSafeZero;
  has_pending_ = false;
  hydraulics::ControllerSafeZero(&ctrl_);
}

bool SimMachine::Write(const core::Command& command) {
  if (lifecycle_ != core::Lifecycle::kActive) return false;
  if (!AllFinite(command.value)) {
    // As on the STM32: a malformed command drops the controller to safe zero.
    SafeZero();
    return false;
  }
  pending_ = command;
  pending_.seq = ++seq_;  // the link layer numbers commands, as the deployment side does
  has_pending_ = true;
  return true;
}

void SimMachine::Cycle() {
  const bool fresh = has_pending_;
  has_pending_ = false;
  for (int s = 0; s < substeps_; ++s) PhysicsStep(fresh && s == 0 ? &pending_ : nullptr);
  UpdateTruth();
  UpdateReport();
  if (ctrl_.mode == hydraulics::ControlMode::kSafeZero && lifecycle_ == core::Lifecycle::kActive)
    lifecycle_ = core::Lifecycle::kSafeZero;
}

void SimMachine::ComputeLoads() {
  // External forces on the machine (soil, payload) as forces along each cylinder: joint torque
  // tau = J^T F at the application point, then F_cyl = tau / (dL/dq).
  core::AxisArray joint_tau{0, 0, 0, 0};
  for (int b = index_.machine_body_begin; b < index_.machine_body_end; ++b) {
    const mjtNum* f = data_->xfrc_applied + 6 * b;
    if (f[0] == 0 && f[1] == 0 && f[2] == 0 && f[3] == 0 && f[4] == 0 && f[5] == 0) continue;
    double* jr = jac_.data() + 3 * model_->nv;
    mj_jacBodyCom(model_, data_.get(), jac_.data(), jr, b);
    for (std::size_t a = 0; a < kNumAxes; ++a) {
      const int dof = index_.dof[a];
      double t = 0;
      for (int r = 0; r < 3; ++r)
        t += jac_[r * model_->nv + dof] * f[r] + jr[r * model_->nv + dof] * f[3 + r];
      joint_tau[a] += t;
    }
  }
  for (std::size_t a = 0; a < kNumAxes; ++a) {
    const auto ax = core::Axis(a);
    double load;
    if (a == kSwing) {
      load = -joint_tau[a];  // URDF swing joint angle is -yaw
    } else {
      load = joint_tau[a] / linkage_.DlDq(ax, data_->qpos[index_.qpos[a]]);
    }
    truth_.load_fraction[a] =
        hydraulics::LoadFraction(params_.hydraulics, ax, truth_.valve[a], load);
  }
}

void SimMachine::PhysicsStep(const core::Command* fresh_command) {
  const double dt = config_.timestep_s;
  mjData* d = data_.get();
  // Controller (STM32 model): measured velocities are the encoder-rate estimates it has.
  core::AxisArray measured = act_.velocity;
  truth_.valve =
      hydraulics::ControllerStep(params_.controller, &ctrl_, fresh_command, measured, dt);

  // External loads of this step: payload weight (no soil) and whatever the hook applies.
  mju_zero(d->xfrc_applied, 6 * model_->nbody);
  if (config_.payload_kg > 0) {
    const int b = index_.body_bucket;
    mjtNum local[3] = {kPayloadPoint[0], kPayloadPoint[1], kPayloadPoint[2]}, point[3];
    mju_mulMatVec(point, d->xmat + 9 * b, local, 3, 3);
    mju_addTo3(point, d->xpos + 3 * b);
    // A wrench at the body's centre of mass (xfrc_applied), so that the load mapping sees it.
    mjtNum force[3] = {0, 0, -config_.payload_kg * 9.81};
    mjtNum r[3], tq[3];
    mju_sub3(r, point, d->xipos + 3 * b);
    mju_cross(tq, r, force);
    mju_addTo3(d->xfrc_applied + 6 * b, force);
    mju_addTo3(d->xfrc_applied + 6 * b + 3, tq);
  }
  if (hook_) hook_(model_, d, dt);
  ComputeLoads();

  core::AxisArray position = stroke_;
  hydraulics::ActuatorStep(params_.hydraulics, &act_, truth_.valve, truth_.load_fraction, position,
                           dt);
  hydraulics::IntegratePosition(params_.hydraulics, act_, &stroke_, dt);

  // Joint set-points from the strokes; the cylinders hold the arm against gravity.
  for (std::size_t a = 0; a < kNumCylinders; ++a)
    d->ctrl[index_.actuator[a]] = linkage_.JointFromCylinder(core::Axis(a), stroke_[a]);
  d->ctrl[index_.actuator[kSwing]] = -stroke_[kSwing];
  mju_zero(d->qfrc_applied, model_->nv);
  for (std::size_t a = 0; a < kNumAxes; ++a)
    d->qfrc_applied[index_.dof[a]] = d->qfrc_bias[index_.dof[a]];
  mj_step(model_, d);
}

void SimMachine::UpdateTruth() {
  const mjData* d = data_.get();
  for (std::size_t a = 0; a < kNumCylinders; ++a) truth_.q[a] = d->qpos[index_.qpos[a]];
  truth_.q[kSwing] = -d->qpos[index_.qpos[kSwing]];
  for (std::size_t a = 0; a < kNumCylinders; ++a) truth_.cyl_pos_m[a] = stroke_[a];
  truth_.axis_vel = act_.velocity;
  truth_.tip = Eigen::Vector3d(d->site_xpos + 3 * index_.site_tip);
}

void SimMachine::UpdateReport() {
  core::MachineState& s = report_;
  const double period = config_.control_period_s;
  const double res = config_.encoder_resolution_m;
  core::CylArray enc;
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    // The encoder measures the cylinder the joint actually sits at.
    double pos = linkage_.CylinderFromJoint(core::Axis(a), truth_.q[a]);
    enc[a] = res > 0 ? std::round(pos / res) * res : pos;
  }
  const double yaw = truth_.q[kSwing];
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    s.cyl_vel_mps[a] = report_valid_ ? (enc[a] - prev_enc_[a]) / period : 0.0;
    s.cyl_pos_m[a] = enc[a];
    s.joint_rad[a] = linkage_.JointFromCylinder(core::Axis(a), enc[a]);
  }
  s.swing_rate_radps = report_valid_ ? (yaw - prev_yaw_) / period : 0.0;
  s.swing_rad = yaw;
  core::JointArray q{s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], yaw};
  core::FkResult fk = kin_.Fk(q);
  s.tip_vel_mps =
      report_valid_ ? Eigen::Vector3d((fk.tip - prev_tip_) / period) : Eigen::Vector3d::Zero();
  s.tip_pos_m = fk.tip;
  s.bucket_pitch_rate_radps = report_valid_ ? core::AngleDiff(fk.pitch, prev_pitch_) / period : 0.0;
  s.bucket_pitch_rad = fk.pitch;
  s.stamp_s = data_->time;
  s.lifecycle = lifecycle_;
  s.mode = ctrl_.mode == hydraulics::ControlMode::kManual ? core::CommandMode::kNormalized
                                                          : core::CommandMode::kVelocity;
  s.command_rx_seq = ctrl_.rx_seq;
  s.command_timed_out = ctrl_.timed_out;
  s.fault_flags = 0;
  prev_enc_ = enc;
  prev_yaw_ = yaw;
  prev_tip_ = fk.tip;
  prev_pitch_ = fk.pitch;
  report_valid_ = true;
}

bool SimMachine::Read(core::MachineState* state) {
  if (!report_valid_) return false;
  *state = report_;
  return true;
}

}  // namespace autodig::sim
