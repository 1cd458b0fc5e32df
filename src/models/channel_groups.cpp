#include "hapticloc/models/channel_groups.hpp"

#include <algorithm>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {
std::string list_channels(const ChannelLayout& layout) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(layout.size(), 12);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + layout.names()[i];
  if (layout.size() > shown) s += ", ... (" + std::to_string(layout.size()) + " in all)";
  return s.empty() ? "(none)" : s;
}
}  // namespace

std::vector<std::size_t> select_channels(const ChannelLayout& layout, const std::string& selector,
                                         const std::string& model_name) {
  try {
    auto out = layout.select(selector);
    if (out.empty()) throw ConfigError("empty selector");
    return out;
  } catch (const ConfigError& e) {
    throw ConfigError("model '" + model_name + "' needs channels matching '" + selector +
                      "' but the map has none (" + e.what() + "); the map's channels are: " + list_channels(layout));
  }
}

std::vector<ChannelGroup> tactile_groups(const ChannelLayout& layout, const std::string& selector,
                                         const std::string& model_name) {
  const auto picked = select_channels(layout, selector, model_name);
  std::vector<ChannelGroup> groups;
  for (std::size_t c : picked) {
    const std::string& n = layout.names()[c];
    const std::size_t dot = n.rfind('.');
    if (n.rfind("tact.", 0) != 0 || dot == std::string::npos || dot <= 5)
      throw ConfigError("model '" + model_name + "': tactile selector '" + selector + "' matches channel '" + n +
                        "', which is not a tactile channel named tact.<sensor>.<k>");
    const std::string sensor = n.substr(5, dot - 5);
    auto it = std::find_if(groups.begin(), groups.end(), [&](const ChannelGroup& g) { return g.sensor == sensor; });
    if (it == groups.end()) {
      groups.push_back({sensor, {}});
      it = groups.end() - 1;
    }
    it->channels.push_back(c);
  }
  return groups;
}

}  // namespace hapticloc
