// hapticloc query: a model's log-likelihood (and local moments) of one logged measurement at given
// states, or over a grid of the map's bounds, for inspecting a map.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/map_query.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {

std::string fmt(double v) {
  if (!std::isfinite(v)) return v < 0 ? "-inf" : "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

void add_query(CLI::App& app) {
  struct Args {
    std::string map, model = "proprio", row, out;
    std::vector<std::string> states;
    double grid = 0;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("query", "A model's log-likelihood, local mean and covariance of a logged measurement");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  std::string names;
  for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
  sub->add_option("--model", args->model, "Model: " + names)->capture_default_str();
  sub->add_option("--measurement-row", args->row, "LOG:ROW: the measurement of data row ROW (0-based) of LOG")
      ->required()
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            try {
              parse_row_ref("--measurement-row", s);
            } catch (const CLI::ValidationError& e) {
              const std::string w = e.what();
              return w.substr(w.find(": ") + 2);
            }
            return {};
          },
          ""));
  sub->add_option("--state", args->states, "X,Y in inches (repeatable)")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            try {
              parse_state("--state", s);
            } catch (const CLI::ValidationError& e) {
              const std::string w = e.what();
              return w.substr(w.find(": ") + 2);
            }
            return {};
          },
          ""));
  add_real(sub, "--grid", args->grid, 0.0, 1e6, true, "Evaluate on a grid of this spacing (inches) over the map's bounds");
  sub->add_option("--out", args->out, "CSV for --grid (x,y,loglik); '-' for stdout")->default_val("-");
  add_model_options(sub, args->filter);  // no filter runs here: only the model's options apply
  sub->callback([args] {
    if (args->states.empty() && args->grid <= 0) throw ConfigError("query: give --state X,Y and/or --grid STEP");
    const auto [log_path, row] = parse_row_ref("--measurement-row", args->row);
    require_input_file(args->map);
    require_input_file(log_path);
    refuse_outputs_over_inputs({{"--out", args->out}},
                               {{"--map", args->map}, {"--measurement-row", log_path}, {"the log's sidecar", sidecar_path(log_path)}});
    const auto map = load_map(args->map);
    apply_map_defaults(args->filter, *map, args->model);
    const std::string note = check_model_limits(args->model, *map, args->filter.model);
    if (!note.empty()) std::cerr << "hapticloc query: note: " << note << "\n";
    const auto model = make_model(args->model, map, args->filter.model);
    CorpusReadOptions ro;
    ro.expected = map->channels();
    ro.required = model->channels();
    ro.default_unit = map->meta().unit;
    ro.default_unit_origin = "the unit of the map's training corpus (the log has no sidecar)";
    const Corpus log = read_corpus(log_path, ro);
    print_warnings("query", log.warnings);
    const Measurement z = measurement_row(log, row);
    for (const auto& s : args->states) {
      const StateQuery q = query_state(*model, map->channels(), parse_state("--state", s), z);
      std::cout << "state " << fmt(q.state.x) << "," << fmt(q.state.y) << ": log-likelihood " << fmt(q.log_likelihood)
                << " (" << model->name() << ")\n";
      for (const auto& p : q.parts) {
        std::cout << "  part " << p.name << ": log-likelihood " << fmt(p.log_likelihood) << "\n";
        if (!p.has_moments) continue;
        std::cout << "    channel                      mean      covariance row\n";
        for (Eigen::Index i = 0; i < p.mean.size(); ++i) {
          char buf[96];
          std::snprintf(buf, sizeof buf, "    %-24s %10.5g   ", p.channels[static_cast<std::size_t>(i)].c_str(), p.mean(i));
          std::cout << buf;
          for (Eigen::Index j = 0; j < p.covariance.cols(); ++j) {
            std::snprintf(buf, sizeof buf, " %10.3g", p.covariance(i, j));
            std::cout << buf;
          }
          std::cout << "\n";
        }
      }
    }
    if (args->grid > 0) {
      const GridQuery g = query_grid(*model, map->bounds(), args->grid, z);
      auto write = [&](std::ostream& os) {
        os << "x,y,loglik\n";
        char buf[96];
        for (Eigen::Index i = 0; i < g.points.rows(); ++i) {
          std::snprintf(buf, sizeof buf, "%.6f,%.6f,%s\n", g.points(i, 0), g.points(i, 1),
                        fmt(g.log_likelihood(i)).c_str());
          os << buf;
        }
      };
      if (args->out == "-") {
        write(std::cout);
      } else {
        const auto parent = std::filesystem::path(args->out).parent_path();
        if (!parent.empty()) make_output_directory(parent.string());
        AtomicFile f(args->out);
        write(f.stream());
        f.commit();
        std::cerr << "hapticloc query: " << g.nx << " x " << g.ny << " grid -> " << args->out << "\n";
      }
    }
  });
}

}  // namespace hapticloc::cli
