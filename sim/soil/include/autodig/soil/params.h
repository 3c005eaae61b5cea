// Soil model parameters (assets/soil/default.yaml). Plain structs with defaults in member
// initializers, loaded and validated through core/config.h. Lengths in m, masses in kg, angles
// in degrees (keys end in _deg; converted once when a SoilModel is built), positions in the
// machine frame (X forward, Y left, Z up, origin at the swing axis on the base).
#pragma once

#include <string>
#include <vector>

namespace autodig::soil {

// The pool and the terrain grid over it. Cell (ix, iy) is centred at
// (x_min + (ix + 0.5) * cell_size, y_min + (iy + 0.5) * cell_size); heights are stored per cell
// centre in integer quanta of height_quantum above the pool floor.
struct PoolParams {
  double x_min = 0.35;           // m
  double x_max = 1.75;           // m
  double y_min = -0.85;          // m
  double y_max = 1.35;           // m
  double floor_z = -1.0;         // pool floor height, m
  double cell_size = 0.025;      // m (SOIL-MODEL.md: 2.5 cm cells)
  double height_quantum = 1e-4;  // m: every transfer is a whole number of quanta
  double max_height = 0.6;       // m above the floor (heightfield normalisation)

  template <class A>
  void Serialize(A* a) {
    a->Visit("x_min", &x_min, -10.0, 10.0);
    a->Visit("x_max", &x_max, -10.0, 10.0);
    a->Visit("y_min", &y_min, -10.0, 10.0);
    a->Visit("y_max", &y_max, -10.0, 10.0);
    a->Visit("floor_z", &floor_z, -10.0, 10.0);
    a->Visit("cell_size", &cell_size, 0.005, 0.2);
    a->Visit("height_quantum", &height_quantum, 1e-6, 1e-2);
    a->Visit("max_height", &max_height, 0.01, 5.0);
  }
};

// Bulk material (one loose density everywhere). Defaults: loose dry sand (SOIL-MODEL.md §1).
struct MaterialParams {
  double density = 1500.0;                // kg/m^3, bulk (loose)
  double friction_angle_deg = 35.0;       // phi, internal friction
  double tool_friction_angle_deg = 22.0;  // delta, soil-steel
  double cohesion = 0.0;                  // c, Pa
  double adhesion = 0.0;                  // c_a, soil-tool, Pa
  double repose_angle_deg = 35.0;         // psi: terrain slopes steeper than this avalanche
  double gravity = 9.81;                  // m/s^2

  template <class A>
  void Serialize(A* a) {
    a->Visit("density", &density, 100.0, 5000.0);
    a->Visit("friction_angle_deg", &friction_angle_deg, 5.0, 60.0);
    a->Visit("tool_friction_angle_deg", &tool_friction_angle_deg, 0.0, 45.0);
    a->Visit("cohesion", &cohesion, 0.0, 1e5);
    a->Visit("adhesion", &adhesion, 0.0, 1e5);
    a->Visit("repose_angle_deg", &repose_angle_deg, 5.0, 60.0);
    a->Visit("gravity", &gravity, 0.0, 20.0);
  }
};

// Bucket geometry and retention. The side profile is a convex polygon in the bucket_link frame
// (x from the bucket pivot toward the central tooth tip T at (0.2, 0, 0); y across the width,
// z completing a right-handed frame), extruded over |y| <= width/2. Vertices run from the teeth
// T (first) over the walls (floor T->heel, back) to the rear lip J (last); the segment J->T is
// the open mouth. The cavity lies on the +z side of the mouth.
// Default: the mouth J-T is at 135 deg to bucket_link's x axis, so it is level (and the heaped
// capacity largest) at kinematic bucket pitch 135 deg (soil theta -135 deg), the full-curl carry
// pitch the real machine's linkage reaches over the pile (115-135 deg; its own runtime test pose
// has 140 deg). A mouth level at pitch 180 deg (J on the x axis) held only ~3 kg at the reachable
// pitches, against ~7 kg per scoop on the real machine. The real bucket's geometry is not
// published; this is a plausible guess: T (0.20, 0), heel (0.172, 0.156), back (0.120, 0.198)
// and (0.075, 0.182), rear lip J (0.075, 0.125). Floor T->heel at 80 deg to x (35 deg to the
// mouth), i.e. 35 deg rake at a 65-deg entry pitch and level at 100 deg; mouth 0.177 m; struck
// 3.03 L, heaped (1:1) 4.99 L, i.e. 7.48 kg at 1500 kg/m^3. The pivot sits 0.14 m above the
// level mouth (the pin ears, not modelled).
struct BucketParams {
  double width = 0.25;                                // m
  // m, bucket_link x and z of T, ..., J
  std::vector<double> profile_x = {0.20, 0.172, 0.120, 0.075, 0.075};
  std::vector<double> profile_z = {0.0, 0.156, 0.198, 0.182, 0.125};
  // Heap slope used for retention: the ISO 7451 / SAE J296 excavator rating uses a 1:1 heap;
  // the side walls let the load stand steeper than the free repose angle.
  double heap_angle_deg = 45.0;
  int lip_samples = 10;              // flux/force samples along the lip (one per cell)
  double spill_time_constant = 0.2;  // s: excess over capacity leaves at rate excess/tau
  // Spilled soil lands this far ahead of the lower lip along the mouth's outward horizontal
  // direction (m), so cut soil over capacity piles up in front of the bucket.
  double spill_offset = 0.0375;
  // The mouth counts as blocked by soil (full heaped capacity, no pitch limit) while the mean
  // cutting depth over the lip exceeds this (m).
  double engaged_depth = 0.005;

