// autodig-deploy move / tasks: the RL Tracker on the machine through the shared motion
// interface (mission::MotionInterface over deploy::Stm32Machine), the same code path that the
// simulated mission runs.
#pragma once

#include <string>
#include <vector>

namespace autodig::deploy::tools {

// Usage text of both subcommands (part of autodig-deploy --help).
extern const char* const kTrackerUsage;

// Exit status: 0 success, 1 failure (motion fault, refused plan, bad policy file, link error),
// throws UsageError for a usage error.
int Move(const std::vector<std::string>& args);
// Exit status: 0 when every selected task ran without a motion fault (whatever the tracker's
// success), 1 otherwise.
int Tasks(const std::vector<std::string>& args);

}  // namespace autodig::deploy::tools
