#include "autodig/hydraulics/calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace autodig::hydraulics {
namespace {

using core::Axis;

struct Sample {
  double e_m = 0.0;    // encoder [m]
  double q_deg = 0.0;  // reported angle [deg]
};

// The cylinder a log sweeps: the largest position range relative to its stroke.
int SweptAxis(const MachineLog& log, const LinkageParams& base) {
  const double span[3] = {base.boom.stroke_max_m - base.boom.stroke_min_m,
                          base.stick.stroke_max_m - base.stick.stroke_min_m,
                          base.bucket.stroke_max_m - base.bucket.stroke_min_m};
  int best = -1;
  double best_range = 0.0;
  for (int a = 0; a < 3; ++a) {
    double lo = 1e9, hi = -1e9;
    for (const MachineLogRow& r : log.rows) {
      if (!r.encoders_ok || r.position[a] <= 0.0) continue;
      lo = std::min(lo, r.position[a]);
      hi = std::max(hi, r.position[a]);
    }
    const double range = hi > lo ? (hi - lo) / span[a] : 0.0;
    if (range > best_range) {
      best_range = range;
      best = a;
    }
  }
  return best_range > 0.1 ? best : -1;
}

// Least squares in millimetres (well conditioned), returned as rad over metres.
std::array<double, 3> PolyFit(const std::vector<Sample>& s, int degree) {
  Eigen::MatrixXd A(Eigen::Index(s.size()), degree + 1);
  Eigen::VectorXd b(Eigen::Index(s.size()));
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double mm = s[i].e_m * 1e3;
    for (int k = 0; k <= degree; ++k) A(Eigen::Index(i), k) = std::pow(mm, k);
    b(Eigen::Index(i)) = s[i].q_deg;
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  std::array<double, 3> out{0, 0, 0};
  for (int k = 0; k <= degree; ++k) out[k] = core::DegToRad(c(k)) * std::pow(1e3, k);
  return out;
}

double EvalDeg(const std::array<double, 3>& c, double e) {
  return core::RadToDeg(c[0] + e * (c[1] + e * c[2]));
}

double Rms(const std::vector<Sample>& s, const std::array<double, 3>& c, double* max_abs) {
  double ss = 0.0;
  *max_abs = 0.0;
  for (const Sample& x : s) {
    const double r = x.q_deg - EvalDeg(c, x.e_m);
    ss += r * r;
    *max_abs = std::max(*max_abs, std::abs(r));
  }
  return s.empty() ? 0.0 : std::sqrt(ss / double(s.size()));
}

// Robust fit of one degree: three passes of fit, then drop residuals beyond the threshold.
std::array<double, 3> RobustFit(std::vector<Sample> s, int degree, const CalibrationOptions& o,
                                std::vector<Sample>* kept) {
  std::array<double, 3> c = PolyFit(s, degree);
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<double> res;
    res.reserve(s.size());
    for (const Sample& x : s) res.push_back(std::abs(x.q_deg - EvalDeg(c, x.e_m)));
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
    const double mad = sorted[sorted.size() / 2];
    const double thr = std::max(o.glitch_k * 1.4826 * mad, o.glitch_floor_deg);
    std::vector<Sample> next;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (res[i] <= thr) next.push_back(s[i]);
    if (next.size() < std::size_t(degree + 2))
      throw std::invalid_argument("calibrate: too few samples left after rejecting glitches");
    s = std::move(next);
    c = PolyFit(s, degree);
  }
  *kept = std::move(s);
  return c;
}

// Samples of one axis from the logs that sweep it, with the sensor, clamp and repeat rejections.
std::vector<Sample> Collect(const std::vector<const MachineLog*>& logs, int a,
                            const std::array<double, 2>* clamp, const CalibrationOptions& o,
                            AxisCalibration* cal) {
  std::vector<Sample> out;
  for (const MachineLog* log : logs) {
    cal->logs.push_back(log->path);
    bool have_prev = false;
    double prev_e = 0.0, prev_q = 0.0;
    for (const MachineLogRow& r : log->rows) {
      ++cal->rows;
      const double e = r.position[a];
      const double q = core::RadToDeg(r.reported_angle_rad[a]);
      if (!r.encoders_ok || !(e > 0.0) || (clamp && !r.adc_ok)) {
        ++cal->rejected_sensor;
        continue;
      }
      if (clamp && (q == 0.0 || q <= (*clamp)[0] + o.clamp_margin_deg ||
                    q >= (*clamp)[1] - o.clamp_margin_deg)) {
        ++cal->rejected_clamped;
        continue;
      }
      if (have_prev && e == prev_e && q == prev_q) {
        ++cal->rejected_repeat;
        continue;
      }
      have_prev = true;
      prev_e = e;
      prev_q = q;
      out.push_back({e, q});
    }
  }
  return out;
}

// Samples used, residual RMS and maximum against `model_deg` (encoder [m] -> angle [deg]), and
// the encoder range covered.
template <class Model>
void Finish(AxisCalibration* cal, const std::vector<Sample>& used, const Model& model_deg) {
  cal->used = int(used.size());
  double ss = 0.0;
  cal->max_abs_deg = 0.0;
  for (const Sample& x : used) {
    const double r = x.q_deg - model_deg(x.e_m);
    ss += r * r;
    cal->max_abs_deg = std::max(cal->max_abs_deg, std::abs(r));
  }
  cal->rms_deg = used.empty() ? 0.0 : std::sqrt(ss / double(used.size()));
  cal->encoder_min_m = 1e9;
  cal->encoder_max_m = -1e9;
  for (const Sample& s : used) {
    cal->encoder_min_m = std::min(cal->encoder_min_m, s.e_m);
    cal->encoder_max_m = std::max(cal->encoder_max_m, s.e_m);
  }
}

}  // namespace

