// training/demo_dataset: ACT-layout HDF5 episodes. Round trip, every validation error of
// ReadDemo (files damaged through libhdf5 after a valid write), WriteDemo's input checks, the
// atomic write and ListDemos.
#include "autodig/training/demo_dataset.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <random>

namespace autodig::training {
namespace {

namespace fs = std::filesystem;

class DemoDatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("autodig_demo_dataset_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static DemoEpisode MakeEpisode(int steps, int width, int height, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    DemoEpisode e;
    e.width = width;
    e.height = height;
    e.camera = "front";
    e.control_period_s = 0.05;
    e.images.resize(std::size_t(steps) * width * height * 3);
    for (auto& b : e.images) b = std::uint8_t(byte(rng));
    e.qpos.resize(std::size_t(steps) * kDemoProprioDim);
    for (auto& q : e.qpos) q = 0.3f * unit(rng);
    e.actions.resize(std::size_t(steps) * kDemoActionDim);
    for (auto& a : e.actions) a = unit(rng);
    e.actions[0] = 1.0f;  // the range ends are valid
    e.actions[1] = -1.0f;
    e.target_x = 1.1;
    e.target_y = -0.35;
    e.surface_z = -0.7;
    e.payload_kg = 6.25;
    e.seed = 0xFFFFFFFFFFFFFFF0ull;  // beyond int64: stored as uint64
    return e;
  }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Writes a valid episode, applies `damage` to the open file, returns the path.
  std::string Damaged(const std::function<void(hid_t)>& damage) {
    const std::string path = Path("damaged.hdf5");
    WriteDemo(path, MakeEpisode(5, 8, 6, 3));
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(f, 0);
    damage(f);
    EXPECT_GE(H5Fclose(f), 0);
    return path;
  }

  // ReadDemo must fail with a message naming the file, `where` and "expected".
  static void ExpectReadError(const std::string& path, const std::string& where,
                              const std::string& detail = "") {
    try {
      ReadDemo(path);
      ADD_FAILURE() << "ReadDemo accepted a file with a bad " << where;
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(where), std::string::npos) << msg;
      EXPECT_NE(msg.find("expected"), std::string::npos) << msg;
      if (!detail.empty()) {
        EXPECT_NE(msg.find(detail), std::string::npos) << msg;
      }
    }
  }

  fs::path dir_;
};

// --- helpers that damage a file through libhdf5 ----------------------------------------------

void DeleteAttr(hid_t f, const char* name) { ASSERT_GE(H5Adelete(f, name), 0); }

void SetStringAttr(hid_t f, const char* name, const std::string& value) {
  if (H5Aexists(f, name) > 0) {
    ASSERT_GE(H5Adelete(f, name), 0);
  }
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);  // fixed-length, the other string kind
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, type, value.c_str()), 0);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

// Variable-length string attribute (h5py's default for str; our files before fixed-length).
void SetVlenStringAttr(hid_t f, const char* name, const std::string& value) {
  if (H5Aexists(f, name) > 0) {
    ASSERT_GE(H5Adelete(f, name), 0);
  }
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  const char* p = value.c_str();
  ASSERT_GE(H5Awrite(a, type, &p), 0);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

template <class T>
void SetNumberAttr(hid_t f, const char* name, hid_t type, T value) {
  if (H5Aexists(f, name) > 0) {
    ASSERT_GE(H5Adelete(f, name), 0);
  }
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, type, &value), 0);
  H5Aclose(a);
  H5Sclose(space);
}

// Replaces dataset `name` by one of `type` and `dims` filled with `fill` (converted).
void ReplaceDataset(hid_t f, const char* name, hid_t type, std::vector<hsize_t> dims, double fill) {
  if (H5Lexists(f, name, H5P_DEFAULT) > 0) {
    ASSERT_GE(H5Ldelete(f, name, H5P_DEFAULT), 0);
  }
  const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  std::size_t n = 1;
  for (hsize_t v : dims) n *= std::size_t(v);
  std::vector<double> values(n, fill);
  if (n > 0) {
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  }
  H5Dclose(d);
  H5Sclose(space);
}

