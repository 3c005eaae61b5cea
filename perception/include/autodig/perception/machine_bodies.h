// The machine's own links as filter bodies for FilterBodyPoints, posed by URDF forward
// kinematics of the reported joints (core::Kinematics): capsules along the boom and the stick
// (pivot to pivot), an oriented box around the bucket shell, a box for the cab (turns with the
// swing) and one for the base and tracks. Works on real clouds: nothing here knows the simulator.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "autodig/core/kinematics.h"
#include "autodig/perception/body_filter.h"

namespace autodig::perception {

// Geometric sizes follow the collision shapes of assets/excavator.urdf; `margin_m` is added to
// every radius and half extent to absorb range noise (3-4 sigma of a 1-cm LiDAR) and the
// cylinders and hoses the URDF boxes leave out.
struct MachineBodyConfig {
  // Boom box 0.78 x 0.08 x 0.10 m: circumradius of its 0.08 x 0.10 section [m].
  double boom_radius_m = 0.065;
  // Stick box 0.35 x 0.06 x 0.08 m [m].
  double stick_radius_m = 0.05;
  // Bucket shell (floor, heel, back and rear plates, 0.25 m wide) and the pivot in the
  // bucket_link frame: x -0.005..0.215, z -0.015..0.213 [m].
  std::array<double, 3> bucket_center_m{0.105, 0.0, 0.099};
  std::array<double, 3> bucket_half_m{0.11, 0.13, 0.114};
  // Cab box in the swing_link frame (origin on the swing axis, turns with the yaw) [m].
  std::array<double, 3> cab_center_m{-0.14, 0.05, -0.06};
  std::array<double, 3> cab_half_m{0.17, 0.15, 0.08};
  // Base and tracks in the base_link frame (origin on the swing axis, does not turn) [m].
  std::array<double, 3> base_center_m{0.0, 0.0, -0.20};
  std::array<double, 3> base_half_m{0.275, 0.225, 0.06};
  // Added to every radius and half extent [m].
  double margin_m = 0.04;

  template <class A>
  void Serialize(A* a) {
    a->Visit("boom_radius_m", &boom_radius_m, 0.0, 2.0);
    a->Visit("stick_radius_m", &stick_radius_m, 0.0, 2.0);
    a->Visit("bucket_center_m", &bucket_center_m, -2.0, 2.0);
    a->Visit("bucket_half_m", &bucket_half_m, 0.0, 2.0);
    a->Visit("cab_center_m", &cab_center_m, -2.0, 2.0);
    a->Visit("cab_half_m", &cab_half_m, 0.0, 2.0);
    a->Visit("base_center_m", &base_center_m, -2.0, 2.0);
    a->Visit("base_half_m", &base_half_m, 0.0, 2.0);
    a->Visit("margin_m", &margin_m, 0.0, 1.0);
  }
};

struct MachineBodies {
  std::vector<Capsule> capsules;   // boom, stick
  std::vector<OrientedBox> boxes;  // bucket, cab, base
};

// Bodies at joints `q` ([boom, stick, bucket] URDF angles [rad], swing yaw [rad]).
MachineBodies MachineBodiesAt(const core::Kinematics& kin, const core::JointArray& q,
                              const MachineBodyConfig& config = {});

// FilterBodyPoints with the bodies at `q`.
PointCloud FilterMachinePoints(const PointCloud& cloud, const core::Kinematics& kin,
                               const core::JointArray& q, const MachineBodyConfig& config = {});

}  // namespace autodig::perception
