// Spec parsing into typed structures, and sampling of distributions.
#include "fmp/generator/spec.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "fmp/core/error.h"
#include "fmp/generator/spec_validator.h"

namespace fmp::generator {

Distribution Distribution::constant(double value) {
  Distribution d;
  d.kind_ = Kind::Constant;
  d.lo_ = d.hi_ = value;
  return d;
}

Distribution Distribution::uniform(double lo, double hi) {
  Distribution d;
  d.kind_ = Kind::Uniform;
  d.lo_ = lo;
  d.hi_ = hi;
  return d;
}

Distribution Distribution::fromJson(const nlohmann::json& j, const std::string& where) {
  if (j.is_number()) return constant(j.get<double>());
  if (!j.is_object() || j.size() != 1) {
    throw Error(where + ": expected a number or one of {uniform, normal, choice, int}, got " +
                j.dump());
  }
  Distribution d;
  const auto first = j.begin();  // items() proxies would dangle here
  const std::string key = first.key();
  const nlohmann::json& value = first.value();
  auto pair = [&](const char* name) {
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
      throw Error(where + "/" + name + ": expected [lo, hi], got " + value.dump());
    }
    d.lo_ = value[0].get<double>();
    d.hi_ = value[1].get<double>();
    if (d.lo_ > d.hi_)
      throw Error(where + "/" + name + ": lo " + value[0].dump() + " > hi " + value[1].dump());
  };
  if (key == "uniform") {
    d.kind_ = Kind::Uniform;
    pair("uniform");
  } else if (key == "int") {
    d.kind_ = Kind::Int;
    pair("int");
  } else if (key == "normal") {
    d.kind_ = Kind::Normal;
    for (const char* k : {"mean", "std", "min", "max"}) {
      if (!value.contains(k) || !value[k].is_number())
        throw Error(where + "/normal/" + k + ": expected a number");
    }
    d.mean_ = value["mean"].get<double>();
    d.std_ = value["std"].get<double>();
    d.lo_ = value["min"].get<double>();
    d.hi_ = value["max"].get<double>();
    if (d.std_ < 0 || d.lo_ > d.hi_) throw Error(where + "/normal: needs std >= 0 and min <= max");
  } else if (key == "choice") {
    d.kind_ = Kind::Choice;
    if (!value.is_array() || value.empty())
      throw Error(where + "/choice: expected a non-empty array");
    for (const auto& v : value) {
      if (!v.is_number()) throw Error(where + "/choice: expected numbers, got " + v.dump());
      d.choices_.push_back(v.get<double>());
    }
    d.lo_ = *std::min_element(d.choices_.begin(), d.choices_.end());
    d.hi_ = *std::max_element(d.choices_.begin(), d.choices_.end());
  } else {
    throw Error(where + ": unknown distribution '" + key +
                "' (expected uniform, normal, choice or int)");
  }
  return d;
}

double Distribution::sample(Rng& rng) const {
  switch (kind_) {
    case Kind::Constant:
      return lo_;
    case Kind::Uniform:
      return lo_ + uniform01(rng) * (hi_ - lo_);
    case Kind::Int: {
      const double span = std::floor(hi_) - std::ceil(lo_) + 1;
      return std::ceil(lo_) + std::min(std::floor(uniform01(rng) * span), span - 1);
    }
    case Kind::Normal: {
      // Box-Muller from our own uniforms: identical on every platform.
      const double u1 = std::max(uniform01(rng), 1e-300), u2 = uniform01(rng);
      const double n = std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
      return std::clamp(mean_ + std_ * n, lo_, hi_);
    }
    case Kind::Choice:
      return choices_[std::min(
          static_cast<size_t>(uniform01(rng) * static_cast<double>(choices_.size())),
          choices_.size() - 1)];
  }
  return lo_;
}

int Distribution::sampleInt(Rng& rng) const { return static_cast<int>(std::lround(sample(rng))); }

double Distribution::maxValue() const { return hi_; }

namespace {

Distribution numberOr(const nlohmann::json& j, const char* key, Distribution fallback,
                      const std::string& where) {
  if (!j.contains(key)) return fallback;
  return Distribution::fromJson(j[key], where + "/" + key);
}

std::string stringOr(const nlohmann::json& j, const char* key, const std::string& fallback) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : fallback;
}

}  // namespace

