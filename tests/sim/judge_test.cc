#include "sim/physics/judge.h"

#include <gtest/gtest.h>

#include <numbers>
#include <tuple>
#include <vector>

#include "test_util.h"

namespace simip::sim {
namespace {

// Hand-made physical states (no simulation): box_a at the origin, yaw 0, so the box frame is
// the world frame.
class JudgeTest : public ::testing::Test {
 protected:
  const AssetCatalogue& cat_ = AssetCatalogue::Default();
  const AssetDef& box_ = cat_.Get("box_a");

  Eigen::Vector2d Mid(const std::string& compartment) const {
    const Compartment* c = box_.FindCompartment(compartment);
    return (c->min_m + c->max_m) / 2;
  }
  static Eigen::Isometry3d At(double x, double y, double z, double yaw_deg = 0) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(x, y, z);
    return X;
  }
  /// Object resting at its pose offset (horizontal unless `vertical`).
  BodyState Obj(const std::string& asset, const Eigen::Isometry3d& X, bool vertical = false) {
    BodyState b;
    b.name = b.asset = asset;
    b.X_WO = X * cat_.Get(asset).PoseOffset(vertical);
    return b;
  }
  SceneVerdict Judge(std::vector<BodyState> objects, const std::map<int, bool>& expected = {}) {
    BodyState box;
    box.name = box.asset = "box_a";
    std::vector<BodyState> s = {box};
    for (auto& o : objects) s.push_back(o);
    return JudgeScene(StatesFromRecord(s, cat_), cat_, expected);
  }
  double floor() const { return box_.bottom; }
  double rim() const { return box_.size.z(); }
};

TEST_F(JudgeTest, CupOnTheFloorOfACompartmentIsPacked) {
  const Eigen::Vector2d m = Mid("compartment_1");
  const SceneVerdict v = Judge({Obj("yellow_cup", At(m.x(), m.y(), floor()))});
  ASSERT_EQ(v.objects.size(), 1u);
  EXPECT_EQ(v.objects[0].kind, "compartment");
  EXPECT_EQ(v.objects[0].where, "box_a/compartment_1");
  EXPECT_TRUE(v.all_packed);
  EXPECT_TRUE(v.in_box_lenient);
  EXPECT_DOUBLE_EQ(v.packed_fraction(), 1.0);
}

TEST_F(JudgeTest, StraddlingADividerIsNotPacked) {
  // The green cuboid centred over the divider between compartments 1 and 2, resting on it.
  const Compartment* c1 = box_.FindCompartment("compartment_1");
  const double x = c1->max_m.x() + box_.divider / 2;
  const SceneVerdict v = Judge({Obj("green_cuboid", At(x, Mid("compartment_1").y(), rim()))});
  EXPECT_EQ(v.objects[0].kind, "on_divider");
  EXPECT_FALSE(v.objects[0].packed);
  EXPECT_FALSE(v.all_packed);
}

TEST_F(JudgeTest, RestingOnTheRimIsNotPacked) {
  const SceneVerdict v =
      Judge({Obj("yellow_cup", At(box_.size.x() / 2 - box_.wall / 2, 0.0, rim()))});
  EXPECT_EQ(v.objects[0].kind, "on_rim");
  EXPECT_FALSE(v.all_packed);
}

TEST_F(JudgeTest, FootprintAcrossAnInnerWallIsNotPacked) {
  // Centre inside compartment 3 (70 mm wide) but the 120 mm cuboid reaches over its walls.
  const Eigen::Vector2d m = Mid("compartment_3");
  const SceneVerdict v = Judge({Obj("green_cuboid", At(m.x(), m.y(), rim()))});
  EXPECT_FALSE(v.objects[0].packed);
  EXPECT_NE(v.objects[0].kind, "compartment");
}

TEST_F(JudgeTest, LyingOnAnotherObjectIsNotPacked) {
  const Eigen::Vector2d m = Mid("compartment_2");
  const AssetDef& g = cat_.Get("green_cuboid");
  const SceneVerdict v = Judge({Obj("green_cuboid", At(m.x(), m.y(), floor())),
                                Obj("blue_cuboid", At(m.x(), m.y(), floor() + g.size.z()))});
  EXPECT_TRUE(v.objects[0].packed);
  EXPECT_EQ(v.objects[1].kind, "on_object");
  EXPECT_FALSE(v.objects[1].packed);
  EXPECT_EQ(v.packed, 1);
  EXPECT_DOUBLE_EQ(v.packed_fraction(), 0.5);
}

TEST_F(JudgeTest, ACupTippedInsideACompartmentIsNotPacked) {
  const Eigen::Vector2d m = Mid("compartment_2");
  Eigen::Isometry3d X = At(m.x(), m.y(), floor() + 0.02);
  X.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();  // 23°
  BodyState cup = Obj("yellow_cup", X);
  const SceneVerdict v = Judge({cup});
  EXPECT_GT(v.objects[0].tilt_deg, 20.0);
  EXPECT_EQ(v.objects[0].why, "tipped");
  EXPECT_FALSE(v.all_packed);
}

TEST_F(JudgeTest, AnAppleOnAPlateOutsideTheBoxIsNotPacked) {
  const AssetDef& plate = cat_.Get("blue_plate");
  const SceneVerdict v = Judge(
      {Obj("blue_plate", At(0.35, -0.25, 0)), Obj("red_apple", At(0.35, -0.25, plate.height))});
  EXPECT_EQ(v.objects[0].why, "outside");
  EXPECT_EQ(v.objects[1].kind, "on_object");
  EXPECT_FALSE(v.objects[1].packed);
  EXPECT_EQ(v.packed, 0);
}

TEST_F(JudgeTest, ACupInACanInACompartmentIsPacked) {
  const Eigen::Vector2d m = Mid("compartment_2");
  const AssetDef& can = cat_.Get("black_can");
  const SceneVerdict v = Judge({Obj("black_can", At(m.x(), m.y(), floor())),
                                Obj("blue_cup", At(m.x(), m.y(), floor() + can.bottom))});
  EXPECT_EQ(v.objects[1].kind, "container");
  EXPECT_EQ(v.objects[1].where, "black_can");
  EXPECT_TRUE(v.all_packed);
}

TEST_F(JudgeTest, ACupInACanOnTheTableIsNotPacked) {
  const AssetDef& can = cat_.Get("black_can");
  const SceneVerdict v =
      Judge({Obj("black_can", At(0.35, -0.2, 0)), Obj("blue_cup", At(0.35, -0.2, can.bottom))});
  EXPECT_EQ(v.objects[1].kind, "container");
  EXPECT_EQ(v.objects[1].why, "container_not_packed");
  EXPECT_FALSE(v.all_packed);
}

TEST_F(JudgeTest, PoseMustBeAsPlanned) {
  const Eigen::Vector2d m = Mid("compartment_2");
  const BodyState c = Obj("blue_cuboid", At(m.x(), m.y(), floor()), /*vertical=*/true);
  EXPECT_TRUE(Judge({c}).all_packed);
  const SceneVerdict v = Judge({c}, {{1, false}});
  EXPECT_EQ(v.objects[0].why, "pose");
}

TEST_F(JudgeTest, OffTheTableAndMovingAreNotPacked) {
  BodyState off = Obj("red_apple", At(0.8, 0, -0.3));
  EXPECT_EQ(Judge({off}).objects[0].why, "off_table");
  EXPECT_FALSE(Judge({off}).nothing_off_table);
  const Eigen::Vector2d m = Mid("compartment_1");
  BodyState rolling = Obj("red_apple", At(m.x(), m.y(), floor()));
  rolling.lin_speed = 0.2;
  EXPECT_EQ(Judge({rolling}).objects[0].why, "moving");
}

// Each threshold of the judge from both sides (JudgeOptions' defaults).
TEST_F(JudgeTest, TiltThresholdIsTenDegrees) {
  const Eigen::Vector2d m = Mid("compartment_2");
  for (const double deg : {9.0, 11.0}) {
    Eigen::Isometry3d X = At(m.x(), m.y(), floor() + 0.004);
    X.linear() = Eigen::AngleAxisd(deg * std::numbers::pi / 180, Eigen::Vector3d::UnitX())
                     .toRotationMatrix();
    const SceneVerdict v = Judge({Obj("yellow_cup", X)});
    EXPECT_NEAR(v.objects[0].tilt_deg, deg, 1e-6);
    EXPECT_EQ(v.objects[0].packed, deg < 10.0) << deg << " " << v.objects[0].why;
    if (deg > 10.0) {
      EXPECT_EQ(v.objects[0].why, "tipped");
    }
  }
}

TEST_F(JudgeTest, FootprintMayReachTwoMillimetresPastAnInnerWall) {
  // The green cuboid (120 x 64 mm, turned so its long side is along y) with its -x face past
  // compartment 1's -x inner wall.
  const Compartment* c1 = box_.FindCompartment("compartment_1");
  for (const double past : {0.0019, 0.0021}) {
    const double x = c1->min_m.x() + 0.032 - past;
    const SceneVerdict v =
        Judge({Obj("green_cuboid", At(x, Mid("compartment_1").y(), floor(), 90))});
    EXPECT_EQ(v.objects[0].packed, past < 0.002) << past << " " << v.objects[0].kind;
    EXPECT_EQ(v.objects[0].kind, past < 0.002 ? "compartment" : "straddling");
  }
}

TEST_F(JudgeTest, BottomWithinSixMillimetresOfTheFloor) {
  const Eigen::Vector2d m = Mid("compartment_2");
  for (const double gap : {0.0059, 0.0061}) {
    const SceneVerdict v = Judge({Obj("green_cuboid", At(m.x(), m.y(), floor() + gap))});
    EXPECT_EQ(v.objects[0].kind, gap < 0.006 ? "compartment" : "on_object") << gap;
    EXPECT_EQ(v.objects[0].packed, gap < 0.006);
  }
}

TEST_F(JudgeTest, AtRestBelowOneCentimetrePerSecondAndPointTwoRadians) {
  const Eigen::Vector2d m = Mid("compartment_1");
  for (const auto& [lin, ang, rest] : std::vector<std::tuple<double, double, bool>>{
           {0.0099, 0.0, true}, {0.0101, 0.0, false}, {0.0, 0.199, true}, {0.0, 0.201, false}}) {
    BodyState b = Obj("red_apple", At(m.x(), m.y(), floor()));
    b.lin_speed = lin;
    b.ang_speed = ang;
    const SceneVerdict v = Judge({b});
    EXPECT_EQ(v.objects[0].at_rest, rest) << lin << " " << ang;
    EXPECT_EQ(v.objects[0].packed, rest);
    if (!rest) {
      EXPECT_EQ(v.objects[0].why, "moving");
    }
  }
}

// A gripper's roll may stand a cuboid on either end: both are standing, untilted. A cup turned
// over is tipped.
TEST_F(JudgeTest, ACuboidOnEitherEndStandsACupUpsideDownIsTipped) {
  const Eigen::Vector2d m = Mid("compartment_2");
  for (const double turn : {0.0, std::numbers::pi}) {
    Eigen::Isometry3d X = At(m.x(), m.y(), floor());
    BodyState c = Obj("blue_cuboid", X, /*vertical=*/true);
    const Eigen::Vector3d centre = c.X_WO * cat_.Get("blue_cuboid").LocalBounds().center();
    Eigen::Isometry3d flip = Eigen::Isometry3d::Identity();
    flip.linear() = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitY()).toRotationMatrix();
    c.X_WO = Eigen::Translation3d(centre) * flip * Eigen::Translation3d(-centre) * c.X_WO;
    const SceneVerdict v = Judge({c}, {{1, true}});
    EXPECT_TRUE(v.objects[0].vertical) << turn;
    EXPECT_NEAR(v.objects[0].tilt_deg, 0.0, 1e-6) << turn;
    EXPECT_TRUE(v.objects[0].packed) << turn << " " << v.objects[0].why;
  }
  const Eigen::Vector2d m1 = Mid("compartment_1");
  Eigen::Isometry3d X = At(m1.x(), m1.y(), floor() + cat_.Get("yellow_cup").height);
  X.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const SceneVerdict v = Judge({Obj("yellow_cup", X)});
  EXPECT_EQ(v.objects[0].why, "tipped");
}

