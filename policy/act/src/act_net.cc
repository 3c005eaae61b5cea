#include "autodig/act/act_net.h"

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

namespace autodig::act {

namespace {

namespace nn = torch::nn;

// Post-norm transformer encoder layer; `pos` is added to queries and keys (DETR / ACT).
class EncoderLayerImpl : public nn::Module {
 public:
  EncoderLayerImpl(int d, int heads, int ff, double dropout) {
    attn_ = register_module(
        "self_attn",
        nn::MultiheadAttention(nn::MultiheadAttentionOptions(d, heads).dropout(dropout)));
    lin1_ = register_module("linear1", nn::Linear(d, ff));
    lin2_ = register_module("linear2", nn::Linear(ff, d));
    norm1_ = register_module("norm1", nn::LayerNorm(nn::LayerNormOptions({d})));
    norm2_ = register_module("norm2", nn::LayerNorm(nn::LayerNormOptions({d})));
    drop_ = register_module("dropout", nn::Dropout(dropout));
  }
  // src [S, B, d], pos broadcastable to it, key_padding_mask [B, S] bool (true = ignore) or {}.
  torch::Tensor forward(torch::Tensor src, const torch::Tensor& pos,
                        const torch::Tensor& key_padding_mask) {
    torch::Tensor q = src + pos;
    torch::Tensor a = std::get<0>(attn_->forward(q, q, src, key_padding_mask, false));
    src = norm1_(src + drop_(a));
    torch::Tensor f = lin2_(drop_(torch::relu(lin1_(src))));
    return norm2_(src + drop_(f));
  }

 private:
  nn::MultiheadAttention attn_{nullptr};
  nn::Linear lin1_{nullptr}, lin2_{nullptr};
  nn::LayerNorm norm1_{nullptr}, norm2_{nullptr};
  nn::Dropout drop_{nullptr};
};

// Post-norm decoder layer: self-attention over the queries, cross-attention to the memory.
class DecoderLayerImpl : public nn::Module {
 public:
  DecoderLayerImpl(int d, int heads, int ff, double dropout) {
    auto mha = nn::MultiheadAttentionOptions(d, heads).dropout(dropout);
    self_attn_ = register_module("self_attn", nn::MultiheadAttention(mha));
    cross_attn_ = register_module("cross_attn", nn::MultiheadAttention(mha));
    lin1_ = register_module("linear1", nn::Linear(d, ff));
    lin2_ = register_module("linear2", nn::Linear(ff, d));
    norm1_ = register_module("norm1", nn::LayerNorm(nn::LayerNormOptions({d})));
    norm2_ = register_module("norm2", nn::LayerNorm(nn::LayerNormOptions({d})));
    norm3_ = register_module("norm3", nn::LayerNorm(nn::LayerNormOptions({d})));
    drop_ = register_module("dropout", nn::Dropout(dropout));
  }
  torch::Tensor forward(torch::Tensor tgt, const torch::Tensor& memory, const torch::Tensor& pos,
                        const torch::Tensor& query_pos) {
    torch::Tensor q = tgt + query_pos;
    torch::Tensor a = std::get<0>(self_attn_->forward(q, q, tgt, {}, false));
    tgt = norm1_(tgt + drop_(a));
    a = std::get<0>(cross_attn_->forward(tgt + query_pos, memory + pos, memory, {}, false));
    tgt = norm2_(tgt + drop_(a));
    torch::Tensor f = lin2_(drop_(torch::relu(lin1_(tgt))));
    return norm3_(tgt + drop_(f));
  }

