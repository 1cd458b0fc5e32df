#include "hapticloc/eval/python_baseline.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <sys/wait.h>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {

namespace {
std::string quote(const std::string& s) {  // POSIX shell single quotes
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
std::string number(double v) {
  if (!std::isfinite(v)) return v < 0 ? "-inf" : (v > 0 ? "inf" : "nan");
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}
std::string tail(const std::string& path, std::size_t max_chars = 2000) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string s = ss.str();
  return s.size() > max_chars ? "..." + s.substr(s.size() - max_chars) : s;
}
}  // namespace

void write_reference_loglik(const std::string& path, std::shared_ptr<const HapticMap> map, const Corpus& log,
                            const std::vector<std::string>& models, ModelConfig config, std::size_t rows,
                            std::size_t states, std::uint64_t seed) {
  if (!map || log.size() == 0) throw ConfigError("reference log-likelihoods: need a map and a non-empty log");
  config.state_grid = 0.0;  // the exact reference path
  Rng rng(seed);
  const Box2 b = map->bounds();
  std::uniform_real_distribution<double> ux(b.x_min - 0.1, b.x_max + 0.1), uy(b.y_min - 0.1, b.y_max + 0.1);
  std::uniform_int_distribution<std::size_t> pick(0, map->size() - 1);
  std::normal_distribution<double> jitter(0.0, 0.02);
  const auto n = static_cast<Eigen::Index>(std::max<std::size_t>(states, 8));
  StateMatrix x(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (i < 4) {  // off the map: the mixtures fall back to the k nearest pairs
      x(i, 0) = i % 2 ? b.x_max + 0.6 : b.x_min - 0.6;
      x(i, 1) = i / 2 ? b.y_max + 0.6 : b.y_min - 0.6;
    } else if (i % 2) {
      const auto r = static_cast<Eigen::Index>(pick(rng));
      x(i, 0) = map->states()(r, 0) + jitter(rng);
      x(i, 1) = map->states()(r, 1) + jitter(rng);
    } else {
      x(i, 0) = ux(rng);
      x(i, 1) = uy(rng);
    }
  }
  std::string out = "model,row,x,y,loglik\n";
  Eigen::VectorXd ll(n);
  for (const auto& name : models) {
    MeasurementModelPtr model;
    try {
      model = make_model(name, map, config);
    } catch (const ConfigError&) {
      continue;  // not applicable to this map (e.g. no proprioceptive channel)
    }
    for (std::size_t k = 0; k < std::max<std::size_t>(rows, 1); ++k) {
      const std::size_t row = rows > 1 ? k * (log.size() - 1) / (rows - 1) : 0;
      model->log_likelihood(x, log.z.row(static_cast<Eigen::Index>(row)).transpose(), ll);
      for (Eigen::Index i = 0; i < n; ++i)
        out += name + "," + std::to_string(row) + "," + number(x(i, 0)) + "," + number(x(i, 1)) + "," + number(ll(i)) + "\n";
    }
  }
  AtomicFile f(path);
  f.stream() << out;
  f.commit();
}

bool python_has_numpy_scipy(const std::string& python) {
  if (python.empty()) return false;
  const std::string cmd = quote(python) + " -c 'import numpy, scipy.spatial' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

nlohmann::json run_python_baseline(const PythonBaselineRequest& r) {
  if (r.script.empty() || !std::filesystem::exists(r.script))
    throw ConfigError("python baseline: script '" + r.script + "' not found");
  auto list = [](const auto& v) {
    std::string s;
    for (const auto& x : v) {
      std::ostringstream o;
      o << x;
      if (!s.empty()) s += ',';
      s += o.str();
    }
    return s;
  };
  const std::string err = r.out_json + ".stderr";
  std::ostringstream cmd;
  cmd << quote(r.python) << " " << quote(r.script) << " --train " << quote(r.train_csv) << " --log " << quote(r.log_csv)
      << " --check " << quote(r.reference_csv) << " --json " << quote(r.out_json) << " --models " << quote(list(r.models))
      << " --particle-counts " << list(r.particles) << " --steps " << r.steps << " --max-seconds " << number(r.max_seconds)
      << " --tolerance " << number(r.tolerance) << " --k " << r.model.k << " --floor-fraction "
      << number(r.model.floor_fraction) << " --sigma-x " << number(r.model.gmm_sigma_x) << " --sigma-t "
      << number(r.model.gmm_sigma_t) << " --cutoff-sigmas " << number(r.model.gmm_cutoff_sigmas) << " --process-var "
      << number(r.filter.process_var) << " --inject-fraction " << number(r.filter.inject_fraction) << " --seed "
      << r.filter.seed << " </dev/null >/dev/null 2>" << quote(err);
  std::filesystem::remove(r.out_json);
  const int rc = std::system(cmd.str().c_str());
  const int code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  nlohmann::json j;
  if (std::filesystem::exists(r.out_json)) {
    std::ifstream f(r.out_json);
    try {
      j = nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError("python baseline wrote unreadable JSON " + r.out_json + ": " + e.what());
    }
  }
  // Exit 3: it ran, but disagreed with our log-likelihoods; its JSON says where (agreement.ok false).
  if ((code == 0 || code == 3) && j.contains("agreement")) return j;
  throw ConfigError("python baseline (" + r.script + ") exited with status " + std::to_string(code) + ": " + tail(err));
}

}  // namespace hapticloc
