// python/src/module.cpp: the `meshsal._meshsal` extension module (docs/python.md is its contract).
//
// Options are the executables' flags: each call builds a CLI::App with the same option groups as
// the tool it stands for (apps/options_*.h, apps/job.h), turns the keyword arguments into its
// command line and parses it, so that defaults, validation and messages are the tools' own. The
// whole job (`compute`) is apps/job.h's `run_job`, as `meshsal` runs it. Meshes from arrays go
// through the library's reader (an in-memory binary PLY), so that they are built exactly as from
// a file: polygons fanned, degenerate faces dropped, non-manifold spots given vertex copies.
// Library calls run with the GIL released.
#include "cli.h"
#include "job.h"
#include "options_describe.h"
#include "options_fusion.h"
#include "options_prior.h"
#include "options_saliency.h"
#include "options_segment.h"
#include "options_smooth.h"
#include "options_up.h"

#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/metrics.h>
#include <meshsal/prior.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>
#include <meshsal/version.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace py = pybind11;
using namespace meshsal;

namespace {

// ---- exceptions --------------------------------------------------------------------------------

// The Python classes of error.h's hierarchy (created once, never freed: module lifetime).
PyObject* g_error = nullptr;
PyObject* g_input_error = nullptr;
PyObject* g_missing_error = nullptr;
PyObject* g_io_error = nullptr;
PyObject* g_option_error = nullptr;
PyObject* g_solver_error = nullptr;

PyObject* new_exception(py::module_& m, const char* name, const char* doc, std::vector<PyObject*> bases) {
  py::tuple b(bases.size());
  for (std::size_t i = 0; i < bases.size(); ++i) b[i] = py::reinterpret_borrow<py::object>(bases[i]);
  const std::string qualified = std::string("meshsal.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, b.ptr(), nullptr);
  if (!cls) throw py::error_already_set();
  m.attr(name) = py::reinterpret_borrow<py::object>(cls);
  return cls;
}

void register_exceptions(py::module_& m) {
  g_error = new_exception(m, "Error", "Base of every meshsal error (meshsal::Error).", {PyExc_Exception});
  g_input_error = new_exception(m, "InputError",
                                "The input's content is unusable: bad arrays, bad file content, a mesh "
                                "too small for the request.",
                                {g_error, PyExc_ValueError});
  g_missing_error = new_exception(m, "MissingPropertyError",
                                  "A stage's input lacks what an earlier stage writes; `.property` names "
                                  "it, `.stage` the stage that writes it.",
                                  {g_input_error});
  g_io_error = new_exception(m, "IOError", "A file could not be opened, read or written.", {g_error, PyExc_OSError});
  g_option_error = new_exception(m, "OptionError", "A bad option value.", {g_error, PyExc_ValueError});
  g_solver_error = new_exception(m, "SolverError", "A numerical method failed.", {g_error, PyExc_RuntimeError});
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const MissingPropertyError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(g_missing_error)(e.what());
      exc.attr("property") = e.property();
      exc.attr("stage") = e.stage();
      PyErr_SetObject(g_missing_error, exc.ptr());
    } catch (const InputError& e) {
      PyErr_SetString(g_input_error, e.what());
    } catch (const IOError& e) {
      PyErr_SetString(g_io_error, e.what());
    } catch (const OptionError& e) {
      PyErr_SetString(g_option_error, e.what());
    } catch (const SolverError& e) {
      PyErr_SetString(g_solver_error, e.what());
    } catch (const Error& e) {
      PyErr_SetString(g_error, e.what());
    }
  });
}

// ---- options: keyword arguments as the tool's command line -------------------------------------

std::string flag_of(const std::string& key) {
  std::string name = "--" + key;
  for (char& c : name)
    if (c == '_') c = '-';
  return name;
}

