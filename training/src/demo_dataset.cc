#include "autodig/training/demo_dataset.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <utility>

namespace autodig::training {
namespace {

constexpr const char* kQposPath = "/observations/qpos";
constexpr const char* kQvelPath = "/observations/qvel";
constexpr const char* kActionPath = "/action";
constexpr const char* kImagesGroup = "/observations/images";
constexpr int kGzipLevel = 4;

// libhdf5 (serial) is not thread-safe: every entry point holds this.
std::mutex& Hdf5Mutex() {
  static std::mutex m;
  return m;
}

// Silences libhdf5's own error-stack printing while held (errors are reported by exceptions).
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// What the last failed libhdf5 call found, the innermost two messages of its error stack
// (e.g. "truncated file: eof = ..." or "incorrect metadata checksum after all read attempts"),
// as " (HDF5: ...)"; "" when the stack is empty (the failure was ours, not libhdf5's).
herr_t CollectHdf5Error(unsigned /*n*/, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::vector<std::string>*>(data);
  if (err->desc && *err->desc && out->size() < 2 &&
      std::find(out->begin(), out->end(), err->desc) == out->end())
    out->push_back(err->desc);
  return 0;
}

std::string Hdf5Detail() {
  std::vector<std::string> messages;
  if (H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, CollectHdf5Error, &messages) < 0 || messages.empty())
    return "";
  std::string s = " (HDF5: " + messages[0];
  for (std::size_t i = 1; i < messages.size(); ++i) s += "; " + messages[i];
  return s + ")";
}

// One HDF5 identifier, closed by its own close function.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() { Reset(); }
  Id(Id&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      Reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      close_ = o.close_;
    }
    return *this;
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  // Closes now and reports whether the close succeeded (a file's close flushes it).
  bool Close() {
    if (id_ < 0) return true;
    const herr_t r = close_(id_);
    id_ = H5I_INVALID_HID;
    return r >= 0;
  }

 private:
  void Reset() {
    if (id_ >= 0) close_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

std::string ShapeString(const std::vector<hsize_t>& dims) {
  std::string s = "[";
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(dims[i]);
  }
  return s + "]";
}

// ---------------------------------------------------------------------------------------------
// Writing

void CheckEpisode(const DemoEpisode& e) {
  auto bad = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("WriteDemo: " + field + ": " + what);
  };
  if (e.width <= 0 || e.height <= 0)
    bad("width/height", "expected positive image size, got " + std::to_string(e.width) + " x " +
                            std::to_string(e.height));
  if (e.camera.empty() || e.camera.find('/') != std::string::npos || e.camera == "." ||
      e.camera == "..")
    bad("camera", "expected a non-empty name without '/', got '" + e.camera + "'");
  if (!(std::isfinite(e.control_period_s) && e.control_period_s > 0))
    bad("control_period_s",
        "expected a finite value > 0, got " + std::to_string(e.control_period_s));
  if (e.actions.size() % kDemoActionDim != 0)
    bad("actions", "expected a multiple of " + std::to_string(kDemoActionDim) + " values, got " +
                       std::to_string(e.actions.size()));
  const std::size_t t = std::size_t(e.steps());
  if (t == 0) bad("actions", "expected at least one step, got none");
  if (e.qpos.size() != t * kDemoProprioDim)
    bad("qpos", "expected steps x " + std::to_string(kDemoProprioDim) + " = " +
                    std::to_string(t * kDemoProprioDim) + " values, got " +
                    std::to_string(e.qpos.size()));
  const std::size_t frame = std::size_t(e.width) * std::size_t(e.height) * 3;
  if (e.images.size() != t * frame)
    bad("images", "expected steps x height x width x 3 = " + std::to_string(t * frame) +
                      " bytes, got " + std::to_string(e.images.size()));
  for (std::size_t i = 0; i < e.qpos.size(); ++i)
    if (!std::isfinite(e.qpos[i]))
      bad("qpos", "expected finite values, got " + std::to_string(e.qpos[i]) + " at step " +
                      std::to_string(i / kDemoProprioDim) + ", column " +
                      std::to_string(i % kDemoProprioDim));
  for (std::size_t i = 0; i < e.actions.size(); ++i)
    if (!(std::isfinite(e.actions[i]) && std::abs(e.actions[i]) <= 1.0f))
      bad("actions", "expected finite values in [-1, 1], got " + std::to_string(e.actions[i]) +
                         " at step " + std::to_string(i / kDemoActionDim) + ", axis " +
                         std::to_string(i % kDemoActionDim));
  const std::pair<const char*, double> meta[] = {{"target_x", e.target_x},
                                                 {"target_y", e.target_y},
                                                 {"surface_z", e.surface_z},
                                                 {"payload_kg", e.payload_kg}};
  for (const auto& [name, v] : meta)
    if (!std::isfinite(v)) bad(name, "expected a finite value");
}

