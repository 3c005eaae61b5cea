// sim::SimMachine: the simulated excavator behind core::Machine. MuJoCo carries the rigid-body
// dynamics; the hydraulics (STM32 controller model, valves with direction-specific dead zones
// and speed limits, lag, load slowdown, end stops) decide how fast each cylinder moves.
//
// Per physics step (0.01 s): controller(command, measured velocity) -> valve openings ->
// actuator model -> cylinder rates -> integrate strokes -> linkage -> joint set-points for the
// stiff joint servos (with gravity compensation: the cylinders hold the arm) -> mj_step.
// External loads (soil, payload) on the bucket reach the cylinders as forces through the
// linkage and slow them through the actuator model.
//
// What Read() reports is what the STM32 reports: encoder positions (quantized), velocities
// estimated from them, joint angles, IMU yaw and rate, the tooth tip from URDF kinematics of
// the reported joints. Simulator truth goes through truth()/data(), which deployment never sees.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "autodig/core/kinematics.h"
#include "autodig/core/machine.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/controller.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/sim/world.h"

namespace autodig::sim {

struct SimConfig {
  // Physics step [s] and control period [s] (20 Hz).
  double timestep_s = 0.01;
  double control_period_s = 0.05;
  // Cable-encoder resolution [m per pulse] (0.0125 mm, MACHINE-FACTS).
  double encoder_resolution_m = 0.0125e-3;
  // Payload carried in the bucket without a soil model (loaded transport) [kg].
  double payload_kg = 0.0;

  template <class A>
  void Serialize(A* a) {
    a->Visit("timestep_s", &timestep_s, 1e-4, 0.05);
    a->Visit("control_period_s", &control_period_s, 1e-3, 1.0);
    a->Visit("encoder_resolution_m", &encoder_resolution_m, 0.0, 1e-3);
    a->Visit("payload_kg", &payload_kg, 0.0, 50.0);
  }
};

// Truth that the real machine does not report (for tests, rewards, studies).
struct SimTruth {
  core::CylArray cyl_pos_m{};       // integrated cylinder strokes (encoder coordinates)
  core::AxisArray axis_vel{};       // actuator rates: cylinder length rates [m/s], yaw rate [rad/s]
  core::AxisArray valve{};          // valve openings commanded by the controller [-1, 1]
  core::AxisArray load_fraction{};  // cylinder load over stall force (signed, along extension)
  core::JointArray q{};             // MuJoCo joint angles, machine order (swing as yaw)
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();  // MuJoCo tooth-tip site
};

class SimMachine : public core::Machine {
 public:
  // A hook run before every physics step, e.g. the soil model: it may add forces to
  // d->xfrc_applied (cleared by the machine before the hook runs).
  using PhysicsHook = std::function<void(const mjModel*, mjData*, double dt)>;

  SimMachine(std::shared_ptr<const SimWorld> world, hydraulics::MachineParams params,
             SimConfig config = {});
  // Uses `model` (e.g. a private copy with its own heightfield) instead of the world's.
  SimMachine(std::shared_ptr<const SimWorld> world, const mjModel* model,
             hydraulics::MachineParams params, SimConfig config = {});
  ~SimMachine() override;

  // Puts the machine at rest at the given cylinder strokes [m] (clamped to the stroke) and
  // yaw [rad]; the controller boots in safe zero, as the STM32 does.
  void Reset(const core::CylArray& cyl_pos_m, double yaw_rad);
  // Same from joint angles (machine order, swing as yaw).
  void ResetJoints(const core::JointArray& q);

  // core::Machine
  bool Activate(core::CommandMode mode, std::string* why = nullptr) override;
  void Deactivate() override;
  void SafeZero() override;
  bool Read(core::MachineState* state) override;
  bool Write(const core::Command& command) override;
  void Cycle() override;
  double control_period_s() const override { return config_.control_period_s; }

  // Simulator side.
  void set_physics_hook(PhysicsHook hook) { hook_ = std::move(hook); }
  void set_payload_kg(double kg) { config_.payload_kg = kg; }
  // Replaces the hydraulic parameters (domain randomization between episodes).
  void set_params(const hydraulics::MachineParams& params);
  // Replaces only the actuator and controller parameters (the geometry stays): cheap.
  void set_hydraulics(const hydraulics::HydraulicParams& hydraulics,
                      const hydraulics::ControllerParams& controller);
  const hydraulics::MachineParams& params() const { return params_; }
  const hydraulics::Linkage& linkage() const { return linkage_; }
  const SimTruth& truth() const { return truth_; }
  std::uint32_t last_command_seq() const override { return seq_; }
  const mjModel* model() const { return model_; }
  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }
  const SceneIndex& index() const { return index_; }
  const hydraulics::ControllerState& controller() const { return ctrl_; }
  double time_s() const { return data_->time; }
  int physics_steps_per_cycle() const { return substeps_; }

 private:
  void PhysicsStep(const core::Command* fresh_command);
  void UpdateTruth();
  void UpdateReport();
  void ComputeLoads();

  std::shared_ptr<const SimWorld> world_;
  const mjModel* model_;
  SceneIndex index_;
  DataPtr data_;
  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  SimConfig config_;
  int substeps_ = 5;
  const core::Kinematics& kin_;

  hydraulics::ControllerState ctrl_{};
  hydraulics::ActuatorState act_{};
  core::AxisArray stroke_{};  // integrated cylinder strokes [m] and yaw [rad]
  bool has_pending_ = false;
  std::uint32_t seq_ = 0;
  core::Command pending_{};
  core::Lifecycle lifecycle_ = core::Lifecycle::kInactive;
  core::MachineState report_{};
  bool report_valid_ = false;
  core::CylArray prev_enc_{};
  double prev_yaw_ = 0.0, prev_pitch_ = 0.0;
  Eigen::Vector3d prev_tip_ = Eigen::Vector3d::Zero();
  SimTruth truth_{};
  PhysicsHook hook_;
  std::vector<double> jac_;  // translational and rotational 3 x nv Jacobians (load mapping)
};

}  // namespace autodig::sim
