// Headless RGB rendering of a scene camera (the front camera the ACT policy sees, or the
// overview camera for videos) through OSMesa (software GL, no display, no GPU).
//
// Threading: an OSMesa context belongs to the thread that made it. Create, use and destroy a
// CameraRenderer on one thread; use one renderer per worker thread. Several renderers may share
// a thread (each makes its own context current before drawing).
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace autodig::sim {

struct CameraConfig {
  // Image size [px]. At most the scene's offscreen buffer (<visual><global offwidth offheight/>,
  // 640 x 480 in assets/scene.xml): smaller images are rendered into a viewport of that buffer.
  int width = 640;
  int height = 480;
  // Software rendering runs ~2x faster without shadows and reflections (PLATFORM-NOTES).
  bool shadows = true;
  bool reflections = false;
  bool skybox = false;
  // Scene capacity (geoms drawn).
  int max_geoms = 1000;

  template <class A>
  void Serialize(A* a) {
    a->Visit("width", &width, 1, 8192);
    a->Visit("height", &height, 1, 8192);
    a->Visit("shadows", &shadows);
    a->Visit("reflections", &reflections);
    a->Visit("skybox", &skybox);
    a->Visit("max_geoms", &max_geoms, 10, 100000);
  }
};

CameraConfig LoadCameraConfig(const std::string& path);

// An RGB image, 3 bytes per pixel, rows top to bottom.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

class CameraRenderer {
 public:
  // Makes an OSMesa context current on this thread and uploads `m`'s meshes, textures and
  // heightfields. `m` must outlive the renderer. Throws std::runtime_error if no context can be
  // made, std::invalid_argument if the size exceeds the offscreen buffer.
  CameraRenderer(const mjModel* m, const CameraConfig& config = {});
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  // Renders camera `camera_id` (a model camera id, e.g. SceneIndex::cam_front) of `d` (its
  // kinematics must be current) into `out`. `d` is not changed (MuJoCo's API is not const).
  void Render(mjData* d, int camera_id, RgbImage* out);
  // Re-uploads a heightfield after its data changed in the model (the soil was reshaped).
  void UploadHField(int hfield_id);

  int width() const { return config_.width; }
  int height() const { return config_.height; }

 private:
  struct Impl;
  const mjModel* model_;
  CameraConfig config_;
  std::unique_ptr<Impl> impl_;
};

// Writes a PNG (OpenCV), atomically; throws std::runtime_error naming the path on failure.
void WritePng(const RgbImage& image, const std::string& path);

// Frames to a video (a path ending in .mp4: OpenCV VideoWriter, mp4v) or to a folder of
// frame_00000.png, ... The video is written to `path`.tmp.mp4 and renamed by Close().
class FrameWriter {
 public:
  FrameWriter(const std::string& path, double fps, int width, int height);
  ~FrameWriter();  // closes
  void Write(const RgbImage& image);
  void Close();
  int frames() const { return frames_; }
  bool video() const { return video_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  bool video_ = false, closed_ = false;
  int frames_ = 0, width_ = 0, height_ = 0;
};

}  // namespace autodig::sim
