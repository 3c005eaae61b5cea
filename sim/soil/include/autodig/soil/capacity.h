// Retention of the bucket as a function of its pitch (SOIL-MODEL.md §2 Step C).
//
// Frame: the bucket profile lives in the bucket_link x-z plane (see BucketParams). The pitch is
// described by theta = atan2(up_z, up_x), where (up_x, up_z) is the world "up" direction seen in
// the bucket frame's x-z plane; theta = kinematic pitch + 90 deg. With the default profile,
// theta = -135 deg (pitch 135 deg) is the mouth level and facing up (the curled, carrying pose),
// theta = +45 deg is fully inverted.
#pragma once

#include <array>
#include <vector>

namespace autodig::soil {

// A convex side profile: vertices from the teeth T (index 0) over the walls to the rear lip J
// (last); the edge J -> T is the open mouth. Coordinates are bucket-frame (x, z), m.
struct BucketProfile {
  std::vector<double> x, z;
  double Area() const;  // m^2 (struck cross-section)
  // The cross-section the soil can occupy at pitch theta with heap slope tan(heap_angle): the
  // cavity plus the heap over the mouth, limited by lines rising at the heap angle from each
  // lip and by support (a column whose lower boundary is the open mouth holds nothing).
  // Integrated over `columns` vertical strips (midpoint rule; exact for the clipped polygon up
  // to O(h^2) at its kinks). Centroid returned in bucket-frame (x, z).
  struct Section {
    double area = 0;                   // m^2
    std::array<double, 2> centroid{};  // bucket-frame (x, z), m
    int spill_lip = 0;                 // 0: teeth T is the lower lip, 1: rear lip J
  };
  Section Retained(double theta, double heap_angle, int columns = 800) const;
};

// C(theta) tabulated at init in 0.5 deg steps (720 entries), linearly interpolated (periodic).
class CapacityTable {
 public:
  static constexpr int kSize = 720;
  CapacityTable() = default;
  CapacityTable(const BucketProfile& profile, double width, double heap_angle);

  // Volume (m^3) the bucket retains at pitch theta (rad, any value; wrapped).
  double Volume(double theta) const;
  // Centroid of the retained section (bucket frame x, z) at theta.
  std::array<double, 2> Centroid(double theta) const;
  double MaxVolume() const { return max_volume_; }  // heaped capacity, m^3
  double MaxTheta() const { return max_theta_; }    // pitch of the maximum, rad

 private:
  std::array<double, kSize> volume_{};
  std::array<double, kSize> cx_{}, cz_{};
  double max_volume_ = 0, max_theta_ = 0;
};

}  // namespace autodig::soil
