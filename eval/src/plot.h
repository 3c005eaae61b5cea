// The eval figures' small plotting kit (OpenCV drawing; private to eval/): text, fixed-range
// axes with ticks, lines, points, dashed reference lines, PNG output through WriteFileAtomic.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/core/files.h"

namespace autodig::eval::plot {

inline const cv::Scalar kInk(30, 30, 30), kGrid(225, 225, 225), kFrame(90, 90, 90);

// Series colours (BGR), distinguishable on white.
inline cv::Scalar SeriesColor(int i) {
  static const cv::Scalar c[] = {{200, 90, 30}, {40, 140, 40},  {30, 30, 200}, {160, 60, 160},
                                 {0, 140, 220}, {140, 140, 20}, {90, 90, 90},  {60, 160, 250}};
  return c[std::size_t(i) % (sizeof c / sizeof c[0])];
}

inline void Text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.42,
                 cv::Scalar c = kInk, int thickness = 1) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, thickness, cv::LINE_AA);
}

// A title at `p`, its scale shrunk from `scale` until it fits the image's width.
inline void Title(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.6,
                  int thickness = 2) {
  int base = 0;
  while (scale > 0.3 &&
         cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base).width >
             img.cols - p.x - 10)
    scale *= 0.95;
  Text(img, s, p, scale, kInk, thickness);
}

inline std::string Num(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// A panel of y(x) with fixed ranges; `ticks` intervals on each axis (ticks at both ends).
struct Axes {
  cv::Rect r;
  double x0, x1, y0, y1;
  int ticks = 2;
  int px(double x) const { return r.x + int(std::lround((x - x0) / (x1 - x0) * r.width)); }
  int py(double y) const {
    return r.y + r.height - int(std::lround((y - y0) / (y1 - y0) * r.height));
  }
  void Draw(cv::Mat& img, const std::string& xlabel, const std::string& ylabel, int digits,
            int x_digits = 1) const {
    for (int i = 0; i <= ticks; ++i) {
      const double f = double(i) / ticks;
      const double y = y0 + f * (y1 - y0), x = x0 + f * (x1 - x0);
      cv::line(img, {r.x, py(y)}, {r.x + r.width, py(y)}, kGrid, 1);
      Text(img, Num(y, digits), {r.x - 42, py(y) + 4}, 0.38);
      Text(img, Num(x, x_digits), {px(x) - 12, r.y + r.height + 14}, 0.38);
    }
    cv::rectangle(img, r, kFrame, 1);
    Text(img, ylabel, {r.x, r.y - 5}, 0.4);
    Text(img, xlabel, {r.x + r.width - 60, r.y + r.height + 28}, 0.38);
  }
  void Line(cv::Mat& img, const std::vector<double>& xs, const std::vector<double>& ys,
            cv::Scalar c, int thickness = 2) const {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < xs.size() && i < ys.size(); ++i)
      if (std::isfinite(ys[i]))
        pts.emplace_back(px(std::clamp(xs[i], x0, x1)), py(std::clamp(ys[i], y0, y1)));
    if (pts.size() >= 2) cv::polylines(img, pts, false, c, thickness, cv::LINE_AA);
  }
  void Points(cv::Mat& img, const std::vector<double>& xs, const std::vector<double>& ys,
              cv::Scalar c, int radius = 4) const {
    for (std::size_t i = 0; i < xs.size() && i < ys.size(); ++i)
      if (std::isfinite(ys[i]))
        cv::circle(img, {px(std::clamp(xs[i], x0, x1)), py(std::clamp(ys[i], y0, y1))}, radius, c,
                   cv::FILLED, cv::LINE_AA);
  }
  // A dashed horizontal line at y.
  void DashedH(cv::Mat& img, double y, cv::Scalar c, int thickness = 1) const {
    if (!(y >= y0 && y <= y1)) return;
    const int yp = py(y);
    for (int x = r.x; x < r.x + r.width; x += 12)
      cv::line(img, {x, yp}, {std::min(x + 6, r.x + r.width), yp}, c, thickness);
  }
};

// A legend entry: a short line sample (dashed if asked) and its label at `p` (baseline).
inline void LegendEntry(cv::Mat& img, cv::Point p, const std::string& label, cv::Scalar c,
                        int thickness = 2, bool dashed = false) {
  if (dashed) {
    cv::line(img, {p.x, p.y - 4}, {p.x + 8, p.y - 4}, c, thickness);
    cv::line(img, {p.x + 14, p.y - 4}, {p.x + 22, p.y - 4}, c, thickness);
  } else {
    cv::line(img, {p.x, p.y - 4}, {p.x + 22, p.y - 4}, c, thickness, cv::LINE_AA);
  }
  Text(img, label, {p.x + 28, p.y}, 0.42);
}

// A y range [0, top] with `ticks` round steps covering `max_value` (at least `min_top`).
inline double NiceTop(double max_value, double min_top, int ticks) {
  const double m = std::max(max_value * 1.1, min_top);
  const double step = std::ceil(m / ticks);
  return step * ticks;
}

inline void WritePng(const cv::Mat& img, const std::string& path) {
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace autodig::eval::plot
