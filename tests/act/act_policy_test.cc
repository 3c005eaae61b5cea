// policy/act: checkpoint format, inference schedule, safety of ActPolicy (no trainer needed).
#include "autodig/act/act_policy.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "autodig/act/act_checkpoint.h"
#include "autodig/act/act_net.h"
#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::act {
namespace {

ActModelConfig TinyModel() {
  ActModelConfig m;
  m.image_height = 24;
  m.image_width = 32;
  m.chunk_size = 10;
  m.d_model = 32;
  m.num_heads = 2;
  m.ff_dim = 64;
  m.encoder_layers = 1;
  m.decoder_layers = 1;
  m.cvae_layers = 1;
  m.latent_dim = 8;
  m.backbone_channels = 8;
  m.backbone_stages = 3;
  return m;
}

ActCheckpoint RandomCheckpoint(const ActModelConfig& m, std::uint64_t seed = 1) {
  torch::manual_seed(seed);
  ActNet net(m);
  ActCheckpoint c;
  c.model = m;
  c.tensors = ExportTensors(*net);
  c.norm.qpos_mean.assign(m.qpos_dim, 0.1f);
  c.norm.qpos_std.assign(m.qpos_dim, 2.0f);
  c.norm.action_mean = {0.05f, -0.05f, 0.0f, 0.1f};
  c.norm.action_std = {0.3f, 0.3f, 0.3f, 0.3f};
  return c;
}

// A checkpoint whose every output equals `value` (head weights zero, bias zero, mean = value).
ActCheckpoint ConstantCheckpoint(float value) {
  ActCheckpoint c = RandomCheckpoint(TinyModel());
  for (const char* n : {"action_head.weight", "action_head.bias"}) {
    NamedTensor* t = c.Find(n);
    EXPECT_NE(t, nullptr) << n;
    std::fill(t->data.begin(), t->data.end(), 0.0f);
  }
  c.norm.action_mean.assign(4, value);
  return c;
}

struct Obs {
  std::vector<std::uint8_t> rgb;
  std::vector<float> qpos;
  int h, w;
};
Obs MakeObs(int h, int w, float q = 0.3f) {
  Obs o{std::vector<std::uint8_t>(std::size_t(h) * w * 3), std::vector<float>(kActQposDim, q), h,
        w};
  for (std::size_t i = 0; i < o.rgb.size(); ++i) o.rgb[i] = std::uint8_t((i * 37) % 251);
  return o;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("autodig_act_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(ActCheckpoint, EncodeDecodeRoundTripAndIdenticalOutputs) {
  ActCheckpoint c = RandomCheckpoint(TinyModel());
  c.sections["note"] = "hello";
  const std::string path = TempPath("roundtrip.ckpt");
  SaveActCheckpoint(path, c);
  ActCheckpoint d = ReadActCheckpoint(path);
  EXPECT_EQ(core::ConfigToYaml(d.model), core::ConfigToYaml(c.model));
  ASSERT_EQ(d.tensors.size(), c.tensors.size());
  for (std::size_t i = 0; i < c.tensors.size(); ++i) {
    EXPECT_EQ(d.tensors[i].name, c.tensors[i].name);
    EXPECT_EQ(d.tensors[i].shape, c.tensors[i].shape);
    EXPECT_EQ(d.tensors[i].data, c.tensors[i].data);
  }
  EXPECT_EQ(d.sections.at("note"), "hello");
  EXPECT_EQ(d.norm.action_mean, c.norm.action_mean);

  ActPolicy a(c), b = ActPolicy::Load(path);
  Obs o = MakeObs(24, 32);
  for (int t = 0; t < 12; ++t) {
    o.qpos[0] = 0.1f * t;
    ActAction x = a.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
    ActAction y = b.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
    for (int j = 0; j < 4; ++j) EXPECT_EQ(x[j], y[j]) << "step " << t << " axis " << j;
  }
  std::filesystem::remove(path);
}

TEST(ActCheckpoint, CorruptTruncatedAndForeignFilesAreClearErrors) {
  const std::string path = TempPath("corrupt.ckpt");
  const std::string bytes = EncodeActCheckpoint(RandomCheckpoint(TinyModel()));
  auto expect_error = [&](const std::string& contents, const std::string& what) {
    core::WriteFileAtomic(path, contents);
    try {
      ActPolicy::Load(path);
      ADD_FAILURE() << "no error for " << what;
    } catch (const CheckpointError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  expect_error(flipped, "checksum");
  expect_error(bytes.substr(0, bytes.size() - 100), "truncated");
  expect_error("AUTODIGP policy of another kind", "bad magic");
  expect_error(bytes + "xx", "trailing bytes");
  std::filesystem::remove(path);
  EXPECT_THROW(ActPolicy::Load(path), CheckpointError);
  try {
    ActPolicy::Load(path);
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

// Every truncation and every flipped byte of the frame (magic, version, size, checksum) and of
// a spread of payload bytes: refused with a CheckpointError that names the file and the problem,
// through the file as the policy, the trainer's resume and `eval act` read it.
TEST(ActCheckpoint, EveryTruncationAndFlippedByteIsRefusedNamingTheFile) {
  const std::string path = TempPath("damaged.ckpt");
  const std::string bytes = EncodeActCheckpoint(RandomCheckpoint(TinyModel()));
  const std::size_t n = bytes.size();
  auto expect_refused = [&](std::string_view damaged, const std::string& what,
                            std::initializer_list<const char*> problems) {
    std::string msg;
    try {
      if (damaged.size() == n) {  // a flip: through the file
        core::WriteFileAtomic(path, std::string(damaged));
        ReadActCheckpoint(path);
      } else {  // a truncation: the same decoder, without a file per length
        DecodeActCheckpoint(damaged, path);
      }
      ADD_FAILURE() << what << ": accepted";
      return msg;
    } catch (const CheckpointError& e) {
      msg = e.what();
    }
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << what << ": " << msg;
    bool named = false;
    for (const char* p : problems) named = named || msg.find(p) != std::string::npos;
    EXPECT_TRUE(named) << what << ": " << msg;
    return msg;
  };
  // Every length short of the whole file.
  for (std::size_t cut = 0; cut < n; ++cut) {
    const std::string msg = expect_refused(std::string_view(bytes).substr(0, cut),
                                           "cut to " + std::to_string(cut), {"truncated"});
    if (cut == 0 || cut == 5 || cut == 10 || cut == n / 2)
      std::printf("cut to %zu of %zu bytes: %s\n", cut, n, msg.c_str());
  }
  // A few lengths through the file itself, and one that is too long.
  for (std::size_t cut : {std::size_t(0), std::size_t(7), std::size_t(19), n / 3, n - 1}) {
    core::WriteFileAtomic(path, bytes.substr(0, cut));
    try {
      ReadActCheckpoint(path);
      ADD_FAILURE() << "file cut to " << cut << " accepted";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
  // Flipped bytes: all of the 20-byte header and the 8-byte checksum, 400 spread over the
  // payload.
  std::vector<std::size_t> offsets;
  for (std::size_t i = 0; i < 20; ++i) offsets.push_back(i);
  for (std::size_t k = 0; k < 400; ++k) offsets.push_back(20 + k * (n - 28) / 400);
  for (std::size_t i = n - 8; i < n; ++i) offsets.push_back(i);
  std::map<std::string, int> kinds;
  for (std::size_t i : offsets) {
    std::string damaged = bytes;
    damaged[i] = char(damaged[i] ^ 0x5A);
    const std::string msg =
        expect_refused(damaged, "byte " + std::to_string(i) + " flipped",
                       {"bad magic", "format version", "truncated", "trailing bytes", "checksum"});
    ++kinds[msg.substr(std::min(msg.size(), path.size() + 2), 40)];
  }
  std::printf("%zu flipped bytes of %zu, all refused:\n", offsets.size(), n);
  for (const auto& [k, count] : kinds) std::printf("  %4d x  %s...\n", count, k.c_str());
  std::filesystem::remove(path);
}

TEST(ActCheckpoint, WrongTensorsAndNonFiniteWeightsAreRejected) {
  ActCheckpoint c = RandomCheckpoint(TinyModel());
  ActCheckpoint wrong_shape = c;
  wrong_shape.Find("action_head.bias")->shape = {2, 2};
  const std::string path = TempPath("shape.ckpt");
  SaveActCheckpoint(path, wrong_shape);
  try {
    ActPolicy::Load(path);
    ADD_FAILURE() << "no error";
  } catch (const CheckpointError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("action_head.bias"), std::string::npos) << msg;
  }
  ActCheckpoint missing = c;
  missing.tensors.pop_back();
  EXPECT_THROW(ActPolicy{missing}, CheckpointError);
  ActCheckpoint extra = c;
  extra.tensors.push_back(NamedTensor{"stray.weight", {1}, {0.0f}});
  EXPECT_THROW(ActPolicy{extra}, CheckpointError);
  ActCheckpoint nan = c;
  nan.tensors[0].data[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(EncodeActCheckpoint(nan), CheckpointError);
  ActCheckpoint bad_norm = c;
  bad_norm.norm.qpos_std[3] = 0.0f;
  EXPECT_THROW(EncodeActCheckpoint(bad_norm), CheckpointError);
  std::filesystem::remove(path);
}

// Found by fuzz/act_checkpoint_fuzz: the element count of a shape was a signed 64-bit product,
// so two 2^32 dimensions overflowed (UB), wrapping to 0 and letting an empty tensor claim a
// shape of 2^64 values. Refused now, on writing and on reading, naming the file and the tensor.
TEST(ActCheckpoint, ShapeWhoseCountOverflowsIsRejected) {
  ActCheckpoint c;
  c.model.qpos_dim = 1;
  c.model.action_dim = 1;
  c.norm = {{0.0f}, {1.0f}, {0.0f}, {1.0f}};
  c.tensors.push_back(NamedTensor{"huge", {std::int64_t(1) << 32, std::int64_t(1) << 32}, {}});
  EXPECT_THROW(EncodeActCheckpoint(c), CheckpointError);
  // The same tensor in a file (framed by hand: the encoder refuses it).
  policy::ByteWriter p;
  p.Str(kActSchema);
  p.Str(core::ConfigToYaml(c.model));
  for (const auto* v :
       {&c.norm.qpos_mean, &c.norm.qpos_std, &c.norm.action_mean, &c.norm.action_std})
    p.Vec(*v);
  p.U64(1);
  p.Str("huge");
  p.Vec(c.tensors[0].shape);
  p.Vec(c.tensors[0].data);
  p.U64(0);
  constexpr char kMagic[8] = {'A', 'U', 'T', 'O', 'D', 'I', 'G', 'A'};
  try {
    DecodeActCheckpoint(policy::FramePayload(kMagic, kActCheckpointVersion, p.bytes()), "h.ckpt");
    ADD_FAILURE() << "no error";
  } catch (const CheckpointError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("h.ckpt"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'huge'"), std::string::npos) << msg;
  }
}

TEST(ActPolicy, NonFiniteInputIsRefusedAndOutputsAreClampedAndFinite) {
  ActPolicy p(RandomCheckpoint(TinyModel()));
  Obs o = MakeObs(24, 32);
  o.qpos[4] = std::numeric_limits<float>::quiet_NaN();
  ActAction a = p.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  EXPECT_TRUE(p.input_refused());
  for (float v : a) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(p.queries(), 0);
  o.qpos[4] = std::numeric_limits<float>::infinity();
  p.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  EXPECT_TRUE(p.input_refused());
  o.qpos[4] = 0.2f;
  a = p.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  EXPECT_FALSE(p.input_refused());
  EXPECT_EQ(p.queries(), 1);
  for (float v : a) EXPECT_TRUE(std::isfinite(v) && v >= -1 && v <= 1);
  EXPECT_EQ(p.Step(nullptr, o.h, o.w, o.qpos.data())[0], 0.0f);
  EXPECT_TRUE(p.input_refused());

  // Huge qpos (finite) still gives finite commands in [-1, 1].
  std::vector<float> big(kActQposDim, 1e30f);
  a = p.Step(o.rgb.data(), o.h, o.w, big.data());
  for (float v : a) EXPECT_TRUE(std::isfinite(v) && v >= -1 && v <= 1) << v;

  // A net whose outputs are far outside [-1, 1] is clamped.
  ActPolicy hi(ConstantCheckpoint(5.0f)), lo(ConstantCheckpoint(-5.0f));
  for (float v : hi.Step(o.rgb.data(), o.h, o.w, o.qpos.data())) EXPECT_EQ(v, 1.0f);
  for (float v : lo.Step(o.rgb.data(), o.h, o.w, o.qpos.data())) EXPECT_EQ(v, -1.0f);
}

TEST(ActPolicy, InactiveChunkEndsTheStageAndThenCommandsAreZero) {
  Obs o = MakeObs(24, 32);
  ActRunConfig run;
  run.inactive_threshold = 0.05;
  ActPolicy quiet(ConstantCheckpoint(0.03f), run);
  ActAction a = quiet.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  EXPECT_TRUE(quiet.inactive());
  EXPECT_TRUE(quiet.done());
  EXPECT_NEAR(a[0], 0.03f, 1e-6);
  a = quiet.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  for (float v : a) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(quiet.queries(), 1);
  quiet.Reset();
  EXPECT_FALSE(quiet.done());

  ActPolicy moving(ConstantCheckpoint(0.06f), run);
  moving.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  EXPECT_FALSE(moving.inactive());
  // A chunk with a single active entry is active.
  ActCheckpoint one = ConstantCheckpoint(0.0f);
  one.Find("action_head.bias")->data[2] = 0.2f / 0.3f;  // bucket axis 0.2 after denormalization
  ActPolicy mixed(one, run);
  mixed.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
  EXPECT_FALSE(mixed.inactive());
}

TEST(ActPolicy, ChunkModeQueriesEveryExecuteStepsAndPlaysTheChunk) {
  ActRunConfig run;
  run.execute_steps = 5;
  run.max_steps = 12;
  ActPolicy p(RandomCheckpoint(TinyModel()), run);
  Obs o = MakeObs(24, 32);
  std::vector<float> chunk0 = p.PredictChunk(o.rgb.data(), o.h, o.w, o.qpos.data());
  for (int t = 0; t < 12; ++t) {
    ActAction a = p.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
    const int row = t % 5;  // same observation: every chunk equals chunk0
    for (int j = 0; j < 4; ++j)
      EXPECT_FLOAT_EQ(a[j], std::clamp(chunk0[row * 4 + j], -1.0f, 1.0f)) << t << " " << j;
  }
  EXPECT_EQ(p.queries(), 3);  // steps 0, 5, 10
  EXPECT_TRUE(p.done());      // the 12-step cap
  EXPECT_FALSE(p.inactive());
  for (float v : p.Step(o.rgb.data(), o.h, o.w, o.qpos.data())) EXPECT_EQ(v, 0.0f);
}

TEST(ActPolicy, TemporalEnsemblingAveragesOverlappingChunks) {
  ActRunConfig run;
  run.temporal_ensemble = true;
  run.ensemble_decay = 0.3;
  ActPolicy p(RandomCheckpoint(TinyModel()), run);
  Obs o = MakeObs(24, 32);
  const std::vector<float> c = p.PredictChunk(o.rgb.data(), o.h, o.w, o.qpos.data());
  const int k = TinyModel().chunk_size;
  for (int t = 0; t < 11; ++t) {
    ActAction a = p.Step(o.rgb.data(), o.h, o.w, o.qpos.data());
    // Chunks queried at max(0, t-k+1)..t, oldest weight exp(0); chunk from step s predicts
    // step t with its row t - s.
    const int first = std::max(0, t - k + 1);
    for (int j = 0; j < 4; ++j) {
      double s = 0, w = 0;
      for (int q = first, n = 0; q <= t; ++q, ++n) {
        const double wn = std::exp(-0.3 * n);
        s += wn * c[(t - q) * 4 + j];
        w += wn;
      }
      EXPECT_NEAR(a[j], std::clamp(s / w, -1.0, 1.0), 1e-5) << t << " " << j;
    }
  }
  EXPECT_EQ(p.queries(), 11);
}

TEST(ActPolicy, AnyFrameSizeIsResizedToTheNetwork) {
  ActPolicy p(RandomCheckpoint(TinyModel()));
  Obs small = MakeObs(24, 32), big = MakeObs(96, 128), odd = MakeObs(17, 50);
  for (Obs* o : {&small, &big, &odd}) {
    std::vector<float> c = p.PredictChunk(o->rgb.data(), o->h, o->w, o->qpos.data());
    ASSERT_EQ(c.size(), std::size_t(10 * 4));
    for (float v : c) EXPECT_TRUE(std::isfinite(v));
  }
  // A frame at 4x the size with 4x4 blocks of one colour area-averages to the small frame.
  Obs up = MakeObs(96, 128);
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 128; ++x)
      for (int ch = 0; ch < 3; ++ch)
        up.rgb[(y * 128 + x) * 3 + ch] = small.rgb[((y / 4) * 32 + x / 4) * 3 + ch];
  std::vector<float> a = p.PredictChunk(small.rgb.data(), 24, 32, small.qpos.data());
  std::vector<float> b = p.PredictChunk(up.rgb.data(), 96, 128, up.qpos.data());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-4);
}

TEST(ActNet, PrepareImagesAreaResizeMatchesAdaptiveAveragePooling) {
  ActModelConfig m = TinyModel();  // 24 x 32
  Obs o = MakeObs(50, 70);         // non-integer factors
  torch::Tensor u8 = torch::from_blob(o.rgb.data(), {1, 50, 70, 3}, torch::kUInt8);
  torch::Tensor got = PrepareImages(u8, m);
  torch::Tensor ref =
      torch::adaptive_avg_pool2d(u8.permute({0, 3, 1, 2}).to(torch::kFloat32).div(255.0), {24, 32});
  const torch::Tensor mean = torch::tensor({0.485f, 0.456f, 0.406f}).view({1, 3, 1, 1});
  const torch::Tensor stdv = torch::tensor({0.229f, 0.224f, 0.225f}).view({1, 3, 1, 1});
  ref = (ref - mean) / stdv;
  ASSERT_EQ(got.sizes(), ref.sizes());
  EXPECT_LT((got - ref).abs().max().item<float>(), 1e-4f);
}

TEST(ActConfig, BadValuesNameTheField) {
  EXPECT_THROW(core::LoadConfigFromString<ActRunConfig>("execute_steps: 0", "run.yaml"),
               core::ConfigError);
  try {
    core::LoadConfigFromString<ActModelConfig>("chunk_sise: 20", "model.yaml");
    ADD_FAILURE();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("chunk_sise"), std::string::npos);
  }
  ActModelConfig m = TinyModel();
  m.num_heads = 3;
  try {
    ValidateModelConfig(m);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("num_heads"), std::string::npos);
  }
  ActRunConfig run;
  run.execute_steps = 11;  // > chunk_size 10
  try {
    ActPolicy p(RandomCheckpoint(TinyModel()), run);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("execute_steps"), std::string::npos);
  }
  // Paper defaults.
  EXPECT_EQ(ActModelConfig{}.chunk_size, 20);
  EXPECT_EQ(ActRunConfig{}.execute_steps, 10);
  EXPECT_EQ(ActRunConfig{}.max_steps, 130);
  EXPECT_FALSE(ActRunConfig{}.temporal_ensemble);
}

}  // namespace
}  // namespace autodig::act
