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
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {

Point2 parse_state(const std::string& s) {
  const auto comma = s.find(',');
  try {
    if (comma == std::string::npos) throw std::invalid_argument("");
    std::size_t a = 0, b = 0;
    const double x = std::stod(s.substr(0, comma), &a), y = std::stod(s.substr(comma + 1), &b);
    if (a != comma || b != s.size() - comma - 1 || !std::isfinite(x) || !std::isfinite(y))
      throw std::invalid_argument("");
    return {x, y};
  } catch (const std::exception&) {
    throw ConfigError("--state '" + s + "': expected X,Y in inches, e.g. 1.1,0.5");
  }
}

// LOG:ROW, split at the last ':' so paths may contain colons.
std::pair<std::string, std::size_t> parse_row_ref(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size())
    throw ConfigError("--measurement-row '" + s + "': expected LOG:ROW (ROW 0-based, header not counted)");
  const std::string r = s.substr(colon + 1);
  if (r.find_first_not_of("0123456789") != std::string::npos || r.size() > 18)
    throw ConfigError("--measurement-row '" + s + "': ROW must be a non-negative integer");
  return {s.substr(0, colon), static_cast<std::size_t>(std::stoull(r))};
}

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
  sub->add_option("--measurement-row", args->row, "LOG:ROW: the measurement of data row ROW (0-based) of LOG")->required();
  sub->add_option("--state", args->states, "X,Y in inches (repeatable)");
  sub->add_option("--grid", args->grid, "Evaluate on a grid of this spacing (inches) over the map's bounds")
      ->check(CLI::PositiveNumber);
  sub->add_option("--out", args->out, "CSV for --grid (x,y,loglik); '-' for stdout")->default_val("-");
  add_filter_options(sub, args->filter);
  sub->callback([args] {
    if (args->states.empty() && args->grid <= 0) throw ConfigError("query: give --state X,Y and/or --grid STEP");
    const auto map = load_map(args->map);
    const auto [log_path, row] = parse_row_ref(args->row);
    CorpusReadOptions ro;
    ro.expected = map->channels();
    const Corpus log = read_corpus(log_path, ro);
    const Measurement z = measurement_row(log, row);
    const auto model = make_model(args->model, map, args->filter.model);
    for (const auto& s : args->states) {
      const StateQuery q = query_state(*model, map->channels(), parse_state(s), z);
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
        if (!parent.empty()) std::filesystem::create_directories(parent);
        AtomicFile f(args->out);
        write(f.stream());
        f.commit();
        std::cerr << "hapticloc query: " << g.nx << " x " << g.ny << " grid -> " << args->out << "\n";
      }
    }
  });
}

}  // namespace hapticloc::cli
