// The Python module's compiled part, meshseq._meshseq: pybind11 bindings of
// the public C++ API (meshseq/meshseq.h) and nothing else. meshseq/__init__.py
// is the package users import; it re-exports these and adds the Decoder's
// Python side (its Header dataclass, iteration).
//
// Arrays: positions are float32 (frames, vertices, 3), faces uint32
// (faces, 3). A C-contiguous float32 input is read in place; others are
// converted once. Outputs are numpy arrays that own their memory (no copy of
// what the library returns where it hands over a vector).
//
// Errors: every failure raises meshseq.Error(message) with .code, the
// library's status name ("corrupt", "invalid argument", ...). The GIL is
// released while the library works.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "meshseq/meshseq.h"
#include "meshseq/version.h"

namespace py = pybind11;

namespace meshseq::python {
namespace {

// A Status on its way to Python as meshseq.Error.
struct StatusError {
  Status status;
};

[[noreturn]] void raise(Status status) { throw StatusError{std::move(status)}; }
[[noreturn]] void raise_invalid(const std::string& message) { raise(Status(StatusCode::kInvalidArgument, message)); }

template <typename T>
T take(StatusOr<T> value) {
  if (!value.ok()) raise(std::move(value).take_status());
  return std::move(value).value();
}
void check(Status status) {
  if (!status.ok()) raise(std::move(status));
}

PyObject* g_error_type = nullptr;  // meshseq.Error (lives as long as the module)

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtype_of(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

py::array as_array(const py::handle& obj, const char* what) {
  py::array a = py::array::ensure(obj);
  if (!a || a.dtype().kind() == 'O') {
    raise_invalid(std::string(what) + " must be a numpy array (or convertible to one), not " +
                  py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
  }
  return a;
}

uint32_t count_of(py::ssize_t n, const char* what) {
  if (n > static_cast<py::ssize_t>(UINT32_MAX)) raise_invalid(std::string("too many ") + what);
  return static_cast<uint32_t>(n);
}

// An integer option as uint32_t, or Error naming it.
uint32_t option_u32(int64_t value, const char* name) {
  if (value < 0 || value > int64_t{UINT32_MAX})
    raise_invalid(std::string(name) + " " + std::to_string(value) + " is out of range");
  return static_cast<uint32_t>(value);
}

// Positions as a C-contiguous float32 (frames, vertices, 3) array: the input
// itself when it is one, else one converted copy.
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
FloatArray as_positions(const py::handle& obj, const char* what) {
  py::array a = as_array(obj, what);
  if (a.ndim() != 3 || a.shape(2) != 3) {
    raise_invalid(std::string(what) + " must have shape (frames, vertices, 3), not " + shape_of(a));
  }
  if (a.dtype().kind() != 'f') {
    raise_invalid(std::string(what) + " must be a floating-point array (float32), not " + dtype_of(a));
  }
  FloatArray f = FloatArray::ensure(a);
  if (!f) raise_invalid(std::string(what) + ": cannot be converted to float32");
  return f;
}

SequenceInfo info_of(const FloatArray& positions, double frame_rate) {
  SequenceInfo info;
  info.frame_count = count_of(positions.shape(0), "frames");
  info.vertex_count = count_of(positions.shape(1), "vertices");
  info.frame_rate = frame_rate;
  return info;
}

std::span<const float> span_of(const FloatArray& a) { return {a.data(), static_cast<size_t>(a.size())}; }

// Faces (an integer (faces, 3) array, or None for none) as triangles, each
// index checked against the vertex count.
std::optional<Connectivity> as_faces(const py::handle& obj, uint32_t vertex_count) {
  if (obj.is_none()) return std::nullopt;
  py::array a = as_array(obj, "faces");
  if (a.ndim() != 2 || a.shape(1) != 3) raise_invalid("faces must have shape (faces, 3), not " + shape_of(a));
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u') raise_invalid("faces must be an integer array, not " + dtype_of(a));
  auto ints = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!ints) raise_invalid("faces: cannot be read as integers");
  Connectivity c;
  c.vertex_count = vertex_count;
  c.triangles.resize(static_cast<size_t>(ints.shape(0)));
  const int64_t* v = ints.data();
  for (size_t i = 0; i < 3 * c.triangles.size(); ++i) {
    if (v[i] < 0 || v[i] >= int64_t{vertex_count}) {
      raise_invalid("faces: face " + std::to_string(i / 3) + " references vertex " + std::to_string(v[i]) +
                    " but there are " + std::to_string(vertex_count) + " vertices");
    }
    c.triangles[i / 3][i % 3] = static_cast<uint32_t>(v[i]);
  }
  return c;
}

// A vector handed to numpy without a copy: the array owns it.
template <typename T>
py::array_t<T> adopt(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_when_done);
}

py::array_t<uint32_t> faces_array(std::span<const Triangle> faces) {
  py::array_t<uint32_t> out({static_cast<py::ssize_t>(faces.size()), py::ssize_t{3}});
  if (!faces.empty()) std::memcpy(out.mutable_data(), faces.data(), faces.size_bytes());
  return out;
}

const char* profile_name(Profile p) { return p == Profile::kPaper ? "paper" : "default"; }

Profile parse_profile(const std::string& s) {
  if (s == "default") return Profile::kDefault;
  if (s == "paper") return Profile::kPaper;
  raise_invalid("profile must be \"default\" or \"paper\", not \"" + s + "\"");
}

RatePlan parse_rate_plan(const std::string& s) {
  if (s == "auto") return RatePlan::kAuto;
  if (s == "sequence") return RatePlan::kSequence;
  if (s == "gof") return RatePlan::kGof;
  raise_invalid("rate_plan must be \"auto\", \"sequence\" or \"gof\", not \"" + s + "\"");
}

// The bytes of a .msq: a bytes object is read in place (it is immutable and
// kept alive by `keep`); any other buffer (bytearray, memoryview, numpy
// array, mmap) is copied, since it could change while being decoded.
struct InputBytes {
  py::object keep;
  std::vector<uint8_t> copy;
  std::span<const uint8_t> bytes;
};

void take_bytes(const py::object& data, InputBytes* in) {
  if (py::isinstance<py::bytes>(data)) {
    in->keep = data;
    char* p = nullptr;
    py::ssize_t n = 0;
    if (PyBytes_AsStringAndSize(data.ptr(), &p, &n) != 0) throw py::error_already_set();
    in->bytes = {reinterpret_cast<const uint8_t*>(p), static_cast<size_t>(n)};
    return;
  }
  if (!PyObject_CheckBuffer(data.ptr())) {
    raise_invalid("data must be bytes or a buffer (bytearray, memoryview, uint8 array), not " +
                  py::str(py::type::of(data).attr("__name__")).cast<std::string>());
  }
  Py_buffer view;
  if (PyObject_GetBuffer(data.ptr(), &view, PyBUF_SIMPLE) != 0) {  // contiguous bytes, or an error
    PyErr_Clear();
    raise_invalid("data must be a contiguous buffer");
  }
  try {
    const auto* p = static_cast<const uint8_t*>(view.buf);
    in->copy.assign(p, p + view.len);
  } catch (...) {
    PyBuffer_Release(&view);
    throw;
  }
  PyBuffer_Release(&view);
  in->bytes = in->copy;
}

py::dict header_dict(const Header& h, uint64_t bytes) {
  py::dict d;
  d["format_version"] = h.format_version;
  d["frame_count"] = h.frame_count;
  d["vertex_count"] = h.vertex_count;
  d["face_count"] = h.face_count;
  d["frame_rate"] = h.frame_rate;
  d["start_time"] = h.start_time;
  d["profile"] = profile_name(h.profile);
  d["transform"] = h.transform == TemporalTransform::kKlt ? "klt" : "lifting";
  d["gof_size"] = h.gof_size;
  d["gof_count"] = h.gof_count;
  d["levels"] = h.levels;
  d["clusters"] = h.clusters;
  d["compensation"] = h.compensation;
  d["bbox_diagonal"] = h.bbox_diagonal;
  d["bytes"] = bytes;
  return d;
}

// The compiled side of meshseq.Decoder: one .msq in memory.
class PyDecoder {
 public:
  PyDecoder(const py::object& data, int64_t threads, const std::string& name) {
    DecodeOptions o;
    o.threads = option_u32(threads, "threads");
    take_bytes(data, &in_);
    py::gil_scoped_release unlocked;
    decoder_.emplace(take(Decoder::open(in_.bytes, o, name)));
  }

