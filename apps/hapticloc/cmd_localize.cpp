// hapticloc localize: run the filter over a log, one output row per input row, streaming.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/estimate_writer.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {

EstimateRecord record(const LogRow& row, const Localizer::Output& r) {
  const Estimate& e = r.estimate;
  return {row.scan, row.swipe, row.t, e.mean.x, e.mean.y, e.cov_xx, e.cov_xy, e.cov_yy, e.trace(),
          e.max_weight.x, e.max_weight.y, e.ess, r.skipped};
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
    std::string map, log, out = "-", model = "proprio", unit;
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
    refuse_outputs_over_inputs({{"--out", args->out}},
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
        writer.write(record(row, r));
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
    if (file) file->commit();
    else std::cout.flush();
    if (!std::cout) throw OutputError("standard output", "write failed");
    if (log.size > 0) progress.update(static_cast<std::size_t>(log.size), static_cast<std::size_t>(log.size));
    progress.finish();
    std::cerr << "hapticloc localize: " << rows << " rows, " << loc.skipped_rows() << " skipped\n";
  });
}

}  // namespace hapticloc::cli
