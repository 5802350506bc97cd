#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <tuple>

#include "planner/plan_output.h"
#include "test_util.h"

#ifndef SIMIP_SOURCE_DIR
#error "SIMIP_SOURCE_DIR must be defined"
#endif

namespace simip::planner {
namespace {

using namespace testing;

Plan HardPlan(const PoseDictionary* dict, View* view) {
  SceneLabels labels;
  *view = RenderSynthetic(HardScene(), &labels);
  PerceptionOptions po = FlatPerception();
  po.dictionary = dict;
  PlannerOptions opt;
  opt.method = SearchMethod::kBestFirst;
  return PlanView(Obs(*view, &labels), OraclePerception(po), dict, opt);
}

std::set<std::string> Keys(const Json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

TEST(PlanOutput, JsonHasExactlyTheDesignKeys) {
  const PoseDictionary dict = TestDictionary();
  View v;
  const Plan p = HardPlan(&dict, &v);
  ASSERT_EQ(p.status, PlanStatus::kSolved);
  const Json j = PlanToJson(p);
  EXPECT_EQ(Keys(j),
            (std::set<std::string>{"format", "status", "method", "perception", "completion", "seed",
                                   "objects_outside", "steps", "timing_ms"}));
  EXPECT_EQ(j["method"], "best-first");
  EXPECT_EQ(j["perception"], "oracle");
  EXPECT_EQ(Keys(j["timing_ms"]), (std::set<std::string>{"perception", "search", "total"}));
  ASSERT_EQ(j["steps"].size(), 5u);
  EXPECT_EQ(j["format"], "simip-plan/2");
  for (const Json& s : j["steps"]) {
    std::set<std::string> keys = {
        "action",       "object",           "class",       "rotate_deg",
        "flip",         "target",           "grasp_bbox",  "place_bbox",
        "place_px",     "place_world",      "grasp_world", "place_gripper_world",
        "object_world", "release_height_m", "conflict_px", "conflict_rule",
        "threshold_px", "verdict",          "image"};
    if (s["flip"].get<bool>()) keys.insert("flip_axis");
    EXPECT_EQ(Keys(s), keys);
    EXPECT_EQ(s["place_gripper_world"].size(), 3u);
    EXPECT_EQ(s["place_world"].size(), 3u);
    EXPECT_EQ(s["grasp_bbox"].size(), 4u);
    // Places are inside the box, which lies at x < 0 in the world (left half of the image).
    EXPECT_LT(s["place_world"][0].get<double>(), 0.0);
  }
  EXPECT_EQ(j["steps"][0]["image"], "step_01.png");
}

TEST(PlanOutput, TextFollowsAlgorithmOne) {
  const PoseDictionary dict = TestDictionary();
  View v;
  const Plan p = HardPlan(&dict, &v);
  const std::string t = PlanToText(p);
  EXPECT_NE(t.find("Grasp(\"cup\", Bbox(\"yellow_cup\", \"image_"), std::string::npos) << t;
  EXPECT_NE(t.find("Place_at(\"compartment\", Bbox(\"compartment_"), std::string::npos) << t;
  EXPECT_NE(t.find("Grasp(\"plate\", Bbox(\"blue_plate\", \"image_1\"))"), std::string::npos) << t;
  EXPECT_NE(t.find("Step 1: pick up"), std::string::npos) << t;
  EXPECT_NE(t.find(" mm"), std::string::npos);
  EXPECT_NE(t.find("Status: solved"), std::string::npos);
}

TEST(PlanOutput, RotationAndFlipLines) {
  const PoseDictionary dict = TestDictionary();
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(295, 305, 80, 165), cv::Rect(90, 130, 60, 60)};
  sc.objects = {Cuboid({700, 500}, 0)};
  SceneLabels labels;
  const View v = RenderSynthetic(sc, &labels);
  PerceptionOptions po = FlatPerception();
  po.dictionary = &dict;
  PlannerOptions opt;
  opt.allow_flip = false;
  const Plan p = PlanView(Obs(v, &labels), OraclePerception(po), &dict, opt);
  ASSERT_EQ(p.status, PlanStatus::kSolved);
  const std::string t = PlanToText(p);
  EXPECT_NE(t.find("Rotate(\"blue_cuboid\", " +
                   std::to_string(static_cast<int>(p.steps[0].rotate_deg)) + ")"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("rotate it by"), std::string::npos) << t;
  EXPECT_NE(p.steps[0].rotate_deg, 0);
  // Only the small square compartment: a flip is needed.
  sc.floors = {cv::Rect(90, 130, 60, 60)};
  const View v2 = RenderSynthetic(sc, &labels);
  opt.allow_flip = true;
  const Plan p2 = PlanView(Obs(v2, &labels), OraclePerception(po), &dict, opt);
  ASSERT_EQ(p2.status, PlanStatus::kSolved);
  EXPECT_NE(PlanToText(p2).find("Flip(\"blue_cuboid\")"), std::string::npos) << PlanToText(p2);
  EXPECT_TRUE(p2.steps[0].flip);
}

TEST(PlanOutput, WritesAllFiles) {
  const PoseDictionary dict = TestDictionary();
  View v;
  const Plan p = HardPlan(&dict, &v);
  const auto dir =
      std::filesystem::temp_directory_path() / ("simip_plan_out_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  WritePlanOutputs(dir.string(), p, v.rgb);
  for (const char* f : {"plan.json", "plan.txt", "step_00.png", "step_01.png", "step_05.png",
                        "tree.png", "parse.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  // parse.png: the first scene, each compartment tinted its own colour.
  const cv::Mat parse = cv::imread((dir / "parse.png").string());
  ASSERT_EQ(parse.size(), v.rgb.size());
  const ParsedScene& s = *p.scenes.front();
  std::set<std::tuple<int, int, int>> tints;
  for (int k = 1; k <= 2; ++k) {
    const cv::Mat in = s.part == k;
    ASSERT_GT(cv::countNonZero(in), 0) << k;
    cv::Mat inner;
    cv::erode(in, inner, cv::Mat(), cv::Point(-1, -1), 12);  // away from labels and outlines
    const cv::Scalar m = cv::mean(parse, inner);
    tints.insert({static_cast<int>(m[0]), static_cast<int>(m[1]), static_cast<int>(m[2])});
  }
  EXPECT_EQ(tints.size(), 2u);
  const cv::Mat s0 = cv::imread((dir / "step_00.png").string());
  EXPECT_EQ(cv::norm(s0, v.rgb, cv::NORM_INF), 0);
  const cv::Mat tree = cv::imread((dir / "tree.png").string());
  EXPECT_GT(tree.cols, 5 * 192);
  // No temporary files left behind.
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
  // The imagined masks of every step are kept for comparison with physics.
  for (size_t k = 0; k < p.scenes.size(); ++k) {
    EXPECT_EQ(ImaginedInstance(p, k).type(), CV_16UC1);
  }
  // After step k the moved object's whole mask sits where the step placed it.
  for (size_t k = 1; k < p.scenes.size(); ++k) {
    const PlanStep& st = p.steps[k - 1];
    const auto masks = ImaginedMasks(p, k);
    ASSERT_TRUE(masks.count(st.object));
    EXPECT_EQ(cv::boundingRect(masks.at(st.object)), st.placed_bbox) << st.object;
  }
}

TEST(Wall, PlannerIncludesNoSimBulletOrOsmesaHeader) {
  const std::filesystem::path root = std::filesystem::path(SIMIP_SOURCE_DIR) / "planner";
  ASSERT_TRUE(std::filesystem::exists(root)) << root;
  // The path of an #include line, or "" if the line is no include.
  auto included = [](const std::string& line) -> std::string {
    const size_t hash = line.find_first_not_of(" \t");
    if (hash == std::string::npos || line[hash] != '#') return "";
    const size_t inc = line.find("include", hash);
    if (inc == std::string::npos) return "";
    const size_t open = line.find_first_of("<\"", inc);
    if (open == std::string::npos) return "";
    const size_t close = line.find_first_of(">\"", open + 1);
    return line.substr(open + 1, close == std::string::npos ? std::string::npos : close - open - 1);
  };
  auto forbidden = [](const std::string& path) {
    if (path.rfind("sim/", 0) == 0) return true;
    for (const char* bad : {"Bullet", "bullet", "LinearMath/", "btBulletDynamicsCommon",
                            "btBulletCollisionCommon", "osmesa", "OSMesa", "GL/"}) {
      if (path.find(bad) != std::string::npos) return true;
    }
    return path.rfind("bt", 0) == 0 && path.size() > 2 && std::isupper(path[2]);
  };
  EXPECT_TRUE(forbidden("sim/world.h"));
  EXPECT_TRUE(forbidden("btBulletDynamicsCommon.h"));
  EXPECT_TRUE(forbidden("GL/osmesa.h"));
  EXPECT_FALSE(forbidden("core/view.h"));
  EXPECT_EQ(included("#include \"sim/render/renderer.h\""), "sim/render/renderer.h");
  EXPECT_EQ(included("  #  include <GL/osmesa.h>"), "GL/osmesa.h");
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext != ".h" && ext != ".cc" && ext != ".hpp" && ext != ".cpp" && ext != ".txt") continue;
    ++files;
    std::ifstream in(e.path());
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      EXPECT_FALSE(forbidden(included(line))) << e.path() << ":" << n << ": " << line;
      if (ext == ".txt") {
        EXPECT_EQ(line.find("simip::sim"), std::string::npos) << e.path() << ":" << n;
        EXPECT_EQ(line.find("Bullet"), std::string::npos) << e.path() << ":" << n;
        EXPECT_EQ(line.find("OSMESA"), std::string::npos) << e.path() << ":" << n;
      }
    }
  }
  EXPECT_GT(files, 5);
}

}  // namespace
}  // namespace simip::planner
