// hapticloc analyze: the smoothed tactile map Gamma of Section III-D, its singular values and
// numerical rank, and the leading singular vectors as grid data (Fig. 8).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/eval/tactile_svd.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {
nlohmann::json vec(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}
nlohmann::json spectrum_json(const SvdSpectrum& s) {
  return {{"singular_values", vec(s.values)}, {"normalized", vec(s.normalized)}, {"rank_tol", s.rank_tol},
          {"rank_energy", s.rank_energy}};
}
}  // namespace

void add_analyze(CLI::App& app) {
  struct Args {
    std::string map, out;
    TactileSvdConfig svd;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("analyze", "SVD of the smoothed tactile map on a grid (Section III-D, Fig. 8)");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  sub->add_option("--out", args->out, "Directory for analysis.json and singular_vectors.csv")->required();
  sub->add_option("--sensor", args->svd.sensor, "Tactile sensor (channels tact.<sensor>.*)")->capture_default_str();
  add_real(sub, "--grid", args->svd.grid_step, 0.0, 1e6, true, "Grid cell size, inches");
  auto* k = add_count(sub, "--k", args->svd.k, 1, limits::kMaxK, "Neighbours of the Eq. 6 mean (default: the map's k)")->default_str("");
  add_real(sub, "--rank-tol", args->svd.rank_rel_tol, 1e-15, 0.999999, false, "Numerical rank: sigma_i > tol * sigma_1");
  add_real(sub, "--rank-energy", args->svd.rank_energy, 1e-6, 1.0, false, "Energy rank: share of sum sigma^2");
  sub->callback([args, k] {
    require_input_file(args->map);
    check_output_directory(args->out);
    const std::string json_path = (std::filesystem::path(args->out) / "analysis.json").string();
    const std::string csv_path = (std::filesystem::path(args->out) / "singular_vectors.csv").string();
    refuse_outputs_over_inputs({{"--out", json_path}, {"--out", csv_path}}, {{"--map", args->map}});
    const auto map = load_map(args->map);
    if (k->count() == 0) args->svd.k = map->config().k;  // the map's parameters are the defaults
    const TactileSvd r = tactile_svd(*map, args->svd);
    make_output_directory(args->out);
    nlohmann::json j;
    j["map"] = args->map;
    j["sensor"] = r.sensor;
    j["channels"] = r.channels;
    j["grid_step"] = r.grid_step;
    j["grid"] = {r.nx, r.ny};
    j["cells"] = r.nx * r.ny;
    j["k"] = args->svd.k;
    j["bounds"] = {r.bounds.x_min, r.bounds.y_min, r.bounds.x_max, r.bounds.y_max};
    j["rank_rel_tol"] = args->svd.rank_rel_tol;
    j["rank_energy_share"] = args->svd.rank_energy;
    j["uncentred"] = spectrum_json(r.uncentred);
    j["centred"] = spectrum_json(r.centred);
    j["standardized"] = spectrum_json(r.standardized);
    j["paper_bump_middle_tip"] = {1.9361, 1.2055, 1.0716, 0.7418, 0.2446, 0.1883, 0.0664};
    j["note"] = "uncentred = Gamma as built (Eq. 6 at each cell); centred = each channel's grid mean removed; "
                "standardized = centred and each channel scaled to unit norm, the paper's form (its sigma^2 sum to "
                "its 7 channels; a channel constant over the grid stays zero). "
                "singular_vectors.csv holds the leading left singular vectors of the uncentred Gamma.";
    // Both files are complete before either is renamed into place.
    AtomicFile json_file(json_path);
    json_file.stream() << j.dump(2) << "\n";
    AtomicFile csv_file(csv_path);
    {
      auto& os = csv_file.stream();
      os << "x,y";
      for (Eigen::Index q = 0; q < r.left.cols(); ++q) os << ",v" << q + 1;
      os << "\n";
      char buf[64];
      for (Eigen::Index i = 0; i < r.cells.rows(); ++i) {
        std::snprintf(buf, sizeof buf, "%.5f,%.5f", r.cells(i, 0), r.cells(i, 1));
        os << buf;
        for (Eigen::Index q = 0; q < r.left.cols(); ++q) {
          std::snprintf(buf, sizeof buf, ",%.6g", r.left(i, q));
          os << buf;
        }
        os << "\n";
      }
    }
    json_file.close();
    csv_file.close();
    json_file.commit();
    csv_file.commit();
    std::printf("tactile SVD of %s (%zu channels) on a %zu x %zu grid of %.3g in cells, k = %zu\n", r.sensor.c_str(),
                r.channels.size(), r.nx, r.ny, r.grid_step, args->svd.k);
    for (const auto* which : {&r.uncentred, &r.centred, &r.standardized}) {
      std::printf("  %-12s sigma:", which == &r.uncentred ? "uncentred" : which == &r.centred ? "centred" : "standardized");
      for (Eigen::Index i = 0; i < which->values.size(); ++i) std::printf(" %.4g", which->values(i));
      std::printf("\n  %-12s sigma/sigma1:", "");
      for (Eigen::Index i = 0; i < which->normalized.size(); ++i) std::printf(" %.4f", which->normalized(i));
      std::printf("\n  %-12s rank %zu (sigma_i > %.3g sigma_1), %zu for %.0f%% of the energy\n", "", which->rank_tol,
                  args->svd.rank_rel_tol, which->rank_energy, 100 * args->svd.rank_energy);
    }
  });
}

}  // namespace hapticloc::cli
