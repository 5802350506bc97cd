#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "planner/imagination.h"
#include "test_util.h"

namespace simip::planner {
namespace {

using namespace testing;

int IdOf(const ParsedScene& s, const std::string& name) {
  for (const Layer& l : s.layers) {
    if (l.name == name) return l.id;
  }
  return 0;
}

TEST(Validity, ThresholdScalesWithResolution) {
  ValidityOptions v;
  EXPECT_EQ(v.ThresholdFor(1024), 30);
  EXPECT_EQ(v.ThresholdFor(512), 8);
  v.scale_with_resolution = false;
  EXPECT_EQ(v.ThresholdFor(512), 30);
}

TEST(Validity, PaperRules) {
  SynthScene sc = DefaultBoxScene();
  sc.objects = {Apple({620, 180}), Cup({780, 180}), Plate({850, 550}), Cuboid({650, 500}, 0)};
  const ParsedScene s = Parse(sc);
  Imagination im(s, nullptr, ValidityOptions{}, 3);
  const int apple = IdOf(s, "red_apple"), cup = IdOf(s, "yellow_cup"),
            plate = IdOf(s, "blue_plate"), cuboid = IdOf(s, "blue_cuboid");
  // Centre of compartment 1: valid, target named by its part.
  ActionCheck c = im.Check({apple, 0, false, {187, 212}});
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.target_part, 1);
  EXPECT_EQ(c.conflict_px, 0);
  // On the table: no place-on there.
  EXPECT_EQ(im.Check({apple, 0, false, {700, 300}}).verdict, Verdict::kNotOnPlace);
  // Near a wall: the apple overlaps the box's obstruct wall.
  c = im.Check({apple, 0, false, {100, 212}}, true);
  EXPECT_EQ(c.verdict, Verdict::kConflict);
  EXPECT_GE(c.conflict_px, 30);
  // A few pixels over the wall stay below the threshold (the paper's tolerance).
  c = im.Check({apple, 0, false, {117, 212}}, true);
  EXPECT_TRUE(c.valid()) << VerdictName(c.verdict) << " " << c.conflict_px;
  // Part of the object outside the image.
  EXPECT_EQ(im.Check({cuboid, 0, false, {1020, 700}}).verdict, Verdict::kOutsideImage);
  // Onto the plate outside the box: still outside afterwards.
  EXPECT_EQ(im.Check({apple, 0, false, {850, 550}}).verdict, Verdict::kOutsideBox);
  // Into the cup's hole outside the box: allowed (stacking), the cup becomes the parent.
  c = im.Check({apple, 0, false, {780, 180}});
  EXPECT_TRUE(c.valid()) << VerdictName(c.verdict) << " " << c.conflict_px;
  EXPECT_TRUE(c.into_hole);
  EXPECT_EQ(c.target_layer, cup);
  const ParsedScene stacked = im.Apply({apple, 0, false, {780, 180}});
  EXPECT_EQ(stacked.Find(apple)->parent, cup);
  EXPECT_EQ(stacked.OutsideObjects().size(), 3u);
  // The plate does not fit into the cup: rim conflict.
  EXPECT_EQ(im.Check({plate, 0, false, {780, 180}}).verdict, Verdict::kConflict);
  // The cuboid (150 px long) only fits the narrow compartment 4 (80 px wide) rotated.
  EXPECT_EQ(im.Check({cuboid, 0, false, {335, 387}}).verdict, Verdict::kConflict);
  EXPECT_TRUE(im.Check({cuboid, 90, false, {335, 387}}).valid());
  // Its own hole is not a target for the cup.
  for (const PlaceRegion& r : im.RegionsFor(cup)) EXPECT_NE(r.owner_layer, cup);
}

TEST(Validity, RemovedObjectRevealsWhatWasUnder) {
  SynthScene sc = DefaultBoxScene();
  sc.objects = {Cup({187, 212}), Apple({620, 180})};
  const ParsedScene s = Parse(sc);
  const int cup = IdOf(s, "yellow_cup");
  Imagination im(s, nullptr, ValidityOptions{}, 1);
  // Without the cup the compartment floor is free again.
  EXPECT_EQ(im.AffordanceWithout(cup).at<uchar>(212, 187), kPlaceOn);
  EXPECT_EQ(s.affordance.at<uchar>(212, 187), kHole);
  const ParsedScene moved = im.Apply({cup, 0, false, {392, 212}});
  EXPECT_EQ(moved.affordance.at<uchar>(212, 187), kPlaceOn);
  EXPECT_EQ(moved.part.at<uchar>(212, 187), 1);
  EXPECT_EQ(moved.affordance.at<uchar>(212, 392), kHole);
}

TEST(Flip, SwapsTheLayerForTheDictionaryPose) {
  const PoseDictionary dict = TestDictionary();
  ASSERT_NE(dict.Find("blue_cuboid", true), nullptr);
  ASSERT_NE(dict.Find("blue_cuboid", false), nullptr);
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(90, 130, 60, 60)};  // one small square compartment
  sc.objects = {Cuboid({700, 400}, 0)};
  const ParsedScene s = Parse(sc, true, &dict);
  const int id = IdOf(s, "blue_cuboid");
  Imagination im(s, &dict, ValidityOptions{}, 1);
  EXPECT_TRUE(im.CanFlip(id));
  EXPECT_EQ(im.Check({id, 0, false, {120, 160}}).verdict, Verdict::kConflict);
  EXPECT_EQ(im.Check({id, 90, false, {120, 160}}).verdict, Verdict::kConflict);
  const ActionCheck c = im.Check({id, 0, true, {120, 160}});
  EXPECT_TRUE(c.valid()) << VerdictName(c.verdict) << " " << c.conflict_px;
  const ParsedScene after = im.Apply({id, 0, true, {120, 160}});
  EXPECT_TRUE(after.Find(id)->vertical);
  EXPECT_NEAR(after.Find(id)->bbox.width, 45, 2);
  EXPECT_TRUE(after.OutsideObjects().empty());
  Imagination none(s, nullptr, ValidityOptions{}, 1);
  EXPECT_FALSE(none.CanFlip(id));
  EXPECT_EQ(none.Check({id, 0, true, {120, 160}}).verdict, Verdict::kCannotFlip);
}

