#include "autodig/soil/params.h"

#include <cmath>
#include <string>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::soil {
namespace {
[[noreturn]] void Fail(const std::string& source, const std::string& key, const std::string& what) {
  throw core::ConfigError(source + ": key '" + key + "': " + what);
}
}  // namespace

void ValidateSoilParams(const SoilParams& p, const std::string& source) {
  if (!(p.pool.x_max - p.pool.x_min >= 2 * p.pool.cell_size))
    Fail(source, "pool.x_max", "must exceed pool.x_min by at least two cells");
  if (!(p.pool.y_max - p.pool.y_min >= 2 * p.pool.cell_size))
    Fail(source, "pool.y_max", "must exceed pool.y_min by at least two cells");
  const auto& b = p.bucket;
  if (b.profile_x.size() != b.profile_z.size())
    Fail(source, "bucket.profile_z", "must have as many entries as bucket.profile_x");
  const std::size_t n = b.profile_x.size();
  if (n < 3 || n > 32) Fail(source, "bucket.profile_x", "needs 3 to 32 vertices (T, ..., J)");
  // Convex, non-degenerate: all cross products of consecutive edges share one sign.
  int sign = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n, k = (i + 2) % n;
    const double ax = b.profile_x[j] - b.profile_x[i], az = b.profile_z[j] - b.profile_z[i];
    const double bx = b.profile_x[k] - b.profile_x[j], bz = b.profile_z[k] - b.profile_z[j];
    const double c = ax * bz - az * bx;
    if (std::abs(c) < 1e-12)
      Fail(source, "bucket.profile_x", "profile has collinear or repeated vertices");
    const int s = c > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    if (s != sign) Fail(source, "bucket.profile_x", "profile polygon must be convex");
  }
  if (!(p.fee.min_rake_deg < p.fee.max_rake_deg))
    Fail(source, "fee.min_rake_deg", "must be below fee.max_rake_deg");
  if (!(p.pool.max_height / p.pool.height_quantum < 2e9))
    Fail(source, "pool.height_quantum", "too small for 32-bit heights");
  if (p.reset.level_height > p.pool.max_height)
    Fail(source, "reset.level_height", "exceeds pool.max_height");
}

SoilParams LoadSoilParams(const std::string& path) {
  SoilParams p = core::LoadConfig<SoilParams>(path);
  ValidateSoilParams(p, path);
  return p;
}

SoilParams LoadSoilParamsFromString(const std::string& yaml, const std::string& name) {
  SoilParams p = core::LoadConfigFromString<SoilParams>(yaml, name);
  ValidateSoilParams(p, name);
  return p;
}

SoilParams DefaultSoilParams() { return LoadSoilParams(core::AssetPath("soil/default.yaml")); }

}  // namespace autodig::soil