// Overwrites element [row, col] of a float dataset.
void PokeFloat(hid_t f, const char* name, hsize_t row, hsize_t col, float value) {
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const hid_t fs = H5Dget_space(d);
  const hsize_t start[2] = {row, col}, count[2] = {1, 1};
  ASSERT_GE(H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr), 0);
  const hsize_t one = 1;
  const hid_t ms = H5Screate_simple(1, &one, nullptr);
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_FLOAT, ms, fs, H5P_DEFAULT, &value), 0);
  H5Sclose(ms);
  H5Sclose(fs);
  H5Dclose(d);
}

// --- round trip -----------------------------------------------------------------------------

TEST_F(DemoDatasetTest, RoundTripKeepsEveryValue) {
  const DemoEpisode in = MakeEpisode(37, 16, 12, 7);
  const std::string path = Path(DemoFileName(3));
  WriteDemo(path, in);
  const DemoEpisode out = ReadDemo(path);
  EXPECT_EQ(out.steps(), 37);
  EXPECT_EQ(out.width, 16);
  EXPECT_EQ(out.height, 12);
  EXPECT_EQ(out.camera, "front");
  EXPECT_EQ(out.control_period_s, 0.05);
  EXPECT_EQ(out.images, in.images);
  EXPECT_EQ(out.qpos, in.qpos);
  EXPECT_EQ(out.actions, in.actions);
  EXPECT_EQ(out.target_x, in.target_x);
  EXPECT_EQ(out.target_y, in.target_y);
  EXPECT_EQ(out.surface_z, in.surface_z);
  EXPECT_EQ(out.payload_kg, in.payload_kg);
  EXPECT_EQ(out.seed, in.seed);
  // Accessors address rows.
  EXPECT_EQ(out.image(36)[0], in.images[std::size_t(36) * 16 * 12 * 3]);
  EXPECT_EQ(out.action_at(5)[2], in.actions[5 * 4 + 2]);
  EXPECT_EQ(out.qpos_at(9)[10], in.qpos[9 * 11 + 10]);
}

TEST_F(DemoDatasetTest, OtherCameraNameAndBothStringKindsAreRead) {
  DemoEpisode in = MakeEpisode(2, 4, 3, 1);
  in.camera = "overview";
  const std::string path = Path("a.hdf5");
  WriteDemo(path, in);
  // We store fixed-length strings; h5py (a Python str) and our files before this one stored
  // variable-length ones.
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  SetVlenStringAttr(f, "schema", kDemoSchema);
  SetVlenStringAttr(f, "camera", "overview");
  H5Fclose(f);
  const DemoEpisode out = ReadDemo(path);
  EXPECT_EQ(out.camera, "overview");
  EXPECT_EQ(out.images, in.images);
}

TEST_F(DemoDatasetTest, FramesAreCompressed) {
  DemoEpisode in = MakeEpisode(40, 160, 120, 2);
  std::fill(in.images.begin(), in.images.end(), std::uint8_t(90));  // a flat image
  const std::string path = Path("flat.hdf5");
  WriteDemo(path, in);
  EXPECT_LT(fs::file_size(path), in.images.size() / 10);
  EXPECT_EQ(ReadDemo(path).images, in.images);
}

TEST_F(DemoDatasetTest, WritesWhatActsReferenceLoaderReads) {
  DemoEpisode in = MakeEpisode(6, 4, 3, 5);
  const std::string path = Path("act.hdf5");
  WriteDemo(path, in);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  // root.attrs['sim']: h5py's bool (enum of int8, FALSE = 0, TRUE = 1), true.
  const hid_t a = H5Aopen(f, "sim", H5P_DEFAULT);
  ASSERT_GE(a, 0);
  const hid_t type = H5Aget_type(a);
  EXPECT_EQ(H5Tget_class(type), H5T_ENUM);
  EXPECT_EQ(H5Tget_size(type), 1u);
  EXPECT_EQ(H5Tget_nmembers(type), 2);
  std::int8_t v = -1;
  ASSERT_GE(H5Aread(a, type, &v), 0);
  EXPECT_EQ(v, 1);
  H5Tclose(type);
  H5Aclose(a);
  // /observations/qvel: float32 [T, 4], the velocity columns of qpos.
  const hid_t d = H5Dopen2(f, "/observations/qvel", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const hid_t dtype = H5Dget_type(d);
  EXPECT_GT(H5Tequal(dtype, H5T_IEEE_F32LE), 0);
  const hid_t space = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 2);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], 6u);
  EXPECT_EQ(dims[1], 4u);
  std::vector<float> qvel(6 * 4);
  ASSERT_GE(H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, qvel.data()), 0);
  for (int t = 0; t < 6; ++t)
    for (int k = 0; k < 4; ++k)
      EXPECT_EQ(qvel[std::size_t(t) * 4 + k], in.qpos[std::size_t(t) * 11 + kDemoQvelColumns[k]])
          << t << ", " << k;
  EXPECT_EQ(qvel, DemoQvel(in));
  H5Sclose(space);
  H5Tclose(dtype);
  H5Dclose(d);
  H5Fclose(f);
  EXPECT_TRUE(ReadDemo(path).sim);
  // Real-machine demonstrations: sim = false round-trips.
  in.sim = false;
  WriteDemo(path, in);
  EXPECT_FALSE(ReadDemo(path).sim);
}

