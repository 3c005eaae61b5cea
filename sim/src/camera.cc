#include "autodig/sim/camera.h"

#include <GL/osmesa.h>

#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::sim {

CameraConfig LoadCameraConfig(const std::string& path) {
  return core::LoadConfig<CameraConfig>(path);
}

struct CameraRenderer::Impl {
  OSMesaContext ctx = nullptr;
  int buf_w = 0, buf_h = 0;
  std::vector<unsigned char> buffer;  // the context's default framebuffer (RGBA)
  std::vector<unsigned char> flipped;
  mjvScene scn;
  mjrContext con;
  mjvOption opt;
  mjvCamera cam;
  bool scene_made = false, context_made = false;

  void MakeCurrent() {
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, buf_w, buf_h))
      throw std::runtime_error("camera: OSMesaMakeCurrent failed");
  }
};

CameraRenderer::CameraRenderer(const mjModel* m, const CameraConfig& config)
    : model_(m), config_(config), impl_(std::make_unique<Impl>()) {
  if (!m) throw std::invalid_argument("camera: no model");
  const int ow = m->vis.global.offwidth, oh = m->vis.global.offheight;
  if (config_.width > ow || config_.height > oh)
    throw std::invalid_argument(
        "camera: " + std::to_string(config_.width) + "x" + std::to_string(config_.height) +
        " exceeds the scene's offscreen buffer " + std::to_string(ow) + "x" + std::to_string(oh) +
        " (<visual><global offwidth offheight/> in the scene)");
  Impl& s = *impl_;
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         8,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_COMPAT_PROFILE,
                         0};
  s.ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!s.ctx) throw std::runtime_error("camera: OSMesaCreateContextAttribs failed");
  s.buf_w = ow;
  s.buf_h = oh;
  s.buffer.assign(std::size_t(ow) * oh * 4, 0);
  s.MakeCurrent();
  mjv_defaultScene(&s.scn);
  mjv_makeScene(m, &s.scn, config_.max_geoms);
  s.scene_made = true;
  mjr_defaultContext(&s.con);
  mjr_makeContext(m, &s.con, mjFONTSCALE_100);
  s.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &s.con);
  if (s.con.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("camera: offscreen buffer not available");
  mjv_defaultOption(&s.opt);
  mjv_defaultCamera(&s.cam);
  s.scn.flags[mjRND_SHADOW] = config_.shadows;
  s.scn.flags[mjRND_REFLECTION] = config_.reflections;
  s.scn.flags[mjRND_SKYBOX] = config_.skybox;
  s.flipped.resize(std::size_t(config_.width) * config_.height * 3);
}

CameraRenderer::~CameraRenderer() {
  Impl& s = *impl_;
  if (s.ctx) {
    OSMesaMakeCurrent(s.ctx, s.buffer.data(), GL_UNSIGNED_BYTE, s.buf_w, s.buf_h);
    if (s.context_made) mjr_freeContext(&s.con);
    if (s.scene_made) mjv_freeScene(&s.scn);
    OSMesaDestroyContext(s.ctx);
  }
}

void CameraRenderer::UploadHField(int hfield_id) {
  impl_->MakeCurrent();
  mjr_uploadHField(model_, &impl_->con, hfield_id);
}

void CameraRenderer::Render(mjData* d, int camera_id, RgbImage* out) {
  Impl& s = *impl_;
  if (camera_id < 0 || camera_id >= model_->ncam)
    throw std::invalid_argument("camera: camera id " + std::to_string(camera_id) + " not in model");
  s.MakeCurrent();
  s.cam.type = mjCAMERA_FIXED;
  s.cam.fixedcamid = camera_id;
  mjv_updateScene(model_, d, &s.opt, nullptr, &s.cam, mjCAT_ALL, &s.scn);
  mjr_setBuffer(mjFB_OFFSCREEN, &s.con);
  const mjrRect viewport{0, 0, config_.width, config_.height};
  mjr_render(viewport, &s.scn, &s.con);
  mjr_readPixels(s.flipped.data(), nullptr, viewport, &s.con);
  // OpenGL rows run bottom to top.
  const int w = config_.width, h = config_.height;
  out->width = w;
  out->height = h;
  out->rgb.resize(std::size_t(w) * h * 3);
  const std::size_t row = std::size_t(w) * 3;
  for (int y = 0; y < h; ++y)
    std::memcpy(out->rgb.data() + y * row, s.flipped.data() + (h - 1 - y) * row, row);
}

void WritePng(const RgbImage& image, const std::string& path) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", bgr, png)) throw std::runtime_error("cannot encode image " + path);
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

struct FrameWriter::Impl {
  cv::VideoWriter writer;
  cv::Mat bgr;
};

FrameWriter::FrameWriter(const std::string& path, double fps, int width, int height)
    : impl_(std::make_unique<Impl>()), path_(path), width_(width), height_(height) {
  namespace fs = std::filesystem;
  video_ = fs::path(path).extension() == ".mp4";
  if (video_) {
    impl_->writer.open(path + ".tmp.mp4", cv::CAP_FFMPEG,
                       cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, cv::Size(width, height));
    if (!impl_->writer.isOpened())
      throw std::runtime_error("cannot open a video writer for " + path);
  } else {
    fs::create_directories(path);
  }
}

FrameWriter::~FrameWriter() {
  try {
    Close();
  } catch (...) {
  }
}

void FrameWriter::Write(const RgbImage& image) {
  if (closed_) throw std::runtime_error("FrameWriter: " + path_ + " is closed");
  if (image.width != width_ || image.height != height_)
    throw std::invalid_argument("FrameWriter: frame size differs from the video's");
  if (video_) {
    cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
    cv::cvtColor(rgb, impl_->bgr, cv::COLOR_RGB2BGR);
    impl_->writer.write(impl_->bgr);
  } else {
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05d.png", frames_);
    WritePng(image, (std::filesystem::path(path_) / name).string());
  }
  ++frames_;
}

void FrameWriter::Close() {
  if (closed_) return;
  closed_ = true;
  if (video_) {
    impl_->writer.release();
    std::filesystem::rename(path_ + ".tmp.mp4", path_);
  }
}

}  // namespace autodig::sim
