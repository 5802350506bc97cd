#include "sim/spec/asset.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "core/errors.h"
#include "core/labels.h"
#include "core/view.h"

namespace simip::sim {
namespace {

const std::string kData = std::string(SIMIP_SOURCE_DIR) + "/tests/data/assets/";

TEST(AssetCatalogue, DefaultLoadsElevenAssets) {
  const AssetCatalogue& cat = AssetCatalogue::Default();
  EXPECT_EQ(cat.all().size(), 11u);
  EXPECT_EQ(cat.BoxNames(), (std::vector<std::string>{"box_a", "box_b", "box_c"}));
  EXPECT_EQ(cat.ObjectNames().size(), 8u);
  EXPECT_EQ(&cat, &AssetCatalogue::Default());
  EXPECT_THROW(cat.Get("nope"), std::out_of_range);
  EXPECT_EQ(cat.Find("nope"), nullptr);
}

TEST(AssetDef, CupIsAContainer) {
  const AssetDef& cup = AssetCatalogue::Default().Get("yellow_cup");
  EXPECT_EQ(cup.cls, ObjectClass::kCup);
  EXPECT_EQ(cup.shape, ShapeKind::kTube);
  EXPECT_TRUE(cup.is_container());
  EXPECT_TRUE(cup.round());
  EXPECT_NEAR(cup.radius, 0.040, 1e-12);
  EXPECT_NEAR(cup.inner_radius(), 0.037, 1e-12);
  EXPECT_NEAR(cup.RestingHeight(false), 0.095, 1e-12);
  EXPECT_NEAR(cup.FootprintRadius(false), 0.040, 1e-12);
  EXPECT_EQ(cup.affordances.top, kGrasp | kObstruct);
  EXPECT_EQ(cup.affordances.inside, kHole);
  EXPECT_FALSE(cup.has_vertical);
  EXPECT_NEAR(cup.color.x(), 0.92f, 1e-6);
}

TEST(AssetDef, SphereBoundsStartAtZero) {
  const AssetDef& apple = AssetCatalogue::Default().Get("red_apple");
  const Eigen::AlignedBox3d b = apple.LocalBounds();
  EXPECT_NEAR(b.min().z(), 0.0, 1e-12);
  EXPECT_NEAR(b.max().z(), 0.060, 1e-12);
  EXPECT_NEAR(b.min().x(), -0.030, 1e-12);
  EXPECT_NEAR(apple.RestingHeight(false), 0.060, 1e-12);
  EXPECT_NEAR(apple.rolling_friction, 0.01, 1e-12);
}

TEST(AssetDef, CuboidVerticalPose) {
  const AssetDef& c = AssetCatalogue::Default().Get("blue_cuboid");
  ASSERT_TRUE(c.has_vertical);
  EXPECT_EQ(c.FootprintHalfExtents(false), Eigen::Vector2d(0.080, 0.025));
  EXPECT_TRUE(c.FootprintHalfExtents(true).isApprox(Eigen::Vector2d(0.020, 0.025), 1e-9));
  EXPECT_NEAR(c.RestingHeight(false), 0.040, 1e-12);
  EXPECT_NEAR(c.RestingHeight(true), 0.160, 1e-9);
  EXPECT_NEAR(c.FootprintRadius(true), std::hypot(0.020, 0.025), 1e-9);
  // The vertical pose puts the lowest point on z = 0 and centres the footprint.
  const Eigen::Isometry3d X = c.PoseOffset(true);
  Eigen::AlignedBox3d moved;
  const Eigen::AlignedBox3d b = c.LocalBounds();
  for (int i = 0; i < 8; ++i)
    moved.extend(X * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
  EXPECT_NEAR(moved.min().z(), 0.0, 1e-9);
  EXPECT_NEAR(moved.max().z(), 0.160, 1e-9);
  EXPECT_NEAR(moved.center().x(), 0.0, 1e-9);
  EXPECT_NEAR(moved.center().y(), 0.0, 1e-9);
  EXPECT_TRUE(c.PoseOffset(false).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(AssetDef, BoxACompartments) {
  const AssetDef& box = AssetCatalogue::Default().Get("box_a");
  ASSERT_TRUE(box.is_box());
  ASSERT_EQ(box.compartments.size(), 6u);
  EXPECT_NEAR(box.wall, 0.008, 1e-12);
  EXPECT_NEAR(box.bottom, 0.005, 1e-12);
  EXPECT_NEAR(box.divider, 0.006, 1e-12);
  EXPECT_NEAR(box.height, 0.070, 1e-12);
  const Compartment* c1 = box.FindCompartment("compartment_1");
  ASSERT_NE(c1, nullptr);
  EXPECT_TRUE(c1->min_m.isApprox(Eigen::Vector2d(-0.192, -0.142)));
  EXPECT_TRUE(c1->max_m.isApprox(Eigen::Vector2d(-0.076, 0.028)));
  const Compartment* c3 = box.FindCompartment("compartment_3");
  ASSERT_NE(c3, nullptr);
  EXPECT_NEAR(c3->max_m.x() - c3->min_m.x(), 0.070, 1e-12);
  EXPECT_NEAR(c3->max_m.x(), 0.192, 1e-12);
  const Compartment* c6 = box.FindCompartment("compartment_6");
  ASSERT_NE(c6, nullptr);
  EXPECT_NEAR(c6->max_m.y(), 0.142, 1e-12);
  EXPECT_NEAR(c6->max_m.x(), 0.192, 1e-12);
  EXPECT_EQ(box.FindCompartment("compartment_7"), nullptr);
  EXPECT_EQ(AssetCatalogue::Default().Get("box_b").compartments.size(), 5u);
  EXPECT_EQ(AssetCatalogue::Default().Get("box_c").compartments.size(), 5u);
}

std::string LoadError(const std::string& path) {
  try {
    LoadAsset(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

struct BadCase {
  const char* file;      // under tests/data/assets/, without .json
  const char* expected;  // text after tests/data/assets/ in the message
};

class BadAsset : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadAsset, IsRejectedWithFileLineFieldWhat) {
  const BadCase& c = GetParam();
  const std::string msg = LoadError(kData + c.file + ".json");
  EXPECT_NE(msg.find(kData + c.expected), std::string::npos)
      << "message:  " << msg << "\nexpected: " << kData + c.expected;
}

// clang-format off
const BadCase kBadCases[] = {
    {"unknown_key", "unknown_key.json:10: colour: unknown key"},
    {"unknown_shape_key", "unknown_shape_key.json:5: shape.height_mm: unknown key"},
    {"missing_mass", "missing_mass.json:1: mass_kg: missing"},
    {"bad_format", "bad_format.json:2: format: expected \"simip-asset/1\", got \"simip-asset/0\""},
    {"bad_class", "bad_class.json:4: class: \"Mug cup\" is not a class name"},
    {"name_mismatch", "name_mismatch.json:3: name: \"yellow_cup\" must equal the file name \"name_mismatch\""},
    {"bad_shape_type", "bad_shape_type.json:5: shape.type: unknown shape \"cone\""},
    {"wall_too_thick", "wall_too_thick.json:5: shape.wall_mm: wall 40.0 mm must be thinner than the radius 40.0 mm"},
    {"bottom_too_thick", "bottom_too_thick.json:5: shape.bottom_mm: bottom 95.0 mm must be lower than the height 95.0 mm"},
    {"size_too_small", "size_too_small.json:5: shape.size_mm: 0.5 is outside [1, 1000]"},
    {"radius_too_big", "radius_too_big.json:5: shape.radius_mm: 2000 is outside [1, 1000]"},
    {"mass_out_of_range", "mass_out_of_range.json:7: mass_kg: 80 is outside [0.001, 50]"},
    {"friction_out_of_range", "friction_out_of_range.json:8: friction: -0.1 is outside [0, 5]"},
    {"color_out_of_range", "color_out_of_range.json:6: color: 1.5 is outside [0, 1]"},
    {"color_too_short", "color_too_short.json:6: color: expected 3 numbers, got 2 items"},
    {"bad_affordance", "bad_affordance.json:9: affordances.top[1]: unknown affordance \"lift\""},
    {"affordance_not_string", "affordance_not_string.json:9: affordances.top[0]: expected a string"},
    {"unknown_surface", "unknown_surface.json:9: affordances.bottom: unknown key"},
    {"box_class_tube", "box_class_tube.json:4: class: class \"box\" needs shape type \"compartment_box\""},
    {"poses_on_tube", "poses_on_tube.json:10: poses: only box shapes (cuboids) and meshes have a vertical pose"},
    {"bad_pose_axis", "bad_pose_axis.json:10: poses.vertical.axis: expected \"x\" or \"y\", got \"w\""},
    {"box_widths_wrong", "box_widths_wrong.json:7: shape.rows[1].widths_mm: widths plus dividers are 372.0 mm but the inside is 384.0 mm wide"},
    {"box_depths_wrong", "box_depths_wrong.json:6: shape.rows: row depths plus dividers are 274.0 mm but the inside is 284.0 mm deep"},
    {"box_too_few", "box_too_few.json:6: shape.rows: 3 compartments; a box has 4 to 6"},
    {"box_too_many", "box_too_many.json:6: shape.rows: 7 compartments; a box has 4 to 6"},
    {"box_walls_too_thick", "box_walls_too_thick.json:5: shape.wall_mm: walls leave no inside"},
    {"box_row_unknown_key", "box_row_unknown_key.json:6: shape.rows[0].height_mm: unknown key"},
    {"box_width_not_number", "box_width_not_number.json:6: shape.rows[0].widths_mm[1]: expected a number"},
    {"compartment_box_not_box", "compartment_box_not_box.json:4: class: shape \"compartment_box\" needs class \"box\""},
    {"empty", "empty.json: file is empty"},
    {"malformed", "malformed.json:3: json: expected ',' or '}' in an object"},
    {"not_object", "not_object.json:1: document: expected an object, got a string"}
};
// clang-format on

INSTANTIATE_TEST_SUITE_P(Files, BadAsset, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& p) {
                           return std::string(p.param.file);
                         });

TEST(AssetLoad, GoodTestAssetsLoad) {
  const AssetDef cup = LoadAsset(kData + "good_cup.json");
  EXPECT_EQ(cup.name, "good_cup");
  EXPECT_EQ(cup.file, kData + "good_cup.json");
  EXPECT_EQ(cup.affordances.side, kGrasp);
  EXPECT_EQ(cup.inside_color, cup.color);  // inside_color defaults to color
  const AssetDef box = LoadAsset(kData + "good_box.json");
  EXPECT_EQ(box.compartments.size(), 6u);
}

TEST(AssetLoad, MissingFileAndFolder) {
  EXPECT_EQ(LoadError(kData + "nothing.json"), kData + "nothing.json: no such file");
  EXPECT_EQ(LoadError(kData + "dir_with_bad"), kData + "dir_with_bad: is a directory, not a file");
  try {
    AssetCatalogue::LoadDir(kData + "no_such_dir");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), kData + "no_such_dir: no such asset folder");
  }
}

TEST(AssetLoad, ReportsEveryProblemOfAFile) {
  const std::string msg = LoadError(kData + "box_widths_wrong.json");
  // The one file has one layout problem; a file with several lists them all.
  EXPECT_NE(msg.find("box_widths_wrong.json:7:"), std::string::npos) << msg;
  try {
    ParseAsset(R"({"format": "simip-asset/1", "name": "x", "class": "none",
                   "shape": {"type": "sphere", "radius_mm": 0},
                   "color": [2, 0, 0], "mass_kg": 0.1, "friction": 1, "affordances": {"top": [], "side": []}})",
               "x.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.problems().size(), 3u) << e.what();
    EXPECT_NE(std::string(e.what()).find("x.json:1: class: \"none\" is not a class name"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("x.json:2: shape.radius_mm: 0 is outside [1, 1000]"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("x.json:3: color: 2 is outside [0, 1]"), std::string::npos)
        << e.what();
  }
}

TEST(AssetCatalogue, LoadDirCollectsProblemsOfAllFiles) {
  try {
    AssetCatalogue::LoadDir(kData + "dir_with_bad");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.problems().size(), 2u) << msg;
    EXPECT_NE(msg.find("dir_with_bad/b_cup.json:7: mass_kg: 0 is outside [0.001, 50]"),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("dir_with_bad/c_cup.json:4: class: \"Mug cup\" is not a class name"),
              std::string::npos)
        << msg;
    // Sorted by file name.
    EXPECT_LT(msg.find("b_cup"), msg.find("c_cup"));
  }
}

TEST(AssetCatalogue, UserFoldersComeFromTheEnvironmentAndTheFlag) {
  const char* old = std::getenv("SIMIP_ASSETS");
  const std::string saved = old ? old : "";
  setenv("SIMIP_ASSETS", "/somewhere/else:/and/there", 1);
  EXPECT_EQ(AssetCatalogue::Dirs("/mine"),
            (std::vector<std::string>{AssetCatalogue::BuiltinDir(), "/somewhere/else", "/and/there",
                                      "/mine"}));
  unsetenv("SIMIP_ASSETS");
  EXPECT_EQ(AssetCatalogue::Dirs(""),
            std::vector<std::string>{std::string(SIMIP_SOURCE_DIR) + "/assets"});
  if (old) setenv("SIMIP_ASSETS", saved.c_str(), 1);
}

TEST(AssetCatalogue, BoxesAreSizedAsDesigned) {
  // 4–6 compartments (docs/scenes.md); every inner rectangle inside the walls, none overlapping.
  for (const std::string& name : AssetCatalogue::Default().BoxNames()) {
    SCOPED_TRACE(name);
    const AssetDef& box = AssetCatalogue::Default().Get(name);
    EXPECT_GE(box.compartments.size(), 4u);
    EXPECT_LE(box.compartments.size(), 6u);
    double area = 0;
    for (const auto& c : box.compartments) {
      EXPECT_GE(c.min_m.x(), -box.size.x() / 2 + box.wall - 1e-9);
      EXPECT_LE(c.max_m.y(), box.size.y() / 2 - box.wall + 1e-9);
      area += (c.max_m - c.min_m).prod();
    }
    EXPECT_LT(area, (box.size.x() - 2 * box.wall) * (box.size.y() - 2 * box.wall));
  }
}

}  // namespace
}  // namespace simip::sim

namespace simip::sim {
namespace {

// Classes are data: an asset may name a class of its own, which gets an id past the built-in
// ones; labels.json says what the id means and reading it back gives the same class.
TEST(Classes, AnAssetMayNameAClassOfItsOwn) {
  const AssetDef a = ParseAsset(R"({"format": "simip-asset/1", "name": "pot", "class": "teapot",
      "shape": {"type": "cylinder", "radius_mm": 40, "height_mm": 90},
      "color": [0.5, 0.5, 0.5], "mass_kg": 0.2, "friction": 0.7,
      "affordances": {"top": ["grasp", "obstruct"], "side": ["grasp", "obstruct"]}})",
                                "pot.json");
  EXPECT_STREQ(ClassName(a.cls), "teapot");
  EXPECT_GE(static_cast<int>(a.cls), kNumClasses);
  EXPECT_FALSE(IsBuiltInClass(a.cls));
  EXPECT_EQ(RegisterClass("teapot"), a.cls);
  EXPECT_EQ(ClassFromName("teapot"), a.cls);
  EXPECT_EQ(RegisterClass("cup"), ObjectClass::kCup);
  EXPECT_GE(ClassIdEnd(), static_cast<int>(a.cls) + 1);

  SceneLabels labels;
  ObjectLabel o;
  o.id = 1;
  o.name = "pot";
  o.cls = a.cls;
  labels.objects.push_back(o);
  const Json j = LabelsToJson(labels);
  EXPECT_EQ(j.at("classes").at(std::to_string(static_cast<int>(a.cls))), "teapot");
  EXPECT_EQ(j.at("classes").at("2"), "cup");
  EXPECT_EQ(j.at("objects").at(0).at("class"), "teapot");
  EXPECT_EQ(LabelsFromJson(j, "labels.json").objects.at(0).cls, a.cls);

  for (const char* bad : {"Teapot", "none", "unknown", "", "2pot", "tea pot"}) {
    EXPECT_THROW(RegisterClass(bad), InputError) << bad;
  }
}

}  // namespace
}  // namespace simip::sim
