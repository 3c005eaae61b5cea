#include "autodig/hydraulics/identify.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>

#include "autodig/core/files.h"
#include "csv_fields.h"

namespace autodig::hydraulics {
namespace {

using core::Axis;

// One hold of constant action: its action and the least-squares velocity (rate frame).
struct Hold {
  double action = 0.0;
  double velocity = 0.0;
};

double Slope(const std::vector<LogSample>& s, std::size_t b, std::size_t e) {
  const double n = double(e - b);
  double mt = 0.0, mx = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    mt += s[i].time_s;
    mx += s[i].position;
  }
  mt /= n;
  mx /= n;
  double stt = 0.0, stx = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    const double dt = s[i].time_s - mt;
    stt += dt * dt;
    stx += dt * (s[i].position - mx);
  }
  return stx / stt;
}

std::vector<Hold> ExtractHolds(const std::vector<LogSample>& s, const AxisHydraulicParams& stops,
                               double margin, const IdentifyOptions& o) {
  std::vector<Hold> holds;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t j = i + 1;
    while (j < s.size() && s[j].action == s[i].action &&
           s[j].time_s - s[j - 1].time_s <= o.max_gap_s)
      ++j;
    // Usable part: after the settling time and before the axis comes near an end stop.
    const double t0 = s[i].time_s;
    std::size_t b = i;
    while (b < j && s[b].time_s < t0 + o.settle_s) ++b;
    std::size_t e = b;
    while (e < j && s[e].position > stops.end_stop_min + margin &&
           s[e].position < stops.end_stop_max - margin)
      ++e;
    if (s[i].action != 0.0 && e > b && int(e - b) >= o.min_samples &&
        s[e - 1].time_s - s[b].time_s >= o.min_hold_s)
      holds.push_back({s[i].action, Slope(s, b, e)});
    i = j;
  }
  return holds;
}

struct FitData {
  std::vector<double> a;  // |action|
  std::vector<double> v;  // command-direction speed
  double software_dz = 0.0;
  double vmax0 = 1.0;
  double huber = 1.0;
};

double Model(double a, double dz, double vmax, double software_dz) {
  if (a <= software_dz || a <= dz) return 0.0;
  return vmax * (a - dz) / (1.0 - dz);
}

double Objective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  const FitData& d = *static_cast<const FitData*>(data);
  const double dz = x[0], vmax = x[1] * d.vmax0;
  double sum = 0.0;
  for (std::size_t i = 0; i < d.a.size(); ++i) {
    const double r = std::abs(Model(d.a[i], dz, vmax, d.software_dz) - d.v[i]) / d.huber;
    sum += r <= 1.0 ? 0.5 * r * r : r - 0.5;
  }
  return sum;
}

DirectionFit FitDirection(const std::vector<Hold>& holds, bool positive, Axis axis,
                          double software_dz, double base_dz, const IdentifyOptions& o) {
  FitData d;
  d.software_dz = software_dz;
  for (const Hold& h : holds) {
    if ((h.action > 0.0) != positive) continue;
    d.a.push_back(std::abs(h.action));
    d.v.push_back(h.velocity * kCommandToRate[axis] * (positive ? 1.0 : -1.0));
  }
  DirectionFit fit;
  fit.holds = int(d.a.size());
  if (d.a.size() < 3) return fit;
  fit.min_action = *std::min_element(d.a.begin(), d.a.end());
  if (fit.min_action > o.dead_zone_max_action) {
    // Dead zone not identifiable: the least-squares speed limit with the base's dead zone.
    double sxy = 0.0, sxx = 0.0;
    for (std::size_t i = 0; i < d.a.size(); ++i) {
      const double x = Model(d.a[i], base_dz, 1.0, software_dz);
      sxy += x * d.v[i];
      sxx += x * x;
    }
    if (!(sxx > 0.0) || !(sxy > 0.0)) return fit;
    fit.dead_zone = base_dz;
    fit.speed_limit = sxy / sxx;
    double ss = 0.0;
    for (std::size_t i = 0; i < d.a.size(); ++i) {
      const double r = Model(d.a[i], base_dz, fit.speed_limit, software_dz) - d.v[i];
      ss += r * r;
    }
    fit.rms_residual = std::sqrt(ss / double(d.a.size()));
    fit.ok = true;
    return fit;
  }
  // Initial guess: a line through the holds that clearly move.
  const double vpeak = *std::max_element(d.v.begin(), d.v.end());
  if (!(vpeak > 0.0)) return fit;
  double n = 0, sa = 0, sv = 0, saa = 0, sav = 0;
  for (std::size_t i = 0; i < d.a.size(); ++i) {
    if (d.a[i] <= software_dz || d.v[i] < 0.05 * vpeak) continue;
    n += 1;
    sa += d.a[i];
    sv += d.v[i];
    saa += d.a[i] * d.a[i];
    sav += d.a[i] * d.v[i];
  }
  if (n < 2) return fit;
  const double den = n * saa - sa * sa;
  if (!(std::abs(den) > 0.0)) return fit;
  const double slope = (n * sav - sa * sv) / den;
  const double icpt = (sv - slope * sa) / n;
  if (!(slope > 0.0)) return fit;
  const double dz0 = std::clamp(-icpt / slope, 0.0, 0.8);
  d.vmax0 = std::max(slope * (1.0 - dz0), 1e-6);
  d.huber = std::max(o.huber_fraction * d.vmax0, 1e-9);

  nlopt::opt opt(nlopt::LN_BOBYQA, 2);
  opt.set_lower_bounds(std::vector<double>{0.0, 0.2});
  opt.set_upper_bounds(std::vector<double>{0.9, 5.0});
  opt.set_min_objective(Objective, &d);
  opt.set_xtol_rel(1e-10);
  opt.set_ftol_abs(1e-14);
  opt.set_maxeval(4000);
  opt.set_initial_step(std::vector<double>{0.02, 0.05});
  std::vector<double> x{dz0, 1.0};
  double fmin = 0.0;
  try {
    opt.optimize(x, fmin);
  } catch (const nlopt::roundoff_limited&) {
    // x holds the best point found; precise enough for our purpose.
  } catch (const std::exception&) {
    return fit;
  }
  fit.dead_zone = x[0];
  fit.speed_limit = x[1] * d.vmax0;
  double ss = 0.0;
  for (std::size_t i = 0; i < d.a.size(); ++i) {
    const double r = Model(d.a[i], fit.dead_zone, fit.speed_limit, software_dz) - d.v[i];
    ss += r * r;
  }
  fit.rms_residual = std::sqrt(ss / double(d.a.size()));
  fit.dead_zone_identified = true;
  fit.ok = true;
  return fit;
}

}  // namespace

