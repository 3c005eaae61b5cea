// training/demo_dataset with the ACT ecosystem's reader: episodes written by WriteDemo, read by
// Debian's python3-h5py exactly as ACT's reference loader reads them (act_reference_read.py:
// get_norm_stats and EpisodicDataset.__getitem__), every value compared with what was written.
// Skipped, saying so, where no python3 with h5py is installed (scripts/setup.sh installs
// python3-h5py).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "autodig/training/demo_dataset.h"

#ifndef AUTODIG_ACT_READER_PY
#error "AUTODIG_ACT_READER_PY (the path of act_reference_read.py) must be defined"
#endif

namespace autodig::training {
namespace {

namespace fs = std::filesystem;

// A python3 that imports h5py: $AUTODIG_PYTHON3, Debian's /usr/bin/python3 (python3-h5py is
// installed for it, also where a pyenv or venv python3 comes first on PATH), python3 on PATH.
std::string FindPythonWithH5py() {
  std::vector<std::string> candidates;
  if (const char* p = std::getenv("AUTODIG_PYTHON3"); p && *p) candidates.push_back(p);
  candidates.push_back("/usr/bin/python3");
  candidates.push_back("python3");
  for (const std::string& py : candidates)
    if (std::system(("'" + py + "' -c 'import h5py' >/dev/null 2>&1").c_str()) == 0) return py;
  return "";
}

// Runs `command`, returns its stdout; *status gets the exit status.
std::string RunCommand(const std::string& command, int* status) {
  std::string out;
  FILE* p = ::popen(command.c_str(), "r");
  if (!p) {
    *status = -1;
    return out;
  }
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  *status = ::pclose(p);
  return out;
}

struct Item {
  std::string dtype, shape;
  std::vector<std::string> values;
};

std::map<std::string, Item> ParseItems(const std::string& out) {
  std::map<std::string, Item> items;
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream in(line);
    std::string key;
    Item it;
    in >> key >> it.dtype >> it.shape;
    for (std::string v; in >> v;) it.values.push_back(v);
    items[key] = std::move(it);
  }
  return items;
}

std::string Shape(std::initializer_list<int> dims) {
  std::string s;
  for (int d : dims) {
    if (!s.empty()) s += 'x';
    s += std::to_string(d);
  }
  return s;
}

// The values of a float32 item, compared exactly (Python prints repr of the float32 value as a
// double: the shortest string that reads back as that double).
void ExpectFloats(const std::map<std::string, Item>& items, const std::string& key,
                  const std::string& shape, const std::vector<float>& want) {
  const auto found = items.find(key);
  ASSERT_NE(found, items.end()) << key << " not printed";
  const Item& it = found->second;
  EXPECT_EQ(it.dtype, "float32") << key;
  EXPECT_EQ(it.shape, shape) << key;
  ASSERT_EQ(it.values.size(), want.size()) << key;
  for (std::size_t i = 0; i < want.size(); ++i)
    EXPECT_EQ(std::strtod(it.values[i].c_str(), nullptr), double(want[i]))
        << key << " value " << i << ": python read " << it.values[i];
}

DemoEpisode MakeEpisode(int steps, int width, int height, std::uint64_t seed, bool sim) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  DemoEpisode e;
  e.width = width;
  e.height = height;
  e.camera = "front";
  e.sim = sim;
  e.images.resize(std::size_t(steps) * width * height * 3);
  for (auto& b : e.images) b = std::uint8_t(byte(rng));
  e.qpos.resize(std::size_t(steps) * kDemoProprioDim);
  for (auto& q : e.qpos) q = 0.3f * unit(rng);
  e.actions.resize(std::size_t(steps) * kDemoActionDim);
  for (auto& a : e.actions) a = unit(rng);
  e.seed = seed;
  return e;
}

std::string Hex(const std::uint8_t* p, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += d[p[i] >> 4];
    s += d[p[i] & 15];
  }
  return s;
}

