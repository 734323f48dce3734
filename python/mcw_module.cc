// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The `mcw` Python module: the codec of pipeline/mcw.h with numpy arrays in
// and out.
//
//   mcw.encode(frames, faces, ...) -> bytes, or a stats dict when path= is given
//   mcw.open(path_or_bytes)        -> Reader: r[i], r[a:b], r.read(first, count), ...
//   mcw.eval(a, b)                 -> dict of distortion metrics
//   mcw.Error                      a library error (a ValueError), its message
//                                  naming the file and what is wrong
//
// Contracts, here and in the docstrings (help(mcw)):
// - Frames are float32 (F, V, 3) arrays; other float dtypes are converted,
//   non-float dtypes are a TypeError, a wrong shape a ValueError naming it.
// - Dict keys are the names of docs/json.md (mcw.encode/1, mcw.eval/1,
//   mcw.info/1), with None where the JSON has null.
// - Every library failure is a mcw.Error carrying the library's message and
//   its kind in .code ("bad input", "corrupt", "I/O error", ...); argument
//   errors found here are plain ValueError, TypeError or IndexError.
// - The GIL is released while encoding, decoding, opening and evaluating. A
//   Reader may be shared by threads: one call reads it at a time.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/io.h"
#include "io/reader_base.h"  // CheckFinite: the readers' own check and message
#include "pipeline/heap.h"
#include "pipeline/mcw.h"

namespace py = pybind11;

