#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/errors.h"
#include "sim/spec/packability.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {
namespace {

const std::string kRoot = SIMIP_SOURCE_DIR;
const std::string kBad = kRoot + "/tests/data/scenes/";

const AssetCatalogue& Cat() { return AssetCatalogue::Default(); }

std::string LoadError(const std::string& path) {
  try {
    LoadScene(path, Cat());
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

struct BadCase {
  const char* file;      // under tests/data/scenes/, without .json
  const char* expected;  // text after tests/data/scenes/ in the message
};

class BadScene : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScene, IsRejectedWithFileLineFieldWhat) {
  const BadCase& c = GetParam();
  const std::string msg = LoadError(kBad + c.file + ".json");
  EXPECT_NE(msg.find(kBad + c.expected), std::string::npos)
      << "message:  " << msg << "\nexpected: " << kBad + c.expected;
}

// clang-format off
const BadCase kBadCases[] = {
    {"unknown_key_top", "unknown_key_top.json:7: colour: unknown key"},
    {"unknown_key_object", "unknown_key_object.json:6: objects[1].size: unknown key"},
    {"unknown_key_box", "unknown_key_box.json:3: box.z: unknown key"},
    {"unknown_key_expect", "unknown_key_expect.json:7: expect.steps: unknown key"},
    {"bad_known_failure", "bad_known_failure.json:8: expect.known_failure: expected a failure class (planning, physics:<reason>, judge:<why>, perception), got \"tipped\""},
    {"unknown_asset", "unknown_asset.json:6: objects[1].asset: unknown asset \"green_apple\""},
    {"unknown_box_asset", "unknown_box_asset.json:3: box.asset: unknown asset \"box_z\""},
    {"box_as_object", "box_as_object.json:6: objects[1].asset: \"box_b\" is a box"},
    {"object_as_box", "object_as_box.json:3: box.asset: \"yellow_cup\" is an object, not a box"},
    {"duplicate_name", "duplicate_name.json:6: objects[1].name: duplicate name \"yellow_cup\" (also objects[0])"},
    {"empty_name", "empty_name.json:5: objects[0].name: must not be empty"},
    {"overlap_objects", "overlap_objects.json:6: objects[1]: overlaps objects[0] (\"yellow_cup\")"},
    {"too_close", "too_close.json:6: objects[1]: overlaps objects[0] (\"yellow_cup\") (or is closer than 2.0 mm"},
    {"overlap_cuboids", "overlap_cuboids.json:6: objects[1]: overlaps objects[0] (\"blue_cuboid\")"},
    {"overlap_box", "overlap_box.json:5: objects[0]: overlaps the box \"box_a\""},
    {"off_table_object", "off_table_object.json:6: objects[1]: footprint leaves the table"},
    {"off_table_box", "off_table_box.json:3: box: the box's footprint leaves the table"},
    {"off_table_rotated", "off_table_rotated.json:5: objects[0]: footprint leaves the table"},
    {"huge_number", "huge_number.json:6: objects[1].x: 1e+06 is outside [-10, 10]"},
    {"number_overflow", "number_overflow.json:6: json: number out of range: 1e999"},
    {"yaw_out_of_range", "yaw_out_of_range.json:3: box.yaw_deg: 5000 is outside [-3600, 3600]"},
    {"wrong_type", "wrong_type.json:6: objects[1].x: expected a number, got a string"},
    {"null_number", "null_number.json:6: objects[1].x: expected a number, got a null"},
    {"in_missing_target", "in_missing_target.json:6: objects[1].in: no object named \"blue_cup\""},
    {"in_self", "in_self.json:5: objects[0].in: an object cannot be in itself"},
    {"in_cycle", "in_cycle.json:5: objects[0].in: objects are inside each other in a cycle: \"yellow_cup\" -> \"black_can\" -> \"yellow_cup\""},
    {"in_and_xy", "in_and_xy.json:6: objects[1].in: cannot be combined with x/y"},
    {"no_in_no_xy", "no_in_no_xy.json:6: objects[1]: needs either x and y or in"},
    {"x_without_y", "x_without_y.json:6: objects[1].y: missing (x and y go together)"},
    {"vertical_without_pose", "vertical_without_pose.json:5: objects[0].lying: \"yellow_cup\" has no vertical pose"},
    {"bad_lying", "bad_lying.json:5: objects[0].lying: expected \"horizontal\" or \"vertical\", got \"sideways\""},
    {"in_not_container", "in_not_container.json:6: objects[1].in: objects[0] (\"blue_plate\") is a plate, not a container"},
    {"in_container_too_small", "in_container_too_small.json:6: objects[1].in: \"black_can\" (footprint radius 50.0 mm) does not fit in objects[0] (\"yellow_cup\") (inner radius 37.0 mm"},
    {"in_compartment_too_small", "in_compartment_too_small.json:5: objects[0].in: \"blue_bowl\" (140.0 x 140.0 mm) does not fit in box_a/compartment_1 (116.0 x 170.0 mm)"},
    {"in_compartment_needs_flip", "in_compartment_needs_flip.json:5: objects[0].in: \"blue_cuboid\" (160.0 x 50.0 mm) does not fit in box_b/compartment_3"},
    {"in_unknown_compartment", "in_unknown_compartment.json:5: objects[0].in: \"box_a\" has no compartment \"compartment_9\""},
    {"in_wrong_box", "in_wrong_box.json:5: objects[0].in: no box \"box_b\" in this scene (the box is \"box_a\")"},
    {"two_in_one_compartment", "two_in_one_compartment.json:6: objects[1].in: box_a/compartment_4 already holds objects[0] (\"red_apple\")"},
    {"two_in_one_container", "two_in_one_container.json:7: objects[2].in: objects[0] (\"black_can\") already holds objects[1] (\"red_apple\")"},
    {"wrong_format", "wrong_format.json:2: format: expected \"simip-scene/1\", got \"simip-scene/2\""},
    {"bad_plan_status", "bad_plan_status.json:7: expect.plan_status: expected solved, already_packed, no_valid_action or timeout, got \"done\""},
    {"min_over_max", "min_over_max.json:7: expect.min_steps: min_steps 3 exceeds max_steps 1"},
    {"fractional_steps", "fractional_steps.json:7: expect.max_steps: expected an integer, got 1.5"},
    {"objects_not_array", "objects_not_array.json:4: objects: expected an array, got an object"},
    {"object_not_object", "object_not_object.json:5: objects[0]: expected an object, got a number"},
    {"missing_keys", "missing_keys.json:1: box: missing"},
    {"malformed", "malformed.json:4: json: expected a quoted key"},
    {"trailing_comma", "trailing_comma.json:3: json: unexpected character ']'"},
    {"duplicate_key", "duplicate_key.json:3: json: duplicate key \"format\""},
    {"empty", "empty.json: file is empty"},
    {"bad_utf8_name", "bad_utf8_name.json:5: objects[0].name: not valid UTF-8"},
    {"bad_utf8_description", "bad_utf8_description.json:3: description: not valid UTF-8"},
    {"not_object", "not_object.json:1: document: expected an object, got an array"}
};
// clang-format on

INSTANTIATE_TEST_SUITE_P(Files, BadScene, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& p) {
                           return std::string(p.param.file);
                         });

TEST(SceneLoad, OneAssetMayAppearManyTimesUnderDistinctNames) {
  const SceneSpec s = LoadScene(kBad + "same_asset_twice_ok.json", Cat());
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].asset, s.objects[1].asset);
  EXPECT_NE(s.objects[0].name, s.objects[1].name);
}

