// The box's layout fitted to its label pixels (planner/box_layout.h), on real renders of the
// three boxes: every compartment found where the asset puts it, a compartment an object hides
// whole kept, a leak of floor through a divider closed.
#include "planner/box_layout.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <set>

#include "planner/model_depth.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/spec/scene_spec.h"

namespace simip::planner {
namespace {

const sim::AssetCatalogue& Cat() { return sim::AssetCatalogue::Default(); }

sim::Renderer& SharedRenderer() {
  static sim::Renderer r(Cat());
  return r;
}

struct Seen {
  View view;
  sim::BodyState box;
  LabelMaps maps;
};

/// The empty box `asset` at (x, y, yaw), settled and rendered from the top; the renderer's
/// labels as a perception's label maps.
Seen Render(const std::string& asset, double x, double y, double yaw_deg) {
  char json[256];
  std::snprintf(json, sizeof json,
                R"({"format": "simip-scene/1", "box": {"asset": "%s", "x": %g, "y": %g,
                    "yaw_deg": %g}, "objects": []})",
                asset.c_str(), x, y, yaw_deg);
  sim::World world(sim::ParseScene(json, "s.json", Cat()), Cat());
  world.Settle();
  Seen s;
  const sim::Capture cap =
      sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
  s.view = cap.views[0];
  for (const sim::BodyState& b : world.State())
    if (b.is_box) s.box = b;
  s.maps.instance = s.view.instance.clone();
  s.maps.class_id = s.view.class_id.clone();
  s.maps.affordance = s.view.affordance.clone();
  s.maps.part = s.view.part.clone();
  return s;
}

/// A compartment's centre in the world, on the floor.
Eigen::Vector3d Centre(const sim::BodyState& box, const sim::Compartment& c) {
  const Eigen::Vector2d m = 0.5 * (c.min_m + c.max_m);
  Eigen::Vector3d p = box.X_WO * Eigen::Vector3d(m.x(), m.y(), 0.0);
  p.z() = kBoxFloorTopM;
  return p;
}

cv::Point Pixel(const Camera& camera, const Eigen::Vector3d& p_W) {
  const auto px = camera.Project(p_W);
  return px ? cv::Point(static_cast<int>(std::lround(px->x())),
                        static_cast<int>(std::lround(px->y())))
            : cv::Point(-1, -1);
}

TEST(BoxLayout, FindsEveryCompartmentWhereTheAssetPutsIt) {
  struct Case {
    const char* asset;
    double x, y, yaw;
  };
  for (const Case& k : {Case{"box_a", 0.0, 0.0, 0.0}, Case{"box_b", 0.08, -0.04, 87.0},
                        Case{"box_c", -0.06, 0.05, -23.0}, Case{"box_a", 0.1, 0.08, 38.0}}) {
    SCOPED_TRACE(std::string(k.asset) + " yaw " + std::to_string(k.yaw));
    const Seen s = Render(k.asset, k.x, k.y, k.yaw);
    const BoxLayout layout = FitBoxLayout(s.maps, s.box.id, s.view.camera);
    const sim::AssetDef& def = Cat().Get(k.asset);
    ASSERT_EQ(layout.cells.size(), def.compartments.size());
    EXPECT_GE(layout.agreement, 0.9);
    std::vector<int> hits(layout.cells.size(), 0);
    for (const sim::Compartment& c : def.compartments) {
      const Eigen::Vector3d p = Centre(s.box, c);
      const int cell = layout.CellAt(layout.ToBox(p.head<2>()));
      ASSERT_GE(cell, 0) << c.name;
      ++hits[static_cast<size_t>(cell)];
      // The cell is the floor the camera sees: the compartment less what its walls hide
      // (a few mm on the side away from the camera), so its centre is within 10 mm.
      const BoxLayout::Cell& cl = layout.cells[static_cast<size_t>(cell)];
      const Eigen::Vector2d centre =
          layout.ToWorld({0.5 * (cl.u.lo + cl.u.hi), 0.5 * (cl.v.lo + cl.v.hi)});
      EXPECT_LT((centre - p.head<2>()).norm(), 0.010) << c.name;
      const Eigen::Vector2d size = c.max_m - c.min_m;
      const double a = cl.u.hi - cl.u.lo, b = cl.v.hi - cl.v.lo;
      const double err = std::min(std::abs(a - size.x()) + std::abs(b - size.y()),
                                  std::abs(a - size.y()) + std::abs(b - size.x()));
      EXPECT_LT(err, 0.03) << c.name;
    }
    for (int h : hits) EXPECT_EQ(h, 1);
  }
}