// h5py's boolean type: enum of int8 {FALSE = 0, TRUE = 1}; H5I_INVALID_HID on failure.
hid_t BoolType() {
  const hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
  if (t < 0) return t;
  const std::int8_t f = 0, v = 1;
  if (H5Tenum_insert(t, "FALSE", &f) < 0 || H5Tenum_insert(t, "TRUE", &v) < 0) {
    H5Tclose(t);
    return H5I_INVALID_HID;
  }
  return t;
}

struct Writer {
  std::string path;  // the final path (for messages)
  void Check(bool ok, const std::string& what) const {
    if (!ok) {
      const std::string detail = Hdf5Detail();
      throw std::runtime_error(path + ": cannot write " + what +
                               (detail.empty() ? " (HDF5 error)" : detail));
    }
  }
  void Check(herr_t r, const std::string& what) const { Check(r >= 0, what); }

  Id Group(hid_t parent, const char* name) const {
    Id g(H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    Check(g.ok(), std::string("group ") + name);
    return g;
  }

  // Chunked (one chunk per frame for images, one for the whole dataset otherwise) so that
  // every chunk carries a Fletcher-32 checksum: a damaged value is a read error, not a number.
  void Dataset(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims,
               hid_t file_type, hid_t mem_type, const void* data, bool frames) const {
    Id space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
    Check(space.ok(), name + " dataspace");
    Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    Check(dcpl.ok(), name + " properties");
    std::vector<hsize_t> chunk = dims;
    if (frames) chunk[0] = 1;
    Check(H5Pset_chunk(dcpl.get(), int(chunk.size()), chunk.data()), name + " chunking");
    if (frames && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0)
      Check(H5Pset_deflate(dcpl.get(), kGzipLevel), name + " compression");
    Check(H5Pset_fletcher32(dcpl.get()), name + " checksum");
    Id ds(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(),
                     H5P_DEFAULT),
          H5Dclose);
    Check(ds.ok(), "dataset " + name);
    Check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "dataset " + name);
  }

  void Scalar(hid_t obj, const char* name, hid_t file_type, hid_t mem_type,
              const void* value) const {
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    Check(space.ok(), std::string("attribute ") + name);
    Id attr(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    Check(attr.ok(), std::string("attribute ") + name);
    Check(H5Awrite(attr.get(), mem_type, value), std::string("attribute ") + name);
  }

  // A boolean as h5py stores numpy.bool_ (an enum of int8, FALSE = 0, TRUE = 1): h5py reads it
  // back as numpy.bool_, as ACT's recorder writes root.attrs['sim'].
  void Bool(hid_t obj, const char* name, bool value) const {
    Id type(BoolType(), H5Tclose);
    Check(type.ok(), std::string("attribute ") + name);
    const std::int8_t v = value ? 1 : 0;
    Scalar(obj, name, type.get(), type.get(), &v);
  }

  // Fixed-length, NUL-terminated UTF-8 string (h5py reads it as bytes). Not variable-length:
  // those live in the global heap, which has no checksum, and libhdf5 1.10 can loop forever
  // on a damaged global heap; a fixed-length value sits in the checksummed object header.
  void String(hid_t obj, const char* name, const std::string& value) const {
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    Check(type.ok(), std::string("attribute ") + name);
    Check(H5Tset_size(type.get(), value.size() + 1), std::string("attribute ") + name);
    Check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), std::string("attribute ") + name);
    Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), std::string("attribute ") + name);
    Scalar(obj, name, type.get(), type.get(), value.c_str());
  }
};