TEST(SceneLoad, CollectsEveryProblem) {
  const std::string msg = LoadError(kBad + "two_problems.json");
  EXPECT_NE(msg.find(kBad + "two_problems.json:5: objects[0].asset: unknown asset"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find(kBad + "two_problems.json:6: objects[1].colour: unknown key"),
            std::string::npos)
      << msg;
}

TEST(SceneLoad, MissingFile) {
  EXPECT_EQ(LoadError(kBad + "no_such_scene.json"), kBad + "no_such_scene.json: no such file");
}

TEST(SceneLoad, Directory) {
  EXPECT_EQ(LoadError(kBad.substr(0, kBad.size() - 1)),
            kBad.substr(0, kBad.size() - 1) + ": is a directory, not a file");
}

TEST(SceneLoad, UnreadableFile) {
  const std::string path = ::testing::TempDir() + "/simip_unreadable_scene.json";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("{}", f);
    std::fclose(f);
  }
  std::filesystem::permissions(path, std::filesystem::perms::none);
  FILE* probe = std::fopen(path.c_str(), "r");
  if (probe) {  // running as root: permissions do not apply
    std::fclose(probe);
    std::filesystem::remove(path);
    GTEST_SKIP() << "permissions are not enforced for this user";
  }
  const std::string msg = LoadError(path);
  std::filesystem::remove(path);
  EXPECT_NE(msg.find(path + ": cannot be read"), std::string::npos) << msg;
}

