// hapticloc info: describe a map file.
#include <iomanip>
#include <iostream>

#include "commands.hpp"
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
              << "format:     hapticloc map v" << kMapFormatVersion << "\n"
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
  });
}

}  // namespace hapticloc::cli