 private:
  nn::MultiheadAttention self_attn_{nullptr}, cross_attn_{nullptr};
  nn::Linear lin1_{nullptr}, lin2_{nullptr};
  nn::LayerNorm norm1_{nullptr}, norm2_{nullptr}, norm3_{nullptr};
  nn::Dropout drop_{nullptr};
};

// 1-D sinusoidal table [n, 1, d].
torch::Tensor Sinusoid1d(int n, int d) {
  torch::Tensor t = torch::zeros({n, 1, d});
  auto a = t.accessor<float, 3>();
  for (int p = 0; p < n; ++p)
    for (int i = 0; i < d; ++i) {
      const double angle = p / std::pow(10000.0, 2.0 * (i / 2) / d);
      a[p][0][i] = float(i % 2 == 0 ? std::sin(angle) : std::cos(angle));
    }
  return t;
}

// DETR's normalized 2-D sinusoidal table for an h x w map, [h*w, 1, d]: the first d/2 channels
// encode the row, the rest the column.
torch::Tensor Sinusoid2d(int h, int w, int d) {
  const int npf = d / 2;
  const double two_pi = 2.0 * M_PI, eps = 1e-6;
  torch::Tensor t = torch::zeros({h * w, 1, d});
  auto a = t.accessor<float, 3>();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int i = 0; i < npf; ++i) {
        const double dim_t = std::pow(10000.0, 2.0 * (i / 2) / npf);
        const double ey = (y + 1) / (h + eps) * two_pi / dim_t;
        const double ex = (x + 1) / (w + eps) * two_pi / dim_t;
        a[y * w + x][0][i] = float(i % 2 == 0 ? std::sin(ey) : std::cos(ey));
        a[y * w + x][0][npf + i] = float(i % 2 == 0 ? std::sin(ex) : std::cos(ex));
      }
  return t;
}

// Output size of a stride-2, kernel-3, padding-1 conv.
int Halve(int n) { return (n - 1) / 2 + 1; }

}  // namespace

ActNetImpl::ActNetImpl(const ActModelConfig& config) : cfg_(config) {
  ValidateModelConfig(cfg_);
  const int d = cfg_.d_model, k = cfg_.chunk_size;

  backbone_ = register_module("backbone", nn::Sequential());
  int in = 3, fh = cfg_.image_height, fw = cfg_.image_width;
  for (int s = 0; s < cfg_.backbone_stages; ++s) {
    const int out = std::min(cfg_.backbone_channels << s, std::max(d, cfg_.backbone_channels));
    backbone_->push_back(nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(2).padding(1)));
    backbone_->push_back(nn::GroupNorm(nn::GroupNormOptions(out % 8 == 0 ? 8 : 1, out)));
    backbone_->push_back(nn::ReLU());
    in = out;
    fh = Halve(fh);
    fw = Halve(fw);
  }
  input_proj_ = register_module("input_proj", nn::Conv2d(nn::Conv2dOptions(in, d, 1)));

  cls_embed_ = register_module("cls_embed", nn::Embedding(1, d));
  cvae_action_proj_ = register_module("cvae_action_proj", nn::Linear(cfg_.action_dim, d));
  cvae_qpos_proj_ = register_module("cvae_qpos_proj", nn::Linear(cfg_.qpos_dim, d));
  latent_proj_ = register_module("latent_proj", nn::Linear(d, 2 * cfg_.latent_dim));
  cvae_layers_ = register_module("cvae_layers", nn::ModuleList());
  for (int i = 0; i < cfg_.cvae_layers; ++i)
    cvae_layers_->push_back(
        std::make_shared<EncoderLayerImpl>(d, cfg_.num_heads, cfg_.ff_dim, cfg_.dropout));

  qpos_proj_ = register_module("qpos_proj", nn::Linear(cfg_.qpos_dim, d));
  latent_out_proj_ = register_module("latent_out_proj", nn::Linear(cfg_.latent_dim, d));
  extra_pos_ = register_module("extra_pos", nn::Embedding(2, d));
  query_embed_ = register_module("query_embed", nn::Embedding(k, d));
  encoder_layers_ = register_module("encoder_layers", nn::ModuleList());
  for (int i = 0; i < cfg_.encoder_layers; ++i)
    encoder_layers_->push_back(
        std::make_shared<EncoderLayerImpl>(d, cfg_.num_heads, cfg_.ff_dim, cfg_.dropout));
  decoder_layers_ = register_module("decoder_layers", nn::ModuleList());
  for (int i = 0; i < cfg_.decoder_layers; ++i)
    decoder_layers_->push_back(
        std::make_shared<DecoderLayerImpl>(d, cfg_.num_heads, cfg_.ff_dim, cfg_.dropout));
  decoder_norm_ = register_module("decoder_norm", nn::LayerNorm(nn::LayerNormOptions({d})));
  action_head_ = register_module("action_head", nn::Linear(d, cfg_.action_dim));

  cvae_pos_ = register_buffer("cvae_pos", Sinusoid1d(k + 2, d));
  image_pos_ = register_buffer("image_pos", Sinusoid2d(fh, fw, d));
}