TEST(SceneParse, ErrorsNameTheGivenFile) {
  try {
    ParseScene("{\"format\": \"simip-scene/1\",\n\"box\": 3}", "mem.json", Cat());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mem.json:2: box: expected an object, got a number"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("mem.json:1: objects: missing"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseScene("", "mem.json", Cat()), InputError);
  EXPECT_THROW(ParseScene("\x01\xff", "mem.json", Cat()), InputError);
}

TEST(SceneLoad, DesignExampleLoadsAsWritten) {
  const SceneSpec s = LoadScene(kRoot + "/scenes/design_example.json", Cat());
  EXPECT_EQ(s.box.asset, "box_a");
  EXPECT_DOUBLE_EQ(s.box.x, -0.22);
  EXPECT_DOUBLE_EQ(s.box.y, 0.05);
  ASSERT_EQ(s.objects.size(), 4u);
  EXPECT_EQ(s.objects[0].name, "yellow_cup");
  EXPECT_EQ(s.objects[0].line, 5);
  EXPECT_TRUE(s.objects[0].placed_xy);
  EXPECT_DOUBLE_EQ(s.objects[0].x, 0.15);
  EXPECT_FALSE(s.objects[1].placed_xy);
  EXPECT_EQ(s.objects[1].in, "yellow_cup");
  EXPECT_DOUBLE_EQ(s.objects[2].yaw_deg, 30);
  EXPECT_FALSE(s.objects[2].vertical);
  EXPECT_EQ(s.objects[3].in, "box_a/compartment_2");
  ASSERT_TRUE(s.has_expect);
  EXPECT_EQ(s.expect.plan_status, "solved");
  EXPECT_EQ(s.expect.max_steps, 3);
  EXPECT_EQ(s.expect.executed_success, true);
  EXPECT_FALSE(s.expect.min_steps.has_value());
  EXPECT_EQ(s.FindObject("red_apple"), &s.objects[1]);
  EXPECT_EQ(s.FindObject("nothing"), nullptr);
}

TEST(SceneLoad, NameDefaultsToAsset) {
  const SceneSpec s = ParseScene(
      R"({"format": "simip-scene/1", "box": {"asset": "box_b", "x": -0.25, "y": 0},
          "objects": [{"asset": "blue_cuboid", "x": 0.2, "y": 0, "lying": "vertical"}]})",
      "mem.json", Cat());
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].name, "blue_cuboid");
  EXPECT_TRUE(s.objects[0].vertical);
  EXPECT_FALSE(s.has_expect);
  EXPECT_DOUBLE_EQ(s.box.yaw_deg, 0);
}