void FsyncFile(const std::string& path, const std::string& shown) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0)
    throw std::runtime_error(shown + ": cannot reopen temp file to sync (" + std::strerror(errno) +
                             ")");
  const int r = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (r != 0) throw std::runtime_error(shown + ": fsync failed (" + std::strerror(e) + ")");
}

// ---------------------------------------------------------------------------------------------
// Reading

struct Reader {
  std::string path;
  hid_t file = H5I_INVALID_HID;

  // Throws "<path>: <where>: <what>", with libhdf5's own finding when a libhdf5 call failed.
  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw std::runtime_error(path + ": " + where + ": " + what + Hdf5Detail());
  }

  // Whether the root group has attribute `name`; a lookup that fails is a damaged file.
  bool HasAttribute(const char* name) const {
    const htri_t exists = H5Aexists(file, name);
    if (exists < 0)
      Fail(std::string("attribute ") + name, "cannot be looked up (file corrupt or truncated)");
    return exists > 0;
  }

  Id Attribute(const char* name) const {
    if (!HasAttribute(name))
      Fail(std::string("attribute ") + name, "expected it on the root group, missing");
    Id a(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
    if (!a.ok()) Fail(std::string("attribute ") + name, "cannot be opened");
    Id space(H5Aget_space(a.get()), H5Sclose);
    if (!space.ok() || H5Sget_simple_extent_npoints(space.get()) != 1)
      Fail(std::string("attribute ") + name, "expected a scalar");
    return a;
  }

  std::string String(const char* name) const {
    Id a = Attribute(name);
    Id type(H5Aget_type(a.get()), H5Tclose);
    if (!type.ok() || H5Tget_class(type.get()) != H5T_STRING)
      Fail(std::string("attribute ") + name, "expected a string");
    if (H5Tis_variable_str(type.get()) > 0) {
      Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem.get(), H5T_VARIABLE);
      H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
      char* p = nullptr;
      if (H5Aread(a.get(), mem.get(), &p) < 0 || !p)
        Fail(std::string("attribute ") + name, "cannot be read as a string");
      std::string s(p);
      Id space(H5Aget_space(a.get()), H5Sclose);
      H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, &p);
      return s;
    }
    const std::size_t n = H5Tget_size(type.get());
    std::string s(n, '\0');
    if (n > 0 && H5Aread(a.get(), type.get(), s.data()) < 0)
      Fail(std::string("attribute ") + name, "cannot be read as a string");
    s.resize(std::strlen(s.c_str()));  // fixed-length strings are NUL- or space-padded
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
  }

  double Number(const char* name) const {
    Id a = Attribute(name);
    Id type(H5Aget_type(a.get()), H5Tclose);
    const H5T_class_t c = type.ok() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
    if (c != H5T_FLOAT && c != H5T_INTEGER)
      Fail(std::string("attribute ") + name, "expected a number");
    double v = 0;
    if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0)
      Fail(std::string("attribute ") + name, "cannot be read as a number");
    if (!std::isfinite(v)) Fail(std::string("attribute ") + name, "expected a finite number");
    return v;
  }

  // h5py's numpy.bool_ (enum of int8 FALSE/TRUE) or an integer 0 or 1 (ACT's `sim`).
  bool Bool(const char* name) const {
    Id a = Attribute(name);
    Id type(H5Aget_type(a.get()), H5Tclose);
    const H5T_class_t c = type.ok() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
    if (c == H5T_ENUM) {
      Id mem(BoolType(), H5Tclose);
      std::int8_t v = 0;
      if (!mem.ok() || H5Aread(a.get(), mem.get(), &v) < 0 || (v != 0 && v != 1))
        Fail(std::string("attribute ") + name, "expected a boolean (enum FALSE/TRUE)");
      return v == 1;
    }
    long long v = 0;
    if (c != H5T_INTEGER || H5Aread(a.get(), H5T_NATIVE_LLONG, &v) < 0 || (v != 0 && v != 1))
      Fail(std::string("attribute ") + name, "expected a boolean (true/false or 0/1)");
    return v == 1;
  }

  std::uint64_t Unsigned(const char* name) const {
    Id a = Attribute(name);
    Id type(H5Aget_type(a.get()), H5Tclose);
    if (!type.ok() || H5Tget_class(type.get()) != H5T_INTEGER)
      Fail(std::string("attribute ") + name, "expected an integer");
    if (H5Tget_sign(type.get()) != H5T_SGN_NONE) {
      long long v = 0;
      if (H5Aread(a.get(), H5T_NATIVE_LLONG, &v) < 0 || v < 0)
        Fail(std::string("attribute ") + name, "expected a non-negative integer");
      return std::uint64_t(v);
    }
    std::uint64_t v = 0;
    if (H5Aread(a.get(), H5T_NATIVE_UINT64, &v) < 0)
      Fail(std::string("attribute ") + name, "cannot be read as an unsigned integer");
    return v;
  }

  // Opens `name`, checks its element class (and for uint8 images the size and sign) and rank,
  // and returns its dimensions.
  Id Open(const std::string& name, H5T_class_t cls, bool uint8, int rank,
          std::vector<hsize_t>* dims) const {
    const std::string expected_type = uint8 ? "uint8" : "float";
    if (!Exists(name)) Fail(name, "expected a " + expected_type + " dataset, missing");
    Id ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.ok())
      Fail(name, "expected a " + expected_type +
                     " dataset, cannot open it (not a dataset, or the file is damaged)");
    Id type(H5Dget_type(ds.get()), H5Tclose);
    bool type_ok = type.ok() && H5Tget_class(type.get()) == cls;
    if (type_ok && uint8)
      type_ok = H5Tget_size(type.get()) == 1 && H5Tget_sign(type.get()) == H5T_SGN_NONE;
    if (!type_ok) Fail(name, "expected " + expected_type + " elements");
    Id space(H5Dget_space(ds.get()), H5Sclose);
    if (!space.ok()) Fail(name, "cannot read its shape (file corrupt or truncated)");
    const int r = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (r != rank)
      Fail(name, "expected rank " + std::to_string(rank) + ", got " + std::to_string(r));
    dims->assign(std::size_t(rank), 0);
    H5Sget_simple_extent_dims(space.get(), dims->data(), nullptr);
    return ds;
  }

  // Whether `name` (an absolute path) exists; a lookup that fails is a damaged file. Checks
  // each parent first, as H5Lexists requires.
  bool Exists(const std::string& name) const {
    for (std::size_t slash = name.find('/', 1);; slash = name.find('/', slash + 1)) {
      const std::string prefix = name.substr(0, slash);
      const htri_t r = H5Lexists(file, prefix.c_str(), H5P_DEFAULT);
      if (r < 0) Fail(prefix, "cannot be looked up (file corrupt or truncated)");
      if (r == 0) return false;
      if (slash == std::string::npos) return true;
    }
  }
};

}  // namespace

