#include "sim/render/ipm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <tuple>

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

// Side views of a table painted as a checkerboard (drawn analytically: each pixel gets the
// colour of the table square its ray meets), and the same board as the top camera sees it.
cv::Mat CheckerboardView(const Camera& cam, double square_m) {
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const auto p = cam.IntersectPlaneZ(x, y, 0.0);
      if (!p) continue;
      const long i = static_cast<long>(std::floor(p->x() / square_m)) +
                     static_cast<long>(std::floor(p->y() / square_m));
      img.at<cv::Vec3b>(y, x) = (i & 1) ? cv::Vec3b(30, 160, 220) : cv::Vec3b(200, 60, 40);
    }
  }
  return img;
}

// A checkerboard on the table survives IPM exactly: away from the squares' edges (where the
// side views' bilinear taps mix colours) every top-view pixel has the board's colour, to the
// grey level; and the table point under each pixel is where the top camera sees it.
TEST(Ipm, CheckerboardOnTheTableSurvivesExactly) {
  const CameraRig rig = CameraRig::Default(0.5);
  const double square = 0.05;
  std::vector<View> sides;
  std::vector<Camera> cams;
  for (const Camera& c : rig.side) {
    View v;
    v.camera = c;
    v.rgb = CheckerboardView(c, square);
    sides.push_back(v);
    cams.push_back(c);
  }
  const IpmMapper mapper(cams, rig.top);
  const IpmView ipm = mapper.Map(sides);
  const cv::Mat truth = CheckerboardView(rig.top, square);
  // Pixels at least 12 mm from a square's edge: a side camera's pixel covers up to ≈10 mm of
  // the far table at this scale, and bilinear taps there mix the squares.
  int checked = 0, wrong = 0;
  for (int y = 0; y < rig.top.height; ++y) {
    for (int x = 0; x < rig.top.width; ++x) {
      if (!ipm.views.at<uint8_t>(y, x)) continue;
      const auto p = rig.top.IntersectPlaneZ(x, y, 0.0);
      ASSERT_TRUE(p);
      const double fx = p->x() / square - std::floor(p->x() / square);
      const double fy = p->y() / square - std::floor(p->y() / square);
      const double margin = 0.012 / square;
      if (fx < margin || fx > 1 - margin || fy < margin || fy > 1 - margin) continue;
      ++checked;
      wrong += ipm.rgb.at<cv::Vec3b>(y, x) != truth.at<cv::Vec3b>(y, x);
    }
  }
  EXPECT_GT(checked, rig.top.width * rig.top.height / 4);
  EXPECT_EQ(wrong, 0) << "of " << checked;
}

// A table point seen by a side camera lands on the top-view pixel where the top camera sees it:
// a small spot painted on the table in one side view shows up within 1 px of the point's
// top-view projection.
TEST(Ipm, TablePointMapsToTheTopCamerasPixel) {
  const CameraRig rig = CameraRig::Default(0.5);
  std::vector<Camera> cams(std::begin(rig.side), std::end(rig.side));
  const IpmMapper mapper(cams, rig.top);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.12, -0.07, 0), Eigen::Vector3d(-0.3, 0.2, 0),
                                   Eigen::Vector3d(0.25, 0.18, 0)}) {
    const auto top_px = rig.top.Project(p);
    ASSERT_TRUE(top_px);
    for (size_t k = 0; k < cams.size(); ++k) {
      // Only this side view holds the dot (a 3×3 white square around its pixel).
      std::vector<View> sides;
      for (size_t j = 0; j < cams.size(); ++j) {
        View v;
        v.camera = cams[j];
        v.rgb = cv::Mat::zeros(cams[j].height, cams[j].width, CV_8UC3);
        if (j == k) {
          // A small Gaussian spot centred on the point's exact (sub-pixel) projection.
          const auto q = cams[j].Project(p);
          ASSERT_TRUE(q);
          for (int y = static_cast<int>(q->y()) - 6; y <= static_cast<int>(q->y()) + 6; ++y) {
            for (int x = static_cast<int>(q->x()) - 6; x <= static_cast<int>(q->x()) + 6; ++x) {
              const double r2 = (x - q->x()) * (x - q->x()) + (y - q->y()) * (y - q->y());
              v.rgb.at<cv::Vec3b>(y, x) = cv::Vec3b::all(
                  static_cast<uint8_t>(std::lround(250 * std::exp(-r2 / (2 * 1.5 * 1.5)))));
            }
          }
        }
        sides.push_back(v);
      }
      const IpmView ipm = mapper.Map(sides);
      cv::Mat grey;
      cv::cvtColor(ipm.rgb, grey, cv::COLOR_BGR2GRAY);
      const cv::Moments m = cv::moments(grey, false);
      ASSERT_GT(m.m00, 0) << "side " << k;
      EXPECT_NEAR(m.m10 / m.m00, top_px->x(), 1.0) << "side " << k;
      EXPECT_NEAR(m.m01 / m.m00, top_px->y(), 1.0) << "side " << k;
    }
  }
}

// views.png is a picture: with one camera, what it sees is its colour and the rest black; with
// two, where both see the table the pixel has one of their colours, brighter than where one
// does.
TEST(Ipm, CoveragePictureColoursEachCamera) {
  const CameraRig rig = CameraRig::Default(0.25);
  const cv::Vec3b red(40, 40, 230), green(40, 200, 40);
  const auto scaled = [](cv::Vec3b c, double s) {
    for (int ch = 0; ch < 3; ++ch) c[ch] = static_cast<uint8_t>(std::lround(c[ch] * s));
    return c;
  };
  const IpmMapper one({rig.side[0]}, rig.top);
  const cv::Mat a = one.CoveragePicture();
  ASSERT_EQ(a.type(), CV_8UC3);
  const IpmMapper two({rig.side[0], rig.side[1]}, rig.top);
  const cv::Mat b = two.CoveragePicture();
  int seen = 0, overlap = 0, red_best = 0, green_best = 0;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const int n1 = one.views().at<uint8_t>(y, x), n2 = two.views().at<uint8_t>(y, x);
      EXPECT_EQ(a.at<cv::Vec3b>(y, x), n1 ? red : cv::Vec3b(0, 0, 0));
      seen += n1;
      const cv::Vec3b c = b.at<cv::Vec3b>(y, x);
      if (n2 == 2) {
        ++overlap;
        red_best += c == red;
        green_best += c == green;
        EXPECT_TRUE(c == red || c == green) << c;
      } else if (n2 == 1) {
        EXPECT_TRUE(c == scaled(red, 0.4) || c == scaled(green, 0.4)) << c;
      } else {
        EXPECT_EQ(c, cv::Vec3b(0, 0, 0));
      }
    }
  }
  EXPECT_GT(seen, a.rows * a.cols / 4);
  EXPECT_GT(overlap, 0);
  EXPECT_GT(red_best, 0);
  EXPECT_GT(green_best, 0);
}

}  // namespace
}  // namespace simip::sim