std::vector<LogSample> MachineLogSamples(const std::vector<MachineLog>& logs, double gap_s) {
  std::vector<LogSample> out;
  double offset = 0.0;
  bool have_end = false;
  double end = 0.0;
  for (const MachineLog& log : logs) {
    if (log.rows.empty()) continue;
    if (have_end) offset = end + gap_s - log.rows.front().time_s;
    std::array<bool, core::kNumAxes> moves{};
    for (const MachineLogRow& r : log.rows)
      for (std::size_t a = 0; a < core::kNumAxes; ++a) moves[a] = moves[a] || r.action[a] != 0.0;
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      if (!moves[a]) continue;
      for (const MachineLogRow& r : log.rows) {
        const bool ok = a == core::kSwing ? r.imu_ok : r.encoders_ok;
        if (!ok) continue;
        out.push_back({r.time_s + offset, static_cast<Axis>(a), r.action[a], r.position[a]});
      }
    }
    end = log.rows.back().time_s + offset;
    have_end = true;
  }
  // One axis's samples in time order (Identify reads them per axis, in order).
  std::stable_sort(out.begin(), out.end(), [](const LogSample& x, const LogSample& y) {
    return x.axis != y.axis ? x.axis < y.axis : x.time_s < y.time_s;
  });
  return out;
}

std::vector<LogSample> ParseIdentificationLog(const std::string& text, const std::string& name) {
  std::vector<LogSample> out;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  int idx[4] = {-1, -1, -1, -1};
  const char* cols[4] = {"time_s", "axis", "action", "position"};
  std::size_t ncols = 0;
  bool have_header = false;
  core::AxisArray last_time{-core::kInf, -core::kInf, -core::kInf, -core::kInf};
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = csv::Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = csv::Split(t);
    if (!have_header) {
      ncols = f.size();
      for (int c = 0; c < 4; ++c) {
        for (std::size_t k = 0; k < f.size(); ++k)
          if (f[k] == cols[c]) idx[c] = int(k);
        if (idx[c] < 0)
          csv::Fail(name, lineno, cols[c],
                    "missing from the header (expected columns time_s,axis,action,position)");
      }
      have_header = true;
      continue;
    }
    if (f.size() != ncols)
      csv::Fail(name, lineno, "*",
                "expected " + std::to_string(ncols) + " fields, got " + std::to_string(f.size()));
    LogSample s;
    s.time_s = csv::Number(f[idx[0]], name, lineno, cols[0]);
    const std::string& ax = f[idx[1]];
    bool found = false;
    for (std::size_t a = 0; a < core::kNumAxes; ++a)
      if (ax == core::kAxisNames[a]) {
        s.axis = static_cast<Axis>(a);
        found = true;
      }
    if (!found)
      csv::Fail(name, lineno, cols[1], "unknown axis '" + ax + "' (boom|stick|bucket|swing)");
    s.action = csv::Number(f[idx[2]], name, lineno, cols[2]);
    if (s.action < -1.0 || s.action > 1.0)
      csv::Fail(name, lineno, cols[2], "action " + f[idx[2]] + " is outside [-1, 1]");
    s.position = csv::Number(f[idx[3]], name, lineno, cols[3]);
    if (s.time_s < last_time[s.axis])
      csv::Fail(name, lineno, cols[0], "time goes backwards for axis " + ax);
    last_time[s.axis] = s.time_s;
    out.push_back(s);
  }
  if (!have_header) csv::Fail(name, lineno, "time_s", "no header line (empty log)");
  return out;
}