std::vector<std::string> SceneFiles() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(kRoot + "/scenes")) {
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(Scenes, AtLeastFourteen) { EXPECT_GE(SceneFiles().size(), 14u); }

TEST(Scenes, EveryFileLoadsAndRoundTrips) {
  for (const std::string& f : SceneFiles()) {
    SCOPED_TRACE(f);
    SceneSpec s;
    ASSERT_NO_THROW(s = LoadScene(f, Cat()));
    const Json dumped = SceneToJson(s);
    const SceneSpec again = ParseScene(dumped.dump(2), "roundtrip.json", Cat());
    EXPECT_EQ(SceneToJson(again), dumped);
    EXPECT_EQ(again.description, s.description);
    ASSERT_EQ(again.objects.size(), s.objects.size());
    for (size_t i = 0; i < s.objects.size(); ++i) {
      EXPECT_EQ(again.objects[i].name, s.objects[i].name);
      EXPECT_EQ(again.objects[i].in, s.objects[i].in);
      EXPECT_EQ(again.objects[i].x, s.objects[i].x);
      EXPECT_EQ(again.objects[i].vertical, s.objects[i].vertical);
    }
  }
}

TEST(Scenes, ExpectationsAgreeWithTheEstimate) {
  for (const std::string& f : SceneFiles()) {
    SCOPED_TRACE(f);
    const SceneSpec s = LoadScene(f, Cat());
    ASSERT_TRUE(s.has_expect);
    ASSERT_TRUE(s.expect.plan_status.has_value());
    EXPECT_FALSE(s.description.empty() && f.find("design_example") == std::string::npos);
    const bool packable = CheckPackable(s, Cat()).packable;
    if (*s.expect.plan_status == "no_valid_action") {
      EXPECT_FALSE(packable);
      EXPECT_EQ(s.expect.executed_success, false);
    } else {
      EXPECT_TRUE(packable);
    }
    if (*s.expect.plan_status == "already_packed") {
      EXPECT_EQ(s.expect.max_steps, 0);
    }
  }
}

TEST(Scenes, HandWrittenScenesLeaveRoom) {
  // Objects at least 3 cm apart (and from the box), inside |x| <= 0.47 m, |y| <= 0.34 m.
  for (const std::string& f : SceneFiles()) {
    SCOPED_TRACE(f);
    const SceneSpec s = LoadScene(f, Cat());
    std::vector<Footprint> fps = {
        FootprintOf(Cat().Get(s.box.asset), s.box.x, s.box.y, s.box.yaw_deg, false)};
    for (const auto& o : s.objects) {
      if (!o.placed_xy) continue;
      const Footprint fp = FootprintOf(Cat().Get(o.asset), o.x, o.y, o.yaw_deg, o.vertical);
      const Eigen::Vector2d h = fp.AabbHalf();
      EXPECT_LE(std::abs(o.x) + h.x(), 0.47 + 1e-9) << o.name;
      EXPECT_LE(std::abs(o.y) + h.y(), 0.34 + 1e-9) << o.name;
      for (const auto& g : fps) EXPECT_TRUE(FootprintsClear(fp, g, 0.03)) << o.name;
      fps.push_back(fp);
    }
  }
}

TEST(Scenes, PlacementOrderPutsTargetsFirst) {
  const SceneSpec s = ParseScene(
      R"({"format": "simip-scene/1", "box": {"asset": "box_a", "x": -0.25, "y": 0},
          "objects": [{"asset": "red_apple", "in": "yellow_cup"},
                      {"asset": "yellow_cup", "in": "black_can"},
                      {"asset": "blue_cuboid", "in": "box_a/compartment_3"},
                      {"asset": "black_can", "x": 0.2, "y": 0.1}]})",
      "mem.json", Cat());
  const auto order = s.PlacementOrder();
  ASSERT_EQ(order.size(), 4u);
  auto pos = [&](const std::string& name) {
    for (size_t i = 0; i < order.size(); ++i) {
      if (order[i]->name == name) return i;
    }
    return order.size();
  };
  EXPECT_LT(pos("black_can"), pos("yellow_cup"));
  EXPECT_LT(pos("yellow_cup"), pos("red_apple"));
  EXPECT_LT(pos("blue_cuboid"), order.size());
}

TEST(Footprints, CircleRectangleAndSat) {
  Footprint a;
  a.round = true;
  a.radius = 0.05;
  Footprint b = a;
  b.center = {0.103, 0};
  EXPECT_TRUE(FootprintsClear(a, b, 0.002));
  EXPECT_FALSE(FootprintsClear(a, b, 0.004));
  Footprint r;
  r.half = {0.08, 0.025};
  r.center = {0, 0.1};
  EXPECT_TRUE(FootprintsClear(a, r, 0.02));
  r.yaw_rad = M_PI / 2;  // now 0.08 along y: reaches down to y = 0.02, inside the circle
  EXPECT_FALSE(FootprintsClear(a, r, 0.002));
  Footprint r2;
  r2.half = {0.08, 0.025};
  r2.center = {0.06, 0.1};
  r2.yaw_rad = M_PI / 4;
  EXPECT_FALSE(FootprintsClear(r, r2, 0.002));
  r2.center = {0.2, 0.1};
  EXPECT_TRUE(FootprintsClear(r, r2, 0.002));
  EXPECT_TRUE(FootprintOnTable(r2));
  r2.center = {0.45, 0.1};
  EXPECT_FALSE(FootprintOnTable(r2));
}

SceneSpec Parse(const std::string& objects, const std::string& box = "box_a") {
  return ParseScene(R"({"format": "simip-scene/1", "box": {"asset": ")" + box +
                        R"(", "x": -0.25, "y": 0}, "objects": [)" + objects + "]}",
                    "mem.json", Cat());
}

TEST(EstimatePackable, EmptyAndPackedScenes) {
  EXPECT_TRUE(EstimatePackable(Parse(""), Cat()));
  EXPECT_TRUE(
      EstimatePackable(Parse(R"({"asset": "blue_bowl", "in": "box_a/compartment_2"})"), Cat()));
}

