#include "autodig/planning/config.h"

namespace autodig::planning {

PlannerConfig LoadPlannerConfig(const std::string& path) {
  return core::LoadConfig<PlannerConfig>(path);
}

PlannerConfig DefaultPlannerConfig() { return PlannerConfig{}; }

}  // namespace autodig::planning