  py::dict header() const { return header_dict(decoder_->header(), decoder_->bytes()); }

  // The faces as a read-only view of the decoder's (kept alive by the array).
  static py::array_t<uint32_t> faces(py::object self) {
    PyDecoder& d = self.cast<PyDecoder&>();
    const std::span<const Triangle> t = d.decoder_->faces();
    static const uint32_t kNone[3] = {0, 0, 0};
    const uint32_t* p = t.empty() ? kNone : t.front().data();
    py::array_t<uint32_t> a({static_cast<py::ssize_t>(t.size()), py::ssize_t{3}}, p, self);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
  }

  py::array_t<uint32_t> faces_copy() const { return faces_array(decoder_->faces()); }

  py::array_t<float> frame(uint32_t k) {
    const Header& h = decoder_->header();
    if (k >= h.frame_count) raise_invalid("frame " + std::to_string(k) + " of " + std::to_string(h.frame_count));
    py::array_t<float> out({py::ssize_t{1} * h.vertex_count, py::ssize_t{3}});
    std::span<float> xyz(out.mutable_data(), static_cast<size_t>(out.size()));
    py::gil_scoped_release unlocked;
    std::lock_guard lock(mutex_);
    check(decoder_->read_frame(k, xyz));
    return out;
  }

  // GOF g's frames, copied out of the decoder's buffer (which the next
  // decode reuses).
  py::array_t<float> gof(uint32_t g) {
    const Header& h = decoder_->header();
    if (g >= h.gof_count) raise_invalid("GOF " + std::to_string(g) + " of " + std::to_string(h.gof_count));
    std::unique_lock lock(mutex_, std::defer_lock);
    std::span<const float> src;
    {
      py::gil_scoped_release unlocked;
      lock.lock();
      src = take(decoder_->decode_gof(g));
    }
    const size_t per_frame = 3 * size_t{h.vertex_count};
    py::array_t<float> out(
        {static_cast<py::ssize_t>(src.size() / per_frame), py::ssize_t{h.vertex_count}, py::ssize_t{3}});
    std::memcpy(out.mutable_data(), src.data(), src.size_bytes());
    return out;
  }

