#include "tracker_setup.h"

#include "autodig/core/config.h"
#include "autodig/policy/checkpoint.h"

namespace autodig::apps {

TrackerTrainConfig LoadTrackerTrainConfig(const std::string& path) {
  return core::LoadConfig<TrackerTrainConfig>(path);
}

policy::Mlp LoadTrackerPolicy(const std::string& path) {
  return policy::LoadPolicy(
      path, policy::ObservationContract{policy::kTrackerObsContract, policy::kTrackerObsDim,
                                        policy::kTrackerActDim});
}

}  // namespace autodig::apps