std::vector<LogSample> ReadIdentificationLog(const std::string& path) {
  return ParseIdentificationLog(core::ReadFile(path), path);
}

std::string FormatIdentificationLog(const std::vector<LogSample>& samples) {
  std::string out = "time_s,axis,action,position\n";
  out.reserve(samples.size() * 40 + out.size());
  // A line: %.4f of any finite time (up to 309 digits before the point) and the rest.
  char buf[512];
  for (const LogSample& s : samples) {
    std::snprintf(buf, sizeof buf, "%.4f,%s,%.6g,%.9g\n", s.time_s,
                  std::string(core::kAxisNames[s.axis]).c_str(), s.action, s.position);
    out += buf;
  }
  return out;
}

void WriteIdentificationLog(const std::string& path, const std::vector<LogSample>& samples) {
  core::WriteFileAtomic(path, FormatIdentificationLog(samples));
}

std::vector<LogSample> GenerateIdentificationLog(const MachineParams& m,
                                                 const LogGeneratorOptions& o,
                                                 std::mt19937_64* rng) {
  std::vector<LogSample> out;
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int steps_per_sample = std::max(1, int(std::lround(o.sample_period_s / o.physics_dt_s)));
  double t = 0.0;
  std::uint32_t seq = 0;
  const core::AxisArray zero{0, 0, 0, 0};

  for (std::size_t ai = 0; ai < core::kNumAxes; ++ai) {
    if (!o.axes[ai]) continue;
    const auto axis = static_cast<Axis>(ai);
    const AxisHydraulicParams& hp = m.hydraulics.axis[ai];
    const double scale = axis == core::kSwing ? o.swing_scale : 1.0;
    const double margin = o.end_margin_m * scale;
    ControllerState cs;
    ActuatorState as;
    core::AxisArray pos{};
    for (std::size_t k = 0; k < core::kNumAxes; ++k)
      pos[k] = 0.5 * (m.hydraulics.axis[k].end_stop_min + m.hydraulics.axis[k].end_stop_max);
    core::Command claim = core::Command::Zero(core::CommandMode::kNormalized);
    claim.seq = ++seq;
    ControllerStep(m.controller, &cs, &claim, as.velocity, o.physics_dt_s);

    auto measure = [&]() {
      double x = pos[ai];
      if (axis == core::kSwing) return x + o.swing_noise_rad * gauss(*rng);
      x += o.position_noise_m * gauss(*rng);
      return o.encoder_resolution_m > 0.0
                 ? std::round(x / o.encoder_resolution_m) * o.encoder_resolution_m
                 : x;
    };
    // Moving direction of an action in the rate frame, and whether it reached its end zone.
    auto near_end = [&](double action) {
      const double dir = action * kCommandToRate[ai];
      return (dir > 0.0 && pos[ai] >= hp.end_stop_max - margin) ||
             (dir < 0.0 && pos[ai] <= hp.end_stop_min + margin);
    };
    // Holds `action` for up to `duration`, or until the end zone when `stop_near_end`.
    auto run = [&](double action, double duration, bool stop_near_end) {
      const int periods = std::max(1, int(std::lround(duration / o.sample_period_s)));
      for (int k = 0; k < periods; ++k) {
        if (stop_near_end && near_end(action)) break;
        core::Command c{core::CommandMode::kNormalized, zero, ++seq};
        c.value[ai] = action;
        out.push_back({t, axis, action, measure()});
        for (int s = 0; s < steps_per_sample; ++s) {
          const core::AxisArray valve =
              ControllerStep(m.controller, &cs, s == 0 ? &c : nullptr, as.velocity, o.physics_dt_s);
          ActuatorStep(m.hydraulics, &as, valve, zero, pos, o.physics_dt_s);
          IntegratePosition(m.hydraulics, as, &pos, o.physics_dt_s);
          t += o.physics_dt_s;
        }
      }
    };

    // Positive holds run toward this end of the range; start each level from the other end.
    const double range = hp.end_stop_max - hp.end_stop_min;
    const double reposition = -std::abs(o.reposition_action);
    for (double level : o.levels) {
      const double start_end = kCommandToRate[ai] > 0 ? hp.end_stop_min : hp.end_stop_max;
      if (std::abs(pos[ai] - start_end) > 0.25 * range) {
        run(reposition, 120.0, true);
        run(0.0, o.pause_s, false);
      }
      run(level, o.hold_s, true);
      run(0.0, o.pause_s, false);
      run(-level, o.hold_s, true);
      run(0.0, o.pause_s, false);
    }
    t += 1.0;  // a gap between the axes' records
  }
  return out;
}