// --- ReadDemo: every validation ----------------------------------------------------------------

TEST_F(DemoDatasetTest, MissingOrNonHdf5File) {
  ExpectReadError(Path("none.hdf5"), "episode file", "not found");
  std::ofstream(Path("text.hdf5")) << "not an HDF5 file\n";
  ExpectReadError(Path("text.hdf5"), "HDF5 file");
}

TEST_F(DemoDatasetTest, SchemaAttribute) {
  ExpectReadError(Damaged([](hid_t f) { DeleteAttr(f, "schema"); }), "attribute schema", "missing");
  ExpectReadError(Damaged([](hid_t f) { SetStringAttr(f, "schema", "autodig_act_demo.v0"); }),
                  "attribute schema", "autodig_act_demo.v0");
  ExpectReadError(Damaged([](hid_t f) { SetNumberAttr(f, "schema", H5T_NATIVE_INT, 1); }),
                  "attribute schema", "string");
}

TEST_F(DemoDatasetTest, CameraAttribute) {
  ExpectReadError(Damaged([](hid_t f) { DeleteAttr(f, "camera"); }), "attribute camera");
  ExpectReadError(Damaged([](hid_t f) { SetStringAttr(f, "camera", ""); }), "attribute camera");
  // A camera whose images are not there.
  ExpectReadError(Damaged([](hid_t f) { SetStringAttr(f, "camera", "wrist"); }),
                  "/observations/images/wrist", "missing");
}

TEST_F(DemoDatasetTest, NumericAttributes) {
  ExpectReadError(Damaged([](hid_t f) { DeleteAttr(f, "control_period_s"); }),
                  "attribute control_period_s", "missing");
  ExpectReadError(
      Damaged([](hid_t f) { SetNumberAttr(f, "control_period_s", H5T_NATIVE_DOUBLE, 0.0); }),
      "attribute control_period_s", "> 0");
  ExpectReadError(Damaged([](hid_t f) {
                    SetNumberAttr(f, "control_period_s", H5T_NATIVE_DOUBLE,
                                  std::numeric_limits<double>::quiet_NaN());
                  }),
                  "attribute control_period_s", "finite");
  ExpectReadError(Damaged([](hid_t f) { SetStringAttr(f, "control_period_s", "0.05"); }),
                  "attribute control_period_s", "number");
  for (const char* name : {"target_x", "target_y", "surface_z", "payload_kg", "seed"})
    ExpectReadError(Damaged([&](hid_t f) { DeleteAttr(f, name); }),
                    std::string("attribute ") + name, "missing");
  ExpectReadError(Damaged([](hid_t f) {
                    SetNumberAttr(f, "payload_kg", H5T_NATIVE_DOUBLE,
                                  std::numeric_limits<double>::infinity());
                  }),
                  "attribute payload_kg", "finite");
  ExpectReadError(Damaged([](hid_t f) { SetNumberAttr(f, "seed", H5T_NATIVE_DOUBLE, 1.5); }),
                  "attribute seed", "integer");
  ExpectReadError(Damaged([](hid_t f) { SetNumberAttr(f, "seed", H5T_NATIVE_INT, -3); }),
                  "attribute seed", "non-negative");
  // An array where a scalar belongs.
  ExpectReadError(Damaged([](hid_t f) {
                    DeleteAttr(f, "target_x");
                    const hsize_t two = 2;
                    const hid_t space = H5Screate_simple(1, &two, nullptr);
                    const hid_t a = H5Acreate2(f, "target_x", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT,
                                               H5P_DEFAULT);
                    const double v[2] = {1, 2};
                    H5Awrite(a, H5T_NATIVE_DOUBLE, v);
                    H5Aclose(a);
                    H5Sclose(space);
                  }),
                  "attribute target_x", "scalar");
}

