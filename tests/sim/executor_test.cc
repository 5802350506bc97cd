#include "sim/physics/executor.h"

#include <gtest/gtest.h>

#include "sim/render/capture.h"
#include "sim/render/renderer.h"
#include "test_util.h"

namespace simip::sim {
namespace {

const char* kScene = R"({
  "format": "simip-scene/1",
  "box": {"asset": "box_a", "x": -0.22, "y": 0.05, "yaw_deg": 0},
  "objects": [
    {"name": "yellow_cup", "asset": "yellow_cup", "x": 0.15, "y": -0.12, "yaw_deg": 0},
    {"name": "red_apple",  "asset": "red_apple",  "in": "yellow_cup"},
    {"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.25, "y": 0.15, "yaw_deg": 30}
  ]
})";

class ExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = ParseScene(kScene, "scene.json", cat_);
    world_ = std::make_unique<World>(scene_, cat_);
    world_->Settle();
  }
  /// World point of the floor centre of `compartment` of box_a (at -0.22, 0.05, yaw 0).
  Eigen::Vector3d CompartmentFloor(const std::string& compartment) {
    const AssetDef& box = cat_.Get("box_a");
    const Compartment* c = box.FindCompartment(compartment);
    const Eigen::Vector2d mid = (c->min_m + c->max_m) / 2;
    return Eigen::Vector3d(mid.x() - 0.22, mid.y() + 0.05, box.bottom);
  }
  /// A point on top of `name` (the test may read poses; the executor may not).
  Eigen::Vector3d Top(const std::string& name, double dx = 0) {
    const BodyState b = Find(world_->State(), name);  // a copy: State() is a temporary
    const AssetDef& a = cat_.Get(b.asset);
    return b.X_WO * Eigen::Vector3d(dx, 0, 0) + Eigen::Vector3d(0, 0, a.RestingHeight(b.vertical));
  }
  ActionCommand Cmd(const Eigen::Vector3d& grasp, const Eigen::Vector3d& place, double rot = 0,
                    bool flip = false) {
    ActionCommand c;
    c.grasp_W = grasp;
    c.place_W = place;
    c.rotate_deg = rot;
    c.flip = flip;
    return c;
  }

  const AssetCatalogue& cat_ = AssetCatalogue::Default();
  SceneSpec scene_;
  std::unique_ptr<World> world_;
  Camera top_ = CameraRig::Default().top;
};

TEST_F(ExecutorTest, CupCarriesTheAppleIntoACompartment) {
  // Grasped at the rim: the ray hits the cup's wall, not the apple inside it.
  const ExecutionResult r =
      ExecuteAction(*world_, Cmd(Top("yellow_cup", cat_.Get("yellow_cup").radius - 0.0015),
                                 CompartmentFloor("compartment_5")));
  EXPECT_TRUE(r.grasped);
  EXPECT_EQ(r.body, world_->FindBody("yellow_cup"));
  EXPECT_EQ(r.carried, std::vector<int>{world_->FindBody("red_apple")});
  EXPECT_TRUE(r.released);
  const auto s = world_->State();
  EXPECT_EQ(Find(s, "yellow_cup").container, "box_a/compartment_5");
  EXPECT_TRUE(Find(s, "yellow_cup").inside_box);
  EXPECT_EQ(Find(s, "red_apple").container, "yellow_cup");
  EXPECT_TRUE(Find(s, "red_apple").inside_box);
  // The cuboid was not touched.
  EXPECT_NEAR(Find(s, "blue_cuboid").X_WO.translation().x(), 0.25, 0.002);
}

TEST_F(ExecutorTest, GraspAtTheCupsCentreTakesTheAppleInIt) {
  const ExecutionResult r =
      ExecuteAction(*world_, Cmd(Top("yellow_cup"), CompartmentFloor("compartment_1")));
  ASSERT_TRUE(r.grasped);
  EXPECT_EQ(r.body, world_->FindBody("red_apple"));
  const auto s = world_->State();
  EXPECT_EQ(Find(s, "red_apple").container, "box_a/compartment_1");
  EXPECT_EQ(Find(s, "yellow_cup").container, "");
}