/// Parses `kwargs` with `app` as `tool` would parse "--key value ...": an unknown key is a
/// TypeError, a refused value an OptionError (a ValueError) with the tool's message, the flag's
/// name written as the keyword. None leaves an option at its default; True gives a flag, False
/// leaves it out; a list or tuple gives an option several values (range=(0, 1)).
void parse_kwargs(CLI::App& app, const py::kwargs& kwargs, const std::string& function) {
  std::vector<std::string> args{app.get_name()};
  std::vector<std::pair<std::string, std::string>> names;  // (--flag, keyword) for messages
  for (auto item : kwargs) {
    const std::string key = py::str(item.first);
    const std::string name = flag_of(key);
    const CLI::Option* opt = key == "help" || key == "version" || key.empty() || key[0] == '_'
                                 ? nullptr
                                 : app.get_option_no_throw(name);
    if (!opt || !opt->check_lname(name.substr(2)))
      throw py::type_error(function + "() got an unexpected keyword argument '" + key +
                           "' (options are the tool's flags with _ for -, docs/python.md)");
    names.emplace_back(name, key);
    py::handle v = item.second;
    const bool is_flag = opt->get_expected_max() == 0;
    if (v.is_none()) continue;
    if (py::isinstance<py::bool_>(v) || py::type::of(v).attr("__name__").cast<std::string>() == "bool_") {
      const bool b = v.cast<bool>();
      if (!is_flag)
        throw py::value_error(key + "=" + (b ? "True" : "False") + ": " + key + " takes a value");
      if (b) args.push_back(name);
      continue;
    }
    if (is_flag) throw py::value_error(key + " is a flag: give True or False");
    if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
      args.push_back(name);
      for (auto x : v) args.push_back(py::str(x));
      continue;
    }
    py::object s = py::hasattr(v, "__fspath__") ? py::module_::import("os").attr("fspath")(v) : py::str(v);
    args.push_back(name + "=" + s.cast<std::string>());
  }
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    std::string msg = cli::usage_message(e);
    const std::string see = " (see --help)";  // (the tool's pointer; here, docs/python.md)
    if (msg.size() > see.size() && msg.compare(msg.size() - see.size(), see.size(), see) == 0)
      msg.resize(msg.size() - see.size());
    for (const auto& [flag, key] : names) {  // "--segments must be ..." -> "segments must be ..."
      for (std::size_t at = msg.find(flag); at != std::string::npos; at = msg.find(flag, at + key.size())) {
        const std::size_t end = at + flag.size();
        if (end < msg.size() && (std::isalnum(static_cast<unsigned char>(msg[end])) || msg[end] == '-')) continue;
        msg.replace(at, flag.size(), key);
      }
    }
    throw OptionError(msg);
  }
}

/// --quiet, --verbose and --threads of one call, undone after it (the log level and the
/// OpenMP thread count are process-wide in the library).
class CommonScope {
public:
  explicit CommonScope(const cli::CommonOptions& c) : level_(log_level()) {
    set_log_level(c.quiet ? LogLevel::Quiet : (c.verbose ? LogLevel::Info : LogLevel::Warning));
#ifdef _OPENMP
    threads_ = omp_get_max_threads();
    if (c.threads > 0) omp_set_num_threads(c.threads);
#endif
  }
  ~CommonScope() {
    set_log_level(level_);
#ifdef _OPENMP
    omp_set_num_threads(threads_);
#endif
  }
  CommonScope(const CommonScope&) = delete;
  CommonScope& operator=(const CommonScope&) = delete;

private:
  LogLevel level_;
  int threads_ = 1;
};

void add_common(CLI::App& app, cli::CommonOptions& c) {
  app.add_flag("-q,--quiet", c.quiet, "Print nothing but errors");
  app.add_flag("-v,--verbose", c.verbose, "Print what each step does and how long it takes");
  app.add_option("-j,--threads", c.threads, "Worker threads (0 = every core)")->check(cli::at_least(0));
}

// ---- progress ----------------------------------------------------------------------------------

/// A Python callable as the library's progress sink: called with the GIL taken again, from
/// whichever thread reports; the first exception it raises stops further calls and is raised
/// again once the library call is over (`rethrow`).
class ProgressBridge {
public:
  explicit ProgressBridge(py::object callback) : callback_(std::move(callback)) {
    if (!callback_.is_none() && !PyCallable_Check(callback_.ptr()))
      throw py::type_error("progress must be a callable progress(label, fraction), or None");
  }
  ~ProgressBridge() {
    Py_XDECREF(type_);
    Py_XDECREF(value_);
    Py_XDECREF(trace_);
  }
  ProgressBridge(const ProgressBridge&) = delete;
  ProgressBridge& operator=(const ProgressBridge&) = delete;

  ProgressSink sink() {
    if (callback_.is_none()) return {};
    return [this](const std::string& label, double fraction) {
      py::gil_scoped_acquire gil;
      if (failed_) return;
      try {
        callback_(label, fraction);
      } catch (py::error_already_set& e) {
        failed_ = true;
        e.restore();
        PyErr_Fetch(&type_, &value_, &trace_);
      } catch (...) {
        failed_ = true;
      }
    };
  }
  /// With the GIL held.
  void rethrow() {
    if (!failed_ || !type_) return;
    PyErr_Restore(type_, value_, trace_);
    type_ = value_ = trace_ = nullptr;
    throw py::error_already_set();
  }

private:
  py::object callback_;
  bool failed_ = false;
  PyObject *type_ = nullptr, *value_ = nullptr, *trace_ = nullptr;
};

// ---- arrays ------------------------------------------------------------------------------------

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtype_text(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

char dtype_kind(const py::array& a) { return a.dtype().attr("kind").cast<std::string>()[0]; }

/// `obj` as a C-contiguous float64 array of shape (n, 3) (any real dtype converted).
py::array_t<double, py::array::c_style> vertex_array(py::handle obj) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error("V must be an array of shape (n, 3)");
  const char k = dtype_kind(a);
  if (k != 'f' && k != 'i' && k != 'u')
    throw py::type_error("V must hold real numbers, not " + dtype_text(a));
  if (a.ndim() != 2 || a.shape(1) != 3) throw InputError("V must have shape (n, 3), not " + shape_text(a));
  if (a.shape(0) == 0) throw InputError("V has no vertices");
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
}