namespace mcw::python {
namespace {

// mcw.Error, made once when the module is imported and kept for the life of
// the process (the module holds a reference too).
PyObject* g_error_type = nullptr;

// Raises mcw.Error(status message) with .code = the status's kind. Needs the GIL.
[[noreturn]] void Raise(const Status& status) {
  py::object type = py::reinterpret_borrow<py::object>(g_error_type);
  py::object error = type(status.ToString());
  error.attr("code") = StatusCodeName(status.code());
  PyErr_SetObject(g_error_type, error.ptr());
  throw py::error_already_set();
}

void Check(const Status& status) {
  if (!status.ok()) Raise(status);
}

template <typename T>
T Take(StatusOr<T> value) {
  if (!value.ok()) Raise(value.status());
  return std::move(value).value();
}

// A double for Python: None where docs/json.md writes null (not finite).
py::object Number(double v) {
  return std::isfinite(v) ? py::object(py::float_(v)) : py::object(py::none());
}

std::string ShapeText(const py::array& a) { return py::repr(a.attr("shape")).cast<std::string>(); }

// A str or os.PathLike as a path string.
std::string PathOf(const py::handle& path) {
  return py::module_::import("os").attr("fspath")(path).cast<std::string>();
}

bool IsPathLike(const py::handle& obj) {
  return py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__");
}

// ---- arrays in -------------------------------------------------------------

// `frames` as the positions of `seq`: an (F, V, 3) array of finite floats,
// F, V >= 1.
void TakeFrames(const py::handle& frames, const char* what, Sequence* seq) {
  py::array a = py::array::ensure(frames);
  if (!a)
    throw py::type_error(std::string(what) + " must be an array of shape (frames, vertices, 3)");
  if (a.dtype().kind() != 'f') {
    throw py::type_error(std::string(what) +
                         " must be float32 (or another float type, converted), not " +
                         py::str(a.dtype()).cast<std::string>());
  }
  if (a.ndim() != 3 || a.shape(2) != 3 || a.shape(0) < 1 || a.shape(1) < 1) {
    throw py::value_error(
        std::string(what) +
        " must have shape (frames, vertices, 3) with frames, vertices >= 1, not " + ShapeText(a));
  }
  constexpr py::ssize_t kMax = std::numeric_limits<uint32_t>::max();
  if (a.shape(0) > kMax || a.shape(1) > kMax) {
    throw py::value_error(std::string(what) + " of shape " + ShapeText(a) +
                          " has more than 2^32-1 frames or vertices");
  }
  auto f32 = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!f32) throw py::error_already_set();
  seq->frame_count = static_cast<uint32_t>(a.shape(0));
  seq->vertex_count = static_cast<uint32_t>(a.shape(1));
  // As every file reader does: a NaN or infinite coordinate (also a float64
  // beyond float32's range) is bad input, named by frame and vertex.
  const std::string name = std::string("<") + what + ">";
  Status finite;
  {
    py::gil_scoped_release nogil;  // f32 holds the array alive
    seq->positions.assign(f32.data(), f32.data() + f32.size());
    finite = CheckFinite(name, 0, seq->vertex_count, seq->positions.data(), seq->frame_count);
  }
  Check(finite);
}

// One vertex index of face `face` (any Python integer, numpy's included).
uint32_t TakeIndex(const py::handle& item, size_t face) {
  PyObject* index = PyNumber_Index(item.ptr());
  if (!index) {
    PyErr_Clear();
    throw py::type_error("faces: face " + std::to_string(face) + " holds " +
                         py::repr(item).cast<std::string>() + ", not a vertex index");
  }
  const long long v = PyLong_AsLongLong(index);
  Py_DECREF(index);
  if (v == -1 && PyErr_Occurred()) PyErr_Clear();
  if (v < 0 || v > static_cast<long long>(std::numeric_limits<uint32_t>::max()) - 1) {
    throw py::value_error("faces: face " + std::to_string(face) + " has vertex index " +
                          py::repr(item).cast<std::string>() + ", out of range");
  }
  return static_cast<uint32_t>(v);
}

// `faces` as a mesh over `vertex_count` vertices: an (T, k) integer array
// (k >= 3), or any sequence of polygons, each a sequence of vertex indices.
// The library checks the result (ValidateMesh): a face of under 3 corners or
// an index >= vertex_count is a mcw.Error.
Mesh TakeFaces(const py::handle& faces, uint32_t vertex_count) {
  Mesh mesh;
  mesh.vertex_count = vertex_count;
  if (py::isinstance<py::array>(faces) &&
      py::reinterpret_borrow<py::array>(faces).dtype().kind() != 'O') {
    auto a = py::reinterpret_borrow<py::array>(faces);
    const char kind = a.dtype().kind();
    if (kind != 'i' && kind != 'u') {
      throw py::type_error("faces must be an integer array, not " +
                           py::str(a.dtype()).cast<std::string>());
    }
    if (a.ndim() != 2 || a.shape(1) < 3) {
      throw py::value_error("faces must have shape (faces, 3) (or (faces, k), k >= 3), not " +
                            ShapeText(a));
    }
    auto i64 = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!i64) throw py::error_already_set();
    const size_t T = static_cast<size_t>(a.shape(0)), k = static_cast<size_t>(a.shape(1));
    const int64_t* p = i64.data();
    std::vector<uint32_t> face(k);
    for (size_t t = 0; t < T; ++t) {
      for (size_t c = 0; c < k; ++c) {
        const int64_t v = p[t * k + c];
        if (v < 0 || v >= int64_t{std::numeric_limits<uint32_t>::max()}) {
          throw py::value_error("faces: face " + std::to_string(t) + " has vertex index " +
                                std::to_string(v) + ", out of range");
        }
        face[c] = static_cast<uint32_t>(v);
      }
      mesh.AddFace(face.data(), static_cast<uint32_t>(k));
    }
  } else {
    if (!py::isinstance<py::iterable>(faces)) {
      throw py::type_error("faces must be an (faces, 3) integer array or a sequence of polygons");
    }
    size_t t = 0;
    std::vector<uint32_t> face;
    for (py::handle polygon : faces) {
      if (!py::isinstance<py::iterable>(polygon)) {
        throw py::type_error("faces: face " + std::to_string(t) + " is " +
                             py::repr(polygon).cast<std::string>() +
                             ", not a sequence of vertex indices");
      }
      face.clear();
      for (py::handle item : polygon) face.push_back(TakeIndex(item, t));
      mesh.AddFace(face.data(), static_cast<uint32_t>(face.size()));
      ++t;
    }
  }
  Check(ValidateMesh(mesh, "faces"));
  return mesh;
}

// ---- arrays and dicts out ---------------------------------------------------

// The mesh's faces: an (T, k) int64 array when every face has k corners,
// otherwise a list of polygons (lists of int).
py::object FacesOf(const Mesh& mesh) {
  const size_t T = mesh.face_count();
  bool uniform = T > 0;
  for (size_t f = 1; f < T && uniform; ++f) uniform = mesh.face_size(f) == mesh.face_size(0);
  if (uniform || T == 0) {
    const size_t k = T ? mesh.face_size(0) : 3;
    py::array_t<int64_t> out({static_cast<py::ssize_t>(T), static_cast<py::ssize_t>(k)});
    int64_t* p = out.mutable_data();
    for (size_t i = 0; i < mesh.face_vertices.size(); ++i) p[i] = mesh.face_vertices[i];
    return out;
  }
  py::list out;
  for (size_t f = 0; f < T; ++f) {
    py::list polygon;
    for (uint32_t c = 0; c < mesh.face_size(f); ++c) polygon.append(mesh.face(f)[c]);
    out.append(std::move(polygon));
  }
  return out;
}

