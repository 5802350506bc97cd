#include "sim/render/ipm.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/renderer.h"

namespace simip::sim {
namespace {

TEST(Ipm, TableHomographyAgreesWithProjectingTablePoints) {
  const CameraRig rig = CameraRig::Default();
  for (const Camera& side : rig.side) {
    const cv::Matx33d H = TableHomography(rig.top, side);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.1, -0.2, 0), Eigen::Vector3d(-0.3, 0.15, 0),
                                     Eigen::Vector3d(0, 0, 0)}) {
      const auto a = rig.top.Project(p), b = side.Project(p);
      ASSERT_TRUE(a && b);
      const cv::Vec3d q = H * cv::Vec3d(a->x(), a->y(), 1.0);
      EXPECT_NEAR(q[0] / q[2], b->x(), 1e-6) << side.name;
      EXPECT_NEAR(q[1] / q[2], b->y(), 1e-6) << side.name;
    }
  }
}

TEST(Ipm, SideViewsMakeATopViewOfTheTablePlane) {
  // A flat plate (16 mm) on the table: its IPM footprint must match the top view's, up to
  // the smear of its height; the bare table must have the top view's colour.
  SceneSpec scene;
  scene.box.asset = "box_a";
  scene.box.x = -0.25;
  ObjectSpec plate;
  plate.name = plate.asset = "blue_plate";
  plate.x = 0.2;
  plate.y = -0.05;
  scene.objects.push_back(plate);
  World world(scene, AssetCatalogue::Default());
  world.Settle();
  Renderer r(AssetCatalogue::Default());
  const CameraRig rig = CameraRig::Default(0.5);
  const Capture c = CaptureState(world.State(), AssetCatalogue::Default(), r, rig, true);
  const std::vector<View> sides(c.views.begin() + 1, c.views.end());
  const IpmView ipm = InversePerspectiveTopView(sides, rig.top);
  const View& top = c.views[0];
  ASSERT_EQ(ipm.rgb.size(), top.rgb.size());
  // Every table pixel is seen by at least two side cameras.
  EXPECT_EQ(cv::countNonZero(ipm.views < 2), 0);
  const int plate_id = 2;
  const cv::Mat a = top.instance == plate_id, b = ipm.instance == plate_id;
  const double iou = static_cast<double>(cv::countNonZero(a & b)) / cv::countNonZero(a | b);
  EXPECT_GT(iou, 0.75);
  // Table far from anything: IPM colour = top colour (the same Lambertian plane).
  cv::Mat table = top.instance == 0;
  cv::erode(table, table, cv::Mat(), cv::Point(-1, -1), 40);
  ASSERT_GT(cv::countNonZero(table), 10000);
  cv::Mat diff;
  cv::absdiff(ipm.rgb, top.rgb, diff);
  const cv::Scalar mean = cv::mean(diff, table);
  EXPECT_LT(mean[0] + mean[1] + mean[2], 6.0);
}

}  // namespace
}  // namespace simip::sim
