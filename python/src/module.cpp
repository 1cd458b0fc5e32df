// The Python module `hapticloc._hapticloc` (re-exported by the package `hapticloc`, docs/python.md):
// the library's corpus, simulator, map, models, particle filter and evaluation over numpy arrays.
// Arrays the library owns are returned as read-only views tied to their owner (no copies); bad
// input raises ValueError (hapticloc.InputError, with file, line and field, for data files); the
// GIL is released around every call that may take long.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/eval/evaluation.hpp"
#include "hapticloc/eval/map_query.hpp"
#include "hapticloc/eval/parameter_fit.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/eval/tactile_svd.hpp"
#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/map/map_file.hpp"
#include "hapticloc/models/channel_groups.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/sim_config.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

#ifndef HAPTICLOC_VERSION
#define HAPTICLOC_VERSION "unknown"
#endif

namespace py = pybind11;
using namespace hapticloc;

namespace {

using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// ---- JSON <-> Python (through the json module: exact for every JSON value)
py::object to_py(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }
nlohmann::json to_json(const py::handle& o, const std::string& what) {
  std::string text;
  try {
    text = py::module_::import("json").attr("dumps")(o).cast<std::string>();
  } catch (const py::error_already_set& e) {
    throw ConfigError(what + ": not representable as JSON: " + std::string(e.what()));
  }
  return parse_json(text, what);
}

// A read-only 1-D or 2-D view of `data`, kept alive by `owner`.
template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, const py::handle& owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t s = sizeof(T);
  for (std::size_t i = shape.size(); i-- > 0;) {
    strides[i] = s;
    s *= shape[i];
  }
  py::array a(py::dtype::of<T>(), shape, strides, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}
template <class T>
py::array copy_array(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

// ---- Argument checks (ValueError through ConfigError)
StateMatrix states_of(const DArray& a, const std::string& what) {
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw ConfigError(what + " must have shape [N, 2] (x, y per row), got " + std::to_string(a.ndim()) + "-D array");
  StateMatrix s(a.shape(0), 2);
  if (a.shape(0) > 0) std::memcpy(s.data(), a.data(), static_cast<std::size_t>(a.shape(0)) * 2 * sizeof(double));
  return s;
}
Measurement measurement_of(const DArray& a, std::size_t channels, const std::string& what) {
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != channels)
    throw ConfigError(what + " must be a 1-D array of the map's " + std::to_string(channels) + " channels, got shape [" +
                      (a.ndim() >= 1 ? std::to_string(a.shape(0)) : std::string()) + (a.ndim() > 1 ? ", ..." : "") + "]");
  Measurement z(static_cast<Eigen::Index>(channels));
  std::memcpy(z.data(), a.data(), channels * sizeof(double));
  return z;
}
Point2 point_of(const DArray& a, const std::string& what) {
  if (a.ndim() != 1 || a.shape(0) != 2) throw ConfigError(what + " must be 2 numbers (dx, dy)");
  const Point2 p{a.at(0), a.at(1)};
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw ConfigError(what + " must be finite");
  return p;
}
double real_of(const py::handle& v, const std::string& name, double lo, double hi, bool lo_open) {
  double x;
  try {
    x = v.cast<double>();
  } catch (const py::cast_error&) {
    throw ConfigError(name + " must be a number");
  }
  if (!std::isfinite(x) || x < lo || x > hi || (lo_open && x == lo))
    throw ConfigError(name + " = " + std::to_string(x) + " is outside " + (lo_open ? "(" : "[") + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
  return x;
}
std::size_t count_of(const py::handle& v, const std::string& name, std::size_t lo, std::size_t hi) {
  if (py::isinstance<py::bool_>(v) || !py::isinstance<py::int_>(v)) throw ConfigError(name + " must be an integer");
  const long long x = v.cast<long long>();
  if (x < static_cast<long long>(lo) || static_cast<unsigned long long>(x) > hi)
    throw ConfigError(name + " = " + std::to_string(x) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<std::size_t>(x);
}
std::uint64_t seed_of(const py::handle& v) {
  if (py::isinstance<py::bool_>(v) || !py::isinstance<py::int_>(v)) throw ConfigError("seed must be an integer");
  try {
    return v.cast<std::uint64_t>();
  } catch (const py::cast_error&) {
    throw ConfigError("seed must be in [0, 2^64)");
  }
}

// ---- Wrappers: the library shares maps and models as shared_ptr<const T>.
struct PyMap {
  std::shared_ptr<const HapticMap> map;
};

struct PyModel {
  MeasurementModelPtr model;
  std::shared_ptr<const HapticMap> map;
  ModelConfig config;
  std::unique_ptr<ModelWorkspace> ws;  // guarded by mu: one Python model may be called from many threads
  std::mutex mu;
};

const char* kModelParams = "k, floor_fraction, proprio_channels, tactile_channels, gmm_sigma_x, gmm_sigma_t, "
                           "gmm_cutoff_sigmas, state_grid";

// Model parameters from keyword arguments (the CLI's model options; names as ModelConfig's). Keys
// it uses are removed from `kw`. Defaults are the paper's, k the map's.
ModelConfig model_config(const HapticMap& map, py::dict& kw) {
  ModelConfig c;
  c.k = map.config().k;
  auto take = [&kw](const char* name) -> std::optional<py::object> {
    if (!kw.contains(name)) return std::nullopt;
    py::object v = kw[name];
    PyDict_DelItemString(kw.ptr(), name);
    return v;
  };
  auto auto_or_real = [](const py::object& v, const std::string& name, double auto_value, double lo, bool lo_open) {
    if (py::isinstance<py::str>(v)) {
      if (v.cast<std::string>() == "auto") return auto_value;
      throw ConfigError(name + " must be a number or 'auto'");
    }
    return real_of(v, name, lo, 1e6, lo_open);
  };
  if (auto v = take("k")) c.k = count_of(*v, "k", 1, limits::kMaxK);
  if (auto v = take("floor_fraction")) c.floor_fraction = real_of(*v, "floor_fraction", 0.0, 1e3, false);
  if (auto v = take("proprio_channels")) c.proprio_channels = py::str(*v).cast<std::string>();
  if (auto v = take("tactile_channels")) c.tactile_channels = py::str(*v).cast<std::string>();
  if (auto v = take("gmm_sigma_x")) c.gmm_sigma_x = real_of(*v, "gmm_sigma_x", 0.0, 1e6, true);
  if (auto v = take("gmm_sigma_t")) c.gmm_sigma_t = auto_or_real(*v, "gmm_sigma_t", 0.0, 0.0, true);
  if (auto v = take("gmm_cutoff_sigmas")) c.gmm_cutoff_sigmas = real_of(*v, "gmm_cutoff_sigmas", 0.0, 1e3, true);
  if (auto v = take("state_grid")) c.state_grid = auto_or_real(*v, "state_grid", -1.0, 0.0, false);
  if (c.k > map.size())
    throw ConfigError("k = " + std::to_string(c.k) + " is larger than the map (" + std::to_string(map.size()) +
                      " training pairs)");
  return c;
}

// The parameters a caller passed among those `hapticloc fit` stores: they override the map's values, as
// the CLI's options do. Read before model_config / filter_config take them out of `kw`.
std::vector<std::string> given_fit_params(const py::dict& kw) {
  std::vector<std::string> given;
  for (const char* n : {"k", "floor_fraction", "gmm_sigma_x", "gmm_sigma_t", "process_var", "inject_fraction"})
    if (kw.contains(n)) given.push_back(n);
  return given;
}

// The map's fitted values for `model` (format v2, docs/models.md "Fitting") over the defaults, except `given`.
std::vector<std::string> apply_map_fit(const HapticMap& map, const std::string& model,
                                       const std::vector<std::string>& given, ModelConfig& mc, FilterConfig& fc) {
  if (!map.config().fitted) return {};
  return apply_fitted(*map.config().fitted, model, mc, fc, given);
}

void no_more(const py::dict& kw, const std::string& where, const std::string& valid) {
  if (kw.empty()) return;
  std::string names;
  for (auto item : kw) names += (names.empty() ? "" : ", ") + py::str(item.first).cast<std::string>();
  throw ConfigError(where + ": unknown parameter(s) " + names + " (valid: " + valid + ")");
}

// The CLI's limit on channels per group (apps/hapticloc/options.cpp check_model_limits).
void check_groups(const std::string& name, const HapticMap& map, const ModelConfig& c) {
  const auto names = model_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) return;  // make_model lists the valid ones
  std::vector<std::pair<std::string, std::size_t>> groups;
  if (name.rfind("proprio", 0) == 0)
    groups.push_back({"the proprioceptive channels (" + c.proprio_channels + ")",
                      select_channels(map.channels(), c.proprio_channels, name).size()});
  if (name.find("tactile") != std::string::npos)
    for (const auto& g : tactile_groups(map.channels(), c.tactile_channels, name))
      groups.push_back({"tactile sensor '" + g.sensor + "'", g.channels.size()});
  for (const auto& [g, d] : groups)
    if (d > limits::kMaxChannelsPerGroup)
      throw ConfigError("model '" + name + "': " + g + " has " + std::to_string(d) + " channels, more than the limit of " +
                        std::to_string(limits::kMaxChannelsPerGroup) + " per group");
}

std::shared_ptr<PyModel> build_model(const PyMap& m, const std::string& name, const ModelConfig& c) {
  check_groups(name, *m.map, c);
  auto pm = std::make_shared<PyModel>();
  {
    py::gil_scoped_release nogil;
    pm->model = make_model(name, m.map, c);
    pm->ws = pm->model->make_workspace();
  }
  pm->map = m.map;
  pm->config = c;
  return pm;
}

py::dict config_dict(const ModelConfig& c) {
  py::dict d;
  d["k"] = c.k;
  d["floor_fraction"] = c.floor_fraction;
  d["proprio_channels"] = c.proprio_channels;
  d["tactile_channels"] = c.tactile_channels;
  d["gmm_sigma_x"] = c.gmm_sigma_x;
  d["gmm_sigma_t"] = c.gmm_sigma_t <= 0 ? py::object(py::str("auto")) : py::object(py::float_(c.gmm_sigma_t));
  d["gmm_cutoff_sigmas"] = c.gmm_cutoff_sigmas;
  d["state_grid"] = c.state_grid < 0 ? py::object(py::str("auto")) : py::object(py::float_(c.state_grid));
  return d;
}

// Filter parameters from keyword arguments (the CLI's filter options).
FilterConfig filter_config(py::dict& kw) {
  FilterConfig f;
  auto take = [&kw](const char* name) -> std::optional<py::object> {
    if (!kw.contains(name)) return std::nullopt;
    py::object v = kw[name];
    PyDict_DelItemString(kw.ptr(), name);
    return v;
  };
  if (auto v = take("particles")) f.particles = count_of(*v, "particles", 1, limits::kMaxParticles);
  if (auto v = take("seed")) f.seed = seed_of(*v);
  if (auto v = take("process_var")) f.process_var = real_of(*v, "process_var", 0.0, 1e6, false);
  if (auto v = take("inject_fraction")) f.inject_fraction = real_of(*v, "inject_fraction", 0.0, 1.0, false);
  if (auto v = take("threads")) f.threads = static_cast<int>(count_of(*v, "threads", 1, 256));
  if (auto v = take("negligible_nats")) f.negligible_nats = real_of(*v, "negligible_nats", 0.0, 1e300, false);
  return f;
}
const char* kFilterParams = "particles, seed, process_var, inject_fraction, threads, negligible_nats";

// A log as the map reads it: its channels in the map's order (by name); InputError naming the first
// one it lacks.
Corpus conform(const Corpus& log, const HapticMap& map) {
  if (log.channels == map.channels()) return log;
  Corpus out = log;
  out.channels = map.channels();
  out.z.resize(static_cast<Eigen::Index>(log.size()), static_cast<Eigen::Index>(map.channels().size()));
  for (std::size_t c = 0; c < map.channels().size(); ++c) {
    const auto& name = map.channels().names()[c];
    const auto i = log.channels.index_of(name);
    if (!i) throw InputError(log.source, 1, name, "the map's channel '" + name + "' is missing from the log");
    out.z.col(static_cast<Eigen::Index>(c)) = log.z.col(static_cast<Eigen::Index>(*i));
  }
  return out;
}

// A log given as a path or a Corpus, read against `map` as `hapticloc evaluate` / `localize` do.
std::shared_ptr<const Corpus> log_for(const py::object& log, const HapticMap& map, bool require_state) {
  if (py::isinstance<Corpus>(log)) {
    const Corpus& c = log.cast<const Corpus&>();
    if (require_state && !c.has_state())
      throw InputError(c.source, 0, "x", "an evaluation log needs ground-truth states (columns x, y)");
    return std::make_shared<const Corpus>(conform(c, map));
  }
  if (!py::isinstance<py::str>(log) && !py::hasattr(log, "__fspath__"))
    throw ConfigError("log must be a path or a Corpus");
  const std::string path = py::str(log).cast<std::string>();
  CorpusReadOptions ro;
  ro.require_state = require_state;
  ro.state_needed_by = "an evaluation log (the ground truth)";
  ro.expected = map.channels();
  ro.allow_nonfinite_measurements = !require_state;
  ro.default_unit = map.meta().unit;
  ro.default_unit_origin = "the unit of the map's training corpus (the log has no sidecar)";
  py::gil_scoped_release nogil;
  return std::make_shared<const Corpus>(read_corpus(path, ro));
}

struct PyEstimate {
  Estimate e;
  bool resampled = false;
};

struct PyFilter {
  std::shared_ptr<PyModel> model;
  std::unique_ptr<ParticleFilter> pf;
};

py::dict curve_dict(const std::vector<CurveBin>& bins) {
  std::vector<double> pos, err, var, prior;
  std::vector<std::int64_t> steps, swipes;
  for (const auto& b : bins) {
    pos.push_back(b.position);
    err.push_back(b.mean_error);
    var.push_back(b.mean_variance);
    prior.push_back(b.mean_prior_error);
    steps.push_back(static_cast<std::int64_t>(b.count));
    swipes.push_back(static_cast<std::int64_t>(b.swipes));
  }
  py::dict d;
  d["position"] = copy_array(pos);
  d["mean_error"] = copy_array(err);
  d["mean_variance"] = copy_array(var);
  d["prior_error"] = copy_array(prior);
  d["steps"] = copy_array(steps);
  d["swipes"] = copy_array(swipes);
  return d;
}

py::dict spectrum_dict(const SvdSpectrum& s) {
  py::dict d;
  d["values"] = py::cast(Eigen::VectorXd(s.values));
  d["normalized"] = py::cast(Eigen::VectorXd(s.normalized));
  d["rank_tol"] = s.rank_tol;
  d["rank_energy"] = s.rank_energy;
  return d;
}

py::dict bounds_dict(const Box2& b) {
  py::dict d;
  d["x_min"] = b.x_min;
  d["x_max"] = b.x_max;
  d["y_min"] = b.y_min;
  d["y_max"] = b.y_max;
  return d;
}
Box2 box_of(const py::handle& o) {
  try {
    auto d = o.cast<py::dict>();
    Box2 b{d["x_min"].cast<double>(), d["y_min"].cast<double>(), d["x_max"].cast<double>(), d["y_max"].cast<double>()};
    if (!(b.x_max > b.x_min) || !(b.y_max > b.y_min) || !std::isfinite(b.width()) || !std::isfinite(b.height()))
      throw ConfigError("bounds must have x_min < x_max and y_min < y_max, finite");
    return b;
  } catch (const py::error_already_set&) {
    throw ConfigError("bounds must be a dict with x_min, x_max, y_min, y_max");
  } catch (const py::cast_error&) {
    throw ConfigError("bounds must be a dict with x_min, x_max, y_min, y_max");
  }
}

}  // namespace

PYBIND11_MODULE(_hapticloc, m) {
  m.doc() = "hapticloc: Bayesian localization of features in flexible materials from touch (docs/python.md)";
  m.attr("__version__") = HAPTICLOC_VERSION;

  // InputError: a ValueError with file, line and field.
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object err = py::reinterpret_borrow<py::object>(input_error)(e.what());
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      err.attr("field") = e.field();
      err.attr("reason") = e.reason();
      PyErr_SetObject(input_error.ptr(), err.ptr());
    } catch (const ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });

  // ---- Corpus
  py::class_<Corpus, std::shared_ptr<Corpus>>(m, "Corpus",
                                              "A corpus or log in memory: columns as read-only numpy views, sidecar as a dict")
      .def("__len__", &Corpus::size)
      .def_readonly("source", &Corpus::source)
      .def_property_readonly("channels", [](const Corpus& c) { return c.channels.names(); })
      .def_property_readonly("scan", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        return view(c.scan.data(), {static_cast<py::ssize_t>(c.size())}, self);
      })
      .def_property_readonly("swipe", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        return view(c.swipe.data(), {static_cast<py::ssize_t>(c.size())}, self);
      })
      .def_property_readonly("t", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        return view(c.t.data(), {static_cast<py::ssize_t>(c.size())}, self);
      })
      .def_property_readonly("line", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        return view(c.line.data(), {static_cast<py::ssize_t>(c.line.size())}, self);
      })
      .def_property_readonly("hand", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        return view(c.hand.data(), {c.hand.rows(), 2}, self);
      })
      .def_property_readonly("state", [](py::object self) -> py::object {
        const auto& c = self.cast<const Corpus&>();
        if (!c.has_state()) return py::none();
        return view(c.state.data(), {c.state.rows(), 2}, self);
      }, "[N, 2] ground-truth states (inches), or None if the file has no x, y")
      .def_property_readonly("z", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        return view(c.z.data(), {c.z.rows(), c.z.cols()}, self);
      }, "[N, channels] measurements, columns in `channels` order")
      .def("column", [](py::object self, const std::string& name) {
        const auto& c = self.cast<const Corpus&>();
        const auto i = c.channels.index_of(name);
        if (!i) throw ConfigError("no channel '" + name + "' in " + c.source);
        py::array a(py::dtype::of<double>(), {c.z.rows()}, {static_cast<py::ssize_t>(c.z.cols() * sizeof(double))},
                    c.z.data() + *i, self);
        a.attr("setflags")(py::arg("write") = false);
        return a;
      }, py::arg("name"), "One measurement channel as a [N] view")
      .def_property_readonly("columns", [](py::object self) {
        const auto& c = self.cast<const Corpus&>();
        py::dict d;
        d["scan"] = self.attr("scan");
        d["swipe"] = self.attr("swipe");
        d["t"] = self.attr("t");
        d["hand_x"] = self.attr("hand")[py::make_tuple(py::slice(py::none(), py::none(), py::none()), 0)];
        d["hand_y"] = self.attr("hand")[py::make_tuple(py::slice(py::none(), py::none(), py::none()), 1)];
        if (c.has_state()) {
          d["x"] = self.attr("state")[py::make_tuple(py::slice(py::none(), py::none(), py::none()), 0)];
          d["y"] = self.attr("state")[py::make_tuple(py::slice(py::none(), py::none(), py::none()), 1)];
        }
        for (const auto& n : c.channels.names()) d[py::str(n)] = self.attr("column")(n);
        return d;
      }, "Every column by its CSV name (views)")
      .def_property_readonly("sidecar", [](const Corpus& c) { return to_py(sidecar_to_json(c.sidecar)); },
                             "The JSON sidecar as a dict (lengths in inches)")
      .def_readonly("warnings", &Corpus::warnings)
      .def("write", [](const Corpus& c, const std::string& path) {
        py::gil_scoped_release nogil;
        write_corpus(path, c);
      }, py::arg("path"), "Writes CSV `path` and sidecar `path.json`")
      .def_static("from_arrays", [](const std::vector<std::string>& channels, const DArray& z, const DArray& hand,
                                    std::optional<DArray> state, std::optional<py::array_t<long, py::array::forcecast>> scan,
                                    std::optional<py::array_t<long, py::array::forcecast>> swipe, std::optional<DArray> t,
                                    std::optional<py::dict> sidecar, const std::string& source) {
        auto c = std::make_shared<Corpus>();
        c->source = source;
        c->channels = ChannelLayout(channels);
        if (z.ndim() != 2 || static_cast<std::size_t>(z.shape(1)) != channels.size())
          throw ConfigError("z must have shape [N, " + std::to_string(channels.size()) + "] (one column per channel)");
        const auto n = static_cast<std::size_t>(z.shape(0));
        c->hand = states_of(hand, "hand");
        if (static_cast<std::size_t>(c->hand.rows()) != n) throw ConfigError("hand must have as many rows as z");
        c->z.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(channels.size()));
        if (n > 0) std::memcpy(c->z.data(), z.data(), n * channels.size() * sizeof(double));
        if (state) {
          c->state = states_of(*state, "state");
          if (static_cast<std::size_t>(c->state.rows()) != n) throw ConfigError("state must have as many rows as z");
        }
        auto ints = [n](const std::optional<py::array_t<long, py::array::forcecast>>& a, const char* name, long dflt) {
          std::vector<long> v(n, dflt);
          if (a) {
            if (a->ndim() != 1 || static_cast<std::size_t>(a->shape(0)) != n)
              throw ConfigError(std::string(name) + " must have N entries");
            for (std::size_t i = 0; i < n; ++i) v[i] = a->at(static_cast<py::ssize_t>(i));
          }
          return v;
        };
        c->scan = ints(scan, "scan", 0);
        c->swipe = ints(swipe, "swipe", 0);
        c->t.assign(n, 0.0);
        if (t) {
          if (t->ndim() != 1 || static_cast<std::size_t>(t->shape(0)) != n) throw ConfigError("t must have N entries");
          for (std::size_t i = 0; i < n; ++i) c->t[i] = t->at(static_cast<py::ssize_t>(i));
        } else {
          for (std::size_t i = 0; i < n; ++i) c->t[i] = static_cast<double>(i);
        }
        c->line.resize(n);
        for (std::size_t i = 0; i < n; ++i) c->line[i] = i + 2;  // as if written with a header
        if (sidecar) c->sidecar = sidecar_from_json(to_json(*sidecar, source + " sidecar"), source + " sidecar");
        return c;
      }, py::arg("channels"), py::arg("z"), py::arg("hand"), py::arg("state") = py::none(), py::arg("scan") = py::none(),
         py::arg("swipe") = py::none(), py::arg("t") = py::none(), py::arg("sidecar") = py::none(),
         py::arg("source") = "<arrays>",
         "A corpus from numpy arrays (lengths in inches): z [N, channels], hand [N, 2], state [N, 2] or None");

  m.def("read_corpus", [](const std::string& path, const std::string& unit, bool require_state) {
    CorpusReadOptions ro;
    ro.unit = unit;
    ro.require_state = require_state;
    py::gil_scoped_release nogil;
    return std::make_shared<Corpus>(read_corpus(path, ro));
  }, py::arg("path"), py::arg("unit") = "", py::arg("require_state") = false,
        "Reads CSV `path` and its sidecar `path.json` (docs/data-format.md). InputError (a ValueError with "
        "file, line, field) on any problem.");

  // ---- Simulator
  struct Simulation {
    std::shared_ptr<Corpus> train, test;
  };
  py::class_<Simulation>(m, "Simulation", "The training corpus and test scan of one simulated run")
      .def_readonly("train", &Simulation::train)
      .def_readonly("test", &Simulation::test);
  m.def("simulate", [](const std::string& feature, py::object seed, std::optional<py::dict> config,
                       std::optional<int> train_scans, std::optional<int> test_swipes) {
    sim::SimConfig c;
    if (config) c = sim::sim_config_from_json(to_json(*config, "config"));
    if (!config || !feature.empty()) c.feature = feature.empty() ? "bump" : feature;
    if (train_scans) c.protocol.train_scans = *train_scans;
    if (test_swipes) c.protocol.test_swipes = *test_swipes;
    sim::validate(c);
    const std::uint64_t s = seed_of(seed);
    Simulation out;
    {
      py::gil_scoped_release nogil;
      auto data = sim::simulate(c, s);
      out.train = std::make_shared<Corpus>(std::move(data.train));
      out.test = std::make_shared<Corpus>(std::move(data.test));
    }
    return out;
  }, py::arg("feature") = "bump", py::arg("seed") = 1, py::arg("config") = py::none(), py::arg("train_scans") = py::none(),
        py::arg("test_swipes") = py::none(),
        "Simulates the training scans and the test scan of Section III-A (as `hapticloc simulate`). `config` is "
        "a dict of simulator parameters (docs/simulator.md).");
  m.def("simulator_config", [](const std::string& feature) {
    sim::SimConfig c;
    c.feature = feature;
    sim::validate(c);
    return to_py(sim::to_json(c));
  }, py::arg("feature") = "bump", "The simulator's default parameters as a dict");

  // ---- Map
  py::class_<PyMap, std::shared_ptr<PyMap>>(m, "Map", "A haptic map (Section III-A): training states and measurements")
      .def("__len__", [](const PyMap& p) { return p.map->size(); })
      .def_property_readonly("states", [](py::object self) {
        const auto& mp = *self.cast<const PyMap&>().map;
        return view(mp.states().data(), {mp.states().rows(), 2}, self);
      })
      .def_property_readonly("measurements", [](py::object self) {
        const auto& mp = *self.cast<const PyMap&>().map;
        return view(mp.measurements().data(), {mp.measurements().rows(), mp.measurements().cols()}, self);
      })
      .def_property_readonly("swipe_ids", [](py::object self) {
        const auto& mp = *self.cast<const PyMap&>().map;
        return view(mp.swipe_ids().data(), {static_cast<py::ssize_t>(mp.swipe_ids().size())}, self);
      })
      .def_property_readonly("channels", [](const PyMap& p) { return p.map->channels().names(); })
      .def_property_readonly("k", [](const PyMap& p) { return p.map->config().k; })
      .def_property_readonly("source", [](const PyMap& p) { return p.map->source(); })
      .def_property_readonly("bounds", [](const PyMap& p) { return bounds_dict(p.map->bounds()); })
      .def_property_readonly("channel_std", [](const PyMap& p) { return Eigen::VectorXd(p.map->channel_std()); })
      .def_property_readonly("meta", [](const PyMap& p) { return to_py(sidecar_to_json(sidecar_of(p.map->meta()))); },
                             "The material description (the training corpus's sidecar) as a dict")
      .def("save", [](const PyMap& p, const std::string& path) {
        py::gil_scoped_release nogil;
        save_map(*p.map, path);
      }, py::arg("path"), "Writes the versioned, checksummed map file (docs/map-format.md)")
      .def("nearest", [](const PyMap& p, const DArray& states, std::size_t k) {
        const StateMatrix s = states_of(states, "states");
        if (k == 0 || k > p.map->size()) throw ConfigError("k must be in [1, map size]");
        py::array_t<std::int64_t> idx({static_cast<py::ssize_t>(s.rows()), static_cast<py::ssize_t>(k)});
        py::array_t<double> dist({static_cast<py::ssize_t>(s.rows()), static_cast<py::ssize_t>(k)});
        auto* ip = idx.mutable_data();
        auto* dp = dist.mutable_data();
        {
          py::gil_scoped_release nogil;
          std::vector<std::uint32_t> ii;
          std::vector<double> dd;
          for (Eigen::Index r = 0; r < s.rows(); ++r) {
            p.map->index().knn({s(r, 0), s(r, 1)}, k, ii, dd);
            for (std::size_t j = 0; j < k; ++j) {
              ip[static_cast<std::size_t>(r) * k + j] = ii[j];
              dp[static_cast<std::size_t>(r) * k + j] = dd[j];
            }
          }
        }
        return py::make_tuple(idx, dist);
      }, py::arg("states"), py::arg("k"), "Indices [N, k] and distances [N, k] of the k nearest training states");

  m.def("train", [](const Corpus& corpus, std::size_t k) {
    auto p = std::make_shared<PyMap>();
    MapConfig mc;
    mc.k = k;
    py::gil_scoped_release nogil;
    p->map = HapticMap::build(corpus, mc);
    return p;
  }, py::arg("corpus"), py::arg("k") = 30, "Builds a haptic map from a training corpus (as `hapticloc train`)");
  m.def("load_map", [](const std::string& path) {
    auto p = std::make_shared<PyMap>();
    py::gil_scoped_release nogil;
    p->map = load_map(path);
    return p;
  }, py::arg("path"), "Loads a map file; InputError on a wrong magic, version, truncation or checksum");

  // ---- Models
  m.def("model_names", &model_names, "Measurement models in the paper's order");
  py::class_<PyModel, std::shared_ptr<PyModel>>(m, "Model", "A measurement model over a map (Eq. 4-12)")
      .def_property_readonly("name", [](const PyModel& p) { return p.model->name(); })
      .def_property_readonly("channels", [](const PyModel& p) {
        std::vector<std::string> n;
        for (auto c : p.model->channels()) n.push_back(p.map->channels().names()[c]);
        return n;
      }, "The map channels the model reads")
      .def_property_readonly("params", [](const PyModel& p) { return config_dict(p.config); })
      .def_property_readonly("parts", [](const PyModel& p) {
        std::vector<std::string> n;
        for (const auto* c : p.model->components()) n.push_back(c->name());
        return n;
      })
      .def("log_likelihood", [](PyModel& p, const DArray& states, const DArray& z) {
        const StateMatrix s = states_of(states, "states");
        const Measurement mz = measurement_of(z, p.map->channels().size(), "z");
        Eigen::VectorXd out(s.rows());
        {
          py::gil_scoped_release nogil;
          std::lock_guard lock(p.mu);
          p.model->log_likelihood(s, mz, out, *p.ws);
        }
        return out;
      }, py::arg("states"), py::arg("z"), "log p(z | x) at each of states [N, 2] -> [N] (finite or -inf)")
      .def("log_likelihood_grid", [](PyModel& p, const DArray& z, double step, std::optional<py::dict> bounds) {
        const Measurement mz = measurement_of(z, p.map->channels().size(), "z");
        const Box2 b = bounds ? box_of(*bounds) : p.map->bounds();
        if (!(step > 0) || !std::isfinite(step)) throw ConfigError("step must be > 0");
        GridQuery g;
        {
          py::gil_scoped_release nogil;
          g = query_grid(*p.model, b, step, mz);
        }
        Eigen::VectorXd xs(static_cast<Eigen::Index>(g.nx)), ys(static_cast<Eigen::Index>(g.ny));
        for (std::size_t i = 0; i < g.nx; ++i) xs[static_cast<Eigen::Index>(i)] = g.points(static_cast<Eigen::Index>(i), 0);
        for (std::size_t j = 0; j < g.ny; ++j) ys[static_cast<Eigen::Index>(j)] = g.points(static_cast<Eigen::Index>(j * g.nx), 1);
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> field =
            Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
                g.log_likelihood.data(), static_cast<Eigen::Index>(g.ny), static_cast<Eigen::Index>(g.nx));
        py::dict d;
        d["x"] = xs;
        d["y"] = ys;
        d["log_likelihood"] = field;
        return d;
      }, py::arg("z"), py::arg("step") = 0.02, py::arg("bounds") = py::none(),
         "log p(z | x) over a grid (as `hapticloc query --grid`): x [nx], y [ny], log_likelihood [ny, nx]")
      .def("local_moments", [](const PyModel& p, const DArray& states) {
        const StateMatrix s = states_of(states, "states");
        py::dict out;
        for (const auto* part : p.model->components()) {
          Eigen::VectorXd mean;
          Eigen::MatrixXd cov;
          if (s.rows() == 0 || !part->local_moments({s(0, 0), s(0, 1)}, mean, cov)) continue;
          const auto d = mean.size();
          py::array_t<double> means({static_cast<py::ssize_t>(s.rows()), static_cast<py::ssize_t>(d)});
          py::array_t<double> covs({static_cast<py::ssize_t>(s.rows()), static_cast<py::ssize_t>(d), static_cast<py::ssize_t>(d)});
          double* mp = means.mutable_data();
          double* cp = covs.mutable_data();
          {
            py::gil_scoped_release nogil;
            for (Eigen::Index r = 0; r < s.rows(); ++r) {
              part->local_moments({s(r, 0), s(r, 1)}, mean, cov);
              for (Eigen::Index i = 0; i < d; ++i) {
                mp[r * d + i] = mean[i];
                for (Eigen::Index j = 0; j < d; ++j) cp[(r * d + i) * d + j] = cov(i, j);
              }
            }
          }
          std::vector<std::string> names;
          for (auto c : part->channels()) names.push_back(p.map->channels().names()[c]);
          py::dict pd;
          pd["channels"] = names;
          pd["mean"] = means;
          pd["cov"] = covs;
          out[py::str(part->name())] = pd;
        }
        return out;
      }, py::arg("states"),
         "Eq. 4-7's local mean [N, d] and covariance [N, d, d] of each local-Gaussian part, by part name");

  m.def("make_model", [](const PyMap& map, const std::string& name, py::kwargs kwargs) {
    py::dict kw(kwargs);
    const auto given = given_fit_params(kw);
    ModelConfig c = model_config(*map.map, kw);
    no_more(kw, "make_model", kModelParams);
    FilterConfig unused;
    apply_map_fit(*map.map, name, given, c, unused);
    return build_model(map, name, c);
  }, py::arg("map"), py::arg("name") = "proprio",
        "A measurement model by name (model_names()); keyword parameters as the CLI's model options: k (default: "
        "the map's), floor_fraction, proprio_channels, tactile_channels, gmm_sigma_x, gmm_sigma_t ('auto' or a "
        "number), gmm_cutoff_sigmas, state_grid ('auto', 0 exact, or a spacing)");

  // ---- Particle filter
  py::class_<PyEstimate>(m, "Estimate", "The filter's belief after one step")
      .def_property_readonly("mean", [](const PyEstimate& e) { return Eigen::Vector2d(e.e.mean.x, e.e.mean.y); })
      .def_property_readonly("cov", [](const PyEstimate& e) {
        Eigen::Matrix2d c;
        c << e.e.cov_xx, e.e.cov_xy, e.e.cov_xy, e.e.cov_yy;
        return c;
      })
      .def_property_readonly("max_weight", [](const PyEstimate& e) { return Eigen::Vector2d(e.e.max_weight.x, e.e.max_weight.y); })
      .def_property_readonly("ess", [](const PyEstimate& e) { return e.e.ess; })
      .def_property_readonly("log_evidence", [](const PyEstimate& e) { return e.e.log_evidence; })
      .def_property_readonly("recovered", [](const PyEstimate& e) { return e.e.recovered; })
      .def_property_readonly("resampled", [](const PyEstimate& e) { return e.resampled; })
      .def_property_readonly("trace", [](const PyEstimate& e) { return e.e.trace(); })
      .def("__repr__", [](const PyEstimate& e) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "Estimate(mean=(%.4f, %.4f), trace=%.4g, ess=%.3g, log_evidence=%.4g)", e.e.mean.x,
                      e.e.mean.y, e.e.trace(), e.e.ess, e.e.log_evidence);
        return std::string(buf);
      });

  py::class_<PyFilter>(m, "ParticleFilter", "The SIR particle filter of Section III-B (Eq. 1-3), stepped one row at a time")
      .def(py::init([](const PyMap& map, py::object model, std::optional<py::dict> prior, py::kwargs kwargs) {
             py::dict kw(kwargs);
             const auto given = given_fit_params(kw);
             FilterConfig fc = filter_config(kw);
             auto f = std::make_unique<PyFilter>();
             if (py::isinstance<PyModel>(model)) {
               no_more(kw, "ParticleFilter (model given as a Model)", kFilterParams);
               f->model = model.cast<std::shared_ptr<PyModel>>();
               if (f->model->map != map.map) throw ConfigError("ParticleFilter: the model was made over another map");
               ModelConfig unused = f->model->config;  // the model is built: only the filter's values apply
               apply_map_fit(*map.map, f->model->model->name(), given, unused, fc);
             } else {
               ModelConfig c = model_config(*map.map, kw);
               no_more(kw, "ParticleFilter", std::string(kFilterParams) + ", " + kModelParams);
               const std::string name = py::str(model).cast<std::string>();
               apply_map_fit(*map.map, name, given, c, fc);
               f->model = build_model(map, name, c);
             }
             const Box2 b = prior ? box_of(*prior) : map.map->bounds();
             f->pf = std::make_unique<ParticleFilter>(f->model->model, b, fc);
             return f;
           }),
           py::arg("map"), py::arg("model") = "proprio", py::arg("prior") = py::none(),
           "model: a Model or a model name (then model parameters may be given as keywords). Keywords: particles "
           "(75), seed (1), process_var (0.0004 in^2), inject_fraction (0.13), threads (1), negligible_nats (60). prior: bounds dict "
           "(default: the map's bounds).")
      .def("reset", [](PyFilter& f, std::optional<py::object> seed) {
        if (seed) f.pf->reset(seed_of(*seed));
        else f.pf->reset();
      }, py::arg("seed") = py::none(), "Redraws the particles over the prior (reseeding first if a seed is given)")
      .def("step", [](PyFilter& f, const DArray& u, const DArray& z) {
        const Point2 pu = point_of(u, "u");
        const Measurement mz = measurement_of(z, f.model->map->channels().size(), "z");
        PyEstimate e;
        py::gil_scoped_release nogil;
        e.e = f.pf->step(pu, mz);
        e.resampled = f.pf->resampled();
        return e;
      }, py::arg("u"), py::arg("z"), "One SIR step with hand displacement u (2) and measurement z (map channels)")
      .def("predict_only", [](PyFilter& f, const DArray& u) {
        PyEstimate e;
        e.e = f.pf->predict_only(point_of(u, "u"));
        e.resampled = false;
        return e;
      }, py::arg("u"), "Prediction only (a row with an unusable measurement)")
      .def_property_readonly("particles", [](py::object self) {
        const auto& p = self.cast<const PyFilter&>().pf->particles();
        return view(p.data(), {p.rows(), 2}, self);
      }, "[N, 2] read-only view of the current particles; valid until the next step or reset (copy() to keep)")
      .def_property_readonly("log_weights", [](py::object self) {
        const auto& w = self.cast<const PyFilter&>().pf->log_weights();
        return view(w.data(), {w.size()}, self);
      }, "[N] read-only view of the normalized log weights; valid until the next step or reset")
      .def_property_readonly("resampled", [](const PyFilter& f) { return f.pf->resampled(); })
      .def_property_readonly("model", [](const PyFilter& f) { return f.model; })
      .def_property_readonly("prior", [](const PyFilter& f) { return bounds_dict(f.pf->prior()); })
      .def_property_readonly("underflow_count", [](const PyFilter& f) { return f.pf->underflow_count(); });

  m.def("swipe_seed", &swipe_seed, py::arg("run_seed"), py::arg("scan"), py::arg("swipe"),
        "The seed of one swipe's filter in `localize`/`evaluate` (derived from the run seed)");

  m.def("localize", [](const PyMap& map, py::object log, py::object model, bool keep_belief, std::size_t particles_every,
                       py::kwargs kwargs) {
    py::dict kw(kwargs);
    const auto given = given_fit_params(kw);
    LocalizerOptions lo;
    lo.filter = filter_config(kw);
    lo.keep_belief_across_swipes = keep_belief;
    std::shared_ptr<PyModel> pm;
    if (py::isinstance<PyModel>(model)) {
      no_more(kw, "localize (model given as a Model)", kFilterParams);
      pm = model.cast<std::shared_ptr<PyModel>>();
      ModelConfig unused = pm->config;
      apply_map_fit(*map.map, pm->model->name(), given, unused, lo.filter);
    } else {
      ModelConfig c = model_config(*map.map, kw);
      no_more(kw, "localize", std::string(kFilterParams) + ", " + kModelParams);
      const std::string name = py::str(model).cast<std::string>();
      apply_map_fit(*map.map, name, given, c, lo.filter);
      pm = build_model(map, name, c);
    }
    const auto corpus = log_for(log, *map.map, false);
    const std::size_t n = corpus->size(), np = lo.filter.particles;
    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> mean(n, 2), maxw(n, 2);
    Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> cov(n, 3);
    Eigen::VectorXd ess(n), evidence(n);
    std::vector<std::uint8_t> resampled(n), skipped(n), reset(n);
    std::vector<std::int64_t> snap_rows;
    std::vector<double> snap_particles, snap_logw;
    {
      py::gil_scoped_release nogil;
      Localizer loc(pm->model, map.map->bounds(), lo);
      for (std::size_t i = 0; i < n; ++i) {
        const auto r = loc.process(corpus->row(i));
        const auto& e = r.estimate;
        mean.row(static_cast<Eigen::Index>(i)) << e.mean.x, e.mean.y;
        maxw.row(static_cast<Eigen::Index>(i)) << e.max_weight.x, e.max_weight.y;
        cov.row(static_cast<Eigen::Index>(i)) << e.cov_xx, e.cov_xy, e.cov_yy;
        ess[static_cast<Eigen::Index>(i)] = e.ess;
        evidence[static_cast<Eigen::Index>(i)] = r.skipped ? 0.0 : e.log_evidence;
        resampled[i] = !r.skipped && loc.filter().resampled();
        skipped[i] = r.skipped;
        reset[i] = r.reset;
        if (particles_every > 0 && i % particles_every == 0) {
          snap_rows.push_back(static_cast<std::int64_t>(i));
          const auto& p = loc.filter().particles();
          snap_particles.insert(snap_particles.end(), p.data(), p.data() + 2 * np);
          const auto& w = loc.filter().log_weights();
          snap_logw.insert(snap_logw.end(), w.data(), w.data() + np);
        }
      }
    }
    auto bools = [](const std::vector<std::uint8_t>& v) {
      py::array_t<bool> a(static_cast<py::ssize_t>(v.size()));
      for (std::size_t i = 0; i < v.size(); ++i) a.mutable_at(static_cast<py::ssize_t>(i)) = v[i] != 0;
      return a;
    };
    py::dict d;
    d["mean"] = mean;
    d["cov"] = cov;
    d["max_weight"] = maxw;
    d["ess"] = ess;
    d["log_evidence"] = evidence;
    d["resampled"] = bools(resampled);
    d["skipped"] = bools(skipped);
    d["reset"] = bools(reset);
    d["scan"] = copy_array(corpus->scan);
    d["swipe"] = copy_array(corpus->swipe);
    d["t"] = copy_array(corpus->t);
    if (particles_every > 0) {
      const auto k = static_cast<py::ssize_t>(snap_rows.size());
      py::array_t<double> pp({k, static_cast<py::ssize_t>(np), py::ssize_t{2}});
      py::array_t<double> ww({k, static_cast<py::ssize_t>(np)});
      if (k > 0) {
        std::memcpy(pp.mutable_data(), snap_particles.data(), snap_particles.size() * sizeof(double));
        std::memcpy(ww.mutable_data(), snap_logw.data(), snap_logw.size() * sizeof(double));
      }
      d["particle_rows"] = copy_array(snap_rows);
      d["particles"] = pp;
      d["log_weights"] = ww;
    }
    py::dict params = config_dict(pm->config);
    d["model"] = pm->model->name();
    d["params"] = params;
    d["seed"] = lo.filter.seed;
    return d;
  }, py::arg("map"), py::arg("log"), py::arg("model") = "proprio", py::arg("keep_belief") = false,
        py::arg("particles_every") = 0,
        "Runs the filter over a log row by row as `hapticloc localize` does (reset at each swipe from "
        "swipe_seed(seed, scan, swipe)). Returns a dict of arrays: mean [N,2], cov [N,3] (xx, xy, yy), max_weight, "
        "ess, log_evidence (0 on a skipped row), resampled, skipped, reset; with particles_every = k > 0 also particle_rows [K], "
        "particles [K, P, 2] and log_weights [K, P] after every k-th row.");

  // ---- Evaluation
  m.def("evaluate", [](const PyMap& map, py::object log, std::vector<std::string> models, double bin_width,
                       std::size_t threads, bool keep_belief, py::kwargs kwargs) {
    py::dict kw(kwargs);
    const auto given = given_fit_params(kw);
    EvaluationConfig cfg;
    cfg.localizer.filter = filter_config(kw);
    cfg.localizer.keep_belief_across_swipes = keep_belief;
    cfg.model = model_config(*map.map, kw);
    no_more(kw, "evaluate", std::string(kFilterParams) + ", " + kModelParams);
    if (models.empty()) throw ConfigError("evaluate: models names no model");
    for (const auto& name : models) {  // each model with its own fitted values, as `hapticloc evaluate`
      ModelConfig mc = cfg.model;
      LocalizerOptions lo = cfg.localizer;
      if (!apply_map_fit(*map.map, name, given, mc, lo.filter).empty()) cfg.per_model[name] = {mc, lo};
    }
    if (!(bin_width > 0) || !std::isfinite(bin_width)) throw ConfigError("bin_width must be > 0");
    for (const auto& name : models) check_groups(name, *map.map, cfg.model);
    cfg.models = models;
    cfg.bin_width = bin_width;
    cfg.threads = threads;
    const auto test = log_for(log, *map.map, true);
    Evaluation ev;
    {
      py::gil_scoped_release nogil;
      ev = evaluate(map.map, *test, cfg);
    }
    py::dict out = to_py(evaluation_summary_json(ev));
    py::dict curves;
    for (const auto& me : ev.models) curves[py::str(me.model)] = curve_dict(me.curve);
    out["curves"] = curves;
    out["params"] = config_dict(cfg.model);
    return out;
  }, py::arg("map"), py::arg("log"), py::arg("models") = std::vector<std::string>{"proprio"}, py::arg("bin_width") = 0.05,
        py::arg("threads") = 0, py::arg("keep_belief") = false,
        "Localizes every swipe of a test scan with each model (as `hapticloc evaluate`). Returns summary.json's "
        "content as a dict plus 'curves': {model: {position, mean_error, mean_variance, prior_error, steps, swipes}}.");

  m.def("tactile_svd", [](const PyMap& map, const std::string& sensor, double grid_step, std::size_t k, std::size_t vectors) {
    TactileSvdConfig c;
    c.sensor = sensor;
    c.grid_step = grid_step;
    c.k = k;
    c.vectors = vectors;
    TactileSvd s;
    {
      py::gil_scoped_release nogil;
      s = tactile_svd(*map.map, c);
    }
    py::dict d;
    d["sensor"] = s.sensor;
    d["channels"] = s.channels;
    d["bounds"] = bounds_dict(s.bounds);
    d["grid_step"] = s.grid_step;
    d["nx"] = s.nx;
    d["ny"] = s.ny;
    d["cells"] = s.cells;
    d["gamma"] = s.gamma;
    d["uncentred"] = spectrum_dict(s.uncentred);
    d["centred"] = spectrum_dict(s.centred);
    d["standardized"] = spectrum_dict(s.standardized);
    d["left"] = s.left;
    d["right"] = s.right;
    return d;
  }, py::arg("map"), py::arg("sensor") = "middle_tip", py::arg("grid_step") = 0.02, py::arg("k") = 30,
        py::arg("vectors") = 4,
        "Section III-D: SVD of the smoothed tactile map Gamma (as `hapticloc analyze`); left[:, i] reshaped to "
        "(ny, nx) is the i-th singular vector as an image (Fig. 8).");
}