TEST(PoseDictionary, OnlyUnoccludedObservationsAreAdded) {
  SynthScene sc;
  sc.with_box = false;
  sc.objects = {Cuboid({500, 400}, 0), Plate({560, 400})};
  SceneLabels labels;
  const View v = RenderSynthetic(sc, &labels);
  PoseDictionary dict;
  EXPECT_FALSE(dict.AddObservation(v, labels.FindByName("blue_cuboid")->id, "blue_cuboid",
                                   labels.FindByName("blue_cuboid")->cls,
                                   labels.FindByName("blue_cuboid")->vertical));
  EXPECT_TRUE(dict.AddObservation(v, labels.FindByName("blue_plate")->id, "blue_plate",
                                  labels.FindByName("blue_plate")->cls,
                                  labels.FindByName("blue_plate")->vertical));
  EXPECT_FALSE(dict.AddObservation(v, labels.FindByName("blue_plate")->id, "blue_plate",
                                   labels.FindByName("blue_plate")->cls,
                                   labels.FindByName("blue_plate")->vertical));
  EXPECT_EQ(dict.size(), 1u);
}

std::string TempDir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("simip_planner_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

TEST(PoseDictionary, SaveLoadRoundTrip) {
  const PoseDictionary dict = TestDictionary();
  const std::string dir = TempDir("posedict");
  dict.Save(dir);
  const PoseDictionary back = PoseDictionary::Load(dir);
  ASSERT_EQ(back.size(), dict.size());
  for (const PoseEntry* e : dict.Entries()) {
    const PoseEntry* b = back.Find(e->name, e->vertical);
    ASSERT_NE(b, nullptr) << e->name;
    EXPECT_EQ(b->cls, e->cls);
    EXPECT_EQ(cv::norm(b->appearance.mask, e->appearance.mask, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(b->appearance.rgb, e->appearance.rgb, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(b->appearance.affordance, e->appearance.affordance, cv::NORM_INF), 0);
    EXPECT_LT(cv::norm(b->appearance.depth, e->appearance.depth, cv::NORM_INF), 1e-4);
  }
  std::filesystem::remove_all(dir);
}

std::string ExpectLoadError(const std::string& index_text) {
  const std::string dir = TempDir("bad");
  std::ofstream(dir + "/posedict.json") << index_text;
  try {
    PoseDictionary::Load(dir);
  } catch (const InputError& e) {
    std::filesystem::remove_all(dir);
    return e.what();
  }
  std::filesystem::remove_all(dir);
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(PoseDictionary, BadIndexGivesFileLineErrors) {
  EXPECT_NE(ExpectLoadError("").find("posedict.json"), std::string::npos);
  const std::string wrong_format =
      ExpectLoadError("{\n  \"format\": \"x\",\n  \"entries\": []\n}\n");
  EXPECT_NE(wrong_format.find("posedict.json:2: format"), std::string::npos) << wrong_format;
  const std::string bad_entry = ExpectLoadError(
      "{\n  \"format\": \"simip-posedict/1\",\n  \"entries\": [\n    {\"name\": \"a\", "
      "\"class\": \"Spoon!\", \"pose\": \"lying\", \"width\": 3, \"height\": 3,\n     \"rgb\": "
      "\"a.png\", \"mask\": \"m.png\", \"affordance\": \"f.png\", \"depth\": \"d.png\", "
      "\"extra\": 1}\n  ]\n}\n");
  EXPECT_NE(bad_entry.find("posedict.json:4: entries[0].class: \"Spoon!\" is not a class name"),
            std::string::npos)
      << bad_entry;
  EXPECT_NE(bad_entry.find("entries[0].pose"), std::string::npos) << bad_entry;
  EXPECT_NE(bad_entry.find("posedict.json:5: entries[0].extra: unknown key"), std::string::npos)
      << bad_entry;
  const std::string missing_png = ExpectLoadError(
      "{\"format\": \"simip-posedict/1\", \"entries\": [{\"name\": \"a\", \"class\": \"cup\", "
      "\"pose\": \"vertical\", \"width\": 3, \"height\": 3, \"rgb\": \"a.png\", \"mask\": "
      "\"m.png\", \"affordance\": \"f.png\", \"depth\": \"d.png\"}]}");
  EXPECT_NE(missing_png.find("cannot read image"), std::string::npos) << missing_png;
}

}  // namespace
}  // namespace simip::planner
