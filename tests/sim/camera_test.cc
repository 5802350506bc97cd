#include "core/camera.h"

#include <gtest/gtest.h>

namespace simip {
namespace {

TEST(Camera, TopCameraLooksDownWithImageRightAlongWorldX) {
  const CameraRig rig = CameraRig::Default();
  const auto centre = rig.top.Project(Eigen::Vector3d(0, 0, 0));
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 511.5, 1e-9);
  EXPECT_NEAR(centre->y(), 383.5, 1e-9);
  EXPECT_NEAR(centre->z(), 1.0, 1e-12);
  // 10 cm along +x is 102.4 px to the right; +y is up in the image.
  const auto px = rig.top.Project(Eigen::Vector3d(0.1, 0, 0));
  const auto py = rig.top.Project(Eigen::Vector3d(0, 0.1, 0));
  EXPECT_NEAR(px->x() - centre->x(), 102.4, 1e-9);
  EXPECT_NEAR(py->y() - centre->y(), -102.4, 1e-9);
}

TEST(Camera, ProjectUnprojectRoundTripForEveryCamera) {
  const CameraRig rig = CameraRig::Default();
  std::vector<Camera> cams = {rig.top, rig.side[0], rig.side[1], rig.side[2], rig.side[3]};
  for (const Camera& c : cams) {
    for (double x : {-0.4, 0.0, 0.3}) {
      for (double y : {-0.3, 0.05, 0.25}) {
        for (double z : {0.0, 0.08}) {
          const Eigen::Vector3d p(x, y, z);
          const auto uvd = c.Project(p);
          ASSERT_TRUE(uvd) << c.name;
          const Eigen::Vector3d back = c.Unproject(uvd->x(), uvd->y(), uvd->z());
          EXPECT_LT((back - p).norm(), 1e-9) << c.name;
          const auto hit = c.IntersectPlaneZ(uvd->x(), uvd->y(), z);
          ASSERT_TRUE(hit);
          EXPECT_LT((*hit - p).norm(), 1e-9) << c.name;
        }
      }
    }
  }
}

TEST(Camera, SideCamerasSeeTheTableCentreUpright) {
  const CameraRig rig = CameraRig::Default();
  for (const Camera& c : rig.side) {
    const auto centre = c.Project(Eigen::Vector3d::Zero());
    ASSERT_TRUE(centre);
    EXPECT_NEAR(centre->x(), (c.width - 1) / 2.0, 1e-6);
    EXPECT_NEAR(centre->y(), (c.height - 1) / 2.0, 1e-6);
    // A point above the centre appears higher in the image (smaller v).
    EXPECT_LT(c.Project(Eigen::Vector3d(0, 0, 0.1))->y(), centre->y());
  }
}

TEST(Camera, BehindTheCameraIsNotProjected) {
  const CameraRig rig = CameraRig::Default();
  EXPECT_FALSE(rig.top.Project(Eigen::Vector3d(0, 0, 2.0)));
}

}  // namespace
}  // namespace simip