  // Every frame, GOF after GOF, into one array (numpy's memory is committed
  // as it is written: a header that announces more than the file holds fails
  // at its first bad GOF, not here).
  py::array_t<float> all_frames() {
    const Header& h = decoder_->header();
    py::array_t<float> out;
    try {
      out = py::array_t<float>({py::ssize_t{h.frame_count}, py::ssize_t{h.vertex_count}, py::ssize_t{3}});
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_MemoryError)) throw;
      raise(Status(StatusCode::kOutOfMemory, "out of memory for " + std::to_string(h.frame_count) + " frames x " +
                                                 std::to_string(h.vertex_count) + " vertices"));
    }
    float* dst = out.mutable_data();
    const size_t total = static_cast<size_t>(out.size());
    py::gil_scoped_release unlocked;
    std::lock_guard lock(mutex_);
    size_t at = 0;
    for (uint32_t g = 0; g < h.gof_count; ++g) {
      std::span<const float> src = take(decoder_->decode_gof(g));
      if (src.size() > total - at) raise(Status(StatusCode::kInternal, "GOFs hold more frames than the header"));
      std::memcpy(dst + at, src.data(), src.size_bytes());
      at += src.size();
    }
    if (at != total) raise(Status(StatusCode::kInternal, "GOFs hold fewer frames than the header"));
    return out;
  }

 private:
  InputBytes in_;                   // before decoder_: it reads these bytes
  std::optional<Decoder> decoder_;  // set by the constructor
  std::mutex mutex_;                // one decode at a time (the GIL is released)
};

py::bytes encode(const py::handle& positions_obj, const py::handle& faces_obj, std::optional<double> kg,
                 std::optional<double> bpvf, std::optional<double> quality, const std::string& profile,
                 std::optional<int64_t> gof, bool keep_vertex_order, std::optional<int64_t> levels,
                 std::optional<int64_t> clusters, bool compensation, const std::string& rate_plan, bool keep_model,
                 double frame_rate, int64_t threads, const std::optional<std::string>& transform,
                 std::optional<int64_t> window) {
  FloatArray positions = as_positions(positions_obj, "positions");
  const SequenceInfo info = info_of(positions, frame_rate);
  std::optional<Connectivity> faces = as_faces(faces_obj, info.vertex_count);
  EncodeOptions o;
  o.profile = parse_profile(profile);
  o.target_kg = kg;
  o.target_bpvf = bpvf;
  if (quality) o.quality = *quality;
  if (gof) o.gof = option_u32(*gof, "gof");
  if (levels) o.levels = option_u32(*levels, "levels");
  if (clusters) o.clusters = option_u32(*clusters, "clusters");
  o.keep_vertex_order = keep_vertex_order;
  o.compensation = compensation;
  o.rate_plan = parse_rate_plan(rate_plan);
  o.keep_model = keep_model;
  o.threads = option_u32(threads, "threads");
  if (transform) {
    if (*transform == "klt") {
      o.transform = TemporalTransform::kKlt;
    } else if (*transform == "lifting") {
      o.transform = TemporalTransform::kLifting;
    } else {
      raise_invalid("transform must be \"klt\" or \"lifting\", not \"" + *transform + "\"");
    }
  }
  if (window) o.window = option_u32(*window, "window");
  check(validate(o));
  std::vector<uint8_t> out;
  {
    py::gil_scoped_release unlocked;
    std::span<const Triangle> t;
    if (faces) t = faces->triangles;
    (void)take(meshseq::encode(info, span_of(positions), t, o, &out));
  }
  return py::bytes(reinterpret_cast<const char*>(out.data()), out.size());
}

