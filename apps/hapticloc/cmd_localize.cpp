// hapticloc localize: run the filter over a log, one output row per input row, streaming.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/estimate_writer.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

#ifndef HAPTICLOC_VERSION
#define HAPTICLOC_VERSION "unknown"
#endif

namespace hapticloc::cli {

namespace {

EstimateRecord record(const LogRow& row, const Localizer::Output& r, bool resampled) {
  const Estimate& e = r.estimate;
  return {row.scan, row.swipe, row.t, e.mean.x, e.mean.y, e.cov_xx, e.cov_xy, e.cov_yy, e.trace(),
          e.max_weight.x, e.max_weight.y, e.ess, r.skipped,
          r.skipped ? 0.0 : e.log_evidence, !r.skipped && resampled};
}

// What replays the run: the output's sidecar (docs/data-format.md).
nlohmann::json run_sidecar(const std::string& map, const std::string& log, const std::string& model,
                           const ModelConfig& m, const LocalizerOptions& o) {
  nlohmann::json j;
  j["command"] = "localize";
  j["hapticloc_version"] = HAPTICLOC_VERSION;
  j["map"] = map;
  j["log"] = log;
  j["model"] = model;
  j["seed"] = o.filter.seed;
  j["model_params"] = {{"k", m.k},
                       {"floor_fraction", m.floor_fraction},
                       {"proprio_channels", m.proprio_channels},
                       {"tactile_channels", m.tactile_channels},
                       {"gmm_sigma_x", m.gmm_sigma_x},
                       {"gmm_sigma_t", m.gmm_sigma_t <= 0 ? nlohmann::json("auto") : nlohmann::json(m.gmm_sigma_t)},
                       {"gmm_cutoff_sigmas", m.gmm_cutoff_sigmas},
                       {"state_grid", m.state_grid < 0 ? nlohmann::json("auto") : nlohmann::json(m.state_grid)}};
  j["filter_params"] = {{"particles", o.filter.particles},
                        {"process_var", o.filter.process_var},
                        {"inject_fraction", o.filter.inject_fraction},
                        {"negligible_nats", o.filter.negligible_nats},
                        {"keep_belief", o.keep_belief_across_swipes}};
  return j;
}

// Distance of p outside box b (0 inside).
double outside(Point2 p, const Box2& b) {
  const double dx = std::max({b.x_min - p.x, 0.0, p.x - b.x_max});
  const double dy = std::max({b.y_min - p.y, 0.0, p.y - b.y_max});
  return std::hypot(dx, dy);
}

std::string box_text(const Box2& b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "x in [%.4g, %.4g], y in [%.4g, %.4g] in", b.x_min, b.x_max, b.y_min, b.y_max);
  return buf;
}

}  // namespace

