// hapticloc evaluate: error and variance curves over a test scan, per model (Figs. 6d, 7, 9, 11, 12).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/evaluation.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {

void print_table(const Evaluation& ev, std::ostream& os) {
  char buf[256];
  os << "feature " << (ev.feature.empty() ? "(unnamed)" : ev.feature) << ": " << ev.test_swipes
     << " test swipes; mean L2 error (in) / mean particle variance (in^2) by position along the swipe from the feature centre\n";
  os << "  pos(in)";
  for (const auto& m : ev.models) {
    std::snprintf(buf, sizeof buf, " | %24s", m.model.c_str());
    os << buf;
  }
  os << "\n";
  // Rows: every other bin keeps the table readable; curve.csv has all of them.
  const auto& first = ev.models.front().curve;
  for (std::size_t b = 0; b < first.size(); b += 2) {
    std::snprintf(buf, sizeof buf, "  %+7.2f", first[b].position);
    os << buf;
    for (const auto& m : ev.models) {
      const CurveBin* bin = nullptr;
      for (const auto& c : m.curve)
        if (std::abs(c.position - first[b].position) < 1e-9) bin = &c;
      if (bin)
        std::snprintf(buf, sizeof buf, " | %12.3f %11.4f", bin->mean_error, bin->mean_variance);
      else
        std::snprintf(buf, sizeof buf, " | %24s", "-");
      os << buf;
    }
    os << "\n";
  }
  for (const auto& m : ev.models) {
    const auto& s = m.summary;
    std::snprintf(buf, sizeof buf,
                  "  %-26s min %.3f at %+.2f | window %.3f | pre-contact %.3f | post-contact %.3f | final %.3f | prior %.3f\n",
                  m.model.c_str(), s.min_mean_error, s.min_at, s.window_mean_error, s.pre_contact_mean_error,
                  s.post_contact_mean_error, s.final_mean_error, s.prior_mean_error);
    os << buf;
  }
}

}  // namespace

void add_evaluate(CLI::App& app) {
  struct Args {
    std::string map, log, out, models = "proprio";
    double bin_width = 0.05;
    std::size_t threads = 0;
    bool quiet = false;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("evaluate", "Error and variance curves over a test scan with ground truth");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  sub->add_option("--log", args->log, "Test scan CSV with ground-truth x, y")->required();
  sub->add_option("--out", args->out, "Directory for curve.csv and summary.json")->required();
  std::string names;
  for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
  sub->add_option("--models", args->models, "Comma-separated models: " + names)->capture_default_str();
  sub->add_option("--bin-width", args->bin_width, "Curve bin width, inches")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--threads", args->threads, "Worker threads (0: all cores); results do not depend on it")->capture_default_str();
  sub->add_flag("--quiet", args->quiet, "Do not print the table");
  add_filter_options(sub, args->filter);
  sub->callback([args] {
    const auto map = load_map(args->map);
    CorpusReadOptions ro;
    ro.require_state = true;
    ro.expected = map->channels();
    const Corpus test = read_corpus(args->log, ro);
    EvaluationConfig cfg;
    cfg.models = split_list(args->models);
    if (cfg.models.empty()) throw ConfigError("--models names no model");
    cfg.model = args->filter.model;
    cfg.localizer = args->filter.localizer;
    cfg.bin_width = args->bin_width;
    cfg.threads = args->threads;
    Progress progress("evaluate " + (test.sidecar.feature.empty() ? args->log : test.sidecar.feature));
    cfg.progress = [&progress](std::size_t d, std::size_t t) { progress.update(d, t); };
    const Evaluation ev = evaluate(map, test, cfg);

    std::filesystem::create_directories(args->out);
    {
      AtomicFile f((std::filesystem::path(args->out) / "curve.csv").string());
      f.stream() << evaluation_curve_csv(ev);
      f.commit();
    }
    {
      AtomicFile f((std::filesystem::path(args->out) / "summary.json").string());
      f.stream() << evaluation_summary_json(ev).dump(2) << "\n";
      f.commit();
    }
    if (!args->quiet) print_table(ev, std::cout);
  });
}

}  // namespace hapticloc::cli
