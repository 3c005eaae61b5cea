# The soil model (SOIL-MODEL.md): MuJoCo-free, so it is unit-tested on its own; sim/ couples it.
autodig_add_library(soil
  SOURCES src/params.cc src/fee.cc src/capacity.cc src/terrain.cc src/soil_model.cc
          src/scripted_dig.cc src/heightmap_image.cc
  DEPS autodig::core
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