void add_localize(CLI::App& app) {
  struct Args {
    std::string map, log, out = "-", model = "proprio", unit, particles_out;
    std::size_t particles_every = 1;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  std::string names;
  for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
  auto* sub = app.add_subcommand("localize", "Localize the thumb on the material along a log (Eq. 1-3)");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  sub->add_option("--log", args->log, "Log CSV, or - for standard input (read row by row)")->required();
  sub->add_option("--out", args->out,
                  "Output CSV (written to a temporary and renamed when complete), or - for standard output "
                  "(streamed, one flushed line per input row)")
      ->capture_default_str();
  sub->add_option("--model", args->model, "Measurement model: " + names)->capture_default_str();
  sub->add_option("--unit", args->unit,
                  "Length unit of the log: inch, in, mm, cm, m (default: its sidecar's, else the unit of the map's "
                  "training corpus)");
  sub->add_option("--particles-out", args->particles_out,
                  "Also write the particles and their normalized log weights after every (--particles-every) row: CSV "
                  "row,scan,swipe,t,particle,x,y,log_weight");
  add_count(sub, "--particles-every", args->particles_every, 1, 1000000000, "With --particles-out: every k-th row (default 1)");
  add_filter_options(sub, args->filter);
  sub->callback([args] {
    // Every check that can fail happens before the output is touched.
    if (!args->unit.empty()) {
      try {
        (void)inches_per_unit(args->unit);
      } catch (const ConfigError& e) {
        throw ConfigError(std::string("--unit: ") + e.what());
      }
    }
    require_input_file(args->map);
    require_input_file(args->log);
    std::vector<NamedPath> outputs{{"--out", args->out}};
    if (args->out != "-") outputs.push_back({"--out's sidecar", sidecar_path(args->out)});
    if (!args->particles_out.empty()) {
      if (args->particles_out == "-") throw ConfigError("--particles-out: give a file (standard output is --out's)");
      if (args->particles_out == args->out) throw ConfigError("--particles-out: the same file as --out");
      outputs.push_back({"--particles-out", args->particles_out});
    }
    refuse_outputs_over_inputs(outputs,
                               {{"--map", args->map}, {"--log", args->log}, {"the log's sidecar", sidecar_path(args->log)}});
    const auto map = load_map(args->map);
    apply_map_defaults(args->filter, *map, args->model);
    const std::string note = check_model_limits(args->model, *map, args->filter.model);
    if (!note.empty()) std::cerr << "hapticloc localize: note: " << note << "\n";
    const auto model = make_model(args->model, map, args->filter.model);

    CorpusReadOptions ro;
    ro.expected = map->channels();
    ro.required = model->channels();  // only what the model reads must be in the log
    ro.allow_nonfinite_measurements = true;
    ro.unit = args->unit;
    ro.default_unit = map->meta().unit;
    ro.default_unit_origin = "the unit of the map's training corpus (the log has no sidecar)";
    if (args->log == "-") std::ios::sync_with_stdio(false);  // 2x faster std::cin
    OpenLog log = open_log(args->log, ro);
    print_warnings("localize", log.warnings);
    Localizer loc(model, map->bounds(), args->filter.localizer);

    std::optional<AtomicFile> file;
    if (args->out != "-") file.emplace(args->out);
    const bool stream = !file || file->direct();
    EstimateWriter writer(file ? file->stream() : std::cout, args->out == "-" ? "standard output" : args->out, stream);
    std::optional<AtomicFile> sidecar, particles;
    if (file) sidecar.emplace(sidecar_path(args->out));
    if (!args->particles_out.empty()) {
      particles.emplace(args->particles_out);
      particles->stream() << "row,scan,swipe,t,particle,x,y,log_weight\n";
    }

    Progress progress("localize " + args->log);
    const Box2 box = map->bounds();
    const double far = std::max({box.width(), box.height(), 1e-9});
    bool warned_far = false, warned_hand = false;
    Point2 swipe_start;
    LogRow row;
    std::size_t rows = 0;
    try {
      while (log.reader->next(row)) {
        const auto r = loc.process(row);
        writer.write(record(row, r, loc.filter().resampled()));
        if (particles && rows % args->particles_every == 0) {
          const auto& p = loc.filter().particles();
          const auto& w = loc.filter().log_weights();
          char line[256];
          auto& os = particles->stream();
          for (Eigen::Index i = 0; i < p.rows(); ++i) {
            const int n = std::snprintf(line, sizeof line, "%zu,%ld,%ld,%.17g,%ld,%.9g,%.9g,%.9g\n", rows, row.scan,
                                        row.swipe, row.t, static_cast<long>(i), p(i, 0), p(i, 1), w[i]);
            os.write(line, n);
          }
          if (!os) throw OutputError(args->particles_out, "write failed");
        }
        if (r.reset) swipe_start = row.hand;
        if (!warned_hand && norm(row.hand - swipe_start) > 3 * std::hypot(box.width(), box.height())) {
          // A swipe's hand track much longer than the map: most often a unit mismatch too.
          warned_hand = true;
          std::cerr << "hapticloc localize: warning: " << args->log << ":" << row.line
                    << ": the hand moved " << norm(row.hand - swipe_start) << " in within one swipe, more than 3 times "
                    << "the map's diagonal: the log is read in " << log.unit << " (" << log.unit_origin
                    << "), the map's corpus was in " << map->meta().unit << "; if they differ, give --unit or a sidecar\n";
        }
        ++rows;
        if (r.skipped)
          std::cerr << "hapticloc localize: warning: " << args->log << ":" << row.line
                    << ": non-finite measurement, row skipped (prediction only)\n";
        if (!warned_far && outside(r.estimate.mean, box) > far) {
          // Most often a unit mismatch: say which unit each side was read in.
          warned_far = true;
          char at[96];
          std::snprintf(at, sizeof at, "(%.4g, %.4g) in", r.estimate.mean.x, r.estimate.mean.y);
          std::cerr << "hapticloc localize: warning: " << args->log << ":" << row.line << ": the estimate " << at
                    << " is far outside the map's states (" << box_text(box) << "): the log is read in " << log.unit
                    << " (" << log.unit_origin << "), the map's corpus was in " << map->meta().unit
                    << "; if they differ, give --unit or a sidecar\n";
        }
        if (log.size > 0 && (rows & 255) == 0) {
          const auto at = log.file->tellg();
          if (at >= 0) progress.update(static_cast<std::size_t>(at), static_cast<std::size_t>(log.size));
        }
      }
    } catch (const TruncatedLineError& e) {
      // A log cut off mid-line (a robot process killed): everything before it is processed.
      std::cerr << "hapticloc localize: warning: " << e.what() << "; stopped there\n";
    }
    if (sidecar) {
      nlohmann::json j = run_sidecar(args->map, args->log, args->model, args->filter.model, args->filter.localizer);
      j["rows"] = rows;
      j["skipped_rows"] = loc.skipped_rows();
      if (particles) j["particles_out"] = {{"file", args->particles_out}, {"every", args->particles_every}};
      sidecar->stream() << j.dump(2) << "\n";
      sidecar->close();
    }
    if (particles) particles->close();
    if (file) file->commit();
    else std::cout.flush();
    if (sidecar) sidecar->commit();
    if (particles) particles->commit();
    if (!std::cout) throw OutputError("standard output", "write failed");
    if (log.size > 0) progress.update(static_cast<std::size_t>(log.size), static_cast<std::size_t>(log.size));
    progress.finish();
    std::cerr << "hapticloc localize: " << rows << " rows, " << loc.skipped_rows() << " skipped\n";
  });
}

}  // namespace hapticloc::cli