TEST_F(DemoDatasetTest, Groups) {
  ExpectReadError(Damaged([](hid_t f) { H5Ldelete(f, "/observations", H5P_DEFAULT); }),
                  "/observations", "group");
  ExpectReadError(Damaged([](hid_t f) { H5Ldelete(f, "/observations/images", H5P_DEFAULT); }),
                  "/observations/images", "group");
}

TEST_F(DemoDatasetTest, ImageDataset) {
  const char* img = "/observations/images/front";
  ExpectReadError(Damaged([&](hid_t f) { H5Ldelete(f, img, H5P_DEFAULT); }), img, "missing");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_FLOAT, {5, 6, 8, 3}, 0);
                  }),
                  img, "uint8");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_UINT16, {5, 6, 8, 3}, 0);
                  }),
                  img, "uint8");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_INT8, {5, 6, 8, 3}, 0);
                  }),
                  img, "uint8");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_UINT8, {5, 6, 24}, 0);
                  }),
                  img, "rank 4");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_UINT8, {5, 6, 8, 4}, 0);
                  }),
                  img, "[5, 6, 8, 4]");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_UINT8, {4, 6, 8, 3}, 0);
                  }),
                  img, "T of /action");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, img, H5T_NATIVE_UINT8, {5, 0, 8, 3}, 0);
                  }),
                  img, "[5, 0, 8, 3]");
  // A group where the dataset belongs.
  ExpectReadError(Damaged([&](hid_t f) {
                    H5Ldelete(f, img, H5P_DEFAULT);
                    H5Gclose(H5Gcreate2(f, img, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
                  }),
                  img, "not a dataset");
}

// Found by fuzz/demo_hdf5_fuzz (a hand-built 2-kB episode): a chunked dataset whose chunks were
// never written reads as fill values, so a tiny file declaring [T, 32768, 32768, 3] images made
// ReadDemo allocate T x 3 GB (out of memory, or std::bad_alloc for a large T). The bytes a
// shape promises must be stored in the file.
TEST_F(DemoDatasetTest, ShapesBeyondTheStoredDataAreRefusedBeforeAllocating) {
  const char* img = "/observations/images/front";
  const std::string path = Damaged([&](hid_t f) {
    ASSERT_GE(H5Ldelete(f, img, H5P_DEFAULT), 0);
    const hsize_t dims[4] = {5, 32768, 32768, 3}, chunk[4] = {1, 64, 64, 3};
    const hid_t space = H5Screate_simple(4, dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 4, chunk);
    const hid_t ds =
        H5Dcreate2(f, img, H5T_STD_U8LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);  // no data
    ASSERT_GE(ds, 0);
    H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(space);
  });
  ExpectReadError(path, img, "stores only");
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    ReadDemoFromMemory(bytes, "mem.hdf5");
    ADD_FAILURE() << "ReadDemoFromMemory accepted the file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("mem.hdf5: /observations/images/front"), std::string::npos)
        << e.what();
  }
}

TEST_F(DemoDatasetTest, QposDataset) {
  const char* q = "/observations/qpos";
  ExpectReadError(Damaged([&](hid_t f) { H5Ldelete(f, q, H5P_DEFAULT); }), q, "missing");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, q, H5T_NATIVE_INT, {5, 11}, 0);
                  }),
                  q, "float");
  ExpectReadError(Damaged([&](hid_t f) { ReplaceDataset(f, q, H5T_NATIVE_FLOAT, {55}, 0); }), q,
                  "rank 2");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, q, H5T_NATIVE_FLOAT, {5, 10}, 0);
                  }),
                  q, "[5, 10]");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, q, H5T_NATIVE_FLOAT, {6, 11}, 0);
                  }),
                  q, "[6, 11]");
  ExpectReadError(
      Damaged([&](hid_t f) { PokeFloat(f, q, 3, 7, std::numeric_limits<float>::quiet_NaN()); }), q,
      "[3, 7]");
  // float64 is converted, not refused (qvel, the velocity columns of qpos, alike).
  const std::string ok = Damaged([&](hid_t f) {
    ReplaceDataset(f, q, H5T_NATIVE_DOUBLE, {5, 11}, 0.25);
    ReplaceDataset(f, "/observations/qvel", H5T_NATIVE_DOUBLE, {5, 4}, 0.25);
  });
  EXPECT_EQ(ReadDemo(ok).qpos_at(4)[10], 0.25f);
}