// Learned compartment names follow the box format's numbering (rows from the box's −y side,
// each from −x), so that a plan's target means what physics reports: for every compartment, the
// name of the part seen at its centre is its own.
TEST(BoxLayout, CompartmentNamesAreTheAssetsOwn) {
  struct Case {
    const char* asset;
    double x, y, yaw;
  };
  for (const Case& k : {Case{"box_a", 0.0, 0.0, 0.0}, Case{"box_b", 0.08, -0.04, 87.0},
                        Case{"box_c", -0.06, 0.05, -23.0}, Case{"box_a", 0.1, 0.08, 38.0},
                        Case{"box_c", 0.0, 0.0, 0.0}, Case{"box_b", 0.0, 0.0, -60.0}}) {
    SCOPED_TRACE(std::string(k.asset) + " yaw " + std::to_string(k.yaw));
    Seen s = Render(k.asset, k.x, k.y, k.yaw);
    const BoxLayout layout = FitBoxLayout(s.maps, s.box.id, s.view.camera);
    BoxBackground under;
    ASSERT_GT(ApplyBoxLayout(layout, s.box.id, s.view.camera, false, &s.maps, &under), 0);
    for (const sim::Compartment& c : Cat().Get(k.asset).compartments) {
      const cv::Point px = Pixel(s.view.camera, Centre(s.box, c));
      const int part = s.maps.part.at<uchar>(px);
      ASSERT_GT(part, 0) << c.name;
      EXPECT_EQ(s.maps.identity.compartments.at(part), "box/" + c.name);
    }
  }
}

// An object's mask covering a compartment's whole floor (as a tall can's does in a corrected
// IPM view): the segmenter's place-on regions lose the compartment; the layout keeps it, and
// what lies under the mask is that compartment's floor, with the dividers around it obstruct.
TEST(BoxLayout, ACompartmentHiddenWholeKeepsItsPlace) {
  Seen s = Render("box_b", 0.0, 0.0, 0.0);
  const sim::AssetDef& def = Cat().Get("box_b");
  const sim::Compartment& c = def.compartments[3];
  // The hiding object: id 9, over the compartment's floor grown by 3 mm (onto the dividers'
  // feet).
  std::vector<cv::Point> quad;
  for (const Eigen::Vector2d& corner :
       {Eigen::Vector2d(c.min_m.x() - 0.003, c.min_m.y() - 0.003),
        Eigen::Vector2d(c.max_m.x() + 0.003, c.min_m.y() - 0.003),
        Eigen::Vector2d(c.max_m.x() + 0.003, c.max_m.y() + 0.003),
        Eigen::Vector2d(c.min_m.x() - 0.003, c.max_m.y() + 0.003)}) {
    quad.push_back(
        Pixel(s.view.camera, s.box.X_WO * Eigen::Vector3d(corner.x(), corner.y(), kBoxFloorTopM)));
  }
  cv::Mat cover = cv::Mat::zeros(s.maps.instance.size(), CV_8UC1);
  cv::fillConvexPoly(cover, quad, 255);
  s.maps.instance.setTo(9, cover);
  s.maps.class_id.setTo(static_cast<int>(ObjectClass::kCan), cover);
  s.maps.affordance.setTo(kObstruct, cover);
  s.maps.part.setTo(0, cover);
  const cv::Point centre = Pixel(s.view.camera, Centre(s.box, c));
  ASSERT_EQ(s.maps.instance.at<uint16_t>(centre), 9);
  std::set<int> seen_parts;
  for (int y = 0; y < s.maps.part.rows; ++y)
    for (int x = 0; x < s.maps.part.cols; ++x)
      if (s.maps.part.at<uchar>(y, x)) seen_parts.insert(s.maps.part.at<uchar>(y, x));
  EXPECT_EQ(seen_parts.size(), def.compartments.size() - 1);  // the labels lost it

  const BoxLayout layout = FitBoxLayout(s.maps, s.box.id, s.view.camera);
  ASSERT_EQ(layout.cells.size(), def.compartments.size());
  BoxBackground under;
  const int n = ApplyBoxLayout(layout, s.box.id, s.view.camera, true, &s.maps, &under);
  EXPECT_EQ(n, static_cast<int>(def.compartments.size()));
  ASSERT_EQ(under.valid.at<uchar>(centre), 255);
  EXPECT_TRUE(under.affordance.at<uchar>(centre) & kPlaceOn);
  const int k = under.part.at<uchar>(centre);
  EXPECT_GT(k, 0);
  // No seen floor pixel carries that number: the compartment is new.
  EXPECT_EQ(cv::countNonZero(s.maps.part == k), 0);
  // Its floor at the floor's depth; under the whole cover nothing but that compartment's
  // floor and, at the cover's edges, the dividers' feet.
  const auto d = s.view.camera.Project(Centre(s.box, c));
  EXPECT_NEAR(under.depth.at<float>(centre), d->z(), 0.002);
  int place = 0, obstruct = 0, other_part = 0;
  for (int y = 0; y < cover.rows; ++y) {
    for (int x = 0; x < cover.cols; ++x) {
      if (!cover.at<uchar>(y, x)) continue;
      ASSERT_EQ(under.valid.at<uchar>(y, x), 255);
      const uchar a = under.affordance.at<uchar>(y, x);
      place += (a & kPlaceOn) != 0;
      obstruct += (a & kObstruct) != 0;
      other_part += (a & kPlaceOn) && under.part.at<uchar>(y, x) != k;
    }
  }
  EXPECT_EQ(other_part, 0);
  EXPECT_GT(obstruct, 0);
  EXPECT_GT(place, 0.8 * cv::countNonZero(cover));
}

