// Height images of the pile, to show that digging reshapes it (before/after PNGs).
#pragma once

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

}  // namespace autodig::soil
