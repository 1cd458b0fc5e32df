#pragma once
// The NumPy/SciPy reference implementation (bench/baseline.py: the same equations written the way a
// researcher would, scipy.spatial.cKDTree) run as a subprocess on the same corpus and log files.
// Before it times anything, baseline.py checks its log-likelihoods against ours at the same states
// (the reference CSV written by write_reference_loglik, our exact path, state_grid = 0).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

/// Writes CSV `path` with header `model,row,x,y,loglik`: for each model (exact path, `config` with
/// state_grid forced to 0), `rows` measurement rows of `log` spread over it, each at `states` states
/// (uniform over the map's bounds grown by 0.1 in, plus training states), loglik at full precision
/// (-inf written as "-inf"). Models that cannot be built on the map are left out. Deterministic by seed.
void write_reference_loglik(const std::string& path, std::shared_ptr<const HapticMap> map, const Corpus& log,
                            const std::vector<std::string>& models, ModelConfig config, std::size_t rows = 4,
                            std::size_t states = 48, std::uint64_t seed = 1);

struct PythonBaselineRequest {
  std::string python = "/usr/bin/python3";
  std::string script;                    ///< bench/baseline.py
  std::string train_csv, log_csv;        ///< same files as ours (sidecars beside them)
  std::string reference_csv;             ///< from write_reference_loglik
  std::string out_json;                  ///< baseline.py's result
  std::vector<std::string> models;
  std::vector<std::size_t> particles;
  std::size_t steps = 100;
  double max_seconds = 2.0;              ///< per (model, particles): stop after >= 2 steps past this
  double tolerance = 1e-8;
  ModelConfig model;                     ///< k, floor, Sigma_x, Sigma_t, cutoff (selectors: prop.*, tact.*)
  FilterConfig filter;                   ///< process_var, inject_fraction, seed
};

/// True if `python` runs and imports numpy and scipy.spatial.
bool python_has_numpy_scipy(const std::string& python);

/// Runs baseline.py; returns its JSON ({"agreement": {...}, "rows": [...]}). Throws ConfigError with
/// the tail of its standard error if it fails to run or exits non-zero (a disagreement exits 3).
nlohmann::json run_python_baseline(const PythonBaselineRequest& request);

}  // namespace hapticloc