  template <class A>
  void Serialize(A* a) {
    a->Visit("width", &width, 0.02, 2.0);
    a->Visit("profile_x", &profile_x, -2.0, 2.0);
    a->Visit("profile_z", &profile_z, -2.0, 2.0);
    a->Visit("heap_angle_deg", &heap_angle_deg, 0.0, 70.0);
    a->Visit("lip_samples", &lip_samples, 1, 64);
    a->Visit("spill_time_constant", &spill_time_constant, 0.0, 10.0);
    a->Visit("spill_offset", &spill_offset, 0.0, 0.5);
    a->Visit("engaged_depth", &engaged_depth, 0.0, 0.1);
  }
};

// Cutting resistance (Fundamental Earthmoving Equation, SOIL-MODEL.md §1 and §3).
struct FeeParams {
  bool enabled = true;
  double velocity_epsilon = 0.004;     // m/s: force scaled by tanh(|v_c| / v_eps)
  double min_rake_deg = 10.0;          // alpha clamp (N -> inf as alpha -> 0)
  double max_rake_deg = 90.0;          // past 90 deg the wedge model no longer fits
  double max_depth = 0.2;              // m, cutting depth clamp (bucket depth)
  double max_force = 1500.0;           // N, magnitude clamp
  double filter_time_constant = 0.04;  // s, first-order low-pass on the force vector (0: off)
  double max_force_rate = 2000.0;      // N/s, rate limit of the filtered force magnitude
  // Surcharge q = factor * (weight of the fill) / (mouth area), Luengo's V_s term. Default 0:
  // the heap pushed ahead of the lip is already part of the terrain, so the cutting depth
  // (sampled ahead of the lip on the current surface) includes it; the fill itself rests on the
  // bucket floor, not on the failure wedge.
  double surcharge_factor = 0.0;
  // Exterior (heel/back) pushing: force = coefficient * bulldozed volume rate (N per m^3/s),
  // against the bucket's horizontal velocity.
  double bulldoze_coefficient = 1.0e5;

  template <class A>
  void Serialize(A* a) {
    a->Visit("enabled", &enabled);
    a->Visit("velocity_epsilon", &velocity_epsilon, 1e-5, 1.0);
    a->Visit("min_rake_deg", &min_rake_deg, 1.0, 89.0);
    a->Visit("max_rake_deg", &max_rake_deg, 2.0, 90.0);
    a->Visit("max_depth", &max_depth, 0.0, 2.0);
    a->Visit("max_force", &max_force, 0.0, 1e6);
    a->Visit("filter_time_constant", &filter_time_constant, 0.0, 1.0);
    a->Visit("max_force_rate", &max_force_rate, 1.0, 1e8);
    a->Visit("surcharge_factor", &surcharge_factor, 0.0, 10.0);
    a->Visit("bulldoze_coefficient", &bulldoze_coefficient, 0.0, 1e8);
  }
};

// Angle-of-repose relaxation budget per Step().
struct RelaxParams {
  int passes_per_step = 2;
  int max_cells_per_pass = 256;