py::dict PartsDict(const PartSizes& p) {
  py::dict d;
  d["header"] = p.header;
  d["connectivity"] = p.connectivity;
  d["key_frames"] = p.key_frames;
  d["labels"] = p.labels;
  d["displacements"] = p.displacements;
  d["coefficients"] = p.coefficients;
  d["corrections"] = p.corrections;
  d["gof_overhead"] = p.gof_overhead;
  d["index"] = p.index;
  d["attributes"] = p.attributes;
  return d;
}

// mcw.info/1's stored_attributes (docs/json.md): what the ATTR chunk holds,
// None when the file stores no attributes.
py::object StoredAttributes(const FileInfo& f) {
  if (!f.has_attributes) return py::none();
  const bool uv_q = f.uvs.quantized(), n_q = f.normals.quantized();
  py::dict d;
  d["uvs"] = f.uvs.values;
  d["uv_corners"] = f.uvs.corners;
  d["uv_bits"] = uv_q ? py::object(py::int_(f.uvs.bits)) : py::object(py::none());
  d["uv_step"] = uv_q ? Number(f.uvs.largest_step()) : py::object(py::none());
  d["normals"] = f.normals.values;
  d["normal_corners"] = f.normals.corners;
  d["normal_bits"] = n_q ? py::object(py::int_(f.normals.bits)) : py::object(py::none());
  d["normal_step"] = n_q ? Number(f.normals.largest_step()) : py::object(py::none());
  d["statements"] = f.statements;
  d["material_libraries"] = f.statement_counts[0];
  d["objects"] = f.statement_counts[1];
  d["groups"] = f.statement_counts[2];
  d["materials"] = f.statement_counts[3];
  d["smoothing_groups"] = f.statement_counts[4];
  return d;
}

py::object TargetValue(TargetKind target, double value) {
  return target == TargetKind::kLossless ? py::object(py::none()) : Number(value);
}

// mcw.encode/1's fields (docs/json.md), less schema and input.
py::dict StatsDict(const EncodeStats& s, const EncodeOptions& o, const std::string& output) {
  py::dict d;
  d["output"] = output;
  d["clip"] = py::none();  // arrays in: no glTF clip
  d["vertices"] = s.vertices;
  d["frames"] = s.frames;
  d["gofs"] = s.gofs;
  d["bytes"] = s.sizes.total;
  d["ratio"] = Number(12.0 * s.vertices * s.frames / double(s.sizes.total));
  d["bpvf"] = Number(s.bpvf_total);
  d["bpvf_geometry"] = Number(s.bpvf_geometry);
  d["kg_percent"] = Number(s.kg_percent);
  d["max_error"] = Number(s.max_error);
  d["mean_clusters"] = Number(s.mean_clusters);
  d["encode_seconds"] = Number(s.seconds);
  d["refine_seconds"] = Number(s.refine_seconds);
  d["target"] = TargetKindName(o.target);
  d["target_value"] = TargetValue(o.target, o.target_value);
  d["warnings"] = s.warnings;
  d["parts"] = PartsDict(s.sizes);
  return d;
}

// mcw.info/1's fields (docs/json.md), less schema, file and gof_list.
py::dict InfoDict(const FileInfo& f) {
  py::dict d;
  d["format_version"] = f.format_version;
  d["format_minor"] = f.format_minor;
  d["encoder"] = f.encoder.empty() ? py::object(py::none()) : py::object(py::str(f.encoder));
  d["vertices"] = f.vertices;
  d["frames"] = f.frames;
  d["faces"] = f.faces;
  d["gof_size"] = f.gof_size;
  d["gofs"] = f.gofs.size();
  d["lifting"] = SchemeName(f.scheme);
  d["levels"] = f.levels ? py::object(py::int_(f.levels)) : py::object(py::none());
  d["compensation"] = CompensationName(f.compensation);
  d["predictor"] = PredictorName(f.predictor);
  d["target"] = TargetKindName(f.target);
  d["target_value"] = TargetValue(f.target, f.target_value);
  d["grid_step"] = Number(f.grid_step);
  d["source_format"] = SourceFormatName(f.source.format);
  d["frame_rate"] = f.source.frame_rate > 0 ? Number(f.source.frame_rate) : py::object(py::none());
  d["bytes"] = f.sizes.total;
  d["bpvf"] = Number(f.bpvf_total);
  d["bpvf_geometry"] = Number(f.bpvf_geometry);
  d["parts"] = PartsDict(f.sizes);
  d["stored_attributes"] = StoredAttributes(f);
  return d;
}