/// `obj` as a C-contiguous int64 array of shape (m, 3) (any integer dtype converted).
py::array_t<std::int64_t, py::array::c_style> face_array(py::handle obj) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error("F must be an array of shape (m, 3)");
  const char k = dtype_kind(a);
  if (k != 'i' && k != 'u')
    throw py::type_error("F must hold integer vertex indices, not " + dtype_text(a));
  if (a.ndim() != 2 || a.shape(1) != 3) throw InputError("F must have shape (m, 3), not " + shape_text(a));
  if (a.shape(0) == 0) throw InputError("F has no faces");
  return py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
}

/// A per-vertex vector of float64 values (metrics).
std::vector<double> value_vector(py::handle obj, const char* what) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of shape (n,)");
  const char k = dtype_kind(a);
  if (k != 'f' && k != 'i' && k != 'u' && k != 'b')
    throw py::type_error(std::string(what) + " must hold real numbers, not " + dtype_text(a));
  if (a.ndim() != 1) throw InputError(std::string(what) + " must have shape (n,), not " + shape_text(a));
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  return std::vector<double>(d.data(), d.data() + d.size());
}

template <class T>
void put(std::string& out, T x) {
  char b[sizeof(T)];
  std::memcpy(b, &x, sizeof(T));
  out.append(b, sizeof(T));  // (x86-64: little-endian, as the header says)
}

/// V and F, checked, as the bytes of a binary PLY (float coordinates: the tools' readers keep
/// coordinates at float precision).
std::string ply_bytes(const py::array_t<double, py::array::c_style>& V,
                      const py::array_t<std::int64_t, py::array::c_style>& F) {
  const py::ssize_t n = V.shape(0), m = F.shape(0);
  if (n > static_cast<py::ssize_t>(INT32_MAX / 2)) throw InputError("V has too many vertices");
  if (m > static_cast<py::ssize_t>(INT32_MAX / 4)) throw InputError("F has too many faces");
  std::string out = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(m) + "\nproperty list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + static_cast<std::size_t>(n) * 12 + static_cast<std::size_t>(m) * 13);
  const double* v = V.data();
  for (py::ssize_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double x = v[3 * i + c];
      if (!std::isfinite(x)) throw InputError("V[" + std::to_string(i) + "] has a non-finite coordinate");
      if (std::fabs(x) > FLT_MAX)
        throw InputError("V[" + std::to_string(i) + "] has a coordinate beyond float range");
      put(out, static_cast<float>(x));
    }
  const std::int64_t* f = F.data();
  for (py::ssize_t j = 0; j < m; ++j) {
    out.push_back(3);
    for (int c = 0; c < 3; ++c) {
      const std::int64_t k = f[3 * j + c];
      if (k < 0 || k >= n)
        throw InputError("F[" + std::to_string(j) + "] has vertex index " + std::to_string(k) + ", V has " +
                         std::to_string(n) + " vertices");
      put(out, static_cast<std::int32_t>(k));
    }
  }
  return out;
}

/// Builds `mesh` from the PLY bytes (with the GIL released by the caller); the reader's "stdin"
/// is the arrays here.
void read_arrays(const std::string& bytes, Mesh& mesh) {
  std::istringstream in(bytes);
  try {
    read_mesh(in, "ply", mesh);
  } catch (const InputError& e) {
    std::string m = e.what();
    if (m.rfind("stdin: ", 0) == 0) m = "V, F: " + m.substr(7);
    throw InputError(m);
  }
}

// ---- Mesh --------------------------------------------------------------------------------------

struct MeshState;

/// What a NumPy view of a property keeps alive: the mesh, or, once detached, its own copy of the
/// values (a stage may replace or remove a property: before a stage runs, every live view takes
/// over the storage it shows, and the mesh gets a copy).
struct View {
  std::shared_ptr<MeshState> owner;
  std::string name;
  bool is_int = false;
  std::vector<float> floats;
  std::vector<int> ints;
};

struct MeshState {
  Mesh mesh;
  std::vector<std::weak_ptr<View>> views;
  bool busy = false;  ///< a stage runs on it (with the GIL released)

  void detach_views() {
    for (auto& w : views)
      if (auto v = w.lock()) {
        if (v->is_int) {
          OpenMesh::VPropHandleT<int> h;
          if (mesh.get_property_handle(h, v->name)) {
            auto& data = mesh.property(h).data_vector();
            v->ints = std::move(data);
            data = v->ints;
          }
        } else {
          OpenMesh::VPropHandleT<float> h;
          if (mesh.get_property_handle(h, v->name)) {
            auto& data = mesh.property(h).data_vector();
            v->floats = std::move(data);
            data = v->floats;
          }
        }
      }
    views.clear();
  }
};