py::tuple decode(const py::object& data, int64_t threads, const std::string& name) {
  PyDecoder d(data, threads, name);
  py::array_t<float> positions = d.all_frames();
  return py::make_tuple(positions, d.faces_copy());
}

py::tuple read(const std::string& path, const std::string& mesh, std::optional<uint32_t> start_number) {
  ReadOptions o;
  o.mesh_path = mesh;
  o.start_number = start_number;
  std::vector<std::string> notes;
  o.note = [&notes](const std::string& n) { notes.push_back(n); };
  SequenceData d;
  {
    py::gil_scoped_release unlocked;
    d = take(read_sequence(path, o));
  }
  if (!notes.empty()) {
    py::object warn = py::module_::import("warnings").attr("warn");
    for (const std::string& n : notes) warn(n, py::module_::import("builtins").attr("UserWarning"), 2);
  }
  py::array_t<float> positions = adopt(
      std::move(d.positions), {py::ssize_t{d.info.frame_count}, py::ssize_t{d.info.vertex_count}, py::ssize_t{3}});
  py::object faces = py::none();
  if (d.connectivity) faces = faces_array(d.connectivity->triangles);
  return py::make_tuple(positions, faces);
}

void write(const std::string& path, const py::handle& positions_obj, const py::handle& faces_obj, double frame_rate,
           bool overwrite, uint32_t start_number) {
  FloatArray positions = as_positions(positions_obj, "positions");
  const SequenceInfo info = info_of(positions, frame_rate);
  std::optional<Connectivity> faces = as_faces(faces_obj, info.vertex_count);
  WriteOptions o;
  o.overwrite = overwrite;
  o.start_number = start_number;
  py::gil_scoped_release unlocked;
  check(write_sequence(path, info, span_of(positions), faces ? &*faces : nullptr, o));
}

py::dict error_metrics(const py::handle& a_obj, const py::handle& b_obj) {
  FloatArray a = as_positions(a_obj, "reference");
  FloatArray b = as_positions(b_obj, "test");
  if (a.shape(0) != b.shape(0) || a.shape(1) != b.shape(1)) {
    raise_invalid("the sequences differ in shape: reference " + shape_of(a) + ", test " + shape_of(b));
  }
  const SequenceInfo info = info_of(a, 0.0);
  ReconstructionError e;
  {
    py::gil_scoped_release unlocked;
    e = take(compare(info, span_of(a), span_of(b)));
  }
  py::dict d;
  d["kg_error_percent"] = e.kg_error_percent;
  d["rmse"] = e.rmse;
  d["max_abs_error"] = e.max_abs_error;
  d["psnr_db"] = e.psnr_db;
  return d;
}

}  // namespace
}  // namespace meshseq::python