// mcw.eval/1's fields (docs/json.md), less schema, original and decoded.
py::dict MetricsDict(const Metrics& m) {
  py::dict d;
  d["vertices"] = m.vertices;
  d["frames"] = m.frames;
  d["kg_percent"] = Number(m.kg_percent);
  d["sted_s"] = Number(m.sted_s);
  d["sted_t"] = Number(m.sted_t);
  d["max_error"] = Number(m.max_error);
  d["max_error_relative"] = Number(m.max_error_relative);
  d["rmse"] = Number(m.rmse);
  d["psnr_db"] = Number(m.psnr_db);
  d["rmse_vertex"] = Number(m.rmse_vertex);
  d["psnr_vertex_db"] = Number(m.psnr_vertex_db);
  d["bbox_diagonal"] = Number(m.bbox_diagonal);
  return d;
}

// ---- options ----------------------------------------------------------------

Backend TakeBackend(const std::string& name) {
  for (Backend b : {Backend::kScalar, Backend::kHighway, Backend::kOpenCL}) {
    if (name == BackendName(b)) return b;
  }
  throw py::value_error("backend must be 'scalar', 'highway' or 'opencl', not " +
                        py::repr(py::str(name)).cast<std::string>());
}

int TakeThreads(std::optional<int> threads) {
  if (threads && *threads < 0) throw py::value_error("threads must be >= 0 (0: all cores)");
  return threads.value_or(0);
}

double Positive(const char* name, double v) {
  if (!(v > 0) || !std::isfinite(v))
    throw py::value_error(std::string(name) + " must be a positive number");
  return v;
}

struct EncodeArgs {
  std::optional<double> kg, bpvf, max_error;
  bool lossless = false;
  std::optional<int> gof, threads;
  std::string backend;
  py::object metadata;
};

// The target (one of kg, bpvf, max_error, lossless; none: kg 0.5), the GOF
// size, threads, backend and the caller's metadata pairs. The library checks
// the rest (the GOF range, reserved or repeated metadata keys).
EncodeOptions TakeOptions(const EncodeArgs& a) {
  EncodeOptions o;
  const int targets =
      a.kg.has_value() + a.bpvf.has_value() + a.max_error.has_value() + (a.lossless ? 1 : 0);
  if (targets > 1) throw py::value_error("give one of kg, bpvf, max_error, lossless");
  if (a.bpvf) {
    o.target = TargetKind::kBpvf;
    o.target_value = Positive("bpvf", *a.bpvf);
  } else if (a.max_error) {
    o.target = TargetKind::kMaxError;
    o.target_value = Positive("max_error", *a.max_error);
  } else if (a.lossless) {
    o.target = TargetKind::kLossless;
    o.target_value = 0;
  } else {
    o.target = TargetKind::kKg;
    o.target_value = a.kg ? Positive("kg", *a.kg) : 0.5;
  }
  if (a.gof && *a.gof < 0) throw py::value_error("gof must be >= 0 (0: the default)");
  o.gof = static_cast<uint32_t>(a.gof.value_or(0));
  o.threads = TakeThreads(a.threads);
  o.backend = TakeBackend(a.backend);
  if (!a.metadata.is_none()) {
    if (!py::isinstance<py::dict>(a.metadata))
      throw py::type_error("metadata must be a dict of str to str");
    for (auto [key, value] : py::reinterpret_borrow<py::dict>(a.metadata)) {
      if (!py::isinstance<py::str>(key) || !py::isinstance<py::str>(value)) {
        throw py::type_error("metadata must be a dict of str to str");
      }
      o.metadata.emplace_back(key.cast<std::string>(), value.cast<std::string>());
    }
  }
  return o;
}

// ---- encode -------------------------------------------------------------------

py::object Encode(const py::handle& frames, const py::handle& faces, const EncodeArgs& args,
                  const py::object& path, bool overwrite) {
  Sequence seq;
  TakeFrames(frames, "frames", &seq);
  seq.mesh = TakeFaces(faces, seq.vertex_count);
  seq.has_mesh = true;
  const EncodeOptions options = TakeOptions(args);
  const std::unique_ptr<FrameReader> input = MakeMemoryReader(seq, "<frames>");
  if (!path.is_none()) {
    const std::string out = PathOf(path);
    StatusOr<EncodeStats> stats = [&] {
      py::gil_scoped_release nogil;
      return EncodeToFile(*input, out, options, {.overwrite = overwrite});
    }();
    return StatsDict(Take(std::move(stats)), options, out);
  }
  StatusOr<std::vector<uint8_t>> bytes = [&] {
    py::gil_scoped_release nogil;
    return EncodeToMemory(*input, options);
  }();
  const std::vector<uint8_t> b = Take(std::move(bytes));
  return py::bytes(reinterpret_cast<const char*>(b.data()), b.size());
}

// ---- Reader -------------------------------------------------------------------