using MeshPtr = std::shared_ptr<MeshState>;

/// Marks a mesh busy for one library call that releases the GIL (refusing a second thread's
/// calls meanwhile); a call that changes the mesh detaches the views first.
class Busy {
public:
  explicit Busy(MeshState& s, bool changes = true) : s_(s) {
    if (s_.busy) throw py::value_error("this Mesh is busy: another thread runs a stage on it");
    s_.busy = true;
    if (changes) s_.detach_views();
  }
  ~Busy() { s_.busy = false; }
  Busy(const Busy&) = delete;
  Busy& operator=(const Busy&) = delete;

private:
  MeshState& s_;
};

void check_idle(const MeshState& s) {
  if (s.busy) throw py::value_error("this Mesh is busy: another thread runs a stage on it");
}

py::capsule keeper(std::shared_ptr<void> p) {
  return py::capsule(new std::shared_ptr<void>(std::move(p)),
                     [](void* q) { delete static_cast<std::shared_ptr<void>*>(q); });
}

template <class T>
py::array read_only_view(std::vector<py::ssize_t> shape, const T* data, py::capsule base) {
  py::array a(py::dtype::of<T>(), std::move(shape), {}, data, base);
  a.attr("flags").attr("writeable") = false;
  return a;
}

std::string path_arg(py::handle p) { return py::module_::import("os").attr("fspath")(p).cast<std::string>(); }

py::object json_record(const Mesh& mesh, const std::string& stage) {
  const std::string r = run_record(mesh, stage);
  if (r.empty()) return py::none();
  return py::module_::import("json").attr("loads")(r);
}

MeshPtr mesh_from_arrays(py::handle V, py::handle F) {
  const std::string bytes = ply_bytes(vertex_array(V), face_array(F));
  auto s = std::make_shared<MeshState>();
  py::gil_scoped_release nogil;
  read_arrays(bytes, s->mesh);
  return s;
}

MeshPtr mesh_from_file(const std::string& path) {
  auto s = std::make_shared<MeshState>();
  py::gil_scoped_release nogil;
  read_mesh(path, s->mesh);
  return s;
}

/// The vertex property `name` as an array: a read-only view for float and int maps, a copy
/// (n, k) for a descriptor; a mesh property as a Python value.
py::object property_of(const MeshPtr& s, const std::string& name) {
  check_idle(*s);
  Mesh& mesh = s->mesh;
  const py::ssize_t n = static_cast<py::ssize_t>(mesh.n_vertices());
  {
    OpenMesh::VPropHandleT<float> h;
    if (mesh.get_property_handle(h, name)) {
      auto v = std::make_shared<View>(View{s, name, false, {}, {}});
      s->views.push_back(v);
      return read_only_view<float>({n}, mesh.property(h).data_vector().data(), keeper(v));
    }
  }
  {
    OpenMesh::VPropHandleT<int> h;
    if (mesh.get_property_handle(h, name)) {
      auto v = std::make_shared<View>(View{s, name, true, {}, {}});
      s->views.push_back(v);
      return read_only_view<int>({n}, mesh.property(h).data_vector().data(), keeper(v));
    }
  }
  {
    OpenMesh::VPropHandleT<std::vector<float>> h;
    if (mesh.get_property_handle(h, name)) {
      const auto& data = mesh.property(h).data_vector();
      const std::size_t k = data.empty() ? 0 : data[0].size();
      py::array_t<float> out({n, static_cast<py::ssize_t>(k)});
      float* o = out.mutable_data();
      for (std::size_t i = 0; i < data.size(); ++i) {
        if (data[i].size() != k)
          throw InputError("vertex property '" + name + "' has " + std::to_string(data[i].size()) +
                           " values at vertex " + std::to_string(i) + ", " + std::to_string(k) + " at vertex 0");
        std::copy(data[i].begin(), data[i].end(), o + i * k);
      }
      return std::move(out);
    }
  }
  {
    OpenMesh::MPropHandleT<std::string> h;
    if (mesh.get_property_handle(h, name)) return py::str(mesh.property(h));
  }
  {
    OpenMesh::MPropHandleT<int> h;
    if (mesh.get_property_handle(h, name)) return py::int_(mesh.property(h));
  }
  {
    OpenMesh::MPropHandleT<float> h;
    if (mesh.get_property_handle(h, name)) return py::float_(mesh.property(h));
  }
  for (const auto& p : props::contract())
    if (p.name == name) {
      const props::Entity e = p.entity == "mesh" ? props::Entity::Mesh : props::Entity::Vertex;
      props::throw_missing(mesh, e, p.name.c_str(), p.type_name.c_str(), p.written_by.c_str(), "Mesh.property");
    }
  throw py::key_error("no vertex or mesh property '" + name + "'");
}