TEST(EstimatePackable, PlateFitsOneCompartmentOfBoxAAndOfBoxB) {
  // 160 mm plus the planner's clearance: box_a's 186 × 170 and box_b's 220 × 172 mm
  // compartments; box_c's widest is 154 mm.
  const std::string plate = R"({"asset": "blue_plate", "x": 0.25, "y": 0})";
  EXPECT_TRUE(EstimatePackable(Parse(plate, "box_b"), Cat()));
  EXPECT_FALSE(EstimatePackable(Parse(plate, "box_c"), Cat()));
  EXPECT_TRUE(EstimatePackable(Parse(plate, "box_a"), Cat()));
  EXPECT_FALSE(EstimatePackable(
      Parse(plate + R"(, {"asset": "blue_bowl", "in": "box_a/compartment_2"})", "box_a"), Cat()));
}

TEST(EstimatePackable, BowlNeedsTheOneLargeCompartmentOfBoxA) {
  // box_a's only compartment that takes the bowl is compartment_2.
  EXPECT_TRUE(EstimatePackable(Parse(R"({"asset": "blue_bowl", "x": 0.25, "y": 0})"), Cat()));
  EXPECT_FALSE(EstimatePackable(Parse(R"({"asset": "blue_bowl", "x": 0.25, "y": 0},
                                         {"asset": "red_apple", "in": "box_a/compartment_2"})"),
                                Cat()));
}

TEST(EstimatePackable, RotationAndFlipCount) {
  // All but compartment_3 (70 x 170 mm) full: the green cuboid fits after a 90° turn.
  const std::string full_but_3 =
      R"({"asset": "black_can", "in": "box_a/compartment_1"},
         {"asset": "blue_bowl", "in": "box_a/compartment_2"},
         {"asset": "yellow_cup", "in": "box_a/compartment_4"},
         {"asset": "blue_cup", "in": "box_a/compartment_5"},
         {"asset": "red_apple", "in": "box_a/compartment_6"},)";
  EXPECT_TRUE(EstimatePackable(
      Parse(full_but_3 + R"({"asset": "green_cuboid", "x": 0.25, "y": 0})"), Cat()));
  // The plate fits none of those.
  EXPECT_FALSE(
      EstimatePackable(Parse(full_but_3 + R"({"asset": "blue_plate", "x": 0.25, "y": 0})"), Cat()));
  // box_b with both large compartments full: the blue cuboid only fits standing up.
  EXPECT_TRUE(EstimatePackable(Parse(R"({"asset": "blue_bowl", "in": "box_b/compartment_1"},
                                        {"asset": "black_can", "in": "box_b/compartment_2"},
                                        {"asset": "blue_cuboid", "x": 0.25, "y": 0})",
                                     "box_b"),
                               Cat()));
}

TEST(EstimatePackable, Stacking) {
  // box_c full; the apple can only go into the cup on the table, the cup with it into the can.
  const std::string full =
      R"({"asset": "blue_cuboid", "in": "box_c/compartment_1"},
         {"asset": "green_cuboid", "in": "box_c/compartment_2"},
         {"asset": "blue_bowl", "in": "box_c/compartment_3"},
         {"asset": "black_can", "in": "box_c/compartment_4"},
         {"asset": "yellow_cup", "in": "box_c/compartment_5"},)";
  EXPECT_TRUE(EstimatePackable(Parse(full + R"({"asset": "blue_cup", "x": 0.25, "y": 0},
                      {"asset": "red_apple", "x": 0.25, "y": 0.2})",
                                     "box_c"),
                               Cat()));
  // Two apples' worth of objects but one free container: the plate cannot be stacked.
  EXPECT_FALSE(EstimatePackable(
      Parse(full + R"({"asset": "blue_plate", "x": 0.25, "y": 0})", "box_c"), Cat()));
  // Nothing stacks into a container that is already holding something.
  EXPECT_FALSE(EstimatePackable(Parse(R"({"asset": "blue_cuboid", "in": "box_c/compartment_1"},
               {"asset": "green_cuboid", "in": "box_c/compartment_2"},
               {"asset": "blue_bowl", "in": "box_c/compartment_3"},
               {"asset": "black_can", "in": "box_c/compartment_4"},
               {"asset": "blue_cup", "in": "black_can"},
               {"asset": "red_apple", "in": "blue_cup"},
               {"asset": "yellow_cup", "x": 0.25, "y": 0},
               {"asset": "blue_plate", "x": 0.25, "y": 0.2})",
                                      "box_c"),
                                Cat()));
}

}  // namespace
}  // namespace simip::sim
