#include "sim/physics/world.h"

#include <gtest/gtest.h>

#include <cstring>

#include "sim/spec/scene_spec.h"
#include "test_util.h"

namespace simip::sim {
namespace {

const char* kExample = R"({
  "format": "simip-scene/1",
  "box": {"asset": "box_a", "x": -0.22, "y": 0.05, "yaw_deg": 0},
  "objects": [
    {"name": "yellow_cup", "asset": "yellow_cup", "x": 0.15, "y": -0.12, "yaw_deg": 0},
    {"name": "red_apple",  "asset": "red_apple",  "in": "yellow_cup"},
    {"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.25, "y": 0.15,
     "yaw_deg": 30, "lying": "horizontal"},
    {"name": "blue_bowl", "asset": "blue_bowl", "in": "box_a/compartment_2"}
  ]
})";

SceneSpec Example() { return ParseScene(kExample, "example.json", AssetCatalogue::Default()); }

TEST(World, SettlesAndReportsContainment) {
  World world(Example(), AssetCatalogue::Default());
  const SettleResult r = world.Settle();
  EXPECT_TRUE(r.settled);
  EXPECT_LT(r.steps, 2400);
  const auto s = world.State();
  ASSERT_EQ(s.size(), 5u);
  EXPECT_TRUE(s[0].is_box);
  EXPECT_EQ(s[0].id, 1);
  EXPECT_EQ(Find(s, "red_apple").container, "yellow_cup");
  EXPECT_FALSE(Find(s, "red_apple").inside_box);
  EXPECT_EQ(Find(s, "blue_bowl").container, "box_a/compartment_2");
  EXPECT_TRUE(Find(s, "blue_bowl").inside_box);
  EXPECT_FALSE(Find(s, "yellow_cup").inside_box);
  EXPECT_EQ(Find(s, "yellow_cup").container, "");
  for (const auto& b : s) EXPECT_TRUE(b.on_table) << b.name;
  // Things on the table stay where the scene put them (they were dropped from 0.5 mm).
  const Eigen::Vector3d cup = Find(s, "yellow_cup").X_WO.translation();
  EXPECT_NEAR(cup.x(), 0.15, 0.002);
  EXPECT_NEAR(cup.y(), -0.12, 0.002);
  EXPECT_NEAR(cup.z(), 0.0, 0.002);
  const Eigen::Vector3d apple = Find(s, "red_apple").X_WO.translation();
  EXPECT_NEAR(apple.z(), 0.004, 0.003);  // on the cup's 4 mm floor
}

TEST(World, ABowlHoldingACupIsNotInTheCup) {
  const SceneSpec spec = ParseScene(R"({
    "format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.22, "y": 0.05, "yaw_deg": 0},
    "objects": [
      {"name": "blue_bowl", "asset": "blue_bowl", "x": 0.15, "y": -0.10, "yaw_deg": 0},
      {"name": "blue_cup", "asset": "blue_cup", "in": "blue_bowl"}
    ]
  })",
                                    "bowl.json", AssetCatalogue::Default());
  World world(spec, AssetCatalogue::Default());
  ASSERT_TRUE(world.Settle().settled);
  const auto s = world.State();
  EXPECT_EQ(Find(s, "blue_cup").container, "blue_bowl");
  EXPECT_EQ(Find(s, "blue_bowl").container, "");
}

TEST(World, RebuiltWorldsAreBitIdentical) {
  const SceneSpec scene = Example();
  std::vector<std::vector<BodyState>> runs;
  for (int i = 0; i < 2; ++i) {
    World world(scene, AssetCatalogue::Default());
    world.Settle();
    world.Step(100);
    runs.push_back(world.State());
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) {
    EXPECT_EQ(0, std::memcmp(runs[0][i].X_WO.data(), runs[1][i].X_WO.data(), sizeof(double) * 16))
        << runs[0][i].name;
  }
}

TEST(World, RandomScenesSettleOnTheTable) {
  const auto& cat = AssetCatalogue::Default();
  int settled = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    World world(RandomScene(seed, cat), cat);
    settled += world.Settle().settled;
    for (const auto& b : world.State()) EXPECT_TRUE(b.on_table) << "seed " << seed << " " << b.name;
  }
  EXPECT_GE(settled, 19);
}

TEST(World, VerticalCuboidStaysVertical) {
  SceneSpec scene;
  scene.box.asset = "box_b";
  scene.box.x = -0.25;
  ObjectSpec o;
  o.name = o.asset = "blue_cuboid";
  o.x = 0.2;
  o.vertical = true;
  scene.objects.push_back(o);
  World world(scene, AssetCatalogue::Default());
  world.Settle();
  const auto s = world.State();
  EXPECT_TRUE(Find(s, "blue_cuboid").vertical);
  // Standing on its end: the lowest corner touches the table, the top is 160 mm up.
  const AssetDef& a = AssetCatalogue::Default().Get("blue_cuboid");
  const Eigen::AlignedBox3d b = a.LocalBounds();
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i < 8; ++i) {
    const double z =
        (Find(s, "blue_cuboid").X_WO * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)))
            .z();
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  EXPECT_NEAR(lo, 0.0, 0.003);
  EXPECT_NEAR(hi, 0.160, 0.003);
}

}  // namespace
}  // namespace simip::sim
