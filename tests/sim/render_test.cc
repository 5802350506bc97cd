#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/renderer.h"

namespace simip::sim {
namespace {

class RenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = new Renderer(AssetCatalogue::Default()); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static Renderer* renderer_;
};
Renderer* RenderTest::renderer_ = nullptr;

Eigen::Isometry3d At(double x, double y, double yaw_deg) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, 0);
  X.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

// The rendered mask of a cuboid matches the projection of its known top face: outside a
// one-pixel band around the projected outline every pixel agrees.
TEST_F(RenderTest, InstanceMaskMatchesProjectedGeometry) {
  const AssetDef& a = AssetCatalogue::Default().Get("green_cuboid");
  const Eigen::Isometry3d X = At(0.013, -0.021, 27);
  renderer_->SetScene({{"green_cuboid", X, 7, ObjectClass::kCuboid}});
  const Camera cam = CameraRig::Default().top;
  const View v = renderer_->Render(cam);
  std::vector<cv::Point2f> poly;
  for (auto [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    const Eigen::Vector3d p_O(sx * a.size.x() / 2, sy * a.size.y() / 2, a.size.z());
    const auto uv = cam.Project(X * p_O);
    poly.emplace_back(static_cast<float>(uv->x()), static_cast<float>(uv->y()));
  }
  int disagree_inside_band = 0, pixels = 0;
  for (int r = 0; r < v.instance.rows; ++r) {
    for (int c = 0; c < v.instance.cols; ++c) {
      const double d = cv::pointPolygonTest(poly, cv::Point2f(c, r), true);
      const bool rendered = v.instance.at<uint16_t>(r, c) == 7;
      pixels += rendered;
      if (std::abs(d) > 1.0 && rendered != (d > 0)) ++disagree_inside_band;
    }
  }
  EXPECT_EQ(disagree_inside_band, 0);
  EXPECT_NEAR(pixels, cv::contourArea(poly), 0.01 * cv::contourArea(poly));
  // Class and affordance follow the instance exactly; amodal equals visible when unoccluded.
  EXPECT_EQ(
      cv::countNonZero((v.class_id == static_cast<int>(ObjectClass::kCuboid)) != (v.instance == 7)),
      0);
  EXPECT_EQ(cv::countNonZero((v.affordance == (kGrasp | kObstruct)) != (v.instance == 7)), 0);
  EXPECT_EQ(cv::countNonZero(v.amodal.at(7) != (v.instance == 7)), 0);
  // Depth of the top face: camera at 1 m, face at 44 mm.
  const auto centre = cam.Project(X * Eigen::Vector3d(0, 0, a.size.z()));
  EXPECT_NEAR(v.depth.at<float>(static_cast<int>(centre->y()), static_cast<int>(centre->x())),
              1.0 - a.size.z(), 1e-4);
}

TEST_F(RenderTest, InstanceIdsAreNotSquashedAndAmodalSeesThroughOccluders) {
  // A plate under a cuboid: the cuboid hides part of the plate, the amodal mask does not.
  renderer_->SetScene({{"blue_plate", At(0, 0, 0), 300, ObjectClass::kPlate},
                       {"blue_cuboid", At(0, 0, 0) * Eigen::Translation3d(0, 0, 0.016), 40000,
                        ObjectClass::kCuboid}});
  const View v = renderer_->Render(CameraRig::Default().top);
  EXPECT_GT(cv::countNonZero(v.instance == 300), 10000);
  EXPECT_GT(cv::countNonZero(v.instance == 40000), 5000);
  const cv::Mat amodal = v.amodal.at(300), visible = v.instance == 300;
  const cv::Mat cuboid = v.instance == 40000;
  // Amodal ⊇ visible, and every hidden plate pixel is covered by the cuboid.
  EXPECT_EQ(cv::countNonZero(visible & ~amodal), 0);
  EXPECT_EQ(cv::countNonZero(amodal & ~visible & ~cuboid), 0);
  EXPECT_GT(cv::countNonZero(amodal & cuboid), 8000);
  // Plate top is grasp|place-on.
  EXPECT_GT(cv::countNonZero(v.affordance == (kGrasp | kPlaceOn)), 10000);
}

TEST_F(RenderTest, BoxFloorsCarryCompartmentNumbersAndPlaceOn) {
  renderer_->SetScene({{"box_a", At(0, 0, 0), 1, ObjectClass::kBox}});
  const View v = renderer_->Render(CameraRig::Default().top);
  const AssetDef& box = AssetCatalogue::Default().Get("box_a");
  for (size_t i = 0; i < box.compartments.size(); ++i) {
    const auto& c = box.compartments[i];
    const Eigen::Vector2d mid = (c.min_m + c.max_m) / 2;
    const auto uv = CameraRig::Default().top.Project(Eigen::Vector3d(mid.x(), mid.y(), box.bottom));
    const int r = static_cast<int>(uv->y()), col = static_cast<int>(uv->x());
    EXPECT_EQ(v.part.at<uint8_t>(r, col), i + 1);
    EXPECT_EQ(v.affordance.at<uint8_t>(r, col), kPlaceOn);
  }
  EXPECT_GT(cv::countNonZero(v.affordance == (kGrasp | kObstruct)), 5000);  // wall tops
}

TEST_F(RenderTest, SameSceneSameBytes) {
  renderer_->SetScene({{"black_can", At(0.1, 0.1, 10), 2, ObjectClass::kCan}});
  const View a = renderer_->Render(CameraRig::Default().top);
  const View b = renderer_->Render(CameraRig::Default().top);
  EXPECT_EQ(cv::countNonZero(a.rgb.reshape(1) != b.rgb.reshape(1)), 0);
  EXPECT_EQ(cv::countNonZero(a.instance != b.instance), 0);
}

}  // namespace
}  // namespace simip::sim
