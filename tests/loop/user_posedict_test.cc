// The pose dictionary entries of a user's assets: built on first use by rendering the object
// alone, cached by content, and found for every copy of the asset in a scene.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/io.h"
#include "loop/closed_loop.h"
#include "loop/posedict_builder.h"
#include "planner/imagination.h"
#include "planner/perception.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/spec/scene_spec.h"

namespace simip::loop {
namespace {
namespace fs = std::filesystem;

const sim::AssetCatalogue& Examples() {
  static const sim::AssetCatalogue cat =
      sim::AssetCatalogue::WithUserDirs(std::string(SIMIP_SOURCE_DIR) + "/assets/examples");
  return cat;
}

sim::Renderer& SharedRenderer() {
  static sim::Renderer r(Examples());
  return r;
}

/// A fresh SIMIP_CACHE for one test.
struct FreshCache {
  FreshCache() {
    dir = fs::temp_directory_path() /
          ("simip_posedict_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    setenv("SIMIP_CACHE", dir.c_str(), 1);
  }
  ~FreshCache() {
    unsetenv("SIMIP_CACHE");
    fs::remove_all(dir);
  }
  fs::path dir;
};

const planner::PoseDictionary& Bundled() {
  static const planner::PoseDictionary d =
      planner::PoseDictionary::Load(std::string(SIMIP_SOURCE_DIR) + "/models/posedict");
  return d;
}

TEST(UserAssetEntries, AreBuiltOnceThenReadFromTheCacheAndRebuiltWhenDamaged) {
  FreshCache cache;
  bool built = false;
  const planner::PoseDictionary a = UserAssetEntries(Examples(), "crate", SharedRenderer(), &built);
  EXPECT_TRUE(built);
  ASSERT_EQ(a.size(), 2u);  // the crate lies and stands ("poses": "auto")
  const planner::PoseEntry* lying = a.Find("crate", false);
  const planner::PoseEntry* standing = a.Find("crate", true);
  ASSERT_TRUE(lying && standing);
  EXPECT_EQ(lying->cls, ObjectClass::kCuboid);
  EXPECT_GT(cv::countNonZero(lying->appearance.mask), 1000);
  EXPECT_NE(cv::countNonZero(lying->appearance.mask), cv::countNonZero(standing->appearance.mask));

  const planner::PoseDictionary b = UserAssetEntries(Examples(), "crate", SharedRenderer(), &built);
  EXPECT_FALSE(built);
  ASSERT_TRUE(b.Find("crate", false));
  EXPECT_EQ(cv::norm(b.Find("crate", false)->appearance.rgb, lying->appearance.rgb, cv::NORM_INF),
            0.0);

  // A damaged cache entry is built again, not read.
  int damaged = 0;
  for (const auto& e : fs::recursive_directory_iterator(cache.dir)) {
    if (e.path().filename() == "posedict.json") {
      std::ofstream(e.path()) << "{ not json";
      ++damaged;
    }
  }
  ASSERT_EQ(damaged, 1);
  UserAssetEntries(Examples(), "crate", SharedRenderer(), &built);
  EXPECT_TRUE(built);
}

// Two copies of one asset under distinct names: the planner finds the asset's entries for
// each (by the asset, not the object's name), so both can be flipped.
TEST(UserAssetEntries, EveryCopyOfAnAssetCanBeFlipped) {
  FreshCache cache;
  const sim::SceneSpec scene = sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.25, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "crate_1", "asset": "crate", "x": 0.2, "y": 0.1, "yaw_deg": 0},
                {"name": "crate_2", "asset": "crate", "x": 0.2, "y": -0.1, "yaw_deg": 90}]})",
                                               "two_crates.json", Examples());
  sim::World world(scene, Examples());
  world.Settle();
  const sim::Capture cap =
      sim::CaptureState(world.State(), Examples(), SharedRenderer(), CameraRig::Default(), false);
  const planner::Identity identity = IdentityFromLabels(cap.labels);
  ASSERT_EQ(identity.assets.size(), 2u);

  const planner::PoseDictionary dict =
      WithUserAssetEntries(Bundled(), Examples(), {"crate", "crate"}, SharedRenderer());
  EXPECT_EQ(dict.size(), Bundled().size() + 2);
  for (bool standing : {false, true}) {
    const planner::PoseEntry* e = dict.Find("crate", standing);
    ASSERT_TRUE(e);
    EXPECT_GT(cv::countNonZero(e->appearance.mask), 1000);
  }
  for (const planner::PoseDictionary* d : {&Bundled(), &dict}) {
    planner::PerceptionOptions po;
    po.dictionary = d;
    const planner::ParsedScene parsed = planner::OraclePerception(po).Parse(
        planner::Observe(cap.views[0], planner::kOracleChannels, identity));
    planner::Imagination im(parsed, d, {}, 1);
    int crates = 0;
    for (const planner::Layer& l : parsed.layers) {
      if (l.asset != "crate") continue;
      ++crates;
      // Without the user's entries nothing is known of the crate's other pose.
      EXPECT_EQ(im.CanFlip(l.id), d == &dict) << l.name;
    }
    EXPECT_EQ(crates, 2);
  }
}

}  // namespace
}  // namespace simip::loop
