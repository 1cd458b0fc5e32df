// hapticloc localize: run the filter over a log, one output row per input row, streaming.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/log_reader.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {
constexpr const char* kHeader = "scan,swipe,t,mean_x,mean_y,cov_xx,cov_xy,cov_yy,trace,max_x,max_y,ess,skipped\n";
}

void add_localize(CLI::App& app) {
  struct Args {
    std::string map, log, out = "-", model = "proprio", unit;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("localize", "Localize the thumb on the material along a log (Eq. 1-3)");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  sub->add_option("--log", args->log, "Log CSV, or - for standard input (read row by row)")->required();
  sub->add_option("--out", args->out, "Output CSV, or - for standard output")->capture_default_str();
  sub->add_option("--model", args->model, "Measurement model (see 'hapticloc evaluate --help')")->capture_default_str();
  sub->add_option("--unit", args->unit, "Length unit of the log (default: its sidecar's, else inch)");
  add_filter_options(sub, args->filter);
  sub->callback([args] {
    const auto map = load_map(args->map);
    const auto model = make_model(args->model, map, args->filter.model);
    LogReaderOptions ro;
    ro.expected = map->channels();
    ro.allow_nonfinite_measurements = true;
    std::string unit = args->unit;
    if (unit.empty() && args->log != "-") {
      std::ifstream probe(sidecar_path(args->log));
      if (probe) unit = read_sidecar(sidecar_path(args->log)).unit;
    }
    ro.inches_per_unit = inches_per_unit(unit.empty() ? "inch" : unit);
    std::ifstream file;
    if (args->log != "-") {
      file.open(args->log, std::ios::binary);
      if (!file) throw InputError(args->log, 0, "", "cannot open the log");
    }
    if (args->log == "-") std::ios::sync_with_stdio(false);  // 2x faster std::cin; output goes through stdio alone
    std::istream& in = args->log == "-" ? std::cin : file;
    LogReader reader(in, args->log, ro);

    // Output row i is complete and flushed before row i+1 is read, so a consumer behind a pipe
    // never waits on a buffer, and a killed run leaves complete lines only.
    std::FILE* out = args->out == "-" ? stdout : std::fopen(args->out.c_str(), "wb");
    if (!out) throw InputError(args->out, 0, "", "cannot open the output for writing");
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> guard(out == stdout ? nullptr : out, &std::fclose);
    std::fputs(kHeader, out);
    std::fflush(out);
    Localizer loc(model, map->bounds(), args->filter.localizer);
    LogRow row;
    std::size_t rows = 0;
    char line[512];
    try {
      while (reader.next(row)) {
        const auto r = loc.process(row);
        const Estimate& e = r.estimate;
        const int n = std::snprintf(line, sizeof line, "%ld,%ld,%.17g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%d\n",
                                    row.scan, row.swipe, row.t, e.mean.x, e.mean.y, e.cov_xx, e.cov_xy, e.cov_yy,
                                    e.trace(), e.max_weight.x, e.max_weight.y, e.ess, r.skipped ? 1 : 0);
        std::fwrite(line, 1, static_cast<std::size_t>(n), out);
        std::fflush(out);
        ++rows;
        if (r.skipped)
          std::cerr << "hapticloc localize: warning: " << args->log << ":" << row.line
                    << ": non-finite measurement, row skipped (prediction only)\n";
      }
    } catch (const InputError& e) {
      if (e.reason().rfind("truncated line", 0) != 0) {
        // A bad input before any row: no output file is left behind (after a row, a stream's consumer
        // has already seen the complete lines before the error, so they stay).
        if (rows == 0 && out != stdout) {
          guard.reset();
          std::remove(args->out.c_str());
        }
        throw;
      }
      // A log cut off mid-line (a robot process killed): everything before it is processed.
      std::cerr << "hapticloc localize: warning: " << e.what() << "; stopped there\n";
    }
    std::cerr << "hapticloc localize: " << rows << " rows, " << loc.skipped_rows() << " skipped\n";
  });
}

}  // namespace hapticloc::cli
