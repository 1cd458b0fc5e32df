// One conformance suite every registered model passes, plus the registry's error messages.
#include "hapticloc/models/model_registry.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/product_model.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const HapticMap> conformance_map() {
  static const auto map = HapticMap::build(testing::synthetic_corpus(71, 2, 0.03, 0.1));
  return map;
}

class Conformance : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    map_ = conformance_map();
    model_ = make_model(GetParam(), map_);
    Rng rng(72);
    std::uniform_real_distribution<double> u(-0.2, 2.2);
    states_.resize(60, 2);
    for (Eigen::Index i = 0; i < states_.rows(); ++i) states_.row(i) << u(rng), u(rng);
    const Point2 t = testing::true_state();
    states_.row(0) << t.x, t.y;
    states_.row(1) << 1e3, -1e3;   // far outside the map
    states_.row(2) << -25.0, 40.0;
    z_ = testing::synthetic_measurement(t, rng);  // a fresh noisy measurement at the true state
  }
  std::shared_ptr<const HapticMap> map_;
  MeasurementModelPtr model_;
  StateMatrix states_;
  Measurement z_;
};

TEST_P(Conformance, NameAndChannels) {
  EXPECT_EQ(model_->name(), GetParam());
  const auto ch = model_->channels();
  ASSERT_FALSE(ch.empty());
  for (std::size_t c : ch) EXPECT_LT(c, map_->channels().size());
  const bool wants_prop = GetParam().rfind("proprio", 0) == 0;
  const bool wants_tact = GetParam().find("tactile") != std::string::npos;
  bool has_prop = false, has_tact = false;
  for (std::size_t c : ch) (map_->channels().names()[c].rfind("prop.", 0) == 0 ? has_prop : has_tact) = true;
  EXPECT_EQ(has_prop, wants_prop);
  EXPECT_EQ(has_tact, wants_tact);
}

TEST_P(Conformance, FiniteInsideAndFarOutsideTheMap) {
  Eigen::VectorXd out(states_.rows());
  model_->log_likelihood(states_, z_, out);
  for (Eigen::Index i = 0; i < out.size(); ++i) EXPECT_TRUE(std::isfinite(out(i))) << "state " << i;
}

TEST_P(Conformance, HugeOrNonFiniteStatesNeverGiveNaN) {
  StateMatrix s(4, 2);
  s << 1e200, -1e200, 1e300, 0.5, std::nan(""), 0.5, std::numeric_limits<double>::infinity(), 0.0;
  Eigen::VectorXd out(4);
  model_->log_likelihood(s, z_, out);
  for (Eigen::Index i = 0; i < 4; ++i) EXPECT_FALSE(std::isnan(out(i))) << "state " << i;
  EXPECT_EQ(out(2), -std::numeric_limits<double>::infinity());
}

TEST_P(Conformance, EmptyBatchAndSizeMismatch) {
  StateMatrix none(0, 2);
  Eigen::VectorXd out(0);
  EXPECT_NO_THROW(model_->log_likelihood(none, z_, out));
  Eigen::VectorXd wrong(states_.rows() + 1);
  EXPECT_THROW(model_->log_likelihood(states_, z_, wrong), ConfigError);
}

TEST_P(Conformance, TrueStateBeatsFarStates) {
  StateMatrix s(3, 2);
  const Point2 t = testing::true_state(), f = testing::flat_state();
  s << t.x, t.y, f.x, f.y, 1e3, -1e3;
  Eigen::VectorXd out(3);
  model_->log_likelihood(s, z_, out);
  EXPECT_GT(out(0), out(1) + 1.0);  // by more than a factor e
  EXPECT_GT(out(0), out(2) + 1.0);
}

TEST_P(Conformance, BatchedEqualsOneAtATime) {
  Eigen::VectorXd batch(states_.rows());
  model_->log_likelihood(states_, z_, batch);
  for (Eigen::Index i = 0; i < states_.rows(); ++i) {
    StateMatrix one = states_.row(i);
    Eigen::VectorXd o(1);
    model_->log_likelihood(one, z_, o);
    EXPECT_EQ(o(0), batch(i)) << "state " << i;
  }
}

TEST_P(Conformance, ConstCallsAreThreadSafe) {
  Eigen::VectorXd ref(states_.rows()), a(states_.rows()), b(states_.rows());
  model_->log_likelihood(states_, z_, ref);
  std::thread ta([&] { for (int r = 0; r < 3; ++r) model_->log_likelihood(states_, z_, a); });
  std::thread tb([&] { for (int r = 0; r < 3; ++r) model_->log_likelihood(states_, z_, b); });
  ta.join();
  tb.join();
  EXPECT_EQ(a, ref);
  EXPECT_EQ(b, ref);
}

