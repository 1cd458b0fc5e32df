#include "hapticloc/map/haptic_map.hpp"

#include <cmath>
#include <map>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/io/sidecar.hpp"

namespace hapticloc {

HapticMap::HapticMap(StateMatrix states, MeasurementMatrix z, ChannelLayout channels, MaterialInfo meta, MapConfig config,
                     std::string source, std::vector<long> swipe_ids)
    : states_(std::move(states)),
      z_(std::move(z)),
      channels_(std::move(channels)),
      meta_(std::move(meta)),
      config_(config),
      source_(std::move(source)),
      swipe_ids_(std::move(swipe_ids)),
      index_(states_),
      bounds_(bounding_box(states_)) {
  const double n = static_cast<double>(z_.rows());
  const Eigen::RowVectorXd mean = z_.colwise().mean();
  channel_std_ = ((z_.rowwise() - mean).array().square().colwise().sum() / std::max(1.0, n)).sqrt().transpose();
}

std::shared_ptr<const HapticMap> HapticMap::build(const Corpus& corpus, MapConfig config) {
  const std::string& src = corpus.source;
  if (corpus.size() == 0) throw InputError(src, 0, "", "the corpus has no rows");
  if (!corpus.has_state()) throw InputError(src, 0, "x", "a training corpus needs state columns 'x' and 'y'");
  if (corpus.channels.empty())
    throw InputError(src, 0, "", "the corpus has no measurement channels (columns named prop.* or tact.*)");
  if (config.k == 0) throw ConfigError("k must be at least 1");
  if (config.k > corpus.size())
    throw ConfigError("k = " + std::to_string(config.k) + " is larger than the corpus " + src + " (" +
                      std::to_string(corpus.size()) + " rows)");
  for (std::size_t i = 0; i < corpus.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    const std::size_t line = i < corpus.line.size() ? corpus.line[i] : 0;
    if (!std::isfinite(corpus.state(r, 0)) || !std::isfinite(corpus.state(r, 1)))
      throw InputError(src, line, std::isfinite(corpus.state(r, 0)) ? "y" : "x", "state is not finite");
    if (std::fabs(corpus.state(r, 0)) > limits::kMaxCoordinate || std::fabs(corpus.state(r, 1)) > limits::kMaxCoordinate)
      throw InputError(src, line, std::fabs(corpus.state(r, 0)) > limits::kMaxCoordinate ? "x" : "y",
                       "state beyond the limit of 1e6 inches");
    for (Eigen::Index c = 0; c < corpus.z.cols(); ++c)
      if (!std::isfinite(corpus.z(r, c)))
        throw InputError(src, line, corpus.channels.names()[static_cast<std::size_t>(c)], "measurement is not finite");
  }
  const Box2 box = bounding_box(corpus.state);
  if (box.width() <= 0.0 && box.height() <= 0.0)
    throw InputError(src, 0, "x", "all training states are identical: the map cannot tell states apart");
  // Dense ids in order of first appearance: no arithmetic on user ids, so none can overflow or collide.
  std::vector<long> ids(corpus.size());
  std::map<std::pair<long, long>, long> dense;
  for (std::size_t i = 0; i < corpus.size(); ++i)
    ids[i] = dense.emplace(std::pair{corpus.scan[i], corpus.swipe[i]}, static_cast<long>(dense.size())).first->second;
  return std::make_shared<const HapticMap>(corpus.state, corpus.z, corpus.channels, material_info(corpus.sidecar), config, src,
                                           std::move(ids));
}

}  // namespace hapticloc