// Any FrameReader (an .mcw, decoded on demand through its GOF cache, or a
// .pc2/.mdd/OBJ folder/glTF) behind a mutex: Python threads share it one call
// at a time, with the GIL released while it works.
class Reader {
 public:
  Reader(std::unique_ptr<FrameReader> reader, std::optional<FileInfo> info)
      : reader_(std::move(reader)), info_(std::move(info)) {
    name_ = reader_->path();
    vertices_ = reader_->vertex_count();
    frames_ = reader_->frame_count();
  }

  const std::string& name() const { return name_; }
  uint32_t vertices() const { return vertices_; }
  uint32_t frames() const { return frames_; }
  bool closed() {
    std::lock_guard<std::mutex> lock(mu_);
    return !reader_;
  }

  py::dict metadata() const {
    py::dict d;
    if (info_)
      for (const auto& [key, value] : info_->metadata) d[py::str(key)] = value;
    return d;
  }
  py::object info() const { return info_ ? py::object(InfoDict(*info_)) : py::object(py::none()); }

  py::object faces() {
    std::lock_guard<std::mutex> lock(mu_);
    FrameReader& r = Current();
    return r.has_mesh() ? FacesOf(r.mesh()) : py::object(py::none());
  }

  // Frames [first, first + count) as an (count, V, 3) float32 array.
  py::array_t<float> Read(int64_t first, int64_t count) {
    if (count < 0 || first < 0 || first + count > int64_t{frames_}) {
      throw py::index_error("frames [" + std::to_string(first) + ", " +
                            std::to_string(first + count) + ") out of range of " +
                            std::to_string(frames_) + " frames");
    }
    py::array_t<float> out(
        {static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(vertices_), py::ssize_t{3}});
    if (count == 0) return out;
    float* data = out.mutable_data();
    Status s = WithReader([&](FrameReader& r) {
      return r.ReadFrames(static_cast<uint32_t>(first), static_cast<uint32_t>(count), data);
    });
    Check(s);
    return out;
  }

  // r[i] -> (V, 3); r[a:b:step] -> (n, V, 3). Negative indices count from the end.
  py::object GetItem(const py::object& key) {
    if (py::isinstance<py::slice>(key)) {
      size_t start = 0, stop = 0, step = 0, n = 0;
      if (!py::reinterpret_borrow<py::slice>(key).compute(frames_, &start, &stop, &step, &n)) {
        throw py::error_already_set();
      }
      if (step == 1) return Read(static_cast<int64_t>(start), static_cast<int64_t>(n));
      return ReadStrided(static_cast<py::ssize_t>(start), static_cast<py::ssize_t>(step), n);
    }
    if (!PyIndex_Check(key.ptr())) {
      throw py::type_error("a Reader is indexed by a frame number or a slice, not " +
                           py::str(key.get_type().attr("__name__")).cast<std::string>());
    }
    // (An index beyond the platform's range is an IndexError too.)
    const py::ssize_t asked = PyNumber_AsSsize_t(key.ptr(), PyExc_IndexError);
    if (asked == -1 && PyErr_Occurred()) throw py::error_already_set();
    const int64_t i = asked < 0 ? int64_t{asked} + frames_ : int64_t{asked};
    if (i < 0 || i >= int64_t{frames_}) {
      throw py::index_error("frame " + std::to_string(asked) + " out of range of " +
                            std::to_string(frames_) + " frames");
    }
    py::array_t<float> one = Read(i, 1);
    return one.attr("reshape")(vertices_, 3);
  }

  void Close() {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(mu_);
    reader_.reset();
  }

  // Runs f on the reader with the GIL released and the mutex held; a closed
  // reader is a ValueError. (Eval, which may need two readers at once, locks
  // their mutexes itself.)
  template <typename F>
  Status WithReader(F&& f) {
    Status s;
    bool closed = false;
    {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      if (reader_)
        s = f(*reader_);
      else
        closed = true;
    }
    if (closed) throw py::value_error(name_ + ": the reader is closed");
    return s;
  }

  std::mutex& mutex() { return mu_; }
  // The reader, with the mutex held by the caller; closed: a ValueError.
  FrameReader& Current() {
    if (!reader_) throw py::value_error(name_ + ": the reader is closed");
    return *reader_;
  }
  // The reader, with the mutex held by the caller; closed: null.
  FrameReader* OpenOrNull() { return reader_.get(); }