// What the gripper finds under a point is the true shape: a ray 1.5 mm or more beside the
// cuboid's edges or corners hits the table, 1.5 mm or more inside hits the cuboid.
TEST_F(ExecutorTest, RayDownHitsTheTrueShapeAtEdgesAndCorners) {
  const BodyState b = Find(world_->State(), "blue_cuboid");
  const Eigen::Vector3d half = Eigen::Vector3d(0.160, 0.050, 0.040) / 2;
  int checked = 0;
  for (double t = -1.0; t <= 1.0; t += 0.125) {
    for (double d : {-0.004, -0.0015, 0.0015, 0.004}) {
      // Along the long and the short sides, and out from a corner along its diagonal.
      const Eigen::Vector3d pts[] = {
          {t * half.x(), half.y() + d, 0},
          {half.x() + d, t * half.y(), 0},
          {(half.x() + d / std::sqrt(2.0)) * (t < 0 ? -1 : 1), half.y() + d / std::sqrt(2.0), 0}};
      for (const Eigen::Vector3d& p_O : pts) {
        const Eigen::Vector3d p = b.X_WO * p_O;
        const RayHit hit = world_->RayDown(p.x(), p.y());
        const bool on_cuboid = hit.body >= 0 && world_->asset(hit.body).name == "blue_cuboid";
        EXPECT_EQ(on_cuboid, d < 0) << "t " << t << " d " << d << " at " << p.transpose();
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 17 * 4 * 3);
}

TEST_F(ExecutorTest, NothingUnderTheGraspPointIsAMiss) {
  const ExecutionResult r =
      ExecuteAction(*world_, Cmd({0.3, -0.3, 0.0}, CompartmentFloor("compartment_1")));
  EXPECT_FALSE(r.grasped);
  EXPECT_EQ(r.body, -1);
  EXPECT_EQ(world_->steps_taken(), World(scene_, cat_).Settle().steps);
}

TEST_F(ExecutorTest, RotateAndFlipStandTheCuboidUpInANarrowCompartment) {
  const ExecutionResult r =
      ExecuteAction(*world_, Cmd(Top("blue_cuboid"), CompartmentFloor("compartment_6"), 60, true));
  EXPECT_TRUE(r.released);
  EXPECT_TRUE(r.vertical);
  const auto s = world_->State();
  EXPECT_TRUE(Find(s, "blue_cuboid").vertical);
  EXPECT_EQ(Find(s, "blue_cuboid").container, "box_a/compartment_6");
}

TEST_F(ExecutorTest, NoSnappingToCompartmentCentres) {
  // The cuboid put 12 mm off the compartment's centre stays 12 mm off: the executor does not
  // correct a plan's imprecision.
  Eigen::Vector3d place = CompartmentFloor("compartment_2");
  place.x() += 0.012;
  const int body = world_->FindBody("blue_cuboid");
  const ExecutionResult r = ExecuteAction(*world_, Cmd(Top("blue_cuboid"), place, 0));
  ASSERT_TRUE(r.grasped);
  EXPECT_EQ(r.target_W, place);
  const AssetDef& a = cat_.Get("blue_cuboid");
  const Eigen::Vector3d c = world_->Pose(body) * a.LocalBounds().center();
  EXPECT_NEAR(c.x(), place.x(), 0.005);
  EXPECT_NEAR(c.y(), place.y(), 0.005);
  EXPECT_GT(std::abs(c.x() - CompartmentFloor("compartment_2").x()), 0.007);
}

TEST_F(ExecutorTest, NoiseIsSeededAndMovesThePlacement) {
  ExecutorOptions noisy;
  noisy.noise.pos_mm = 5;
  noisy.noise.seed = 7;
  const ActionCommand c = Cmd(Top("blue_cuboid"), CompartmentFloor("compartment_2"), 15);
  World a(scene_, cat_), b(scene_, cat_);
  a.Settle();
  b.Settle();
  const ExecutionResult ra = ExecuteAction(a, c, noisy), rb = ExecuteAction(b, c, noisy);
  EXPECT_EQ(ra.target_W, rb.target_W);
  EXPECT_GT((ra.target_W - c.place_W).head<2>().norm(), 1e-4);
  EXPECT_LT((ra.target_W - c.place_W).head<2>().norm(), 0.03);
}

TEST_F(ExecutorTest, SameCommandSameOutcomeBitForBit) {
  const ActionCommand c = Cmd(Top("blue_cuboid"), CompartmentFloor("compartment_2"), 15);
  ExecuteAction(*world_, c);
  World again(scene_, cat_);
  again.Settle();
  ExecuteAction(again, c);
  const auto a = world_->State(), b = again.State();
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(a[i].X_WO.data(), b[i].X_WO.data(), sizeof(double) * 16)) << a[i].name;
  }
}

}  // namespace
}  // namespace simip::sim
