#include "autodig/soil/heightmap_image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

namespace {

std::string Metres(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

void Put(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.42,
         cv::Scalar c = cv::Scalar(30, 30, 30), int thick = 1) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, thick, cv::LINE_AA);
}

}  // namespace

void WriteHeightFigurePng(const std::string& path, const std::vector<std::vector<float>>& heights,
                          int nx, int ny, double z_lo, double z_hi, const HeightFigure& fig,
                          int scale) {
  if (heights.empty() || nx <= 0 || ny <= 0 || scale <= 0 || !(z_hi > z_lo))
    throw std::runtime_error(path + ": nothing to draw");
  const int k = int(heights.size());
  const int pw = nx * scale, ph = ny * scale, left = 60, top = 70, gap = 70, bar = 90;
  const int W = left + k * pw + (k - 1) * gap + bar + 40, H = top + ph + 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  Put(img, fig.title, {15, 25}, 0.5, cv::Scalar(20, 20, 20), 1);
  auto to_px = [&](int panel, double x, double y) {
    const int x0 = left + panel * (pw + gap);
    return cv::Point(x0 + int(std::lround((x - fig.x_min) / fig.cell * scale)),
                     top + ph - int(std::lround((y - fig.y_min) / fig.cell * scale)));
  };
  const double x_max = fig.x_min + nx * fig.cell, y_max = fig.y_min + ny * fig.cell;
  for (int m = 0; m < k; ++m) {
    if (int(heights[m].size()) != nx * ny) throw std::runtime_error(path + ": wrong image size");
    cv::Mat gray(ny, nx, CV_8UC1);
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        const double v = (heights[m][iy * nx + ix] - z_lo) / (z_hi - z_lo);
        gray.at<unsigned char>(ny - 1 - iy, ix) =
            static_cast<unsigned char>(std::clamp(v, 0.0, 1.0) * 255.0 + 0.5);
      }
    cv::Mat big, color;
    cv::resize(gray, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
    cv::applyColorMap(big, color, cv::COLORMAP_TURBO);
    const int x0 = left + m * (pw + gap);
    color.copyTo(img(cv::Rect(x0, top, pw, ph)));
    cv::rectangle(img, cv::Rect(x0, top, pw, ph), cv::Scalar(60, 60, 60), 1);
    if (m < int(fig.panel_titles.size())) Put(img, fig.panel_titles[m], {x0, top - 10}, 0.48);
    // Ticks every 0.25 m.
    for (double x = std::ceil(fig.x_min / 0.25) * 0.25; x <= x_max + 1e-9; x += 0.25) {
      const cv::Point p = to_px(m, x, fig.y_min);
      cv::line(img, p, p + cv::Point(0, 5), cv::Scalar(60, 60, 60), 1);
      Put(img, Metres(x, 2), p + cv::Point(-14, 20), 0.36);
    }
    for (double y = std::ceil(fig.y_min / 0.25) * 0.25; y <= y_max + 1e-9; y += 0.25) {
      const cv::Point p = to_px(m, fig.x_min, y);
      cv::line(img, p, p - cv::Point(5, 0), cv::Scalar(60, 60, 60), 1);
      Put(img, Metres(y, 2), p + cv::Point(-46, 4), 0.36);
    }
    Put(img, "X [m]", {x0 + pw / 2 - 15, top + ph + 40}, 0.42);
    Put(img, "Y [m]", {x0 - 50, top - 25}, 0.42);
    if (m == 0) continue;
    int i = 0;
    for (const auto& q : fig.crosses) {
      const cv::Point p = to_px(m, q[0], q[1]);
      cv::drawMarker(img, p, cv::Scalar(255, 255, 255), cv::MARKER_TILTED_CROSS, 11, 3);
      cv::drawMarker(img, p, cv::Scalar(0, 0, 0), cv::MARKER_TILTED_CROSS, 11, 1);
    }
    for (const auto& q : fig.markers) {
      const cv::Point p = to_px(m, q[0], q[1]);
      cv::circle(img, p, 6, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
      cv::circle(img, p, 6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      Put(img, std::to_string(++i), p + cv::Point(7, -6), 0.4, cv::Scalar(0, 0, 0), 1);
    }
  }
  // Colorbar.
  const int bx = left + k * pw + (k - 1) * gap + 25, bw = 18;
  for (int r = 0; r < ph; ++r) {
    cv::Mat px(1, 1, CV_8UC1, cv::Scalar(int(std::lround(255.0 * (ph - 1 - r) / (ph - 1)))));
    cv::Mat c;
    cv::applyColorMap(px, c, cv::COLORMAP_TURBO);
    cv::line(img, {bx, top + r}, {bx + bw, top + r}, cv::Scalar(c.at<cv::Vec3b>(0, 0)), 1);
  }
  cv::rectangle(img, cv::Rect(bx, top, bw, ph), cv::Scalar(60, 60, 60), 1);
  for (int i = 0; i <= 4; ++i) {
    const double z = z_lo + (z_hi - z_lo) * i / 4.0;
    const int y = top + ph - int(std::lround(double(ph) * i / 4.0));
    cv::line(img, {bx + bw, y}, {bx + bw + 4, y}, cv::Scalar(60, 60, 60), 1);
    Put(img, Metres(z, 2), {bx + bw + 6, y + 4}, 0.36);
  }
  Put(img, "height Z [m]", {bx - 20, top - 10}, 0.42);
  if (k > 1 && (!fig.markers.empty() || !fig.crosses.empty()))
    Put(img, "o: " + fig.marker_label + " (numbered)   x: " + fig.cross_label, {left, H - 12},
        0.42);
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", img, buf)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

}  // namespace autodig::soil