 private:
  py::array_t<float> ReadStrided(py::ssize_t start, py::ssize_t step, size_t n) {
    py::array_t<float> out(
        {static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(vertices_), py::ssize_t{3}});
    float* data = out.mutable_data();
    const size_t frame_floats = size_t{vertices_} * 3;
    Status s = WithReader([&](FrameReader& r) {
      for (size_t k = 0; k < n; ++k) {
        const auto f = static_cast<uint32_t>(start + static_cast<py::ssize_t>(k) * step);
        MCW_RETURN_IF_ERROR(r.ReadFrames(f, 1, data + k * frame_floats));
      }
      return Status::Ok();
    });
    Check(s);
    return out;
  }

  std::mutex mu_;
  std::unique_ptr<FrameReader> reader_;
  std::optional<FileInfo> info_;
  std::string name_;
  uint32_t vertices_ = 0, frames_ = 0;
};

DecodeOptions TakeDecodeOptions(const std::string& backend, std::optional<int> threads) {
  DecodeOptions o;
  o.backend = TakeBackend(backend);
  o.threads = TakeThreads(threads);
  return o;
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A path as a FrameReader: an .mcw (by its signature or its name; then
// `info` gets its FileInfo) or any input OpenSequence takes. Runs without
// the GIL.
StatusOr<std::unique_ptr<FrameReader>> OpenPath(const std::string& path, const OpenOptions& open,
                                                const DecodeOptions& options,
                                                std::optional<StatusOr<FileInfo>>* info) {
  if (!LooksLikeMcw(path) && !EndsWith(path, ".mcw")) return OpenSequence(path, open);
  info->emplace(ReadInfo(path));
  if (!(*info)->ok()) return (*info)->status();
  return OpenMcw(path, options);
}

// An .mcw's bytes (any contiguous buffer: bytes, bytearray, memoryview), an
// .mcw path, or an input path (.pc2/.mdd with `mesh` or NAME.obj beside it,
// a folder of OBJ frames, .glb/.gltf).
std::unique_ptr<Reader> Open(const py::object& source, const py::object& mesh,
                             const std::string& backend, std::optional<int> threads) {
  const DecodeOptions options = TakeDecodeOptions(backend, threads);
  if (PyObject_CheckBuffer(source.ptr()) && !IsPathLike(source)) {
    Py_buffer view;
    if (PyObject_GetBuffer(source.ptr(), &view, PyBUF_SIMPLE) != 0) throw py::error_already_set();
    std::vector<uint8_t> bytes(static_cast<const uint8_t*>(view.buf),
                               static_cast<const uint8_t*>(view.buf) + view.len);
    PyBuffer_Release(&view);
    std::optional<StatusOr<FileInfo>> info;
    std::optional<StatusOr<std::unique_ptr<FrameReader>>> reader;
    {
      py::gil_scoped_release nogil;
      info.emplace(ReadInfoBytes(bytes));
      if (info->ok()) reader.emplace(OpenMcwBytes(std::move(bytes), options));
    }
    FileInfo file_info = Take(std::move(*info));
    return std::make_unique<Reader>(Take(std::move(*reader)), std::move(file_info));
  }
  if (!IsPathLike(source)) {
    throw py::type_error("mcw.open takes a path or the bytes of an .mcw, not " +
                         py::str(source.get_type().attr("__name__")).cast<std::string>());
  }
  OpenOptions open;
  if (!mesh.is_none()) open.mesh_path = PathOf(mesh);
  const std::string path = PathOf(source);
  std::optional<StatusOr<FileInfo>> info;
  StatusOr<std::unique_ptr<FrameReader>> reader = [&] {
    py::gil_scoped_release nogil;
    return OpenPath(path, open, options, &info);
  }();
  std::optional<FileInfo> file_info;
  if (info) file_info = Take(std::move(*info));
  return std::make_unique<Reader>(Take(std::move(reader)), std::move(file_info));
}

// ---- eval ---------------------------------------------------------------------

// One side of mcw.eval: a Reader of the caller's (locked for the call), or a
// reader made here of an array or a path (used by this call alone).
struct Side {
  Reader* shared = nullptr;
  Sequence seq;
  std::unique_ptr<FrameReader> own;

  uint32_t vertices() const { return shared ? shared->vertices() : own->vertex_count(); }
};

void TakeSide(const py::handle& obj, const char* what, Side* side) {
  if (py::isinstance<Reader>(obj)) {
    side->shared = obj.cast<Reader*>();
    return;
  }
  if (IsPathLike(obj)) {
    const std::string path = PathOf(obj);
    std::optional<StatusOr<FileInfo>> info;
    StatusOr<std::unique_ptr<FrameReader>> reader = [&] {
      py::gil_scoped_release nogil;
      return OpenPath(path, OpenOptions(), DecodeOptions(), &info);
    }();
    if (info) Take(std::move(*info));
    side->own = Take(std::move(reader));
    return;
  }
  TakeFrames(obj, what, &side->seq);
  side->own = MakeMemoryReader(side->seq, std::string("<") + what + ">");
}

py::dict Eval(const py::handle& original, const py::handle& decoded, const py::object& faces) {
  Side a, b;
  TakeSide(original, "original", &a);
  TakeSide(decoded, "decoded", &b);
  std::optional<Mesh> mesh;
  if (!faces.is_none()) mesh = TakeFaces(faces, a.vertices());
  // Each distinct shared Reader locked once (both sides may be the same one).
  Reader* ra = a.shared;
  Reader* rb = b.shared == a.shared ? nullptr : b.shared;
  StatusOr<Metrics> metrics = InternalError("not evaluated");
  bool closed = false;
  {
    py::gil_scoped_release nogil;
    std::unique_lock<std::mutex> la, lb;
    if (ra) la = std::unique_lock<std::mutex>(ra->mutex(), std::defer_lock);
    if (rb) lb = std::unique_lock<std::mutex>(rb->mutex(), std::defer_lock);
    if (ra && rb)
      std::lock(la, lb);
    else if (ra)
      la.lock();
    else if (rb)
      lb.lock();
    FrameReader* fa = a.shared ? a.shared->OpenOrNull() : a.own.get();
    FrameReader* fb = b.shared ? b.shared->OpenOrNull() : b.own.get();
    if (fa && fb)
      metrics = Evaluate(*fa, *fb, mesh ? &*mesh : nullptr);
    else
      closed = true;
  }
  if (closed) throw py::value_error("mcw.eval: a reader given is closed");
  return MetricsDict(Take(std::move(metrics)));
}

}  // namespace
}  // namespace mcw::python

