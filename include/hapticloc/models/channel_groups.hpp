#pragma once
// Grouping of selected channels per tactile sensor: "tact.<sensor>.<k>" belongs to <sensor>.
// Models that treat sensors as conditionally independent given state (Eq. 8, 11) build one part
// per group.
#include <cstddef>
#include <string>
#include <vector>

#include "hapticloc/core/channels.hpp"

namespace hapticloc {

struct ChannelGroup {
  std::string sensor;                  ///< tactile sensor name, e.g. "middle_tip"
  std::vector<std::size_t> channels;   ///< indices into the layout, layout order
};

/// Channels matched by `selector` (ChannelLayout::select), grouped per tactile sensor in order of
/// first appearance. Throws ConfigError if the selector matches nothing (naming it and the
/// layout's channels) or matches a channel that is not "tact.<sensor>.<k>".
std::vector<ChannelGroup> tactile_groups(const ChannelLayout& layout, const std::string& selector,
                                         const std::string& model_name = "");

/// ChannelLayout::select with a message that says which model needed the channels and what the map
/// has: "model 'M' needs channels matching 'S' but the map has none: ...".
std::vector<std::size_t> select_channels(const ChannelLayout& layout, const std::string& selector,
                                         const std::string& model_name);

}  // namespace hapticloc
