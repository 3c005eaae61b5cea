// Height images of the pile, to show that digging reshapes it (before/after PNGs).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace autodig::soil {

// Writes a colour PNG (OpenCV "turbo" map; row 0 = largest Y at the top, X to the right, one
// pixel block of `scale` x `scale` per cell) of `heights` (row-major, rows along Y, ny x nx,
// metres), mapping [z_lo, z_hi] onto the colour scale. Several images of the same size are
// placed side by side with the same scale (e.g. {before, after}). Written atomically; throws
// std::runtime_error naming the path on failure.
void WriteHeightPng(const std::string& path, const std::vector<std::vector<float>>& heights, int nx,
                    int ny, double z_lo, double z_hi, int scale = 6);

// A labelled figure of the same maps: one panel per map, X [m] to the right and Y [m] up with
// ticks, a colorbar in metres of height, each panel's title, and markers (a numbered circle at
// each point of `markers`, an x at each point of `crosses`, in machine-frame metres) on every
// panel after the first (the "after" panels).
struct HeightFigure {
  std::string title;
  std::vector<std::string> panel_titles;
  double x_min = 0, y_min = 0, cell = 0.025;  // the grid's corner and cell size [m]
  std::vector<std::array<double, 2>> markers, crosses;
  std::string marker_label = "selected targets", cross_label = "dig positions";
};
void WriteHeightFigurePng(const std::string& path, const std::vector<std::vector<float>>& heights,
                          int nx, int ny, double z_lo, double z_hi, const HeightFigure& fig,
                          int scale = 5);

}  // namespace autodig::soil
