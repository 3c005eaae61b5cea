#include "autodig/act/act_config.h"

#include <stdexcept>
#include <string>

namespace autodig::act {

void ValidateModelConfig(const ActModelConfig& c) {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("ActModelConfig." + field + ": " + what);
  };
  auto positive = [&](const char* field, int v) {
    if (v <= 0) fail(field, "must be positive, got " + std::to_string(v));
  };
  positive("image_height", c.image_height);
  positive("image_width", c.image_width);
  positive("qpos_dim", c.qpos_dim);
  positive("action_dim", c.action_dim);
  positive("chunk_size", c.chunk_size);
  positive("d_model", c.d_model);
  positive("num_heads", c.num_heads);
  positive("ff_dim", c.ff_dim);
  positive("encoder_layers", c.encoder_layers);
  positive("decoder_layers", c.decoder_layers);
  positive("cvae_layers", c.cvae_layers);
  positive("latent_dim", c.latent_dim);
  positive("backbone_channels", c.backbone_channels);
  if (c.backbone_stages < 1 || c.backbone_stages > 6)
    fail("backbone_stages", "expected 1..6, got " + std::to_string(c.backbone_stages));
  if (c.d_model % c.num_heads != 0)
    fail("num_heads", "d_model " + std::to_string(c.d_model) + " is not divisible by " +
                          std::to_string(c.num_heads));
  if (c.d_model % 2 != 0) fail("d_model", "must be even (sinusoidal positions)");
  const int stride = 1 << c.backbone_stages;
  if (c.image_height < stride || c.image_width < stride)
    fail("image_height/image_width", "the image must be at least " + std::to_string(stride) +
                                         " px (backbone stride) on each side");
  if (!(c.dropout >= 0.0 && c.dropout < 1.0))
    fail("dropout", "expected [0, 1), got " + std::to_string(c.dropout));
}

}  // namespace autodig::act