std::vector<std::string> property_names(const MeshState& s) {
  std::vector<std::string> names;
  auto add = [&](auto begin, auto end) {
    for (auto it = begin; it != end; ++it)
      if (*it && !(*it)->name().empty() && (*it)->name()[0] != '<' &&  // (anonymous ones: "<vprop>")
          !((*it)->name().size() > 1 && (*it)->name()[1] == ':'))         // (OpenMesh's own: "v:points")
        names.push_back((*it)->name());
  };
  add(s.mesh.vprops_begin(), s.mesh.vprops_end());
  add(s.mesh.mprops_begin(), s.mesh.mprops_end());
  return names;
}

/// Per input vertex: the file's vertices (float64 (n, 3)) and the triangles by file vertex (int32).
py::tuple source_arrays(const Mesh& mesh) {
  const std::size_t n = source_vertex_count(mesh);
  py::array_t<double> V({static_cast<py::ssize_t>(n), py::ssize_t(3)});
  py::array_t<std::int32_t> F({static_cast<py::ssize_t>(mesh.n_faces()), py::ssize_t(3)});
  double* v = V.mutable_data();
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) v[3 * i + c] = mesh.point(Mesh::VertexHandle(static_cast<int>(i)))[c];
  const auto hs = props::find(mesh, props::source_vertex);
  std::int32_t* f = F.mutable_data();
  std::size_t k = 0;
  for (auto fh : mesh.faces())
    for (auto vh : mesh.fv_range(fh)) f[k++] = hs ? mesh.property(*hs, vh) : vh.idx();
  return py::make_tuple(V, F);
}

py::array_t<double> as_array(const std::vector<double>& x) {
  py::array_t<double> a(static_cast<py::ssize_t>(x.size()));
  std::copy(x.begin(), x.end(), a.mutable_data());
  return a;
}

// ---- the stages --------------------------------------------------------------------------------

// The `progress` keyword argument (a callable, or None when absent), taken out of kwargs.
py::object pop_progress(py::kwargs& kwargs) {
  if (!kwargs.contains("progress")) return py::none();
  py::object p = kwargs["progress"];
  PyDict_DelItemString(kwargs.ptr(), "progress");
  return p;
}

// One stage as its executable runs it: `add` puts the stage's option groups on a CLI app named
// after the executable, the keyword arguments (but `progress`) are parsed there with the common
// ones, and `work` runs on the mesh without the GIL, describe's progress going to `progress`.
template <class Add, class Work>
void run_stage(MeshState& s, const char* executable, py::kwargs& kwargs, const std::string& function, Add add,
               Work work) {
  py::object progress = pop_progress(kwargs);
  CLI::App app{"", executable};
  cli::CommonOptions common;
  add(app);
  add_common(app, common);
  parse_kwargs(app, kwargs, function);
  ProgressBridge bridge(std::move(progress));
  {
    Busy busy(s);
    CommonScope scope(common);
    py::gil_scoped_release nogil;
    ProgressSinkScope sink(bridge.sink());
    work(s.mesh);
  }
  bridge.rethrow();
}

py::dict stage_describe(const MeshPtr& s, py::kwargs kwargs) {
  DescribeOptions o;
  run_stage(*s, "meshsal-describe", kwargs, "describe", [&](CLI::App& app) { cli::add_describe_options(app, o); },
            [&](Mesh& m) { describe(m, o); });
  return json_record(s->mesh, "describe");
}

py::dict stage_segment(const MeshPtr& s, py::kwargs kwargs) {
  SegmentOptions o;
  run_stage(*s, "meshsal-segment", kwargs, "segment", [&](CLI::App& app) { cli::add_segment_options(app, o); },
            [&](Mesh& m) { segment(m, o); });
  return json_record(s->mesh, "segment");
}

py::dict stage_saliency(const MeshPtr& s, py::kwargs kwargs) {
  SaliencyOptions o;
  run_stage(
      *s, "meshsal-saliency", kwargs, "saliency",
      [&](CLI::App& app) {
        cli::add_saliency_options(app, o);
        cli::add_up_option(&app, o.up);
      },
      [&](Mesh& m) { saliency(m, o); });
  return json_record(s->mesh, "saliency");
}

/// As meshsal-smooth: the smooth stage, the fusion (unless preset="paper"), the height prior.
py::dict stage_smooth(const MeshPtr& s, py::kwargs kwargs) {
  SmoothOptions o;
  cli::PriorFlags prior;
  cli::FusionFlags fusion;
  run_stage(
      *s, "meshsal-smooth", kwargs, "smooth",
      [&](CLI::App& app) {
        cli::add_smooth_options(app, o);
        cli::add_fusion_options(app, fusion);
        cli::add_prior_options(app, prior);
        cli::add_up_option(&app, prior.up);
      },
      [&](Mesh& m) {
        const FusionOptions f = fusion.resolved();
        smooth(m, o);
        if (fusion.enabled()) fuse(m, f);
        if (prior.enabled()) height_prior(m, prior.options());
      });
  py::dict record = json_record(s->mesh, "smooth");
  if (fusion.enabled()) record["fusion"] = json_record(s->mesh, "fusion");
  if (prior.enabled()) record["prior"] = json_record(s->mesh, "prior");
  return record;
}