TEST_F(DemoDatasetTest, ActionDataset) {
  const char* a = "/action";
  ExpectReadError(Damaged([&](hid_t f) { H5Ldelete(f, a, H5P_DEFAULT); }), a, "missing");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, a, H5T_NATIVE_UINT8, {5, 4}, 0);
                  }),
                  a, "float");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, a, H5T_NATIVE_FLOAT, {5, 4, 1}, 0);
                  }),
                  a, "rank 2");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, a, H5T_NATIVE_FLOAT, {5, 3}, 0);
                  }),
                  a, "[5, 3]");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, a, H5T_NATIVE_FLOAT, {0, 4}, 0);
                  }),
                  a, "at least one step");
  ExpectReadError(Damaged([&](hid_t f) { PokeFloat(f, a, 2, 1, 1.5f); }), a, "[-1, 1]");
  ExpectReadError(Damaged([&](hid_t f) { PokeFloat(f, a, 4, 3, -1.0001f); }), a, "[4, 3]");
  ExpectReadError(
      Damaged([&](hid_t f) { PokeFloat(f, a, 0, 0, std::numeric_limits<float>::infinity()); }), a,
      "finite");
}

TEST_F(DemoDatasetTest, QvelDatasetAndSimAttribute) {
  const char* v = "/observations/qvel";
  // Files from before qvel and sim: read, as simulated demonstrations.
  const std::string old = Damaged([&](hid_t f) {
    H5Ldelete(f, v, H5P_DEFAULT);
    DeleteAttr(f, "sim");
  });
  const DemoEpisode e = ReadDemo(old);
  EXPECT_TRUE(e.sim);
  EXPECT_TRUE(e.lacks_act_fields);
  EXPECT_EQ(e.qpos, MakeEpisode(5, 8, 6, 3).qpos);
  // Written again (as `record demos` does on resume): qvel and sim are there.
  WriteDemo(old, e);
  const DemoEpisode again = ReadDemo(old);
  EXPECT_FALSE(again.lacks_act_fields);
  EXPECT_EQ(again.qpos, e.qpos);
  EXPECT_EQ(again.images, e.images);
  EXPECT_FALSE(ReadDemo(Damaged([](hid_t) {})).lacks_act_fields);
  EXPECT_TRUE(ReadDemo(Damaged([](hid_t f) { DeleteAttr(f, "sim"); })).lacks_act_fields);
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, v, H5T_NATIVE_INT, {5, 4}, 0);
                  }),
                  v, "float");
  ExpectReadError(Damaged([&](hid_t f) { ReplaceDataset(f, v, H5T_NATIVE_FLOAT, {20}, 0); }), v,
                  "rank 2");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, v, H5T_NATIVE_FLOAT, {5, 3}, 0);
                  }),
                  v, "[5, 3]");
  ExpectReadError(Damaged([&](hid_t f) {
                    ReplaceDataset(f, v, H5T_NATIVE_FLOAT, {4, 4}, 0);
                  }),
                  v, "T of /action");
  // Values that are not qpos's velocity columns.
  ExpectReadError(Damaged([&](hid_t f) { PokeFloat(f, v, 2, 3, 0.5f); }), v, "qpos column 10");
  // sim: a boolean, or an integer 0 or 1.
  EXPECT_FALSE(ReadDemo(Damaged([](hid_t f) { SetNumberAttr(f, "sim", H5T_NATIVE_INT, 0); })).sim);
  EXPECT_TRUE(ReadDemo(Damaged([](hid_t f) { SetNumberAttr(f, "sim", H5T_NATIVE_UINT8, 1); })).sim);
  ExpectReadError(Damaged([](hid_t f) { SetNumberAttr(f, "sim", H5T_NATIVE_INT, 2); }),
                  "attribute sim", "boolean");
  ExpectReadError(Damaged([](hid_t f) { SetStringAttr(f, "sim", "True"); }), "attribute sim",
                  "boolean");
}

