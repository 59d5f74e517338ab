// The parsed form of a scene spec (format: scenes/README.md) and seeded sampling of its numbers.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fmp/core/rng.h"

namespace fmp::generator {

/// A number in a spec: a constant or a distribution (uniform, normal with clamp, choice, int).
class Distribution {
 public:
  enum class Kind { Constant, Uniform, Normal, Choice, Int };

  Distribution() = default;
  static Distribution constant(double value);
  static Distribution uniform(double lo, double hi);
  /// Parses any of the forms in scenes/README.md; throws fmp::Error naming `where`.
  static Distribution fromJson(const nlohmann::json& json, const std::string& where);

  double sample(Rng& rng) const;
  /// Samples and rounds; throws fmp::Error naming `where` when the value is not integral
  /// (a uniform where an integer is required).
  int sampleInt(Rng& rng) const;
  Kind kind() const { return kind_; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  /// The largest value it can produce (for feasibility checks such as level indices).
  double maxValue() const;

 private:
  Kind kind_{Kind::Constant};
  double lo_{0}, hi_{0}, mean_{0}, std_{0};
  std::vector<double> choices_;
};

struct PlacementSpec {
  std::string relation;  ///< from_base | within_reach | on | inside | against_wall
  std::string other;     ///< support / container / wall object id
  std::string surface;   ///< for on / inside
  Distribution distance, min_distance, max_distance, bearing_deg, yaw_deg, z, margin, offset, gap;
  bool has_z{false};
};

struct ObjectSpec {
  std::string id;
  std::string kind;
  Distribution count;
  std::map<std::string, Distribution> params;  ///< given values; kind defaults fill the rest
  PlacementSpec place;
};

struct TargetSpec {
  std::string id;
  std::string object;
  std::string surface{"top"};
  Distribution height;
  Distribution margin;
  std::string orientation{"top_down"};  ///< top_down | horizontal_in | free
  Distribution tilt_deg;
  double weight{1.0};
};

/// The UR5e's neutral pose (rad), what every spec's `neutral_q` defaulted to before robot
/// configs carried named states: the neutral start of a 6-joint robot without `ready` or `home`
/// (neutralStart), so the UR5e's suites and datasets stay as they were.
inline const std::vector<double> kUr5eNeutralQ{0, -1.571, 1.571, -1.571, -1.571, 0};

struct ProblemMix {
  double start_neutral{0.3};
  double start_target{0.7};
  /// The spec's neutral pose (rad); empty when the spec gives none, and the robot's own is used
  /// (neutralStart in generate.h).
  std::vector<double> neutral_q;
  bool keep_trivial{false};
  double clearance_m{0.01};
  int ik_attempts{30};
};

struct Spec {
  std::string path;  ///< file it came from, for messages
  std::string name;
  std::string description;
  std::string split;  ///< train | heldout
  Distribution ground_z;
  Distribution base_x, base_y, base_z, base_yaw_deg;
  std::vector<ObjectSpec> objects;
  std::vector<TargetSpec> targets;
  ProblemMix problems;
  nlohmann::json json;  ///< the document as read
};

/// Builds the spec model from a (schema-valid) document; throws fmp::Error with `path` and the
/// JSON pointer of anything it cannot use.
Spec parseSpec(const nlohmann::json& json, const std::string& path);
/// Reads, validates (every problem listed) and parses a spec file.
Spec loadSpec(const std::string& path);

}  // namespace fmp::generator