Spec parseSpec(const nlohmann::json& json, const std::string& path) {
  Spec spec;
  spec.path = path;
  spec.json = json;
  const std::string at = path + ": ";
  if (!json.is_object()) throw Error(at + "/: expected an object");
  spec.name = stringOr(json, "name", "");
  spec.description = stringOr(json, "description", "");
  spec.split = stringOr(json, "split", "train");
  if (spec.name.empty()) throw Error(at + "/name: required");
  spec.ground_z = numberOr(json, "ground_z", Distribution::constant(0), at);
  if (json.contains("robot_base")) {
    const auto& b = json["robot_base"];
    spec.base_x = numberOr(b, "x", Distribution::constant(0), at + "/robot_base");
    spec.base_y = numberOr(b, "y", Distribution::constant(0), at + "/robot_base");
    spec.base_z = numberOr(b, "z", Distribution::constant(0), at + "/robot_base");
    spec.base_yaw_deg = numberOr(b, "yaw_deg", Distribution::constant(0), at + "/robot_base");
  } else {
    spec.base_x = spec.base_y = spec.base_z = spec.base_yaw_deg = Distribution::constant(0);
  }
  if (!json.contains("objects") || !json["objects"].is_array() || json["objects"].empty()) {
    throw Error(at + "/objects: expected a non-empty array");
  }
  for (size_t i = 0; i < json["objects"].size(); ++i) {
    const auto& o = json["objects"][i];
    const std::string where = at + "/objects/" + std::to_string(i);
    ObjectSpec obj;
    obj.id = stringOr(o, "id", "");
    obj.kind = stringOr(o, "kind", "");
    obj.count = numberOr(o, "count", Distribution::constant(1), where);
    if (o.contains("params")) {
      for (const auto& [k, v] : o["params"].items())
        obj.params[k] = Distribution::fromJson(v, where + "/params/" + k);
    }
    if (!o.contains("place")) throw Error(where + "/place: required");
    const auto& p = o["place"];
    const std::string pw = where + "/place";
    PlacementSpec& pl = obj.place;
    pl.relation = stringOr(p, "relation", "");
    pl.other = stringOr(p, "support", stringOr(p, "container", stringOr(p, "wall", "")));
    pl.surface = stringOr(p, "surface", pl.relation == "inside" ? "floor" : "top");
    pl.distance = numberOr(p, "distance", Distribution::constant(0.6), pw);
    pl.min_distance = numberOr(p, "min_distance", Distribution::constant(0.3), pw);
    pl.max_distance = numberOr(p, "max_distance", Distribution::constant(0.8), pw);
    pl.bearing_deg = numberOr(p, "bearing_deg",
                              pl.relation == "within_reach" ? Distribution::uniform(-180, 180)
                                                            : Distribution::constant(0),
                              pw);
    pl.yaw_deg =
        numberOr(p, "yaw_deg",
                 (pl.relation == "on" || pl.relation == "inside") ? Distribution::uniform(-180, 180)
                                                                  : Distribution::constant(0),
                 pw);
    pl.has_z = p.contains("z");
    pl.z = numberOr(p, "z", Distribution::constant(0), pw);
    pl.margin =
        numberOr(p, "margin", Distribution::constant(pl.relation == "inside" ? 0.01 : 0.02), pw);
    pl.offset = numberOr(p, "offset", Distribution::constant(0), pw);
    pl.gap = numberOr(p, "gap", Distribution::constant(0), pw);
    spec.objects.push_back(std::move(obj));
  }
  if (!json.contains("targets") || !json["targets"].is_array() || json["targets"].empty()) {
    throw Error(at + "/targets: expected a non-empty array");
  }
  for (size_t i = 0; i < json["targets"].size(); ++i) {
    const auto& t = json["targets"][i];
    const std::string where = at + "/targets/" + std::to_string(i);
    TargetSpec target;
    target.id = stringOr(t, "id", "target_" + std::to_string(i));
    target.object = stringOr(t, "object", "");
    target.surface = stringOr(t, "surface", "top");
    target.height = numberOr(t, "height", Distribution::uniform(0.05, 0.2), where);
    target.margin = numberOr(t, "margin", Distribution::constant(0.05), where);
    target.orientation = stringOr(t, "orientation", "top_down");
    target.tilt_deg = numberOr(t, "tilt_deg", Distribution::constant(0), where);
    target.weight = t.value("weight", 1.0);
    spec.targets.push_back(std::move(target));
  }
  if (json.contains("problems")) {
    const auto& p = json["problems"];
    ProblemMix& mix = spec.problems;
    if (p.contains("start")) {
      mix.start_neutral = p["start"].value("neutral", 0.0);
      mix.start_target = p["start"].value("target", 0.0);
      if (!(mix.start_neutral + mix.start_target > 0))
        throw Error(at + "/problems/start: weights must not all be 0");
    }
    if (p.contains("neutral_q")) mix.neutral_q = p["neutral_q"].get<std::vector<double>>();
    mix.keep_trivial = p.value("keep_trivial", false);
    mix.clearance_m = p.value("clearance_m", 0.01);
    mix.ik_attempts = p.value("ik_attempts", 30);
  }
  return spec;
}

Spec loadSpec(const std::string& path) { return parseSpec(loadValidSpec(path), path); }

}  // namespace fmp::generator