// --- damaged bytes: truncated and corrupted files -----------------------------------------------

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

bool SameEpisode(const DemoEpisode& a, const DemoEpisode& b) {
  return a.width == b.width && a.height == b.height && a.camera == b.camera &&
         a.control_period_s == b.control_period_s && a.images == b.images && a.qpos == b.qpos &&
         a.actions == b.actions && a.sim == b.sim && a.target_x == b.target_x &&
         a.target_y == b.target_y && a.surface_z == b.surface_z && a.payload_kg == b.payload_kg &&
         a.seed == b.seed;
}

TEST_F(DemoDatasetTest, TruncatedFileIsRefusedNamingTheFile) {
  const DemoEpisode in = MakeEpisode(5, 8, 6, 3);
  const std::string good = Path("good.hdf5");
  WriteDemo(good, in);
  const std::string bytes = FileBytes(good);
  const std::string path = Path(DemoFileName(0));
  // Every length short of the whole file: the message names the file and says "truncated".
  int refused = 0;
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    WriteBytes(path, bytes.substr(0, cut));
    try {
      ReadDemo(path);
      ADD_FAILURE() << "ReadDemo accepted the file cut to " << cut << " of " << bytes.size()
                    << " bytes";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find("truncated"), std::string::npos) << "cut " << cut << ": " << msg;
      if (cut == 0 || cut == 40 || cut == bytes.size() / 2 || cut + 1 == bytes.size())
        std::printf("cut to %zu of %zu bytes: %s\n", cut, bytes.size(), msg.c_str());
      ++refused;
    }
  }
  EXPECT_EQ(refused, int(bytes.size()));
  WriteBytes(path, bytes);
  EXPECT_TRUE(SameEpisode(ReadDemo(path), in));
}

TEST_F(DemoDatasetTest, CorruptedBytesAreRefusedOrHarmless) {
  // Every byte of the file, flipped: either ReadDemo refuses the file with a message naming it,
  // or the byte was not part of the episode (unused space) and every value reads back intact.
  // Never a crash or a hang, never a silently different episode. (libhdf5 1.10.8 leaks a
  // little memory on a failed metadata checksum and says "HDF5: infinite loop closing library"
  // at exit after this test; the test's result is not affected.)
  const DemoEpisode in = MakeEpisode(5, 8, 6, 3);
  const std::string good = Path("good.hdf5");
  WriteDemo(good, in);
  const std::string bytes = FileBytes(good);
  const std::string path = Path(DemoFileName(0));
  int refused = 0, intact = 0;
  std::map<std::string, int> problems;  // message without the path -> count (printed)
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string damaged = bytes;
    damaged[i] = char(damaged[i] ^ 0xA5);
    WriteBytes(path, damaged);
    try {
      const DemoEpisode out = ReadDemo(path);
      EXPECT_TRUE(SameEpisode(out, in)) << "byte " << i << " changed the episode silently";
      ++intact;
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      ASSERT_EQ(msg.rfind(path + ": ", 0), 0u) << "byte " << i << ": " << msg;
      ++problems[msg.substr(path.size() + 2)];
      ++refused;
    }
  }
  std::printf("%d of %zu flipped bytes refused, %d harmless (unused bytes); messages:\n", refused,
              bytes.size(), intact);
  for (const auto& [msg, n] : problems) std::printf("  %5d x  %s\n", n, msg.c_str());
  // The rest is unused space in libhdf5's metadata blocks (about 30 % of this small file).
  EXPECT_GT(refused, int(bytes.size()) / 2);
  // No handle stays open after a refused file.
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

// --- WriteDemo: input checks and atomicity ---------------------------------------------------

