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
  /// Pixel where the floor centre of `compartment` is seen (`height` is unused: the plan's
  /// place pixel names the surface point the footprint centre goes to).
  Eigen::Vector2d PixelOfCompartment(const std::string& compartment, double height) {
    (void)height;
    const AssetDef& box = cat_.Get("box_a");
    const Compartment* c = box.FindCompartment(compartment);
    const Eigen::Vector2d mid = (c->min_m + c->max_m) / 2;
    const auto uv = top_.Project(Eigen::Vector3d(mid.x() - 0.22, mid.y() + 0.05, box.bottom));
    return uv->head<2>();
  }
  cv::Mat Depth() {
    Renderer r(cat_);
    return CaptureState(world_->State(), cat_, r, CameraRig::Default(), false).views[0].depth;
  }

  const AssetCatalogue& cat_ = AssetCatalogue::Default();
  SceneSpec scene_;
  std::unique_ptr<World> world_;
  Camera top_ = CameraRig::Default().top;
};

TEST_F(ExecutorTest, CupCarriesTheAppleIntoACompartment) {
  const Eigen::Vector2d px = PixelOfCompartment("compartment_5", 0.095);
  const cv::Mat depth = Depth();
  const ExecutionResult r =
      ExecuteAction(*world_, {"yellow_cup", px.x(), px.y(), 0, false}, top_, depth);
  EXPECT_TRUE(r.grasped);
  EXPECT_TRUE(r.released);
  const auto s = world_->State();
  EXPECT_EQ(Find(s, "yellow_cup").container, "box_a/compartment_5");
  EXPECT_TRUE(Find(s, "yellow_cup").inside_box);
  EXPECT_EQ(Find(s, "red_apple").container, "yellow_cup");
  EXPECT_TRUE(Find(s, "red_apple").inside_box);
  // The cuboid was not touched.
  EXPECT_NEAR(Find(s, "blue_cuboid").X_WO.translation().x(), 0.25, 0.002);
}

TEST_F(ExecutorTest, RotateAndFlipStandTheCuboidUpInANarrowCompartment) {
  const Eigen::Vector2d px = PixelOfCompartment("compartment_6", 0.160);
  const cv::Mat depth = Depth();
  const ExecutionResult r =
      ExecuteAction(*world_, {"blue_cuboid", px.x(), px.y(), 60, true}, top_, depth);
  EXPECT_TRUE(r.released);
  const auto s = world_->State();
  EXPECT_TRUE(Find(s, "blue_cuboid").vertical);
  EXPECT_EQ(Find(s, "blue_cuboid").container, "box_a/compartment_6");
}

TEST_F(ExecutorTest, SameCommandSameOutcomeBitForBit) {
  const Eigen::Vector2d px = PixelOfCompartment("compartment_2", 0.04);
  const cv::Mat depth = Depth();
  ExecuteAction(*world_, {"blue_cuboid", px.x(), px.y(), 15, false}, top_, depth);
  World again(scene_, cat_);
  again.Settle();
  ExecuteAction(again, {"blue_cuboid", px.x(), px.y(), 15, false}, top_, depth);
  const auto a = world_->State(), b = again.State();
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(a[i].X_WO.data(), b[i].X_WO.data(), sizeof(double) * 16)) << a[i].name;
  }
}

TEST_F(ExecutorTest, UnknownObjectIsNotGrasped) {
  const ExecutionResult r = ExecuteAction(*world_, {"no_such", 500, 400, 0, false}, top_, Depth());
  EXPECT_FALSE(r.grasped);
}

}  // namespace
}  // namespace simip::sim