IdentifyResult Identify(const std::vector<LogSample>& samples, const MachineParams& base,
                        const IdentifyOptions& o) {
  IdentifyResult r;
  bool any = false;
  for (std::size_t ai = 0; ai < core::kNumAxes; ++ai) {
    const auto axis = static_cast<Axis>(ai);
    std::vector<LogSample> s;
    for (const LogSample& x : samples)
      if (x.axis == axis) s.push_back(x);
    if (s.empty()) continue;
    const double margin = o.end_margin_m * (axis == core::kSwing ? o.swing_scale : 1.0);
    const std::vector<Hold> holds = ExtractHolds(s, base.hydraulics.axis[ai], margin, o);
    const double sdz = base.controller.manual_dead_zone[ai];
    const AxisHydraulicParams& hp = base.hydraulics.axis[ai];
    r.fit[ai][0] = FitDirection(holds, true, axis, sdz, hp.positive.dead_zone, o);
    r.fit[ai][1] = FitDirection(holds, false, axis, sdz, hp.negative.dead_zone, o);
    any = any || r.fit[ai][0].ok || r.fit[ai][1].ok;
  }
  if (!any)
    throw std::invalid_argument(
        "identification: no axis has enough holds of constant action to fit (need at least 3 "
        "per direction, after the settling time)");
  return r;
}

MachineParams ApplyIdentification(const MachineParams& base, const IdentifyResult& r) {
  MachineParams m = base;
  for (std::size_t ai = 0; ai < core::kNumAxes; ++ai)
    for (int d = 0; d < 2; ++d) {
      const DirectionFit& f = r.fit[ai][d];
      if (!f.ok) continue;
      DirectionParams& p = d == 0 ? m.hydraulics.axis[ai].positive : m.hydraulics.axis[ai].negative;
      if (f.dead_zone_identified) p.dead_zone = f.dead_zone;
      // The fit is the full-valve speed: the plant's. Where the axis' command limit is set apart
      // from it (the swing's firmware cap), only the plant's speed changes.
      (p.full_valve_speed > 0.0 ? p.full_valve_speed : p.speed_limit) = f.speed_limit;
    }
  return m;
}

std::string FormatIdentifyResult(const IdentifyResult& r) {
  // Direction labels: identify's +/- are COMMAND directions (the bucket's + shortens).
  auto motion = [](std::size_t ai, bool positive) {
    if (ai == core::kSwing) return positive ? "yaw+" : "yaw-";
    return (kCommandToRate[ai] > 0) == positive ? "lengthen" : "shorten";
  };
  std::string out =
      "axis    dir motion    holds  dead_zone           speed_limit    rms_residual\n";
  char buf[200];
  for (std::size_t ai = 0; ai < core::kNumAxes; ++ai)
    for (int d = 0; d < 2; ++d) {
      const DirectionFit& f = r.fit[ai][d];
      const auto axis = static_cast<Axis>(ai);
      const char* unit = axis == core::kSwing ? "deg/s" : "mm/s";
      const std::string name(core::kAxisNames[ai]);
      if (!f.ok) {
        if (f.holds == 0) continue;  // axis or direction not in the log
        std::snprintf(buf, sizeof buf, "%-7s %-3s %-9s %5d  (not enough data)\n", name.c_str(),
                      d == 0 ? "+" : "-", motion(ai, d == 0), f.holds);
      } else {
        char dz[64];
        if (f.dead_zone_identified)
          std::snprintf(dz, sizeof dz, "%9.4f", f.dead_zone);
        else
          std::snprintf(dz, sizeof dz, "n/i (|a|>=%.2f)", f.min_action);
        std::snprintf(buf, sizeof buf, "%-7s %-3s %-9s %5d  %-18s %8.3f %-5s %8.4f %s\n",
                      name.c_str(), d == 0 ? "+" : "-", motion(ai, d == 0), f.holds, dz,
                      ToLoopUnits(axis, f.speed_limit), unit, ToLoopUnits(axis, f.rms_residual),
                      unit);
      }
      out += buf;
    }
  bool any_ni = false;
  for (const auto& a : r.fit)
    for (const DirectionFit& f : a) any_ni = any_ni || (f.ok && !f.dead_zone_identified);
  if (any_ni)
    out +=
        "n/i: dead zone not identified (no hold near it); the base machine's dead zone is kept "
        "and used in the speed-limit fit\n";
  return out;
}

}  // namespace autodig::hydraulics
