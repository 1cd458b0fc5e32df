#include "hapticloc/map/fitted_parameters.hpp"

#include <cmath>
#include <stdexcept>

namespace hapticloc {

const FittedParameter* FittedParameters::find(const std::string& model, const std::string& name,
                                              const std::string& group) const {
  for (const auto& v : values)
    if (v.model == model && v.name == name && v.group == group) return &v;
  return nullptr;
}

nlohmann::json fitted_to_json(const FittedParameters& f) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j{{"folds", f.folds}, {"corpus", f.corpus}, {"values", nlohmann::json::array()}};
  for (const auto& v : f.values) {
    j["values"].push_back({{"model", v.model}, {"name", v.name}, {"value", v.value}, {"default", v.default_value},
                           {"criterion", v.criterion}, {"score", num(v.score)}, {"default_score", num(v.default_score)},
                           {"candidates", v.candidates}});
    if (!v.group.empty()) j["values"].back()["group"] = v.group;  // v3; a whole-model value has none, as in v2
  }
  return j;
}

FittedParameters fitted_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::runtime_error("fitted parameters: not an object");
  auto num = [](const nlohmann::json& v) { return v.is_null() ? std::nan("") : v.get<double>(); };
  FittedParameters f;
  f.folds = j.at("folds").get<std::string>();
  f.corpus = j.at("corpus").get<std::string>();
  for (const auto& v : j.at("values")) {
    FittedParameter p;
    p.model = v.at("model").get<std::string>();
    p.name = v.at("name").get<std::string>();
    p.value = v.at("value").get<double>();
    p.default_value = v.at("default").get<double>();
    p.criterion = v.at("criterion").get<std::string>();
    p.score = num(v.at("score"));
    p.default_score = num(v.at("default_score"));
    p.candidates = v.at("candidates").get<std::size_t>();
    if (v.contains("group")) p.group = v.at("group").get<std::string>();
    if (!std::isfinite(p.value) || !(p.value >= 0)) throw std::runtime_error("fitted parameters: " + p.name + " is not a finite non-negative value");
    f.values.push_back(std::move(p));
  }
  return f;
}

}  // namespace hapticloc