ActNetOutput ActNetImpl::forward(const torch::Tensor& images, const torch::Tensor& qpos,
                                 const torch::Tensor& actions, const torch::Tensor& is_pad) {
  const int64_t B = qpos.size(0);
  const int d = cfg_.d_model, L = cfg_.latent_dim;
  ActNetOutput out;
  torch::Tensor z;
  if (actions.defined()) {
    torch::Tensor cls = cls_embed_->weight.unsqueeze(0).expand({B, 1, d});
    torch::Tensor qp = cvae_qpos_proj_(qpos).unsqueeze(1);
    torch::Tensor ac = cvae_action_proj_(actions);
    torch::Tensor x = torch::cat({cls, qp, ac}, 1).permute({1, 0, 2});
    torch::Tensor pad;
    if (is_pad.defined())
      pad = torch::cat(
          {torch::zeros({B, 2}, is_pad.options().dtype(torch::kBool)), is_pad.to(torch::kBool)}, 1);
    for (std::size_t i = 0; i < cvae_layers_->size(); ++i)
      x = cvae_layers_->at<EncoderLayerImpl>(i).forward(x, cvae_pos_, pad);
    torch::Tensor lat = latent_proj_(x[0]);
    out.mu = lat.slice(1, 0, L);
    out.logvar = lat.slice(1, L, 2 * L);
    z = out.mu + torch::exp(0.5 * out.logvar) * torch::randn_like(out.mu);
  } else {
    z = torch::zeros({B, L}, qpos.options());
    out.mu = z;
    out.logvar = z;
  }

  torch::Tensor feat = input_proj_(backbone_->forward(images));  // [B, d, h, w]
  torch::Tensor img = feat.flatten(2).permute({2, 0, 1});        // [hw, B, d]
  if (img.size(0) != image_pos_.size(0))
    throw std::invalid_argument("ActNet: image of " + std::to_string(images.size(2)) + "x" +
                                std::to_string(images.size(3)) + " px, the net was built for " +
                                std::to_string(cfg_.image_height) + "x" +
                                std::to_string(cfg_.image_width));
  torch::Tensor src =
      torch::cat({latent_out_proj_(z).unsqueeze(0), qpos_proj_(qpos).unsqueeze(0), img}, 0);
  torch::Tensor pos = torch::cat({extra_pos_->weight.unsqueeze(1), image_pos_}, 0);
  torch::Tensor memory = src;
  for (std::size_t i = 0; i < encoder_layers_->size(); ++i)
    memory = encoder_layers_->at<EncoderLayerImpl>(i).forward(memory, pos, {});

  torch::Tensor query_pos = query_embed_->weight.unsqueeze(1);  // [k, 1, d]
  torch::Tensor tgt = torch::zeros({cfg_.chunk_size, B, d}, memory.options());
  for (std::size_t i = 0; i < decoder_layers_->size(); ++i)
    tgt = decoder_layers_->at<DecoderLayerImpl>(i).forward(tgt, memory, pos, query_pos);
  out.actions = action_head_(decoder_norm_(tgt).permute({1, 0, 2}));
  return out;
}

namespace {

// ImageNet statistics, as ACT's backbone expects.
constexpr float kMean[3] = {0.485f, 0.456f, 0.406f}, kStd[3] = {0.229f, 0.224f, 0.225f};

// Area averaging (the semantics of adaptive average pooling: output cell i covers input
// [floor(i*in/out), ceil((i+1)*in/out))) straight from uint8 HWC to normalized float CHW: one
// pass over the frame instead of torch's permute / convert / pool on a 640x480 image.
torch::Tensor AreaResizeNormalize(const torch::Tensor& frames, int H, int W) {
  torch::Tensor f = frames.to(torch::kCPU).contiguous();
  const int64_t B = f.size(0), h = f.size(1), w = f.size(2);
  torch::Tensor out = torch::empty({B, 3, H, W}, torch::kFloat32);
  const std::uint8_t* src = f.data_ptr<std::uint8_t>();
  float* dst = out.data_ptr<float>();
  std::vector<int64_t> x0(W), x1(W);
  for (int ox = 0; ox < W; ++ox) {
    x0[ox] = ox * w / W;
    x1[ox] = ((ox + 1) * w + W - 1) / W;
  }
  std::vector<float> row(std::size_t(W) * 3);
  for (int64_t b = 0; b < B; ++b)
    for (int oy = 0; oy < H; ++oy) {
      const int64_t y0 = oy * h / H, y1 = ((oy + 1) * h + H - 1) / H;
      std::fill(row.begin(), row.end(), 0.0f);
      for (int64_t y = y0; y < y1; ++y) {
        const std::uint8_t* line = src + ((b * h + y) * w) * 3;
        for (int ox = 0; ox < W; ++ox) {
          int s0 = 0, s1 = 0, s2 = 0;
          for (int64_t x = x0[ox]; x < x1[ox]; ++x) {
            s0 += line[3 * x];
            s1 += line[3 * x + 1];
            s2 += line[3 * x + 2];
          }
          row[3 * ox] += float(s0);
          row[3 * ox + 1] += float(s1);
          row[3 * ox + 2] += float(s2);
        }
      }
      for (int ox = 0; ox < W; ++ox) {
        const float n = float((y1 - y0) * (x1[ox] - x0[ox])) * 255.0f;
        for (int c = 0; c < 3; ++c)
          dst[((b * 3 + c) * H + oy) * W + ox] = (row[3 * ox + c] / n - kMean[c]) / kStd[c];
      }
    }
  return out.to(frames.device());
}

}  // namespace

