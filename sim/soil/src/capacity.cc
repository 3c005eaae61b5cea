#include "autodig/soil/capacity.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace autodig::soil {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

double BucketProfile::Area() const {
  double a = 0;
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    a += x[i] * z[j] - x[j] * z[i];
  }
  return 0.5 * std::abs(a);
}

BucketProfile::Section BucketProfile::Retained(double theta, double heap_angle, int columns) const {
  Section out;
  const int n = int(x.size());
  if (n < 3 || columns < 1) return out;
  // World-aligned coordinates in the profile plane: h up, s horizontal.
  const double ux = std::cos(theta), uz = std::sin(theta);  // up
  const double px = uz, pz = -ux;                           // horizontal (perpendicular)
  double s[64], h[64];
  double s_lo = std::numeric_limits<double>::infinity(), s_hi = -s_lo;
  for (int i = 0; i < n && i < 64; ++i) {
    s[i] = x[i] * px + z[i] * pz;
    h[i] = x[i] * ux + z[i] * uz;
    s_lo = std::min(s_lo, s[i]);
    s_hi = std::max(s_hi, s[i]);
  }
  const int mouth = n - 1;  // edge J (n-1) -> T (0)
  const double t = std::tan(heap_angle);
  const double sT = s[0], hT = h[0], sJ = s[n - 1], hJ = h[n - 1];
  out.spill_lip = hT <= hJ ? 0 : 1;
  const double ds = (s_hi - s_lo) / columns;
  if (!(ds > 0)) return out;
  double area = 0, ms = 0, mh = 0;
  for (int c = 0; c < columns; ++c) {
    const double sc = s_lo + (c + 0.5) * ds;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    int f_lo = -1, f_hi = -1;
    for (int e = 0; e < n; ++e) {
      const int f = (e + 1) % n;
      const double s0 = s[e], s1 = s[f];
      if (s0 == s1) continue;
      const double u = (sc - s0) / (s1 - s0);
      if (u < 0.0 || u > 1.0) continue;
      const double hc = h[e] + u * (h[f] - h[e]);
      if (hc < lo) lo = hc, f_lo = e;
      if (hc > hi) hi = hc, f_hi = e;
    }
    if (f_lo < 0 || f_lo == mouth) continue;  // nothing below but the open mouth
    const double heap = std::min(hT + t * std::abs(sc - sT), hJ + t * std::abs(sc - sJ));
    const double top = f_hi == mouth ? heap : std::min(hi, heap);
    const double len = top - lo;
    if (len <= 0) continue;
    area += len * ds;
    ms += sc * len * ds;
    mh += 0.5 * (top + lo) * len * ds;
  }
  out.area = area;
  if (area > 0) {
    const double sc = ms / area, hc = mh / area;
    out.centroid = {sc * px + hc * ux, sc * pz + hc * uz};
  }
  return out;
}

CapacityTable::CapacityTable(const BucketProfile& profile, double width, double heap_angle) {
  for (int i = 0; i < kSize; ++i) {
    const double theta = -kPi + i * (2.0 * kPi / kSize);
    const BucketProfile::Section sec = profile.Retained(theta, heap_angle);
    volume_[i] = sec.area * width;
    cx_[i] = sec.centroid[0];
    cz_[i] = sec.centroid[1];
    if (volume_[i] > max_volume_) max_volume_ = volume_[i], max_theta_ = theta;
  }
}

namespace {
inline void Locate(double theta, int n, int* i0, int* i1, double* frac) {
  double u = (theta + kPi) / (2.0 * kPi);
  u -= std::floor(u);
  const double f = u * n;
  *i0 = std::min(int(f), n - 1);
  *i1 = (*i0 + 1) % n;
  *frac = f - *i0;
}
}  // namespace

double CapacityTable::Volume(double theta) const {
  int i0, i1;
  double fr;
  Locate(theta, kSize, &i0, &i1, &fr);
  return volume_[i0] + fr * (volume_[i1] - volume_[i0]);
}

std::array<double, 2> CapacityTable::Centroid(double theta) const {
  int i0, i1;
  double fr;
  Locate(theta, kSize, &i0, &i1, &fr);
  // Interpolate the first moments so an empty entry does not pull the centroid to the origin.
  const double v0 = volume_[i0], v1 = volume_[i1];
  const double v = v0 + fr * (v1 - v0);
  if (!(v > 0)) return {cx_[i0], cz_[i0]};
  return {(v0 * cx_[i0] + fr * (v1 * cx_[i1] - v0 * cx_[i0])) / v,
          (v0 * cz_[i0] + fr * (v1 * cz_[i1] - v0 * cz_[i0])) / v};
}

}  // namespace autodig::soil