TEST(DemoDatasetH5py, ActsReferenceLoaderReadsWhatWasWritten) {
  const std::string python = FindPythonWithH5py();
  if (python.empty())
    GTEST_SKIP() << "no python3 with h5py (tried $AUTODIG_PYTHON3, /usr/bin/python3, python3): "
                    "install Debian's python3-h5py (scripts/setup.sh does)";
  const fs::path dir =
      fs::temp_directory_path() / ("autodig_demo_h5py_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "demos");
  fs::create_directories(dir / "act");
  // Episode 0 simulated, episode 1 as a real-machine episode (ACT's other branch).
  const std::vector<DemoEpisode> episodes = {MakeEpisode(5, 4, 3, 11, true),
                                             MakeEpisode(3, 4, 3, 12, false)};
  for (std::size_t k = 0; k < episodes.size(); ++k) {
    const fs::path file = dir / "demos" / DemoFileName(int(k));
    WriteDemo(file.string(), episodes[k]);
    // ACT names episodes episode_<i>.hdf5, ours are episode_NNNNNN.hdf5: a link per episode.
    fs::create_symlink(file, dir / "act" / ("episode_" + std::to_string(k) + ".hdf5"));
  }
  int status = 0;
  const std::string out =
      RunCommand("'" + python + "' '" AUTODIG_ACT_READER_PY "' '" + (dir / "act").string() + "' " +
                     std::to_string(episodes.size()) + " front 2>&1",
                 &status);
  ASSERT_EQ(status, 0) << python << " failed:\n" << out;
  const auto items = ParseItems(out);
  ASSERT_TRUE(items.count("done")) << out;

  for (std::size_t k = 0; k < episodes.size(); ++k) {
    const DemoEpisode& e = episodes[k];
    const int T = e.steps();
    const std::string ks = std::to_string(k);
    // get_norm_stats: the whole datasets.
    ExpectFloats(items, "norm_stats:" + ks + ":qpos", Shape({T, 11}), e.qpos);
    ExpectFloats(items, "norm_stats:" + ks + ":qvel", Shape({T, 4}), DemoQvel(e));
    ExpectFloats(items, "norm_stats:" + ks + ":action", Shape({T, 4}), e.actions);
    // root.attrs['sim']: numpy.bool_ (the line is "sim:<k> <type> <value>").
    const auto sim = items.find("sim:" + ks);
    ASSERT_NE(sim, items.end());
    EXPECT_EQ(sim->second.dtype, "numpy.bool_");
    EXPECT_EQ(sim->second.shape, e.sim ? "True" : "False");
    // __getitem__ at every start_ts.
    for (int t = 0; t < T; ++t) {
      const std::string key = "item:" + ks + ":" + std::to_string(t);
      ExpectFloats(items, key + ":qpos", "11",
                   std::vector<float>(e.qpos_at(t), e.qpos_at(t) + kDemoProprioDim));
      std::vector<float> qvel;
      for (int j = 0; j < kDemoQvelDim; ++j) qvel.push_back(e.qvel_at(t, j));
      ExpectFloats(items, key + ":qvel", "4", qvel);
      // Cylinder velocities and swing rate, in that order (qpos columns 3, 4, 5, 10).
      EXPECT_EQ(qvel[0], e.qpos_at(t)[3]);
      EXPECT_EQ(qvel[3], e.qpos_at(t)[10]);
      const auto img = items.find(key + ":images");
      ASSERT_NE(img, items.end());
      EXPECT_EQ(img->second.dtype, "uint8");
      EXPECT_EQ(img->second.shape, Shape({1, e.height, e.width, 3}));
      ASSERT_EQ(img->second.values.size(), 1u);
      EXPECT_EQ(img->second.values[0], Hex(e.image(t), std::size_t(e.height) * e.width * 3)) << key;
      const int from = e.sim ? t : std::max(0, t - 1);
      const std::vector<float> rest(e.action_at(from), e.actions.data() + e.actions.size());
      ExpectFloats(items, key + ":action", Shape({T - from, 4}), rest);
      std::vector<float> padded(std::size_t(T) * 4, 0.0f);
      std::copy(rest.begin(), rest.end(), padded.begin());
      ExpectFloats(items, key + ":padded_action", Shape({T, 4}), padded);
      const auto pad = items.find(key + ":is_pad");
      ASSERT_NE(pad, items.end());
      ASSERT_EQ(pad->second.values.size(), std::size_t(T));
      for (int i = 0; i < T; ++i)
        EXPECT_EQ(pad->second.values[i], i < T - from ? "False" : "True") << key << " " << i;
    }
  }
  std::printf("%s read %zu episodes as ACT's loader does (%zu items, all as written); e.g.\n",
              python.c_str(), episodes.size(), items.size());
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line))
    if (line.rfind("sim:", 0) == 0 || line.rfind("item:0:2:", 0) == 0 ||
        line.rfind("norm_stats:0:qvel", 0) == 0)
      std::printf("  %s\n", line.substr(0, 160).c_str());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace autodig::training