// Place-on pixels across a divider (a segmenter's leak) join two compartments into one; the
// layout cuts them apart and the leak becomes obstruct.
TEST(BoxLayout, ALeakAcrossADividerIsClosed) {
  Seen s = Render("box_a", 0.02, 0.0, 10.0);
  const sim::AssetDef& def = Cat().Get("box_a");
  // compartments 1 and 2 share a divider at x = max of 1.
  const sim::Compartment& c1 = def.compartments[0];
  const sim::Compartment& c2 = def.compartments[1];
  const double y = 0.5 * (c1.min_m.y() + c1.max_m.y());
  const cv::Point a = Pixel(s.view.camera, Centre(s.box, c1));
  const cv::Point b = Pixel(s.view.camera, Centre(s.box, c2));
  const cv::Point l =
      Pixel(s.view.camera, s.box.X_WO * Eigen::Vector3d(c1.max_m.x() - 0.02, y, kBoxFloorTopM));
  const cv::Point r =
      Pixel(s.view.camera, s.box.X_WO * Eigen::Vector3d(c2.min_m.x() + 0.02, y, kBoxFloorTopM));
  cv::Mat leak = cv::Mat::zeros(s.maps.instance.size(), CV_8UC1);
  cv::line(leak, l, r, 255, 10);
  s.maps.affordance.setTo(kPlaceOn, leak & (s.maps.instance == s.box.id));
  const cv::Point mid((l.x + r.x) / 2, (l.y + r.y) / 2);
  ASSERT_TRUE(s.maps.affordance.at<uchar>(mid) & kPlaceOn);

  const BoxLayout layout = FitBoxLayout(s.maps, s.box.id, s.view.camera);
  ASSERT_EQ(layout.cells.size(), def.compartments.size());
  BoxBackground under;
  ASSERT_EQ(ApplyBoxLayout(layout, s.box.id, s.view.camera, true, &s.maps, &under),
            static_cast<int>(def.compartments.size()));
  EXPECT_FALSE(s.maps.affordance.at<uchar>(mid) & kPlaceOn);
  EXPECT_TRUE(s.maps.affordance.at<uchar>(mid) & kObstruct);
  EXPECT_GT(s.maps.part.at<uchar>(a), 0);
  EXPECT_GT(s.maps.part.at<uchar>(b), 0);
  EXPECT_NE(s.maps.part.at<uchar>(a), s.maps.part.at<uchar>(b));
}

TEST(BoxLayout, NoBoxNoLayoutAndFewerCompartmentsChangeNothing) {
  Seen s = Render("box_c", 0.0, 0.0, 0.0);
  EXPECT_TRUE(FitBoxLayout(s.maps, 0, s.view.camera).empty());
  // A layout with fewer compartments than the labels already have changes nothing.
  Seen t = Render("box_c", 0.0, 0.0, 0.0);
  BoxLayout layout = FitBoxLayout(t.maps, t.box.id, t.view.camera);
  ASSERT_FALSE(layout.empty());
  layout.cells.pop_back();
  const cv::Mat before = t.maps.part.clone();
  BoxBackground under;
  EXPECT_EQ(ApplyBoxLayout(layout, t.box.id, t.view.camera, true, &t.maps, &under), -1);
  EXPECT_EQ(cv::countNonZero(before != t.maps.part), 0);
}

}  // namespace
}  // namespace simip::planner