void WriteDemo(const std::string& path, const DemoEpisode& e) {
  CheckEpisode(e);
  std::lock_guard<std::mutex> lock(Hdf5Mutex());
  QuietHdf5 quiet;
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const Writer w{path};
  try {
    // The HDF5 1.10 file format: checksums on all metadata (superblock, object headers, chunk
    // indexes), so that a damaged file is refused on reading; readable by HDF5 >= 1.10 (any
    // h5py built on it, as Debian 12's and the PyPI wheels are).
    Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    w.Check(fapl.ok(), "file (access properties)");
    w.Check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110),
            "file (format version bounds)");
    Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
    if (!file.ok()) {
      const std::string detail = Hdf5Detail();
      throw std::runtime_error(path + ": cannot create temp file " + tmp +
                               (detail.empty() ? " (HDF5 error)" : detail));
    }
    const hsize_t t = hsize_t(e.steps());
    {
      Id obs = w.Group(file.get(), "observations");
      Id images = w.Group(obs.get(), "images");
      w.Dataset(images.get(), e.camera, {t, hsize_t(e.height), hsize_t(e.width), 3}, H5T_STD_U8LE,
                H5T_NATIVE_UINT8, e.images.data(), /*chunk_frames=*/true);
      w.Dataset(obs.get(), "qpos", {t, hsize_t(kDemoProprioDim)}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                e.qpos.data(), false);
      const std::vector<float> qvel = DemoQvel(e);
      w.Dataset(obs.get(), "qvel", {t, hsize_t(kDemoQvelDim)}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                qvel.data(), false);
    }
    w.Dataset(file.get(), "action", {t, hsize_t(kDemoActionDim)}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
              e.actions.data(), false);
    w.Bool(file.get(), "sim", e.sim);
    w.String(file.get(), "schema", kDemoSchema);
    w.String(file.get(), "camera", e.camera);
    const std::pair<const char*, double> numbers[] = {{"control_period_s", e.control_period_s},
                                                      {"target_x", e.target_x},
                                                      {"target_y", e.target_y},
                                                      {"surface_z", e.surface_z},
                                                      {"payload_kg", e.payload_kg}};
    for (const auto& [name, v] : numbers)
      w.Scalar(file.get(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
    w.Scalar(file.get(), "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, &e.seed);
    w.Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "file (flush)");
    w.Check(file.Close(), "file (close)");
    FsyncFile(tmp, path);
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec)
      throw std::runtime_error(path + ": rename from " + tmp + " failed (" + ec.message() + ")");
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

namespace {

// Reads and validates the episode in an opened file (ReadDemo, ReadDemoFromMemory).
DemoEpisode ReadOpenDemo(const Reader& r) {
  const std::string schema = r.String("schema");
  if (schema != kDemoSchema)
    r.Fail("attribute schema",
           std::string("expected \"") + kDemoSchema + "\", got \"" + schema + "\"");
  DemoEpisode e;
  e.camera = r.String("camera");
  if (e.camera.empty() || e.camera.find('/') != std::string::npos)
    r.Fail("attribute camera", "expected a camera name, got \"" + e.camera + "\"");
  e.control_period_s = r.Number("control_period_s");
  if (!(e.control_period_s > 0))
    r.Fail("attribute control_period_s",
           "expected a value > 0, got " + std::to_string(e.control_period_s));
  e.target_x = r.Number("target_x");
  e.target_y = r.Number("target_y");
  e.surface_z = r.Number("surface_z");
  e.payload_kg = r.Number("payload_kg");
  e.seed = r.Unsigned("seed");
  // Files written before the `sim` attribute and /observations/qvel existed were all simulated.
  const bool has_sim = r.HasAttribute("sim");
  e.sim = has_sim ? r.Bool("sim") : true;

  if (!r.Exists("/observations")) r.Fail("/observations", "expected a group, missing");
  if (!r.Exists(kImagesGroup)) r.Fail(kImagesGroup, "expected a group, missing");
  const std::string image_path = std::string(kImagesGroup) + "/" + e.camera;
  std::vector<hsize_t> idims, qdims, adims;
  Id images = r.Open(image_path, H5T_INTEGER, true, 4, &idims);
  Id qpos = r.Open(kQposPath, H5T_FLOAT, false, 2, &qdims);
  Id action = r.Open(kActionPath, H5T_FLOAT, false, 2, &adims);
  std::vector<hsize_t> vdims;
  Id qvel;  // optional (older files lack it); when present it must be qpos's velocity columns
  if (r.Exists(kQvelPath)) qvel = r.Open(kQvelPath, H5T_FLOAT, false, 2, &vdims);
  e.lacks_act_fields = !has_sim || !qvel.ok();

  if (adims[0] == 0) r.Fail(kActionPath, "expected at least one step, got shape [0, ...]");
  if (adims[1] != hsize_t(kDemoActionDim))
    r.Fail(kActionPath,
           "expected shape [T, " + std::to_string(kDemoActionDim) + "], got " + ShapeString(adims));
  const hsize_t t = adims[0];
  if (qdims[0] != t || qdims[1] != hsize_t(kDemoProprioDim))
    r.Fail(kQposPath, "expected shape [" + std::to_string(t) + ", " +
                          std::to_string(kDemoProprioDim) + "] (T of /action), got " +
                          ShapeString(qdims));
  if (idims[0] != t || idims[1] == 0 || idims[2] == 0 || idims[3] != 3 || idims[1] > 1u << 15 ||
      idims[2] > 1u << 15)
    r.Fail(image_path, "expected shape [" + std::to_string(t) +
                           ", H, W, 3] (T of /action, H and W in 1..32768), got " +
                           ShapeString(idims));
  if (qvel.ok() && (vdims[0] != t || vdims[1] != hsize_t(kDemoQvelDim)))
    r.Fail(kQvelPath, "expected shape [" + std::to_string(t) + ", " + std::to_string(kDemoQvelDim) +
                          "] (T of /action), got " + ShapeString(vdims));
  e.height = int(idims[1]);
  e.width = int(idims[2]);

  // What the shapes promise must be in the file before it is allocated: a dataset's chunks may
  // be absent (read as fill values), so a file of a few kB could otherwise make us allocate
  // gigabytes, and T x H x W x 3 could overflow. Deflate expands at most ~1032:1 (the images
  // are the only compressed dataset).
  const std::uint64_t frame_bytes = idims[1] * idims[2] * 3;  // <= 3 * 2^30
  constexpr std::uint64_t kMaxImageBytes = std::uint64_t(1) << 40;
  if (t > kMaxImageBytes / frame_bytes)
    r.Fail(image_path, "expected at most 2^40 bytes of images, got shape " + ShapeString(idims));
  auto stored = [&](const Id& ds, const std::string& where, std::uint64_t bytes) {
    const std::uint64_t have = H5Dget_storage_size(ds.get());
    if (bytes > 1032 * have + 65536)
      r.Fail(where, "expected the " + std::to_string(bytes) +
                        " bytes its shape needs in the file, it stores only " +
                        std::to_string(have) + " (truncated or damaged)");
  };
  stored(images, image_path, t * frame_bytes);
  stored(qpos, kQposPath, t * kDemoProprioDim * sizeof(float));
  stored(action, kActionPath, t * kDemoActionDim * sizeof(float));
  if (qvel.ok()) stored(qvel, kQvelPath, t * kDemoQvelDim * sizeof(float));

  e.images.resize(std::size_t(t) * idims[1] * idims[2] * 3);
  e.qpos.resize(std::size_t(t) * kDemoProprioDim);
  e.actions.resize(std::size_t(t) * kDemoActionDim);
  if (H5Dread(images.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, e.images.data()) < 0)
    r.Fail(image_path, "cannot read the data (corrupt or unsupported filter)");
  if (H5Dread(qpos.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, e.qpos.data()) < 0)
    r.Fail(kQposPath, "cannot read the data");
  if (H5Dread(action.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, e.actions.data()) < 0)
    r.Fail(kActionPath, "cannot read the data");
  std::vector<float> qvel_values(qvel.ok() ? std::size_t(t) * kDemoQvelDim : 0);
  if (qvel.ok() &&
      H5Dread(qvel.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, qvel_values.data()) < 0)
    r.Fail(kQvelPath, "cannot read the data");

  for (std::size_t i = 0; i < e.qpos.size(); ++i)
    if (!std::isfinite(e.qpos[i]))
      r.Fail(kQposPath, "expected finite values, got " + std::to_string(e.qpos[i]) + " at [" +
                            std::to_string(i / kDemoProprioDim) + ", " +
                            std::to_string(i % kDemoProprioDim) + "]");
  for (std::size_t i = 0; i < e.actions.size(); ++i)
    if (!(std::isfinite(e.actions[i]) && std::abs(e.actions[i]) <= 1.0f))
      r.Fail(kActionPath, "expected finite values in [-1, 1], got " + std::to_string(e.actions[i]) +
                              " at [" + std::to_string(i / kDemoActionDim) + ", " +
                              std::to_string(i % kDemoActionDim) + "]");
  for (std::size_t i = 0; i < qvel_values.size(); ++i) {
    const int step = int(i / kDemoQvelDim), k = int(i % kDemoQvelDim);
    const float want = e.qvel_at(step, k);
    // Exact equality (NaN cannot occur: qpos is finite).
    if (!(qvel_values[i] == want))
      r.Fail(kQvelPath, "expected qpos column " + std::to_string(kDemoQvelColumns[k]) + " (" +
                            std::to_string(want) + ") at [" + std::to_string(step) + ", " +
                            std::to_string(k) + "], got " + std::to_string(qvel_values[i]));
  }
  return e;
}

}  // namespace

DemoEpisode ReadDemo(const std::string& path) {
  std::lock_guard<std::mutex> lock(Hdf5Mutex());
  QuietHdf5 quiet;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + ": expected an episode file, not found");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  const std::string size_text = ec ? std::string("size unknown") : std::to_string(size) + " bytes";
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw std::runtime_error(path + ": expected an HDF5 file, got something else (" + size_text +
                             ", no HDF5 signature: truncated or not an episode)");
  Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok())
    throw std::runtime_error(path + ": expected a readable HDF5 file, cannot open it (" +
                             size_text + "; corrupt or truncated)" + Hdf5Detail());
  return ReadOpenDemo(Reader{path, file.get()});
}