// ---- the whole job -----------------------------------------------------------------------------

py::array_t<double> compute(py::object V, py::object F, py::kwargs kwargs) {
  py::object progress = pop_progress(kwargs);
  CLI::App app{"", "meshsal"};
  cli::JobOptions job;
  cli::CommonOptions common;
  cli::add_job_options(app, job);
  add_common(app, common);
  parse_kwargs(app, kwargs, "compute");
  const bool from_file = py::isinstance<py::str>(V) || py::hasattr(V, "__fspath__");
  if (from_file && !F.is_none()) throw py::type_error("compute(path) takes no F");
  if (!from_file && F.is_none()) throw py::type_error("compute() needs V and F, or a mesh file's path");
  std::string bytes, path;
  if (from_file) path = path_arg(V);
  else bytes = ply_bytes(vertex_array(V), face_array(F));
  ProgressBridge bridge(std::move(progress));
  std::vector<double> values;
  {
    CommonScope scope(common);
    py::gil_scoped_release nogil;
    ProgressSinkScope sink(bridge.sink());
    cli::finish_job_options(app, job);
    const FusionOptions fusion_options = job.fusion.resolved();
    Mesh mesh;
    if (from_file) read_mesh(path, mesh);
    else read_arrays(bytes, mesh);
    bytes.clear();
    cli::run_job(mesh, job, fusion_options);
    cli::render_job_picture(mesh, job);
    values = source_values(mesh, props::saliency.name);
  }
  bridge.rethrow();
  return as_array(values);
}

// ---- files -------------------------------------------------------------------------------------

void write_text_mesh(const std::string& path, const std::string& format,
                     const py::array_t<double, py::array::c_style>& V,
                     const py::array_t<std::int64_t, py::array::c_style>& F) {
  const double* v = V.data();
  const std::int64_t* f = F.data();
  const py::ssize_t n = V.shape(0), m = F.shape(0);
  write_atomically(path, [&](std::ostream& out) {
    char b[96];
    if (format == "off") out << "OFF\n" << n << " " << m << " 0\n";
    for (py::ssize_t i = 0; i < n; ++i) {
      std::snprintf(b, sizeof b, "%s%.17g %.17g %.17g\n", format == "obj" ? "v " : "", v[3 * i], v[3 * i + 1],
                    v[3 * i + 2]);
      out << b;
    }
    for (py::ssize_t j = 0; j < m; ++j) {
      const int o = format == "obj" ? 1 : 0;
      std::snprintf(b, sizeof b, "%s%lld %lld %lld\n", format == "obj" ? "f " : "3 ", (long long)f[3 * j] + o,
                    (long long)f[3 * j + 1] + o, (long long)f[3 * j + 2] + o);
      out << b;
    }
  });
}