  template <class A>
  void Serialize(A* a) {
    a->Visit("passes_per_step", &passes_per_step, 0, 100);
    a->Visit("max_cells_per_pass", &max_cells_per_pass, 1, 1 << 20);
  }
};

// Truck bed (axis-aligned rectangle, machine frame) standing on a platform scale. Soil spilled
// or dumped over the bed's inner rectangle is credited to the truck. Defaults match the scene
// (assets/scene.xml): inner 0.6 x 0.5 m centred under the unloading target (-0.2, -0.9), floor
// Z -0.42, rim Z -0.22.
struct TruckParams {
  double center_x = -0.2;  // m
  double center_y = -0.9;  // m
  double length_x = 0.6;   // m, inner
  double width_y = 0.5;    // m, inner
  double floor_z = -0.42;  // m, bed floor top
  double rim_z = -0.22;    // m, bed rim top
  double tare_mass = 0.0;  // kg, empty truck standing on the scale (0: the scene's truck is
                           // not weighed separately)

  template <class A>
  void Serialize(A* a) {
    a->Visit("center_x", &center_x, -10.0, 10.0);
    a->Visit("center_y", &center_y, -10.0, 10.0);
    a->Visit("length_x", &length_x, 0.01, 10.0);
    a->Visit("width_y", &width_y, 0.01, 10.0);
    a->Visit("floor_z", &floor_z, -10.0, 10.0);
    a->Visit("rim_z", &rim_z, -10.0, 10.0);
    a->Visit("tare_mass", &tare_mass, 0.0, 1e4);
  }
};

// The platform scale under the truck (paper: 500-kg scale, 0.05-kg display division).
struct ScaleParams {
  double capacity = 500.0;  // kg; above it the scale shows its capacity and flags overload
  double division = 0.05;   // kg, display division

  template <class A>
  void Serialize(A* a) {
    a->Visit("capacity", &capacity, 0.1, 1e5);
    a->Visit("division", &division, 1e-6, 10.0);
  }
};

// Pile resets (paper: soil reset to nominally 0.30 m above the pool floor).
struct ResetParams {
  double level_height = 0.30;               // m above the pool floor
  double roughness_rms = 0.003;             // m, seeded small-scale roughness (RMS)
  int roughness_smoothing_cells = 2;        // box-blur radius of the roughness field, cells
  double central_depression_x = 1.05;       // m (pool centre)
  double central_depression_y = 0.25;       // m
  double central_depression_radius = 0.30;  // m
  double central_depression_depth = 0.12;   // m at the centre (cosine profile)

  template <class A>
  void Serialize(A* a) {
    a->Visit("level_height", &level_height, 0.0, 5.0);
    a->Visit("roughness_rms", &roughness_rms, 0.0, 0.1);
    a->Visit("roughness_smoothing_cells", &roughness_smoothing_cells, 0, 16);
    a->Visit("central_depression_x", &central_depression_x, -10.0, 10.0);
    a->Visit("central_depression_y", &central_depression_y, -10.0, 10.0);
    a->Visit("central_depression_radius", &central_depression_radius, 0.0, 5.0);
    a->Visit("central_depression_depth", &central_depression_depth, 0.0, 5.0);
  }
};

struct SoilParams {
  PoolParams pool;
  MaterialParams material;
  BucketParams bucket;
  FeeParams fee;
  RelaxParams relax;
  TruckParams truck;
  ScaleParams scale;
  ResetParams reset;
  // Check the mass invariant every N steps (0: never; it sums the whole grid).
  int mass_check_interval = 0;

  template <class A>
  void Serialize(A* a) {
    a->Visit("pool", &pool);
    a->Visit("material", &material);
    a->Visit("bucket", &bucket);
    a->Visit("fee", &fee);
    a->Visit("relax", &relax);
    a->Visit("truck", &truck);
    a->Visit("scale", &scale);
    a->Visit("reset", &reset);
    a->Visit("mass_check_interval", &mass_check_interval, 0, 1 << 30);
  }
};

// Cross-field checks the per-key ranges cannot express (pool extent, a convex profile with at
// least 3 vertices and matching x/z lists, min < max rake...). Throws core::ConfigError naming
// `source` and the offending key.
void ValidateSoilParams(const SoilParams& p, const std::string& source = "<soil params>");

// Loads a soil YAML file (defaults for missing keys) and validates it.
SoilParams LoadSoilParams(const std::string& path);
// Same from YAML text; `name` stands for the file in errors.
SoilParams LoadSoilParamsFromString(const std::string& yaml, const std::string& name);
// The shipped default, assets/soil/default.yaml.
SoilParams DefaultSoilParams();

}  // namespace autodig::soil