CalibrationResult CalibrateLinkage(const std::vector<MachineLog>& logs, const LinkageParams& base,
                                   const CalibrationOptions& o) {
  CalibrationResult out;
  out.linkage = base;
  std::array<std::vector<const MachineLog*>, 3> by_axis;
  for (const MachineLog& log : logs) {
    const int a = SweptAxis(log, base);
    if (a >= 0) by_axis[std::size_t(a)].push_back(&log);
  }
  const char* names[3] = {"boom", "stick", "bucket"};
  for (int a : {0, 2}) {
    AxisCalibration& cal = out.axis[std::size_t(a)];
    if (by_axis[std::size_t(a)].empty())
      throw std::invalid_argument(std::string("calibrate: no log sweeps the ") + names[a]);
    const std::array<double, 2>* clamp = a == 0 ? &o.boom_clamp_deg : &o.bucket_clamp_deg;
    const std::vector<Sample> s = Collect(by_axis[std::size_t(a)], a, clamp, o, &cal);
    if (s.size() < 10)
      throw std::invalid_argument(std::string("calibrate: fewer than 10 usable ") + names[a] +
                                  " samples");
    PolyLinkageParams& map = a == 0 ? out.linkage.boom : out.linkage.bucket;
    std::vector<Sample> used;
    std::array<double, 3> best = RobustFit(s, 1, o, &used);
    int degree = 1;
    double unused = 0.0;
    const double best_rms = Rms(used, best, &unused);
    double emin = 1e9, emax = -1e9;
    for (const Sample& x : used) {
      emin = std::min(emin, x.e_m);
      emax = std::max(emax, x.e_m);
    }
    const double reach = o.max_extrapolation_fraction * (map.stroke_max_m - map.stroke_min_m);
    const bool covered = emin <= map.stroke_min_m + reach && emax >= map.stroke_max_m - reach;
    cal.degree_why = o.max_degree < 2 ? "linear requested"
                     : covered        ? "the linear fit is better or the quadratic not monotonic"
                                      : "the samples do not cover the stroke: a quadratic would be "
                                        "extrapolated";
    if (o.max_degree >= 2 && covered) {
      std::vector<Sample> used2;
      const std::array<double, 3> c2 = RobustFit(s, 2, o, &used2);
      LinkageParams trial = out.linkage;
      (a == 0 ? trial.boom : trial.bucket).coeffs = c2;
      // Compare on the same samples: the quadratic wins only if it is monotonic and better.
      if (Linkage::Check(trial).empty() && used2.size() >= used.size() &&
          Rms(used2, c2, &unused) < best_rms) {
        best = c2;
        used = std::move(used2);
        degree = 2;
        cal.degree_why = "the quadratic is monotonic over the stroke and has the lower RMS";
      }
    }
    map.coeffs = best;
    cal.fitted = true;
    cal.degree = degree;
    cal.coeffs = best;
    cal.rejected_glitch = int(s.size() - used.size());
    Finish(&cal, used, [&](double e) { return EvalDeg(best, e); });
  }
  if (std::string why = Linkage::Check(out.linkage); !why.empty())
    throw std::invalid_argument("calibrate: the fitted maps are not a valid linkage: " + why);
  // Stick: the law of cosines of `base` against the reported angle (no potentiometer clamps).
  AxisCalibration& st = out.axis[1];
  if (!by_axis[1].empty()) {
    const std::vector<Sample> s = Collect(by_axis[1], 1, nullptr, o, &st);
    const Linkage l(out.linkage);
    Finish(&st, s, [&](double e) { return core::RadToDeg(l.JointFromCylinder(core::kStick, e)); });
  }
  return out;
}

std::string FormatCalibration(const CalibrationResult& r) {
  std::string out =
      "axis    map                                      range [mm]     RMS [deg]  max [deg]  used  "
      "rejected (sensor/clamp/repeat/glitch)\n";
  const char* names[3] = {"boom", "stick", "bucket"};
  char b[320];
  for (int a = 0; a < 3; ++a) {
    const AxisCalibration& c = r.axis[std::size_t(a)];
    char map[64];
    if (a == 1) {
      std::snprintf(map, sizeof map, "180 - theta (law of cosines, checked)");
    } else {
      // deg = k0 + k1 L + k2 L^2 with L in mm.
      std::snprintf(map, sizeof map, "%.3f %+.5f L %+.3e L^2", core::RadToDeg(c.coeffs[0]),
                    core::RadToDeg(c.coeffs[1]) * 1e-3, core::RadToDeg(c.coeffs[2]) * 1e-6);
    }
    if (c.used == 0) {
      std::snprintf(b, sizeof b, "%-7s %-40s (no sweep)\n", names[a], map);
    } else {
      std::snprintf(b, sizeof b, "%-7s %-40s %5.1f-%5.1f   %8.3f  %9.3f  %4d  %4d (%d/%d/%d/%d)\n",
                    names[a], map, c.encoder_min_m * 1e3, c.encoder_max_m * 1e3, c.rms_deg,
                    c.max_abs_deg, c.used, c.rejected(), c.rejected_sensor, c.rejected_clamped,
                    c.rejected_repeat, c.rejected_glitch);
    }
    out += b;
  }
  for (int a : {0, 2}) {
    const AxisCalibration& c = r.axis[std::size_t(a)];
    std::snprintf(b, sizeof b, "%s: degree %d (%s)\n", names[a], c.degree, c.degree_why.c_str());
    out += b;
  }
  return out;
}

}  // namespace autodig::hydraulics