TEST_F(JudgeTest, PlaceUnderPointSeesCompartmentsContainersAndWalls) {
  const SceneSpec scene = ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": 0, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "black_can", "asset": "black_can", "in": "box_a/compartment_2"},
                {"name": "red_apple", "asset": "red_apple", "x": 0.35, "y": -0.25}]})",
                                     "s.json", cat_);
  World w(scene, cat_);
  w.Settle();
  const Eigen::Vector2d can = Find(w.State(), "black_can").X_WO.translation().head<2>();
  EXPECT_EQ(PlaceUnderPoint(w, can.x(), can.y()).where, "black_can");
  EXPECT_EQ(PlaceUnderPoint(w, can.x(), can.y()).kind, "container");
  // Looking through the can (as when the can itself is being placed): the compartment.
  EXPECT_EQ(PlaceUnderPoint(w, can.x(), can.y(), {w.FindBody("black_can")}).where,
            "box_a/compartment_2");
  const Eigen::Vector2d m1 = Mid("compartment_1");
  EXPECT_EQ(PlaceUnderPoint(w, m1.x(), m1.y()).where, "box_a/compartment_1");
  const Compartment* c1 = box_.FindCompartment("compartment_1");
  EXPECT_EQ(PlaceUnderPoint(w, c1->max_m.x() + box_.divider / 2, m1.y()).kind, "on_divider");
  EXPECT_EQ(PlaceUnderPoint(w, box_.size.x() / 2 - 0.002, 0).kind, "on_rim");
  EXPECT_EQ(PlaceUnderPoint(w, 0.35, 0.3).kind, "table");
  EXPECT_EQ(PlaceUnderPoint(w, 0.35, -0.25).kind, "on_object");
}

}  // namespace
}  // namespace simip::sim