PYBIND11_MODULE(_meshseq, m) {
  using namespace meshseq::python;
  namespace mp = meshseq::python;
  m.doc() = "meshseq's compiled core (import meshseq, not this).";
  m.attr("__version__") = MESHSEQ_VERSION_STRING;

  g_error_type = PyErr_NewExceptionWithDoc(
      "meshseq.Error",
      "A failure of meshseq: the library's one-line message (naming the file, frame or byte offset), and .code, "
      "the kind of failure (\"invalid argument\", \"i/o error\", \"corrupt\", \"truncated\", \"unsupported\", "
      "\"limit exceeded\", \"out of memory\", \"internal error\").",
      PyExc_Exception, nullptr);
  if (g_error_type == nullptr) throw py::error_already_set();
  m.attr("Error") = py::handle(g_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    const auto raise_error = [](const std::string& message, const char* code) {
      py::object e = py::reinterpret_borrow<py::object>(g_error_type)(message);
      e.attr("code") = code;
      PyErr_SetObject(g_error_type, e.ptr());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const StatusError& e) {
      raise_error(e.status.message(), meshseq::status_code_name(e.status.code()));
    } catch (const std::bad_alloc&) {
      raise_error("out of memory", meshseq::status_code_name(meshseq::StatusCode::kOutOfMemory));
    }
  });

  m.def("encode", &mp::encode, py::arg("positions"), py::arg("faces"), py::kw_only(), py::arg("kg") = py::none(),
        py::arg("bpvf") = py::none(), py::arg("quality") = py::none(), py::arg("profile") = "default",
        py::arg("gof") = py::none(), py::arg("keep_vertex_order") = true, py::arg("levels") = py::none(),
        py::arg("clusters") = py::none(), py::arg("compensation") = true, py::arg("rate_plan") = "auto",
        py::arg("keep_model") = false, py::arg("frame_rate") = 0.0, py::arg("threads") = 0,
        py::arg("transform") = py::none(), py::arg("window") = py::none(),
        R"(Compresses an animation into the bytes of a .msq file.

positions: float32 array (frames, vertices, 3), finite (other floating
    dtypes are converted; a C-contiguous float32 array is read in place).
faces: integer array (faces, 3) of vertex indices, or None for a point cloud.
Rate control, the options of `meshseq encode`: kg, a target KG error in
percent; bpvf, a target in bits per vertex per frame; or neither, one
quantizer step per subband of the first frame's bounding-box diagonal x
2^-quality (default 10). profile: "default" (the best coder) or "paper"
(exactly the paper's). transform: "klt" (a trajectory KLT per window of
frames, the default profile's default) or "lifting" (the paper's, over
groups of frames); window: KLT frames per window (1..256; default: nearly
equal windows of at most 256). gof: lifting frames per group of frames
(default 32, a multiple of 2^levels; 0 = the whole sequence). keep_vertex_order: send the
permutation that restores the input order (else decoded vertices come in
the coder's order). levels (default 4), clusters (default 4 for "paper",
else 1), compensation, rate_plan ("auto", "sequence", "gof"), keep_model,
frame_rate (stored in the header), threads (0: one per core).
Raises meshseq.Error on any failure.)");

  m.def("decode", &mp::decode, py::arg("data"), py::kw_only(), py::arg("threads") = 0, py::arg("name") = "memory",
        R"(Decodes a whole .msq held in `data` (bytes or any buffer).

Returns (positions, faces): float32 (frames, vertices, 3) and uint32
(faces, 3). Raises meshseq.Error for a damaged file, its message starting
with `name`. threads: 0 one per core, 1 the calling thread alone.)");

  m.def("read", &mp::read, py::arg("path"), py::kw_only(), py::arg("mesh") = "", py::arg("start_number") = py::none(),
        R"(Reads an animation file: .pc2, .mdd (faces from `mesh`, an OBJ), a folder
of .obj files or a printf pattern ("frames/f_%04d.obj", first number
`start_number`), .obj, .gltf, .glb, .msq.

Returns (positions, faces): float32 (frames, vertices, 3), and uint32
(faces, 3) or None for a point cache read without a mesh. Notes that are not
errors (polygons triangulated, ...) are issued as warnings.)");

  m.def("write", &mp::write, py::arg("path"), py::arg("positions"), py::arg("faces") = py::none(), py::kw_only(),
        py::arg("frame_rate") = 0.0, py::arg("overwrite") = false, py::arg("start_number") = 1,
        R"(Writes an animation file in the format its path names (.pc2, .mdd, .obj
folder or pattern, .obj, .gltf, .glb; .msq files are made by encode()).

positions: float array (frames, vertices, 3); faces: integer (faces, 3), or
None for the point caches. Nothing appears at `path` unless the whole file is
written; an existing file is refused unless overwrite=True.)");

  m.def("error_metrics", &mp::error_metrics, py::arg("reference"), py::arg("test"),
        R"(The error of `test` against `reference`, two float arrays (frames,
vertices, 3) of one shape, as a dict: kg_error_percent (100 ||G - G'|| /
||G - E(G)||, E(G) the per-frame means), rmse (root mean square vertex
distance), max_abs_error (largest coordinate difference), psnr_db (20 log10
of the first reference frame's bounding-box diagonal / rmse; inf if equal).)");

  py::class_<PyDecoder>(m, "_Decoder")
      .def(py::init<const py::object&, int64_t, const std::string&>(), py::arg("data"), py::arg("threads"),
           py::arg("name"))
      .def("header", &PyDecoder::header)
      .def("faces", &PyDecoder::faces)
      .def("frame", &PyDecoder::frame, py::arg("index"))
      .def("gof", &PyDecoder::gof, py::arg("index"))
      .def("all_frames", &PyDecoder::all_frames);
}
