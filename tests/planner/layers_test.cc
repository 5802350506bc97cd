#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "planner/imagination.h"
#include "planner/polygon.h"
#include "planner/scene.h"
#include "test_util.h"

namespace simip::planner {
namespace {

using namespace testing;

Appearance RectAppearance(int w, int h, cv::Scalar color, uint8_t aff) {
  Appearance a;
  a.mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
  a.rgb = cv::Mat(h, w, CV_8UC3, color);
  a.affordance = cv::Mat(h, w, CV_8UC1, cv::Scalar(aff));
  a.depth = cv::Mat(h, w, CV_32FC1, cv::Scalar(0.95f));
  return a;
}

ParsedScene EmptyScene(int w = 200, int h = 150) {
  ParsedScene s;
  s.camera = CameraRig::Default(w / 1024.0).top;
  s.background = cv::Mat(h, w, CV_8UC3, cv::Scalar(100, 100, 100));
  s.background_affordance = cv::Mat::zeros(h, w, CV_8UC1);
  s.background_part = cv::Mat::zeros(h, w, CV_8UC1);
  s.background_depth = cv::Mat(h, w, CV_32FC1, cv::Scalar(1.0f));
  s.box_region = cv::Mat::zeros(h, w, CV_8UC1);
  return s;
}

Layer MakeLayer(int id, const Appearance& a, cv::Point2d pivot) {
  Layer l;
  l.id = id;
  l.name = "obj" + std::to_string(id);
  l.base = a;
  l.pivot = pivot;
  l.Update();
  return l;
}

TEST(RotateAppearance, QuarterTurnSwapsSidesAndKeepsArea) {
  const Appearance a = RectAppearance(40, 20, cv::Scalar(0, 0, 255), kGrasp | kObstruct);
  const Appearance r = RotateAppearance(a, 90, nullptr);
  EXPECT_EQ(r.mask.cols, 20);
  EXPECT_EQ(r.mask.rows, 40);
  EXPECT_NEAR(cv::countNonZero(r.mask), 800, 40);
  // Nearest neighbour: affordance bits stay exact on the mask.
  for (int y = 0; y < r.mask.rows; ++y) {
    for (int x = 0; x < r.mask.cols; ++x) {
      if (r.mask.at<uchar>(y, x)) {
        EXPECT_EQ(r.affordance.at<uchar>(y, x), kGrasp | kObstruct);
      }
    }
  }
  const Appearance full = RotateAppearance(a, 360, nullptr);
  EXPECT_EQ(full.mask.size(), a.mask.size());
  const Appearance diag = RotateAppearance(a, 45, nullptr);
  EXPECT_GT(diag.mask.cols, 40);
  EXPECT_NEAR(cv::countNonZero(diag.mask), 800, 60);
}

TEST(Compose, LaterLayerIsDrawnOnTopAndAffordanceFollows) {
  ParsedScene s = EmptyScene();
  s.layers.push_back(
      MakeLayer(1, RectAppearance(40, 40, cv::Scalar(0, 0, 255), kPlaceOn), cv::Point2d(60, 60)));
  s.layers.push_back(
      MakeLayer(2, RectAppearance(20, 20, cv::Scalar(255, 0, 0), kObstruct), cv::Point2d(75, 75)));
  s.root_order = {1, 2};
  s.Recompose();
  const cv::Mat rgb = s.ComposeRgb();
  const cv::Mat inst = s.ComposeInstance();
  EXPECT_EQ(inst.at<uint16_t>(75, 75), 2);
  EXPECT_EQ(inst.at<uint16_t>(50, 50), 1);
  EXPECT_EQ(inst.at<uint16_t>(5, 5), 0);
  EXPECT_EQ(rgb.at<cv::Vec3b>(75, 75), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(rgb.at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(rgb.at<cv::Vec3b>(5, 5), cv::Vec3b(100, 100, 100));
  EXPECT_EQ(s.affordance.at<uchar>(75, 75), kObstruct);
  EXPECT_EQ(s.affordance.at<uchar>(50, 50), kPlaceOn);
  // Swapping the order swaps what is visible.
  s.root_order = {2, 1};
  EXPECT_EQ(s.ComposeInstance().at<uint16_t>(75, 75), 1);
}

TEST(CountConflict, HandMadeMasksWithKnownOverlap) {
  cv::Mat aff = cv::Mat::zeros(50, 50, CV_8UC1);
  aff(cv::Rect(20, 0, 3, 50)).setTo(kObstruct | kGrasp);  // a wall 3 px wide
  aff(cv::Rect(0, 0, 20, 50)).setTo(kPlaceOn);
  cv::Mat mask(10, 10, CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(CountConflict(mask, {0, 0}, aff, -1), 0);
  EXPECT_EQ(CountConflict(mask, {15, 5}, aff, -1), 30);  // columns 20..22 of 10 rows
  EXPECT_EQ(CountConflict(mask, {21, 5}, aff, -1), 20);
  mask(cv::Rect(0, 0, 10, 5)).setTo(0);  // half the mask
  EXPECT_EQ(CountConflict(mask, {15, 5}, aff, -1), 15);
  // The limit stops counting early but still reports more than the limit.
  cv::Mat big(40, 10, CV_8UC1, cv::Scalar(255));
  EXPECT_GT(CountConflict(big, {18, 0}, aff, 10), 10);
  EXPECT_LE(CountConflict(big, {18, 0}, aff, 10), 30);
  // Partly outside the map: only the inside counts.
  EXPECT_EQ(CountConflict(cv::Mat(10, 10, CV_8UC1, cv::Scalar(255)), {20, 45}, aff, -1), 15);
}

TEST(InsideOrOnPolygon, AnswersAsOpenCvsPointPolygonTestOnAndOffTheBoundary) {
  // Footprints as the validity check makes them (rotated rectangles and convex hulls, float
  // metres), and points inside, outside, on vertices, on edges and on horizontal edges.
  Rng rng(5);
  int inside = 0, boundary = 0, total = 0;
  for (int n = 0; n < 300; ++n) {
    std::vector<cv::Point2f> poly;
    const int corners = 3 + static_cast<int>(rng.Below(6));
    const float cx = static_cast<float>(rng.Uniform(-0.4, 0.4));
    const float cy = static_cast<float>(rng.Uniform(-0.4, 0.4));
    for (int i = 0; i < corners; ++i) {
      const double t = 2 * CV_PI * i / corners + (n % 3 == 0 ? 0.0 : rng.Uniform(0, 0.3));
      const double r = rng.Uniform(0.02, 0.12);
      poly.emplace_back(cx + static_cast<float>(r * std::cos(t)),
                        cy + static_cast<float>(r * std::sin(t)));
    }
    if (n % 5 == 0) {  // axis-aligned rectangles have horizontal edges
      poly = {{cx, cy}, {cx + 0.05f, cy}, {cx + 0.05f, cy + 0.03f}, {cx, cy + 0.03f}};
    }
    std::vector<cv::Point2f> probes = poly;
    for (size_t i = 0; i < poly.size(); ++i) {
      const cv::Point2f& a = poly[i];
      const cv::Point2f& b = poly[(i + 1) % poly.size()];
      probes.push_back((a + b) * 0.5f);
    }
    for (int i = 0; i < 60; ++i) {
      probes.emplace_back(cx + static_cast<float>(rng.Uniform(-0.15, 0.15)),
                          cy + static_cast<float>(rng.Uniform(-0.15, 0.15)));
    }
    for (const cv::Point2f& q : probes) {
      const double cv_answer = cv::pointPolygonTest(poly, q, false);
      ASSERT_EQ(InsideOrOnPolygon(poly, q), cv_answer >= 0)
          << "polygon " << n << " point (" << q.x << ", " << q.y << ")";
      inside += cv_answer > 0;
      boundary += cv_answer == 0;
      ++total;
    }
  }
  // Every kind of answer was asked for.
  EXPECT_GT(inside, total / 10);
  EXPECT_GT(boundary, 300);
  EXPECT_GT(total - inside - boundary, total / 10);
  EXPECT_FALSE(InsideOrOnPolygon({}, {0, 0}));
}

TEST(MoveSubtree, ChildrenFollowTheirParent) {
  ParsedScene s = EmptyScene(300, 200);
  s.layers.push_back(
      MakeLayer(1, RectAppearance(60, 40, cv::Scalar(0, 0, 255), kHole), cv::Point2d(60, 60)));
  s.layers.push_back(
      MakeLayer(2, RectAppearance(10, 10, cv::Scalar(0, 255, 0), kObstruct), cv::Point2d(70, 60)));
  s.root_order = {1};
  s.layers[0].children = {2};
  s.layers[1].parent = 1;
  const cv::Point2d rel = s.Find(2)->centroid - s.Find(1)->centroid;
  s.MoveSubtree(1, 0, cv::Point2d(200, 120));
  EXPECT_NEAR(s.Find(1)->centroid.x, 200, 1.0);
  EXPECT_NEAR(s.Find(1)->centroid.y, 120, 1.0);
  const cv::Point2d rel2 = s.Find(2)->centroid - s.Find(1)->centroid;
  EXPECT_NEAR(rel2.x, rel.x, 1.0);
  EXPECT_NEAR(rel2.y, rel.y, 1.0);
  // Rotating the parent by 90° CCW turns the offset (+10, 0) into (0, −10) (image y down).
  s.MoveSubtree(1, 90, cv::Point2d(150, 100));
  const cv::Point2d rel3 = s.Find(2)->centroid - s.Find(1)->centroid;
  EXPECT_NEAR(rel3.x, 0, 1.5);
  EXPECT_NEAR(rel3.y, -10, 1.5);
  EXPECT_EQ(s.Find(1)->bbox.size(), cv::Size(40, 60));
  // The child is drawn after (above) its parent.
  const std::vector<int> order = s.DrawOrder();
  ASSERT_EQ(order.size(), 2u);
  EXPECT_EQ(order[0], 1);
  EXPECT_EQ(order[1], 2);
  EXPECT_EQ(s.ComposeInstance().at<uint16_t>(cv::Point(s.Find(2)->centroid)), 2);
}

TEST(Perception, StackedObjectBecomesChildAndMovesWithContainer) {
  SynthScene sc = DefaultBoxScene();
  sc.objects = {Cup({780, 200}), Apple({780, 200})};
  const ParsedScene s = Parse(sc);
  ASSERT_EQ(s.layers.size(), 2u);
  const Layer* cup = nullptr;
  const Layer* apple = nullptr;
  for (const Layer& l : s.layers) (l.name == "yellow_cup" ? cup : apple) = &l;
  ASSERT_TRUE(cup && apple);
  EXPECT_EQ(apple->parent, cup->id);
  EXPECT_EQ(s.root_order, std::vector<int>{cup->id});
  // Only the cup counts as outside: the apple travels with it.
  EXPECT_EQ(s.OutsideObjects(), std::vector<int>{cup->id});
  // Moving the cup into compartment 1 takes the apple along.
  Imagination im(s, nullptr, ValidityOptions{}, 1);
  const Action a{cup->id, 0, false, cv::Point(187, 212)};
  const ActionCheck c = im.Check(a);
  EXPECT_TRUE(c.valid()) << VerdictName(c.verdict) << " " << c.conflict_px;
  const ParsedScene after = im.Apply(a);
  EXPECT_NEAR(after.Find(apple->id)->centroid.x, 187, 2.0);
  EXPECT_NEAR(after.Find(apple->id)->centroid.y, 212, 2.0);
  EXPECT_TRUE(after.OutsideObjects().empty());
  EXPECT_EQ(after.ComposeInstance().at<uint16_t>(212, 187), apple->id);
}

TEST(Perception, BackgroundIsInpaintedAndBoxRegionFound) {
  SynthScene sc = EasyScene();
  SceneLabels labels;
  const View v = RenderSynthetic(sc, &labels);
  const ParsedScene s = OraclePerception(FlatPerception()).Parse(Obs(v, &labels));
  EXPECT_EQ(s.box_name, "box_a");
  EXPECT_EQ(s.layers.size(), 3u);
  // Where the apple was, the background is table colour and has no affordance.
  const cv::Vec3b bg = s.background.at<cv::Vec3b>(180, 620);
  EXPECT_NEAR(bg[0], 190, 3);
  EXPECT_NEAR(bg[1], 200, 3);
  EXPECT_NEAR(bg[2], 205, 3);
  EXPECT_EQ(s.background_affordance.at<uchar>(180, 620), 0);
  EXPECT_EQ(s.box_region.at<uchar>(300, 300), 255);
  EXPECT_EQ(s.box_region.at<uchar>(300, 700), 0);
  EXPECT_EQ(s.OutsideObjects().size(), 3u);
  for (const Layer& l : s.layers) EXPECT_FALSE(l.inside_box);
  // An empty-scene render, when supplied, is the background as is.
  SynthScene empty = sc;
  empty.objects.clear();
  PerceptionOptions o = FlatPerception();
  o.empty_background = RenderSynthetic(empty, nullptr).rgb;
  const ParsedScene e = OraclePerception(o).Parse(Obs(v, &labels));
  EXPECT_EQ(cv::norm(e.background, o.empty_background, cv::NORM_INF), 0);
}

TEST(Perception, CompletionUsesAmodalExtentAndDictionary) {
  const PoseDictionary dict = TestDictionary();
  SynthScene sc = DefaultBoxScene();
  // The cuboid lies partly under the plate.
  sc.objects = {Cuboid({700, 500}, 0), Plate({800, 500})};
  SceneLabels labels;
  const View v = RenderSynthetic(sc, &labels);
  const int cuboid_id = labels.FindByName("blue_cuboid")->id;
  const int amodal_px = cv::countNonZero(v.amodal.at(cuboid_id));
  const int visible_px = cv::countNonZero(v.instance == cuboid_id);
  ASSERT_LT(visible_px, amodal_px - 500);

  PerceptionOptions on = FlatPerception();
  on.dictionary = &dict;
  const ParsedScene with = OraclePerception(on).Parse(Obs(v, &labels));
  const Layer* c = with.Find(cuboid_id);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(cv::countNonZero(c->rendered.mask), amodal_px);
  // Hidden pixels get the cuboid's colour from the dictionary.
  const cv::Vec3b hidden = c->rendered.rgb.at<cv::Vec3b>(c->bbox.height / 2, c->bbox.width - 5);
  EXPECT_NEAR(hidden[0], 180, 10);
  EXPECT_NEAR(hidden[2], 20, 10);

  PerceptionOptions off = FlatPerception();
  off.completion = false;
  const ParsedScene without = OraclePerception(off).Parse(Obs(v, &labels));
  EXPECT_EQ(cv::countNonZero(without.Find(cuboid_id)->rendered.mask), visible_px);
}

}  // namespace
}  // namespace simip::planner