// The engine's threads (ModelWorkspace::set_threads) split its per-state and per-node loops only:
// a call large enough to use them gives bitwise the values of one thread, NaN and far states included.
TEST_P(Conformance, ThreadsGiveBitwiseTheSameValues) {
  Rng rng(73);
  std::uniform_real_distribution<double> u(-0.2, 2.2);
  StateMatrix s(20000, 2);  // above the engine's threshold for threads
  for (Eigen::Index i = 0; i < s.rows(); ++i) s.row(i) << u(rng), u(rng);
  s.row(7) << std::nan(""), 0.5;
  s.row(11) << 1e3, -1e3;
  Eigen::VectorXd one(s.rows()), two(s.rows());
  auto ws1 = model_->make_workspace(), ws2 = model_->make_workspace();
  ws2->set_threads(2);
  model_->log_likelihood(s, z_, one, *ws1);
  model_->log_likelihood(s, z_, two, *ws2);
  for (Eigen::Index i = 0; i < s.rows(); ++i) ASSERT_EQ(one(i), two(i)) << "state " << i;
  EXPECT_FALSE(std::isnan(two(7)));
}

INSTANTIATE_TEST_SUITE_P(AllModels, Conformance, ::testing::ValuesIn(model_names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(ModelRegistry, NamesInThePapersOrder) {
  EXPECT_EQ(model_names(), (std::vector<std::string>{"proprio", "proprio+tactile", "proprio+tactile-gmm",
                                                     "proprio+tactile-gmm-onoff", "tactile", "tactile-gmm"}));
}

TEST(ModelRegistry, TactilePartsArePerSensor) {
  const auto map = conformance_map();
  for (const std::string name : {"proprio+tactile", "proprio+tactile-gmm"}) {
    const auto m = std::dynamic_pointer_cast<const ProductModel>(make_model(name, map));
    ASSERT_TRUE(m);
    ASSERT_EQ(m->parts().size(), 3u);  // prop, index_tip, middle_tip
    EXPECT_EQ(m->parts()[1]->channels().size(), 8u);
    EXPECT_EQ(m->parts()[2]->name(), name + "/middle_tip");
  }
}

TEST(ModelRegistry, UnknownNameListsTheValidOnes) {
  try {
    make_model("kalman", conformance_map());
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'kalman'"));
    for (const auto& n : model_names()) EXPECT_THAT(e.what(), HasSubstr(n));
  }
}

TEST(ModelRegistry, MissingChannelsAreNamed) {
  const auto prop_only = HapticMap::build(testing::synthetic_corpus(73, 1, 0.1, 0.2, true, false));
  const auto tact_only = HapticMap::build(testing::synthetic_corpus(73, 1, 0.1, 0.2, false, true));
  EXPECT_NO_THROW(make_model("proprio", prop_only));
  EXPECT_NO_THROW(make_model("tactile-gmm", tact_only));
  for (const std::string name : {"proprio+tactile", "tactile", "tactile-gmm", "proprio+tactile-gmm-onoff"}) {
    try {
      make_model(name, prop_only);
      FAIL() << name << ": expected ConfigError";
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr("tact.*"));
      EXPECT_THAT(e.what(), HasSubstr(name));
    }
  }
  try {
    make_model("proprio", tact_only);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("prop.*"));
  }
}

TEST(ModelRegistry, OnOffWithoutRegionOrHandIsAConfigError) {
  Corpus c = testing::synthetic_corpus(74, 1, 0.1, 0.2);
  c.sidecar.on_feature = {};
  EXPECT_THAT([&] { make_model("proprio+tactile-gmm-onoff", HapticMap::build(c)); },
              ::testing::ThrowsMessage<ConfigError>(HasSubstr("on-feature region")));
  c = testing::synthetic_corpus(74, 1, 0.1, 0.2);
  c.sidecar.hand.reset();
  EXPECT_THAT([&] { make_model("proprio+tactile-gmm-onoff", HapticMap::build(c)); },
              ::testing::ThrowsMessage<ConfigError>(HasSubstr("hand geometry")));
  // The other models need neither.
  EXPECT_NO_THROW(make_model("proprio+tactile-gmm", HapticMap::build(c)));
}

TEST(ModelRegistry, ChannelSelectorsPickChannelsWithoutNewCode) {
  const auto map = conformance_map();
  ModelConfig cfg;
  cfg.proprio_channels = "prop.thumb_index,prop.thumb_middle";
  cfg.tactile_channels = "tact.middle_tip.*";
  const auto m = std::dynamic_pointer_cast<const ProductModel>(make_model("proprio+tactile-gmm", map, cfg));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->parts().size(), 2u);
  EXPECT_EQ(m->parts()[0]->channels(), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(m->channels().size(), 10u);
  cfg.tactile_channels = "prop.thumb_index";  // not a tactile channel
  EXPECT_THROW(make_model("tactile", map, cfg), ConfigError);
  cfg.tactile_channels = "tact.ring_tip.*";  // no such sensor
  EXPECT_THAT([&] { make_model("tactile", map, cfg); }, ::testing::ThrowsMessage<ConfigError>(HasSubstr("tact.ring_tip.*")));
}

}  // namespace
}  // namespace hapticloc