TEST_F(DemoDatasetTest, WriteRejectsInconsistentEpisodes) {
  auto expect = [&](DemoEpisode e, const std::string& field) {
    const std::string path = Path("bad.hdf5");
    try {
      WriteDemo(path, e);
      ADD_FAILURE() << "WriteDemo accepted a bad " << field;
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(field), std::string::npos) << ex.what();
    }
    EXPECT_FALSE(fs::exists(path));
  };
  const DemoEpisode good = MakeEpisode(4, 5, 3, 9);
  DemoEpisode e = good;
  e.qpos.pop_back();
  expect(e, "qpos");
  e = good;
  e.images.resize(e.images.size() - 3);
  expect(e, "images");
  e = good;
  e.actions.pop_back();
  expect(e, "actions");
  e = good;
  e.actions.clear();
  e.qpos.clear();
  e.images.clear();
  expect(e, "actions");
  e = good;
  e.actions[7] = 1.01f;
  expect(e, "actions");
  e = good;
  e.actions[2] = std::numeric_limits<float>::quiet_NaN();
  expect(e, "actions");
  e = good;
  e.qpos[12] = std::numeric_limits<float>::infinity();
  expect(e, "qpos");
  e = good;
  e.width = 0;
  expect(e, "width");
  e = good;
  e.camera = "a/b";
  expect(e, "camera");
  e = good;
  e.control_period_s = -0.05;
  expect(e, "control_period_s");
  e = good;
  e.payload_kg = std::nan("");
  expect(e, "payload_kg");
}

TEST_F(DemoDatasetTest, WriteIsAtomic) {
  const std::string path = Path(DemoFileName(0));
  const DemoEpisode first = MakeEpisode(3, 4, 4, 1);
  WriteDemo(path, first);
  // No temp file stays beside the episode.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    ++files;
    EXPECT_EQ(entry.path().filename().string(), DemoFileName(0));
  }
  EXPECT_EQ(files, 1);
  // A rejected episode leaves the earlier file intact.
  DemoEpisode bad = MakeEpisode(3, 4, 4, 2);
  bad.actions[0] = 2.0f;
  EXPECT_THROW(WriteDemo(path, bad), std::invalid_argument);
  EXPECT_EQ(ReadDemo(path).images, first.images);
  // Overwriting replaces the whole file.
  const DemoEpisode second = MakeEpisode(6, 4, 4, 3);
  WriteDemo(path, second);
  EXPECT_EQ(ReadDemo(path).steps(), 6);
  // A rename that fails (the target is a non-empty folder) leaves that folder and no temp file.
  const fs::path blocker = dir_ / "blocked.hdf5";
  fs::create_directories(blocker / "inside");
  try {
    WriteDemo(blocker.string(), second);
    ADD_FAILURE() << "WriteDemo renamed onto a folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(blocker.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(blocker / "inside"));
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  // A folder that does not exist: an error naming the path, nothing created.
  const std::string nowhere = (dir_ / "missing" / "episode_000000.hdf5").string();
  try {
    WriteDemo(nowhere, second);
    ADD_FAILURE() << "WriteDemo wrote into a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

// --- names and listing -------------------------------------------------------------------------

TEST_F(DemoDatasetTest, NamesAndListing) {
  EXPECT_EQ(DemoFileName(42), "episode_000042.hdf5");
  EXPECT_EQ(DemoIndexOf("episode_000042.hdf5"), 42);
  EXPECT_EQ(DemoIndexOf("episode_999999.hdf5"), 999999);
  EXPECT_EQ(DemoIndexOf("episode_000042.hdf5.tmp.123"), -1);
  EXPECT_EQ(DemoIndexOf("episode_42.hdf5"), -1);
  EXPECT_EQ(DemoIndexOf("episode_00004x.hdf5"), -1);
  EXPECT_EQ(DemoIndexOf("Episode_000042.hdf5"), -1);
  EXPECT_THROW(DemoFileName(-1), std::invalid_argument);
  EXPECT_THROW(DemoFileName(1000000), std::invalid_argument);

  const DemoEpisode e = MakeEpisode(1, 2, 2, 1);
  for (int k : {7, 0, 12}) WriteDemo(Path(DemoFileName(k)), e);
  std::ofstream(Path("episode_000003.hdf5.tmp.99")) << "partial";
  std::ofstream(Path("notes.txt")) << "x";
  fs::create_directories(dir_ / "episode_000004.hdf5");  // a folder is not an episode
  const std::vector<std::string> got = ListDemos(dir_.string());
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(fs::path(got[0]).filename(), DemoFileName(0));
  EXPECT_EQ(fs::path(got[1]).filename(), DemoFileName(7));
  EXPECT_EQ(fs::path(got[2]).filename(), DemoFileName(12));
  EXPECT_THROW(ListDemos(Path("no_such_folder")), std::runtime_error);
}

}  // namespace
}  // namespace autodig::training