torch::Tensor PrepareImages(const torch::Tensor& frames_u8, const ActModelConfig& c) {
  const int64_t h = frames_u8.size(1), w = frames_u8.size(2);
  if (h >= c.image_height && w >= c.image_width && frames_u8.is_cpu())
    return AreaResizeNormalize(frames_u8, c.image_height, c.image_width);
  torch::Tensor x = frames_u8.permute({0, 3, 1, 2}).to(torch::kFloat32).div(255.0);
  if (h != c.image_height || w != c.image_width) {
    // Bilinear when the frame is smaller than the network's input (or on a GPU).
    namespace F = torch::nn::functional;
    x = F::interpolate(x, F::InterpolateFuncOptions()
                              .size(std::vector<int64_t>{c.image_height, c.image_width})
                              .mode(torch::kBilinear)
                              .align_corners(false));
  }
  torch::Tensor mean = torch::from_blob(const_cast<float*>(kMean), {1, 3, 1, 1}).to(x.device());
  torch::Tensor stdv = torch::from_blob(const_cast<float*>(kStd), {1, 3, 1, 1}).to(x.device());
  return (x - mean) / stdv;
}

torch::Tensor ToTensor(const NamedTensor& t) {
  return torch::from_blob(const_cast<float*>(t.data.data()), t.shape, torch::kFloat32).clone();
}

NamedTensor FromTensor(const std::string& name, const torch::Tensor& t) {
  torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  NamedTensor n;
  n.name = name;
  n.shape.assign(c.sizes().begin(), c.sizes().end());
  n.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return n;
}

std::vector<NamedTensor> ExportTensors(ActNetImpl& net) {
  std::vector<NamedTensor> out;
  for (const auto& p : net.named_parameters(true))
    if (p.value().defined()) out.push_back(FromTensor(p.key(), p.value()));
  for (const auto& b : net.named_buffers(true))
    if (b.value().defined()) out.push_back(FromTensor(b.key(), b.value()));
  return out;
}

void ImportTensors(ActNetImpl& net, const ActCheckpoint& ckpt, const std::string& file,
                   const std::vector<std::string>& ignore_prefixes) {
  std::map<std::string, const NamedTensor*> by_name;
  for (const auto& t : ckpt.tensors) {
    bool ignored = false;
    for (const auto& pre : ignore_prefixes)
      if (t.name.rfind(pre, 0) == 0) ignored = true;
    if (!ignored) by_name[t.name] = &t;
  }
  torch::NoGradGuard no_grad;
  auto copy = [&](const std::string& name, torch::Tensor& dst) {
    auto it = by_name.find(name);
    if (it == by_name.end()) throw CheckpointError(file + ": tensor '" + name + "' is missing");
    const NamedTensor& src = *it->second;
    std::vector<std::int64_t> want(dst.sizes().begin(), dst.sizes().end());
    if (src.shape != want) {
      auto str = [](const std::vector<std::int64_t>& s) {
        std::string r = "[";
        for (std::size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
        return r + "]";
      };
      throw CheckpointError(file + ": tensor '" + name + "' has shape " + str(src.shape) +
                            ", the model needs " + str(want));
    }
    dst.copy_(ToTensor(src).to(dst.device()));
    by_name.erase(it);
  };
  for (auto& p : net.named_parameters(true))
    if (p.value().defined()) copy(p.key(), p.value());
  for (auto& b : net.named_buffers(true))
    if (b.value().defined()) copy(b.key(), b.value());
  if (!by_name.empty())
    throw CheckpointError(file + ": unexpected tensor '" + by_name.begin()->first +
                          "' (not part of this model)");
}

}  // namespace autodig::act
