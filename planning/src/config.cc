#include "autodig/planning/config.h"

namespace autodig::planning {

PlannerConfig LoadPlannerConfig(const std::string& path) {
  return core::LoadConfig<PlannerConfig>(path);
}

PlannerConfig LoadPlannerConfigFromString(const std::string& yaml, const std::string& name) {
  return core::LoadConfigFromString<PlannerConfig>(yaml, name);
}

PlannerConfig DefaultPlannerConfig() { return PlannerConfig{}; }

}  // namespace autodig::planning
