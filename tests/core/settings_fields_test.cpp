// One field list per settings struct (fmp/core/settings_fields.h): JSON form, defaults, type
// errors, hash and the resume rule.
#include "fmp/core/settings_fields.h"

#include <gtest/gtest.h>

namespace fmp {
namespace {

struct Toy {
  int steps{10};
  double rate{0.5};
  std::string mode{"fast"};
  Eigen::Isometry3d pose{Eigen::Isometry3d::Identity()};
  std::string path_not_listed;

  template <class Self, class Visit>
  static void fields(Self& s, Visit&& visit) {
    visit("/steps", s.steps);
    visit("/inner/rate", s.rate);
    visit("/mode", s.mode);
    visit("/pose", s.pose);
  }
};

TEST(SettingsFields, WritesEveryListedFieldAtItsPath) {
  Toy t;
  t.pose.translation() = Eigen::Vector3d(1, 2, 3);
  const nlohmann::json j = settings::toJson(t);
  EXPECT_EQ(j.dump(),
            R"({"inner":{"rate":0.5},"mode":"fast","pose":[[1.0,0.0,0.0,1.0],[0.0,1.0,0.0,2.0],)"
            R"([0.0,0.0,1.0,3.0],[0.0,0.0,0.0,1.0]],"steps":10})");
}

TEST(SettingsFields, ReadsBackAndKeepsDefaultsForMissingFields) {
  Toy t;
  t.steps = 7;
  t.rate = 0.25;
  t.mode = "slow";
  t.pose = Eigen::Translation3d(0.1, 0.2, 0.3) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  const Toy back = settings::fromJson<Toy>(settings::toJson(t), "toy.json");
  EXPECT_EQ(back.steps, 7);
  EXPECT_EQ(back.rate, 0.25);
  EXPECT_EQ(back.mode, "slow");
  EXPECT_EQ(back.pose.matrix(), t.pose.matrix());  // exact: JSON keeps every double's digits
  const Toy partial = settings::fromJson<Toy>(nlohmann::json{{"steps", 3}}, "toy.json");
  EXPECT_EQ(partial.steps, 3);
  EXPECT_EQ(partial.rate, 0.5);
  EXPECT_EQ(partial.mode, "fast");
}

TEST(SettingsFields, AWrongTypeNamesTheFileAndTheField) {
  auto message = [](const nlohmann::json& j) {
    try {
      settings::fromJson<Toy>(j, "toy.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({{"inner", {{"rate", "high"}}}}),
            "toy.json: /inner/rate: expected number, got \"high\"");
  EXPECT_EQ(message({{"pose", {1, 2}}}), "toy.json: /pose: expected array, got [1,2]");
  EXPECT_EQ(message(nlohmann::json::array()), "toy.json: expected a JSON object, got array");
}

TEST(SettingsFields, TheHashChangesWithEveryFieldAndOnlyWithListedOnes) {
  const Toy base;
  const std::string h = settings::hash(base);
  EXPECT_EQ(h.rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(h.size(), 8u + 16u);
  Toy t = base;
  t.path_not_listed = "elsewhere.db";
  EXPECT_EQ(settings::hash(t), h);
  t = base;
  t.steps = 11;
  EXPECT_NE(settings::hash(t), h);
  t = base;
  t.rate = 0.5000001;
  EXPECT_NE(settings::hash(t), h);
  t = base;
  t.pose.translation().x() = 1e-9;
  EXPECT_NE(settings::hash(t), h);
}

TEST(SettingsFields, ResumeToleratesAFieldAddedSinceOnlyAtItsDefault) {
  Toy now;
  nlohmann::json stored = settings::toJson(now);
  EXPECT_FALSE(settings::firstDifference(stored, now));
  stored.erase("mode");  // written before "mode" existed
  EXPECT_FALSE(settings::firstDifference(stored, now));
  now.mode = "slow";
  EXPECT_EQ(settings::firstDifference(stored, now).value_or(""),
            "/mode = \"fast\"; this run asks for \"slow\"");
  now = Toy{};
  now.rate = 0.75;
  EXPECT_EQ(settings::firstDifference(stored, now).value_or(""),
            "/inner/rate = 0.5; this run asks for 0.75");
}

}  // namespace
}  // namespace fmp
