#pragma once
// Names of the measurement channels of a corpus or log, in column order of the measurement vector.
// Convention (docs/data-format.md): proprioceptive channels are `prop.<name>`, tactile channels are
// `tact.<sensor>.<k>`. Nothing here assumes how many channels or sensors there are.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hapticloc {

class ChannelLayout {
 public:
  ChannelLayout() = default;
  explicit ChannelLayout(std::vector<std::string> names);  // throws ConfigError on duplicates

  const std::vector<std::string>& names() const { return names_; }
  std::size_t size() const { return names_.size(); }
  bool empty() const { return names_.empty(); }
  std::optional<std::size_t> index_of(std::string_view name) const;

  /// Indices matching a selector: a comma-separated list of exact names or prefix patterns ending in
  /// `*` (e.g. "prop.*", "tact.middle_tip.*", "tact.*"). Throws ConfigError naming any term that
  /// matches nothing. Result is in layout order, without duplicates.
  std::vector<std::size_t> select(std::string_view selector) const;

  /// Tactile sensor names in order of first appearance ("tact.<sensor>.<k>" -> "<sensor>").
  std::vector<std::string> tactile_sensors() const;

  /// True for channel names the data format accepts as measurements ("prop." or "tact." prefix).
  static bool is_measurement_column(std::string_view column);

  friend bool operator==(const ChannelLayout&, const ChannelLayout&) = default;

 private:
  std::vector<std::string> names_;
};

}  // namespace hapticloc