void write_mesh_py(py::object path_obj, py::object V_obj, py::object F_obj, py::kwargs arrays) {
  const std::string path = path_arg(path_obj);
  const std::string format = format_of(path);
  if (format != "om" && format != "ply" && format != "obj" && format != "off")
    throw OptionError(path + ": write_mesh writes .om, .ply, .obj or .off");
  const auto V = vertex_array(V_obj);
  const auto F = face_array(F_obj);
  const std::string bytes = ply_bytes(V, F);  // (checks V and F)
  if (format == "obj" || format == "off") {
    if (arrays.size() > 0)
      throw OptionError("." + format + " holds no vertex arrays (write .om or .ply)");
    py::gil_scoped_release nogil;
    write_text_mesh(path, format, V, F);
    return;
  }
  if (format == "ply" && arrays.size() > 1)
    throw OptionError(".ply holds one vertex array (as quality and colours), not " + std::to_string(arrays.size()));
  const py::ssize_t n = V.shape(0);
  struct Column {
    std::string name;
    py::array data;
    char kind;
  };
  std::vector<Column> columns;
  for (auto item : arrays) {
    // meshsal's reader keeps the meshsal.* properties only (docs/om-contract.md)
    const std::string key = py::str(item.first);
    const std::string name = key.rfind("meshsal.", 0) == 0 ? key : "meshsal." + key;
    if (name == props::source_vertex.name)
      throw OptionError("property name '" + name + "' is the reader's (the map to the file's vertices)");
    py::array a = py::array::ensure(item.second);
    if (!a) throw py::type_error(name + " must be an array");
    char k = dtype_kind(a);
    if (k != 'f' && k != 'i' && k != 'u' && k != 'b')
      throw py::type_error(name + " must hold numbers, not " + dtype_text(a));
    if (a.ndim() < 1 || a.ndim() > 2 || a.shape(0) != n || (a.ndim() == 2 && k != 'f') ||
        (a.ndim() == 2 && format == "ply"))
      throw InputError(name + " must have shape (" + std::to_string(n) + ",)" +
                       (k == 'f' && format == "om" ? " or (" + std::to_string(n) + ", k)" : "") + ", not " +
                       shape_text(a));
    if (k == 'f') a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
    else a = py::array_t<int, py::array::c_style | py::array::forcecast>::ensure(a);
    columns.push_back({name, a, k == 'f' ? 'f' : 'i'});
  }
  Mesh mesh;
  {
    py::gil_scoped_release nogil;
    read_arrays(bytes, mesh);
  }
  const auto hs = props::require(mesh, props::source_vertex, "write_mesh");
  for (const Column& c : columns) {
    if (c.kind == 'i') {
      OpenMesh::VPropHandleT<int> h;
      mesh.add_property(h, c.name);
      mesh.property(h).set_persistent(true);
      const int* d = static_cast<const int*>(c.data.data());
      for (auto v : mesh.vertices()) mesh.property(h, v) = d[mesh.property(hs, v)];
    } else if (c.data.ndim() == 1) {
      OpenMesh::VPropHandleT<float> h;
      mesh.add_property(h, c.name);
      mesh.property(h).set_persistent(true);
      const float* d = static_cast<const float*>(c.data.data());
      for (auto v : mesh.vertices()) mesh.property(h, v) = d[mesh.property(hs, v)];
    } else {
      OpenMesh::VPropHandleT<std::vector<float>> h;
      mesh.add_property(h, c.name);
      mesh.property(h).set_persistent(true);
      const float* d = static_cast<const float*>(c.data.data());
      const std::size_t k = static_cast<std::size_t>(c.data.shape(1));
      for (auto v : mesh.vertices()) {
        const float* row = d + static_cast<std::size_t>(mesh.property(hs, v)) * k;
        mesh.property(h, v).assign(row, row + k);
      }
    }
  }
  PlyExport ply;
  if (format == "ply" && !columns.empty()) {
    const Column& c = columns[0];
    ply.color_property = c.name;
    if (c.kind == 'f') {
      ply.quality_property = c.name;
      const float* d = static_cast<const float*>(c.data.data());
      bool unit = true;
      for (py::ssize_t i = 0; i < n; ++i) unit = unit && d[i] >= 0.0f && d[i] <= 1.0f;
      if (!unit) ply.lo = ply.hi = 0.0;  // the values' own range
    }
  }
  py::gil_scoped_release nogil;
  if (format == "om") write_mesh(mesh, path);
  else write_ply(mesh, path, ply);
}

py::dict metrics_py(py::handle map, py::handle gt, py::object areas, double positive_fraction) {
  const std::vector<double> m = value_vector(map, "map"), g = value_vector(gt, "ground_truth");
  std::vector<double> w;
  if (!areas.is_none()) w = value_vector(areas, "areas");
  MetricOptions o;
  o.positive_fraction = positive_fraction;
  MetricScores s;
  {
    py::gil_scoped_release nogil;
    s = score(m, g, areas.is_none() ? nullptr : &w, o);
  }
  py::dict d;
  d["lcc"] = s.lcc;
  d["lcc_area"] = s.lcc_weighted;
  d["auc"] = s.auc;
  d["nss"] = s.nss;
  d["kld"] = s.kld;
  d["scored"] = s.scored;
  d["positives"] = s.positives;
  return d;
}

}  // namespace

