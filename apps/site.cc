#include "site.h"

#include <Eigen/Core>

#include "autodig/core/kinematics.h"

namespace autodig::apps {

std::array<double, 3> DumpPivotOverTruck(const soil::SoilParams& soil, double offset_m,
                                         double height_m) {
  const Eigen::Vector2d axis = core::Kinematics::Default().swing_axis().head<2>();
  const Eigen::Vector2d c(soil.truck.center_x, soil.truck.center_y);
  const Eigen::Vector2d p = c + offset_m * (c - axis).normalized();
  return {p.x(), p.y(), soil.truck.rim_z + height_m};
}

}  // namespace autodig::apps
