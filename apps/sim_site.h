// The simulated excavation site behind the mission commands (mission run, eval payload, eval
// selection): the machine digging the soil pile (sim::SoilSim), the LiDAR observing it as
// elevation maps, the truck's scale, the planner, the shared MotionInterface and, with a
// policy, the RL Tracker. The scheduler drives it through mission::MissionIo.
#pragma once

#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "autodig/mission/scheduler.h"
#include "autodig/sim/lidar.h"
#include "autodig/sim/soil_world.h"
#include "cli.h"

namespace autodig::apps {

struct SimSiteOptions {
  std::string machine, soil, selector_config, map_config, tracker_config;
  std::string policy;      // empty: scripted approach and transport
  std::string act_policy;  // ACT checkpoint for the "act" dig skill (needs AUTODIG_ACT)
  int window_scans = 3;
  // The reset pile's relief: a hand-levelled pile is not flat (as `record terrain` records).
  double relief_rms_m = 0.02;
  int relief_cells = 4;
  double approach_tolerance_m = 0.05, transport_tolerance_m = 0.1;
  // Time limit of a tracker stage [s]; 0: the trained episode.
  double tracking_timeout_s = 0.0;
};

// Registers the site's options on `args` (defaults: the shipped assets).
void AddSimSiteOptions(Args* args);
SimSiteOptions SimSiteOptionsFrom(const Args& args);

// The simulated machine as the scheduler sees it, with a callback after every control period
// (video frames). Forwards everything else; a base for other observing wrappers.
class CycleHookMachine : public core::Machine {
 public:
  explicit CycleHookMachine(sim::SimMachine* m) : m_(m) {}
  std::function<void()> after_cycle;
  bool Activate(core::CommandMode mode, std::string* why) override {
    return m_->Activate(mode, why);
  }
  void Deactivate() override { m_->Deactivate(); }
  void SafeZero() override { m_->SafeZero(); }
  bool Read(core::MachineState* s) override { return m_->Read(s); }
  bool Write(const core::Command& c) override { return m_->Write(c); }
  void Cycle() override {
    m_->Cycle();
    if (after_cycle) after_cycle();
  }
  double control_period_s() const override { return m_->control_period_s(); }
  std::uint32_t last_command_seq() const override { return m_->last_command_seq(); }

 private:
  sim::SimMachine* m_;
};

class SimSite {
 public:
  explicit SimSite(const SimSiteOptions& options);

  // Resets the pile ("level" or "depression") with `seed` (roughness and LiDAR noise), puts the
  // machine at the dump pose over the truck (where an unloading ends), empties the truck.
  void Reset(const std::string& reset, std::uint64_t seed);
  // Runs `config.scoops` cycles with `selector` (config.cycle's carry is set to this site's
  // dump pose and the tracker tolerances to the options').
  mission::MissionReport Run(mission::SchedulerConfig config, perception::TargetSelector* selector,
                             bool print_stages = true, bool use_act = false);
  // An ACT policy was given (--act-policy) and this build has ACT.
  bool has_act() const { return act_skill_ != nullptr; }

  sim::SoilSim& sim() { return sim_; }
  // Called after every control period of a Run (e.g. to render video frames).
  void set_after_cycle(std::function<void()> f) { machine_hook_.after_cycle = std::move(f); }
  bool rl() const { return runner_ != nullptr; }
  const hydraulics::MachineParams& machine() const { return machine_; }
  const soil::SoilParams& soil_params() const { return soil_params_; }
  const perception::SelectorConfig& selector_config() const { return selector_config_; }
  // Pile heights at the last Reset and now (soil::SoilModel::HeightImage).
  const std::vector<float>& heights_at_reset() const { return before_; }

 private:
  bool Observe(perception::ElevationMap* map, double* stamp);

  SimSiteOptions opt_;
  hydraulics::MachineParams machine_;
  soil::SoilParams soil_params_;
  hydraulics::Linkage linkage_;
  planning::PlannerConfig planner_;
  planning::IkSolver ik_;
  perception::SelectorConfig selector_config_;
  perception::ElevationMapConfig map_config_;
  sim::SoilSim sim_;
  CycleHookMachine machine_hook_;
  std::unique_ptr<sim::Lidar> lidar_;
  std::unique_ptr<perception::ElevationMapBuilder> builder_;
  std::optional<policy::Mlp> mlp_;
  std::unique_ptr<policy::TrackerRunner> runner_;
  core::JointArray dump_q_{};
  std::array<double, 3> dump_pivot_{};
  std::deque<perception::PointCloud> recent_;
  std::uint64_t scan_index_ = 0;
  std::vector<float> before_;
  std::shared_ptr<void> act_policy_;  // act::ActPolicy (type-erased: builds without ACT)
  std::unique_ptr<mission::DigSkill> act_skill_;
};

// A dig skill named on the command line: "reference" or "fixed" (the built-in digs) or "act"
// (the ACT skill; SimSite::Run's use_act, with --act-policy).
struct DigChoice {
  mission::DigMethod method = mission::DigMethod::kReferenceDig;
  bool act = false;
};
// Throws std::invalid_argument naming `flag` for any other name.
DigChoice ParseDigChoice(const std::string& name, const std::string& flag);

// "temporal" | "spatial" | "highest".
std::unique_ptr<perception::TargetSelector> MakeSelector(const std::string& name,
                                                         const perception::SelectorConfig& c);

// The per-scoop table and the run line of a mission report.
void PrintMissionReport(const mission::MissionReport& rep, int scoops);

}  // namespace autodig::apps