PYBIND11_MODULE(_meshsal, m) {
  m.doc() = "meshsal: per-vertex mesh saliency (absorbing Markov chains) on NumPy arrays; docs/python.md";
  m.attr("__version__") = version();
  register_exceptions(m);

  m.def(
      "read_mesh",
      [](py::object path) {
        MeshPtr s = mesh_from_file(path_arg(path));
        return source_arrays(s->mesh);
      },
      py::arg("path"),
      "read_mesh(path) -> (V, F): a mesh file (.obj .off .ply .stl .om) as float64 vertices (n, 3)\n"
      "in the file's order and int32 triangles (m, 3) by file vertex (polygons fanned, degenerate\n"
      "faces dropped).");
  m.def("write_mesh", &write_mesh_py, py::arg("path"), py::arg("V"), py::arg("F"),
        "write_mesh(path, V, F, **vertex_arrays): .om (every array the vertex property meshsal.<name>:\n"
        "float (n,) -> float, int (n,) -> int32, float (n, k) -> float[k]), .ply (one array: quality\n"
        "and viridis colours, or ids as colours), .obj or .off (no arrays). Written atomically.");
  m.def("compute", &compute, py::arg("V"), py::arg("F") = py::none(),
        "compute(V, F, **options) -> ndarray (n,) float64 in [0, 1]: the whole job, as\n"
        "`meshsal IN OUT.txt --option value ...` (options: the tool's flags with _ for -);\n"
        "compute(path, **options) reads a mesh file. progress=callable(label, fraction).");
  m.def("metrics", &metrics_py, py::arg("map"), py::arg("ground_truth"), py::arg("areas") = py::none(),
        py::arg("positive_fraction") = MetricOptions{}.positive_fraction,
        "metrics(map, ground_truth, areas=None) -> dict(lcc, lcc_area, auc, nss, kld, scored,\n"
        "positives), as meshsal-eval MAP GT prints them (nan in the ground truth: no value;\n"
        "lcc_area is nan without areas).");

  py::class_<MeshState, MeshPtr>(m, "Mesh",
                                 "A mesh and the properties its stages write (the .om contract, "
                                 "docs/om-contract.md).")
      .def(py::init(&mesh_from_arrays), py::arg("V"), py::arg("F"),
           "Mesh(V, F): from float vertices (n, 3) and integer triangles (m, 3), built as the tools "
           "build a file's mesh.")
      .def_static(
          "load", [](py::object path) { return mesh_from_file(path_arg(path)); }, py::arg("path"),
          "Mesh.load(path): any mesh file, or an .om an executable wrote (with its properties).")
      .def(
          "save",
          [](const MeshPtr& s, py::object path) {
            const std::string p = path_arg(path);
            Busy busy(*s, false);
            py::gil_scoped_release nogil;
            write_mesh(s->mesh, p);
          },
          py::arg("path"), "save(path): writes the .om (every property) the executables read; atomic.")
      .def("describe", &stage_describe, "describe(**options) -> record: as meshsal-describe")
      .def("segment", &stage_segment, "segment(**options) -> record: as meshsal-segment")
      .def("saliency", &stage_saliency, "saliency(**options) -> record: as meshsal-saliency")
      .def("smooth", &stage_smooth,
           "smooth(**options) -> record: as meshsal-smooth (the fusion unless preset='paper', and the "
           "height prior; their records under 'fusion' and 'prior')")
      .def("property", &property_of, py::arg("name"),
           "property(name): a vertex property, per mesh vertex (n_vertices): a read-only view (n,) "
           "for maps and ids, a copy (n, k) for meshsal.zernike; a mesh property as str or int.")
      .def("properties", [](const MeshPtr& s) { return property_names(*s); },
           "Names of the vertex and mesh properties the mesh has.")
      .def(
          "values",
          [](const MeshPtr& s, const std::string& name) {
            check_idle(*s);
            return as_array(source_values(s->mesh, name));
          },
          py::arg("name"), "values(name) -> float64 (n_source,): a float or int vertex property per input vertex.")
      .def(
          "record",
          [](const MeshPtr& s, const std::string& stage) {
            check_idle(*s);
            return json_record(s->mesh, stage);
          },
          py::arg("stage"), "record(stage) -> dict or None: meshsal.run.<stage> as stored.")
      .def(
          "vertex_areas",
          [](const MeshPtr& s) {
            check_idle(*s);
            return as_array(vertex_areas(s->mesh));
          },
          "Per input vertex: a third of the incident triangles' areas (metrics' weights).")
      .def(
          "arrays", [](const MeshPtr& s) { check_idle(*s); return source_arrays(s->mesh); },
          "(V, F) per input vertex, as read_mesh gives them.")
      .def_property_readonly(
          "vertices",
          [](const MeshPtr& s) {
            const py::ssize_t n = static_cast<py::ssize_t>(s->mesh.n_vertices());
            return read_only_view<double>({n, 3}, s->mesh.points()->data(), keeper(s));
          },
          "Read-only view (n_vertices, 3) of the mesh's points (copies at non-manifold spots included).")
      .def_property_readonly(
          "faces",
          [](const MeshPtr& s) {
            py::array_t<std::int32_t> F({static_cast<py::ssize_t>(s->mesh.n_faces()), py::ssize_t(3)});
            std::int32_t* f = F.mutable_data();
            std::size_t k = 0;
            for (auto fh : s->mesh.faces())
              for (auto vh : s->mesh.fv_range(fh)) f[k++] = vh.idx();
            return F;
          },
          "Triangles (n_faces, 3) by mesh vertex.")
      .def_property_readonly("n_vertices", [](const MeshPtr& s) { return s->mesh.n_vertices(); })
      .def_property_readonly("n_faces", [](const MeshPtr& s) { return s->mesh.n_faces(); })
      .def_property_readonly("n_source", [](const MeshPtr& s) { return source_vertex_count(s->mesh); },
                             "Vertices of the input (file or V); values() has this many.")
      .def("__repr__", [](const MeshPtr& s) {
        return "<meshsal.Mesh " + std::to_string(s->mesh.n_vertices()) + " vertices, " +
               std::to_string(s->mesh.n_faces()) + " faces>";
      });
}
