// hapticloc info: describe a map file.
#include <cstdio>
#include <iomanip>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/map/map_file.hpp"

namespace hapticloc::cli {

void add_info(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* sub = app.add_subcommand("info", "Describe a haptic map file");
  sub->add_option("map", *path, "Map file")->required();
  sub->callback([path] {
    const auto map = load_map(*path);
    const Box2 b = map->bounds();
    const MaterialInfo& m = map->meta();
    std::cout << "map:        " << *path << "\n"
              << "format:     hapticloc map (this build writes v" << kMapFormatVersion << ")\n"
              << "source:     " << map->source() << "\n"
              << "pairs:      " << map->size() << "\n"
              << "k:          " << map->config().k << " (the default --k of the commands that read the map)\n"
              << "data unit:  " << m.unit << " (the training corpus's; the default unit of logs without a sidecar)\n"
              << std::setprecision(4) << "states:     x in [" << b.x_min << ", " << b.x_max << "], y in [" << b.y_min
              << ", " << b.y_max << "] in\n"
              << "channels:   " << map->channels().size() << " (";
    const auto& names = map->channels().names();
    for (std::size_t i = 0; i < names.size(); ++i) std::cout << (i ? ", " : "") << names[i];
    std::cout << ")\n";
    std::cout << "feature:    " << (m.feature.empty() ? "(unnamed)" : m.feature);
    if (m.feature_center) std::cout << " at (" << m.feature_center->x << ", " << m.feature_center->y << ")";
    if (m.feature_radius) std::cout << ", radius " << *m.feature_radius;
    std::cout << "\n";
    std::cout << "on-feature: " << (m.on_feature.empty() ? "not given" : "given") << "\n";
    std::cout << "hand:       ";
    if (m.hand) {
      for (const auto& [s, o] : m.hand->sensor_offsets) std::cout << s << " (" << o.x << ", " << o.y << ") ";
    } else {
      std::cout << "not given";
    }
    std::cout << "\n";
    // The parameters every command uses by default with this map.
    const auto& fitted = map->config().fitted;
    if (!fitted) {
      std::cout << "parameters: the paper's defaults (k = 30, floor 0.05, Sigma_x = 0.0075 in^2, Sigma_t = 0.001, "
                   "Q = 0.0004 in^2, re-draw 13 %): this map has no fitted values (made by 'train' or an older "
                   "hapticloc; 'hapticloc fit' chooses them on held-out data)\n";
      return;
    }
    const double s = inches_per_unit(m.unit);
    std::cout << "parameters: fitted on " << fitted->corpus << ", " << fitted->folds
              << " (every command uses them for that model unless an option overrides them)\n";
    std::cout << "  model                      group            parameter                value (" << m.unit << ")          paper default      "
                 "criterion: chosen score / default's score\n";
    for (const auto& v : fitted->values) {
      // Lengths are shown in the corpus's unit as well (the map stores inches).
      const bool area = v.name == "gmm_sigma_x" || v.name == "process_var";
      const double f = area ? 1.0 / (s * s) : 1.0;
      char buf[512];
      // A group's value applies to that sensor group's part only (its score is that part's); "all":
      // the whole model (a one-group model, or a filter parameter).
      std::snprintf(buf, sizeof buf, "  %-26s %-16s %-24s %-12.6g%-8s %-12.6g%-6s %s: %.6g / %.6g (%zu candidates)\n",
                    v.model.c_str(), v.group.empty() ? "all" : v.group.c_str(), v.name.c_str(), v.value * f, area ? (m.unit + "2").c_str() : "", v.default_value * f,
                    area ? (m.unit + "2").c_str() : "", v.criterion.c_str(),
                    v.criterion.find("error") != std::string::npos ? v.score / s : v.score,
                    v.criterion.find("error") != std::string::npos ? v.default_score / s : v.default_score, v.candidates);
      std::cout << buf;
    }
  });
}

}  // namespace hapticloc::cli