PYBIND11_MODULE(mcw, m) {
  using namespace mcw::python;
  using mcw::python::Reader;
  m.doc() =
      "Compression of animated meshes with fixed connectivity (the codec of libmcw).\n\n"
      "  data = mcw.encode(frames, faces, kg=0.5)      # frames: float32 (F, V, 3); bytes of an "
      ".mcw\n"
      "  stats = mcw.encode(frames, faces, path='x.mcw')  # writes x.mcw; a dict (docs/json.md "
      "names)\n"
      "  r = mcw.open('x.mcw')  # or mcw.open(data), or any input: .pc2/.mdd, OBJ folder, .glb\n"
      "  r[0], r[-1], r[10:20], r.read(first, count), r.faces, r.metadata, len(r)\n"
      "  mcw.eval(frames, r)   # kg_percent, max_error, psnr_db, ... (docs/json.md names)\n\n"
      "Library errors raise mcw.Error (a ValueError) with the library's message and .code.\n"
      "The GIL is released while encoding, decoding and evaluating.";
  m.attr("__version__") = mcw::Version();

  g_error_type = PyErr_NewExceptionWithDoc("mcw.Error",
                                           "An error of the mcw library: its message names the "
                                           "file (or <frames>, <memory>) and what is wrong;\n"
                                           ".code is its kind: 'invalid argument', 'bad input', "
                                           "'truncated', 'corrupt', 'I/O error', ...\n"
                                           "A subclass of ValueError.",
                                           PyExc_ValueError, nullptr);
  if (!g_error_type) throw py::error_already_set();
  m.attr("Error") = py::reinterpret_borrow<py::object>(g_error_type);

  m.def(
      "encode",
      [](const py::object& frames, const py::object& faces, std::optional<double> kg,
         std::optional<double> bpvf, std::optional<double> max_error, bool lossless,
         std::optional<int> gof, std::optional<int> threads, const std::string& backend,
         const py::object& metadata, const py::object& path, bool overwrite) {
        EncodeArgs a{kg, bpvf, max_error, lossless, gof, threads, backend, metadata};
        return Encode(frames, faces, a, path, overwrite);
      },
      py::arg("frames"), py::arg("faces"), py::kw_only(), py::arg("kg") = py::none(),
      py::arg("bpvf") = py::none(), py::arg("max_error") = py::none(), py::arg("lossless") = false,
      py::arg("gof") = py::none(), py::arg("threads") = py::none(), py::arg("backend") = "highway",
      py::arg("metadata") = py::none(), py::arg("path") = py::none(), py::arg("overwrite") = false,
      "Compresses an animation into an .mcw.\n"
      "frames: (F, V, 3) float32 positions (other float types are converted; a wrong shape is a "
      "ValueError).\n"
      "faces: an (T, k) integer array (k >= 3) or a sequence of polygons (sequences of vertex "
      "indices).\n"
      "Target, at most one of: kg (KG error, percent; the default, 0.5), bpvf (bits per vertex per "
      "frame),\n"
      "max_error (largest vertex distance), lossless (float32 bit-identical).\n"
      "gof: frames per group of frames, 4..256 (None: the default); threads: None or 0 = all "
      "cores.\n"
      "metadata: a dict of str to str recorded in the file.\n"
      "Returns the file's bytes; with path (str or os.PathLike), writes the file there instead "
      "(atomically;\n"
      "an existing file only with overwrite=True) and returns the mcw.encode/1 figures of "
      "docs/json.md\n"
      "as a dict: output, vertices, frames, gofs, bytes, ratio, bpvf, bpvf_geometry, kg_percent, "
      "max_error,\n"
      "mean_clusters, encode_seconds, refine_seconds, target, target_value, warnings, parts.\n"
      "Raises mcw.Error for what the library refuses (bad faces, NaN positions, an existing path, "
      "...).");

  py::class_<Reader>(
      m, "Reader",
      "Frames of an .mcw (decoded on demand, only the GOFs asked for, through a GOF cache) or of\n"
      "another input. len(r) frames; r[i] is a (V, 3) float32 array, r[a:b:step] an (n, V, 3) "
      "one,\n"
      "negative indices counting from the end, IndexError out of range. A context manager;\n"
      "after close() reading is a ValueError. Threads may share it (one read at a time).")
      .def_property_readonly("frames", &Reader::frames, "Number of frames.")
      .def_property_readonly("vertices", &Reader::vertices, "Vertices per frame.")
      .def_property_readonly(
          "faces", &Reader::faces,
          "The faces: an (T, k) int64 array when all have k corners, else a list of polygons;\n"
          "None for an input without a mesh (a bare .pc2/.mdd).")
      .def_property_readonly(
          "metadata", &Reader::metadata,
          "The .mcw's metadata pairs as a dict of str ('encoder': 'mcw 0.1.0', the encode's\n"
          "metadata=...); empty for other inputs.")
      .def_property_readonly(
          "info", &Reader::info,
          "The .mcw's mcw.info/1 figures (docs/json.md) as a dict; None for other inputs.")
      .def_property_readonly("name", &Reader::name, "The path opened, or <memory> for bytes.")
      .def_property_readonly("closed", &Reader::closed)
      .def("read", &Reader::Read, py::arg("first"), py::arg("count"),
           "Frames [first, first + count) as an (count, V, 3) float32 array (r[first:first + "
           "count]).")
      .def("close", &Reader::Close,
           "Frees the reader (its GOF cache); later reads raise ValueError.")
      .def("__len__", &Reader::frames)
      .def("__getitem__", &Reader::GetItem)
      .def("__enter__", [](const py::object& self) { return self; })
      .def("__exit__", [](Reader& r, const py::args&) { r.Close(); })
      .def("__repr__", [](Reader& r) {
        return "<mcw.Reader " + r.name() + ": " + std::to_string(r.frames()) + " frames x " +
               std::to_string(r.vertices()) + " vertices" + (r.closed() ? ", closed>" : ">");
      });

  m.def(
      "open", &Open, py::arg("source"), py::kw_only(), py::arg("mesh") = py::none(),
      py::arg("backend") = "highway", py::arg("threads") = py::none(),
      "source: the bytes of an .mcw (bytes, bytearray, memoryview), an .mcw path, or an input "
      "path\n"
      "(.pc2/.mdd with the OBJ `mesh` or NAME.obj beside it, a folder of OBJ frames, .glb/.gltf).\n"
      "Raises mcw.Error when the file is missing, truncated or corrupt (the message names it).");

  m.def(
      "keep_buffers_allocated", &mcw::KeepBuffersAllocated,
      "Opt-in, for programs (it sets process-wide malloc options, as the mcw program does): freed\n"
      "buffers of up to 64 MiB stay in the heap instead of going back to the kernel, so the "
      "encoder's\n"
      "per-GOF buffers are not faulted in and zeroed again each time. Not called on import.");

  m.def("eval", &Eval, py::arg("original"), py::arg("decoded"), py::kw_only(),
        py::arg("faces") = py::none(),
        "Distortion of `decoded` against `original`; each an (F, V, 3) array, a Reader or a path.\n"
        "faces gives the edges for STED (default: the original's mesh, else the decoded's).\n"
        "Returns the mcw.eval/1 figures of docs/json.md: vertices, frames, kg_percent, sted_s, "
        "sted_t,\n"
        "max_error, max_error_relative, rmse, psnr_db, rmse_vertex, psnr_vertex_db, bbox_diagonal\n"
        "(None where the JSON has null, e.g. psnr_db of identical sequences).");
}
