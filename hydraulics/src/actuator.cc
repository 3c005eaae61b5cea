#include "autodig/hydraulics/actuator.h"

#include <algorithm>
#include <cmath>

namespace autodig::hydraulics {

double ValveToSpeed(const AxisHydraulicParams& p, double u) {
  if (!std::isfinite(u) || u == 0.0) return 0.0;
  u = std::clamp(u, -1.0, 1.0);
  const DirectionParams& d = p.dir(u > 0.0);
  const double mag = std::abs(u);
  if (mag <= d.dead_zone) return 0.0;
  const double speed = d.valve_speed() * (mag - d.dead_zone) / (1.0 - d.dead_zone);
  return u > 0.0 ? speed : -speed;
}

double LoadFraction(const HydraulicParams& p, core::Axis axis, double valve, double external_load) {
  if (!std::isfinite(valve) || !std::isfinite(external_load) || valve == 0.0) return 0.0;
  const bool positive = valve > 0.0;
  // Direction of the asked-for motion in the rate frame; the opposing part of the load is the
  // component against it.
  const double rate_sign = (positive ? 1.0 : -1.0) * kCommandToRate[axis];
  const double opposing = -external_load * rate_sign;
  return opposing / p[axis].dir(positive).stall_load;
}

void ActuatorStep(const HydraulicParams& p, ActuatorState* s, const core::AxisArray& valve,
                  const core::AxisArray& load_fraction, const core::AxisArray& position,
                  double dt) {
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const AxisHydraulicParams& ax = p.axis[i];
    const double sign = kCommandToRate[i];
    const double u = std::isfinite(valve[i]) ? valve[i] : 0.0;
    double speed = ValveToSpeed(ax, u);  // command direction
    if (speed != 0.0) {
      const double f = std::isfinite(load_fraction[i]) ? load_fraction[i] : 0.0;
      const double scale = std::min(std::sqrt(std::max(0.0, 1.0 - f)), ax.assist_speedup_max);
      speed *= scale;
    }
    double target = sign * speed;  // rate frame
    const double x = position[i];
    if (std::isfinite(x)) {
      if (x >= ax.end_stop_max && target > 0.0) target = 0.0;
      if (x <= ax.end_stop_min && target < 0.0) target = 0.0;
    }
    s->target[i] = target;

    // Lag of the direction being driven (or, while stopping, of the direction still moving).
    double v = std::isfinite(s->velocity[i]) ? s->velocity[i] : 0.0;
    const double dir_cmd = target != 0.0 ? target * sign : v * sign;
    const double tau = ax.dir(dir_cmd > 0.0).lag_s;
    const double alpha = tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
    v += (target - v) * alpha;
    // The mechanical stops (overtravel beyond the limits) are rigid: no outward velocity
    // survives there.
    if (std::isfinite(x)) {
      if (x >= ax.end_stop_max + ax.overtravel && v > 0.0) v = 0.0;
      if (x <= ax.end_stop_min - ax.overtravel && v < 0.0) v = 0.0;
    }
    s->velocity[i] = v;
  }
}

void IntegratePosition(const HydraulicParams& p, const ActuatorState& s, core::AxisArray* position,
                       double dt) {
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const double x = (*position)[i] + s.velocity[i] * dt;
    (*position)[i] = std::clamp(x, p.axis[i].end_stop_min - p.axis[i].overtravel,
                                p.axis[i].end_stop_max + p.axis[i].overtravel);
  }
}

}  // namespace autodig::hydraulics
