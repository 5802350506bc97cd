#include "sim/spec/asset.h"

#include <gtest/gtest.h>

#include <string>

#include "core/errors.h"

namespace simip::sim {
namespace {

const std::string kData = std::string(SIMIP_SOURCE_DIR) + "/tests/data/assets/";

TEST(AssetCatalogue, DefaultLoadsElevenAssets) {
  const AssetCatalogue& cat = AssetCatalogue::Default();
  EXPECT_EQ(cat.all().size(), 11u);
  EXPECT_EQ(cat.BoxNames(), (std::vector<std::string>{"box_a", "box_b", "box_c"}));
  EXPECT_EQ(cat.ObjectNames().size(), 8u);
  EXPECT_EQ(&cat, &AssetCatalogue::Default());
  EXPECT_THROW(cat.Get("nope"), std::out_of_range);
  EXPECT_EQ(cat.Find("nope"), nullptr);
}

TEST(AssetDef, CupIsAContainer) {
  const AssetDef& cup = AssetCatalogue::Default().Get("yellow_cup");
  EXPECT_EQ(cup.cls, ObjectClass::kCup);
  EXPECT_EQ(cup.shape, ShapeKind::kTube);
  EXPECT_TRUE(cup.is_container());
  EXPECT_TRUE(cup.round());
  EXPECT_NEAR(cup.radius, 0.040, 1e-12);
  EXPECT_NEAR(cup.inner_radius(), 0.037, 1e-12);
  EXPECT_NEAR(cup.RestingHeight(false), 0.095, 1e-12);
  EXPECT_NEAR(cup.FootprintRadius(false), 0.040, 1e-12);
  EXPECT_EQ(cup.affordances.top, kGrasp | kObstruct);
  EXPECT_EQ(cup.affordances.inside, kHole);
  EXPECT_FALSE(cup.has_vertical);
  EXPECT_NEAR(cup.color.x(), 0.92f, 1e-6);
}

TEST(AssetDef, SphereBoundsStartAtZero) {
  const AssetDef& apple = AssetCatalogue::Default().Get("red_apple");
  const Eigen::AlignedBox3d b = apple.LocalBounds();
  EXPECT_NEAR(b.min().z(), 0.0, 1e-12);
  EXPECT_NEAR(b.max().z(), 0.060, 1e-12);
  EXPECT_NEAR(b.min().x(), -0.030, 1e-12);
  EXPECT_NEAR(apple.RestingHeight(false), 0.060, 1e-12);
  EXPECT_NEAR(apple.rolling_friction, 0.01, 1e-12);
}

TEST(AssetDef, CuboidVerticalPose) {
  const AssetDef& c = AssetCatalogue::Default().Get("blue_cuboid");
  ASSERT_TRUE(c.has_vertical);
  EXPECT_EQ(c.FootprintHalfExtents(false), Eigen::Vector2d(0.080, 0.025));
  EXPECT_TRUE(c.FootprintHalfExtents(true).isApprox(Eigen::Vector2d(0.020, 0.025), 1e-9));
  EXPECT_NEAR(c.RestingHeight(false), 0.040, 1e-12);
  EXPECT_NEAR(c.RestingHeight(true), 0.160, 1e-9);
  EXPECT_NEAR(c.FootprintRadius(true), std::hypot(0.020, 0.025), 1e-9);
  // The vertical pose puts the lowest point on z = 0 and centres the footprint.
  const Eigen::Isometry3d X = c.PoseOffset(true);
  Eigen::AlignedBox3d moved;
  const Eigen::AlignedBox3d b = c.LocalBounds();
  for (int i = 0; i < 8; ++i)
    moved.extend(X * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
  EXPECT_NEAR(moved.min().z(), 0.0, 1e-9);
  EXPECT_NEAR(moved.max().z(), 0.160, 1e-9);
  EXPECT_NEAR(moved.center().x(), 0.0, 1e-9);
  EXPECT_NEAR(moved.center().y(), 0.0, 1e-9);
  EXPECT_TRUE(c.PoseOffset(false).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(AssetDef, BoxACompartments) {
  const AssetDef& box = AssetCatalogue::Default().Get("box_a");
  ASSERT_TRUE(box.is_box());
  ASSERT_EQ(box.compartments.size(), 6u);
  EXPECT_NEAR(box.wall, 0.008, 1e-12);
  EXPECT_NEAR(box.bottom, 0.005, 1e-12);
  EXPECT_NEAR(box.divider, 0.006, 1e-12);
  EXPECT_NEAR(box.height, 0.070, 1e-12);
  const Compartment* c1 = box.FindCompartment("compartment_1");
  ASSERT_NE(c1, nullptr);
  EXPECT_TRUE(c1->min_m.isApprox(Eigen::Vector2d(-0.192, -0.142)));
  EXPECT_TRUE(c1->max_m.isApprox(Eigen::Vector2d(-0.076, 0.028)));
  const Compartment* c3 = box.FindCompartment("compartment_3");
  ASSERT_NE(c3, nullptr);
  EXPECT_NEAR(c3->max_m.x() - c3->min_m.x(), 0.070, 1e-12);
  EXPECT_NEAR(c3->max_m.x(), 0.192, 1e-12);
  const Compartment* c6 = box.FindCompartment("compartment_6");
  ASSERT_NE(c6, nullptr);
  EXPECT_NEAR(c6->max_m.y(), 0.142, 1e-12);
  EXPECT_NEAR(c6->max_m.x(), 0.192, 1e-12);
  EXPECT_EQ(box.FindCompartment("compartment_7"), nullptr);
  EXPECT_EQ(AssetCatalogue::Default().Get("box_b").compartments.size(), 5u);
  EXPECT_EQ(AssetCatalogue::Default().Get("box_c").compartments.size(), 5u);
}

}  // namespace
}  // namespace simip::sim
