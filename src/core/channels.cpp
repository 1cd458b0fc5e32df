#include "hapticloc/core/channels.hpp"

#include <algorithm>
#include <set>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

ChannelLayout::ChannelLayout(std::vector<std::string> names) : names_(std::move(names)) {
  std::set<std::string> seen;
  for (const auto& n : names_)
    if (!seen.insert(n).second) throw ConfigError("duplicate channel '" + n + "'");
}

std::optional<std::size_t> ChannelLayout::index_of(std::string_view name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) return std::nullopt;
  return static_cast<std::size_t>(it - names_.begin());
}

std::vector<std::size_t> ChannelLayout::select(std::string_view selector) const {
  std::vector<bool> picked(names_.size(), false);
  std::size_t start = 0;
  while (start <= selector.size()) {
    std::size_t end = selector.find(',', start);
    if (end == std::string_view::npos) end = selector.size();
    std::string_view term = selector.substr(start, end - start);
    while (!term.empty() && term.front() == ' ') term.remove_prefix(1);
    while (!term.empty() && term.back() == ' ') term.remove_suffix(1);
    if (!term.empty()) {
      bool any = false;
      const bool prefix = term.back() == '*';
      const std::string_view stem = prefix ? term.substr(0, term.size() - 1) : term;
      for (std::size_t i = 0; i < names_.size(); ++i) {
        const bool match = prefix ? std::string_view(names_[i]).substr(0, stem.size()) == stem : names_[i] == term;
        if (match) picked[i] = any = true;
      }
      if (!any) throw ConfigError("no channel matches '" + std::string(term) + "'");
    }
    start = end + 1;
  }
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < picked.size(); ++i)
    if (picked[i]) out.push_back(i);
  return out;
}

std::vector<std::string> ChannelLayout::tactile_sensors() const {
  std::vector<std::string> out;
  for (const auto& n : names_) {
    if (n.rfind("tact.", 0) != 0) continue;
    const std::size_t dot = n.rfind('.');
    if (dot <= 5) continue;
    std::string sensor = n.substr(5, dot - 5);
    if (std::find(out.begin(), out.end(), sensor) == out.end()) out.push_back(sensor);
  }
  return out;
}

bool ChannelLayout::is_measurement_column(std::string_view column) {
  return (column.rfind("prop.", 0) == 0 && column.size() > 5) || (column.rfind("tact.", 0) == 0 && column.size() > 5);
}

}  // namespace hapticloc
