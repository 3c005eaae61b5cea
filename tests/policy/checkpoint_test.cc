// Tests policy/checkpoint.h: round trip, and a clear error for each kind of bad file.
#include "autodig/policy/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "autodig/core/files.h"

namespace autodig::policy {
namespace {

std::uint64_t Fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

Checkpoint Sample() {
  Checkpoint c;
  c.contract = {"tracker_obs.v1", 5, 2};
  c.layer_sizes = {5, 7, 2};
  c.params.resize(Mlp::NumParams(c.layer_sizes));
  std::mt19937_64 rng(7);
  std::normal_distribution<float> g;
  for (float& p : c.params) p = g(rng);
  c.log_std = {-0.5f, -0.25f};
  c.normalization.mean = {1, 2, 3, 4, 5};
  c.normalization.var = {1, 0.5f, 2, 3, 0.1f};
  c.sections["extra"] = std::string("\0abc", 4);
  return c;
}

class CheckpointFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("autodig_ckpt_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  void Write(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
  }
  // Expects LoadPolicy to throw a CheckpointError whose message contains both the file and `what`.
  void ExpectError(const std::string& path, const std::string& what,
                   ObservationContract expected = {"tracker_obs.v1", 5, 2}) {
    try {
      LoadPolicy(path, expected);
      FAIL() << "no error for " << what;
    } catch (const CheckpointError& e) {
      std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  }
  std::filesystem::path dir_;
};

TEST_F(CheckpointFileTest, RoundTrip) {
  Checkpoint c = Sample();
  SaveCheckpoint(Path("a.bin"), c);
  Checkpoint r = ReadCheckpoint(Path("a.bin"));
  EXPECT_EQ(r.contract.name, c.contract.name);
  EXPECT_EQ(r.layer_sizes, c.layer_sizes);
  EXPECT_EQ(r.params, c.params);
  EXPECT_EQ(r.log_std, c.log_std);
  EXPECT_EQ(r.normalization.mean, c.normalization.mean);
  EXPECT_EQ(r.normalization.var, c.normalization.var);
  EXPECT_EQ(r.sections, c.sections);

  Mlp m = LoadPolicy(Path("a.bin"), {"tracker_obs.v1", 5, 2});
  Mlp direct = MakeMlp(c);
  float obs[5] = {0.1f, 2.5f, -1.0f, 4.0f, 5.5f}, a1[2], a2[2];
  m.Forward(obs, a1);
  direct.Forward(obs, a2);
  EXPECT_EQ(a1[0], a2[0]);
  EXPECT_EQ(a1[1], a2[1]);
  EXPECT_EQ(m.log_std(), c.log_std);
}

TEST_F(CheckpointFileTest, MissingFile) { ExpectError(Path("none.bin"), "cannot open"); }

TEST_F(CheckpointFileTest, BadMagic) {
  std::string b = EncodeCheckpoint(Sample());
  b[0] = 'X';
  Write(Path("m.bin"), b);
  ExpectError(Path("m.bin"), "bad magic");
}

TEST_F(CheckpointFileTest, WrongVersion) {
  std::string b = EncodeCheckpoint(Sample());
  std::uint32_t v = 99;
  std::memcpy(&b[8], &v, 4);
  Write(Path("v.bin"), b);
  ExpectError(Path("v.bin"), "version 99");
}

TEST_F(CheckpointFileTest, Truncated) {
  std::string b = EncodeCheckpoint(Sample());
  for (std::size_t cut : {std::size_t(4), std::size_t(15), b.size() / 2, b.size() - 1}) {
    Write(Path("t.bin"), b.substr(0, cut));
    ExpectError(Path("t.bin"), "truncated");  // cut < 8 too: the start of the magic
  }
}

TEST_F(CheckpointFileTest, FlippedByteFailsChecksum) {
  std::string b = EncodeCheckpoint(Sample());
  b[b.size() / 2] ^= 0x10;
  Write(Path("c.bin"), b);
  ExpectError(Path("c.bin"), "checksum");
}

TEST_F(CheckpointFileTest, NanWeightRejected) {
  Checkpoint c = Sample();
  const float marker = 12345.678f;
  c.params[3] = marker;
  std::string b = EncodeCheckpoint(c);
  // Replace the marker by NaN and re-seal the checksum, as a writer with a NaN bug would.
  std::size_t at = b.find(std::string(reinterpret_cast<const char*>(&marker), 4));
  ASSERT_NE(at, std::string::npos);
  float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&b[at], &nan, 4);
  const std::size_t header = 20;
  std::uint64_t sum = Fnv1a(std::string_view(b).substr(header, b.size() - header - 8));
  std::memcpy(&b[b.size() - 8], &sum, 8);
  Write(Path("n.bin"), b);
  ExpectError(Path("n.bin"), "non-finite value in weights at index 3");
}

TEST_F(CheckpointFileTest, ContractMismatch) {
  SaveCheckpoint(Path("k.bin"), Sample());
  ExpectError(Path("k.bin"), "contract mismatch", {"dig_obs.v1", 5, 2});
  ExpectError(Path("k.bin"), "contract mismatch", {"tracker_obs.v1", 38, 2});
  ExpectError(Path("k.bin"), "contract mismatch", {"tracker_obs.v1", 5, 4});
}

TEST(CheckpointTest, RefusesToWriteInconsistent) {
  Checkpoint c = Sample();
  c.params.pop_back();
  EXPECT_THROW(EncodeCheckpoint(c), CheckpointError);
  c = Sample();
  c.contract.obs_dim = 6;
  EXPECT_THROW(EncodeCheckpoint(c), CheckpointError);
}

}  // namespace
}  // namespace autodig::policy