DemoEpisode ReadDemoFromMemory(std::string_view bytes, const std::string& name) {
  std::lock_guard<std::mutex> lock(Hdf5Mutex());
  QuietHdf5 quiet;
  const std::string size_text = std::to_string(bytes.size()) + " bytes";
  // H5Fis_hdf5's test: the superblock signature at offset 0, 512, 1024, 2048, ...
  constexpr std::string_view kSignature("\211HDF\r\n\032\n", 8);
  bool signature = false;
  for (std::size_t at = 0; at + kSignature.size() <= bytes.size() && !signature;
       at = at == 0 ? 512 : 2 * at)
    signature = bytes.substr(at, kSignature.size()) == kSignature;
  if (!signature)
    throw std::runtime_error(name + ": expected an HDF5 file, got something else (" + size_text +
                             ", no HDF5 signature: truncated or not an episode)");
  // The core (memory) driver on a copy of the bytes, no backing store.
  Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!fapl.ok() || H5Pset_fapl_core(fapl.get(), 1 << 16, /*backing_store=*/0) < 0 ||
      H5Pset_file_image(fapl.get(), const_cast<char*>(bytes.data()), bytes.size()) < 0)
    throw std::runtime_error(name + ": cannot set up in-memory HDF5 access" + Hdf5Detail());
  Id file(H5Fopen(name.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  if (!file.ok())
    throw std::runtime_error(name + ": expected a readable HDF5 file, cannot open it (" +
                             size_text + "; corrupt or truncated)" + Hdf5Detail());
  return ReadOpenDemo(Reader{name, file.get()});
}

std::vector<float> DemoQvel(const DemoEpisode& e) {
  std::vector<float> v;
  v.reserve(std::size_t(e.steps()) * kDemoQvelDim);
  for (int t = 0; t < e.steps(); ++t)
    for (int k = 0; k < kDemoQvelDim; ++k) v.push_back(e.qvel_at(t, k));
  return v;
}

std::string DemoFileName(int index) {
  if (index < 0 || index > 999999)
    throw std::invalid_argument("DemoFileName: index expected in 0..999999, got " +
                                std::to_string(index));
  char buf[32];
  std::snprintf(buf, sizeof buf, "episode_%06d.hdf5", index);
  return buf;
}

int DemoIndexOf(const std::string& name) {
  constexpr std::string_view kPrefix = "episode_", kSuffix = ".hdf5";
  if (name.size() != kPrefix.size() + 6 + kSuffix.size()) return -1;
  if (name.compare(0, kPrefix.size(), kPrefix) != 0) return -1;
  if (name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) return -1;
  int index = 0;
  for (std::size_t i = kPrefix.size(); i < kPrefix.size() + 6; ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    index = index * 10 + (name[i] - '0');
  }
  return index;
}

std::vector<std::string> ListDemos(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw std::runtime_error(dir + ": expected a folder of episode files, not a folder");
  std::vector<std::pair<int, std::string>> found;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const int k = DemoIndexOf(entry.path().filename().string());
    if (k >= 0) found.emplace_back(k, entry.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  out.reserve(found.size());
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

}  // namespace autodig::training
