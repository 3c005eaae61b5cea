#include "autodig/soil/heightmap_image.h"

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "autodig/core/files.h"

namespace autodig::soil {

void WriteHeightPng(const std::string& path, const std::vector<std::vector<float>>& heights, int nx,
                    int ny, double z_lo, double z_hi, int scale) {
  if (heights.empty() || nx <= 0 || ny <= 0 || scale <= 0)
    throw std::runtime_error(path + ": nothing to draw");
  const int gap = 2 * scale;
  const int k = int(heights.size());
  cv::Mat gray(ny, k * nx + (k - 1) * gap / scale, CV_8UC1, cv::Scalar(0));
  for (int m = 0; m < k; ++m) {
    if (int(heights[m].size()) != nx * ny) throw std::runtime_error(path + ": wrong image size");
    const int x0 = m * (nx + gap / scale);
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        const double v = (heights[m][iy * nx + ix] - z_lo) / (z_hi - z_lo);
        gray.at<unsigned char>(ny - 1 - iy, x0 + ix) =
            static_cast<unsigned char>(std::clamp(v, 0.0, 1.0) * 255.0 + 0.5);
      }
  }
  cv::Mat big, color;
  cv::resize(gray, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::applyColorMap(big, color, cv::COLORMAP_TURBO);
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", color, buf)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

}  // namespace autodig::soil
