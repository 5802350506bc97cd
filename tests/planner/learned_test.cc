// The shipped learned perception (models/learned) on bundled renders, and its weight loading.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/errors.h"
#include "core/io.h"
#include "core/labels.h"
#include "error_of.h"
#include "planner/learned/detector.h"
#include "planner/learned/learned_perception.h"
#include "planner/perception_factory.h"
#include "planner/pose_dictionary.h"

namespace simip::planner::learned {
namespace {

using testing::ErrorOf;

const std::string kModels = std::string(SIMIP_SOURCE_DIR) + "/models/learned";
const std::string kData = std::string(SIMIP_SOURCE_DIR) + "/tests/data/learned";

class ShippedWeights : public ::testing::TestWithParam<const char*> {};

// Floor for the shipped weights: every object found (IoU ≥ 0.5 with some predicted instance)
// and instance mIoU ≥ 0.9 on each bundled render.
TEST_P(ShippedWeights, FindEveryObjectWithInstanceMiouAbove90) {
  const LearnedModels models(kModels);
  const std::string dir = kData + "/" + GetParam();
  const cv::Mat rgb = cv::imread(dir + "/rgb.png", cv::IMREAD_COLOR);
  const cv::Mat gt = cv::imread(dir + "/instance.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(rgb.empty());
  ASSERT_EQ(gt.type(), CV_16UC1);
  const LearnedOutput out = models.Run(rgb);
  std::map<int, int> gt_px;
  for (auto it = gt.begin<uint16_t>(); it != gt.end<uint16_t>(); ++it)
    if (*it) ++gt_px[*it];
  double sum = 0;
  for (const auto& [id, area] : gt_px) {
    const cv::Mat g = gt == id;
    double best = 0;
    for (size_t k = 1; k <= out.kept.size(); ++k) {
      const cv::Mat p = out.instance == static_cast<int>(k);
      const int inter = cv::countNonZero(g & p);
      if (inter == 0) continue;
      best = std::max(best, static_cast<double>(inter) / cv::countNonZero(g | p));
    }
    EXPECT_GE(best, 0.5) << GetParam() << ": object " << id << " (" << area << " px) not found";
    sum += best;
  }
  EXPECT_GE(sum / static_cast<double>(gt_px.size()), 0.9) << GetParam();
  EXPECT_EQ(out.kept.size(), gt_px.size()) << GetParam() << ": ghost or missing objects";
}

// A frame of many detections is segmented kSegmentChunk at a time: each chunk's masks are, bit
// for bit, those of its detections segmented alone as one frame (a frame of a look the
// detector never saw can have a hundred, and one batch of them all took gigabytes).
TEST(Segmenter, AFrameOfManyDetectionsIsSegmentedInChunks) {
  const Detector detector(kModels + "/detector.pt");
  const Segmenter segmenter(kModels + "/segmenter.pt");
  const cv::Mat rgb = cv::imread(kData + "/seven_objects/rgb.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(rgb.empty());
  std::vector<Detection> dets;
  for (const Detection& d : detector.Detect(rgb, 0.0f, 2 * kSegmentChunk + 4)) {
    if (d.cls != ObjectClass::kBox) dets.push_back(d);
  }
  ASSERT_GT(dets.size(), kSegmentChunk + 1) << "too few detections to fill two chunks";
  const std::vector<CropMasks> together = segmenter.Segment(rgb, dets);
  ASSERT_EQ(together.size(), dets.size());
  for (size_t from = 0; from < dets.size(); from += kSegmentChunk) {
    const std::vector<Detection> chunk(
        dets.begin() + static_cast<std::ptrdiff_t>(from),
        dets.begin() + static_cast<std::ptrdiff_t>(std::min(dets.size(), from + kSegmentChunk)));
    const std::vector<CropMasks> alone = segmenter.Segment(rgb, chunk);
    for (size_t i = 0; i < chunk.size(); ++i) {
      const CropMasks& t = together[from + i];
      EXPECT_EQ(cv::norm(alone[i].object, t.object, cv::NORM_INF), 0.0) << from + i;
      for (size_t a = 0; a < t.aff.size(); ++a)
        EXPECT_EQ(cv::norm(alone[i].aff[a], t.aff[a], cv::NORM_INF), 0.0) << from + i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Renders, ShippedWeights,
                         ::testing::Values("three_objects", "six_objects", "seven_objects",
                                           "stack_apple_in_cup", "box_b_rotated"));

TEST(LearnedPerception, DeclaresRgbOnlyAndParsesARender) {
  PerceptionOptions opt;
  const auto p = MakePerception("learned", opt, kModels);
  EXPECT_EQ(p->name(), "learned");
  EXPECT_EQ(p->channels(), 0u);
  EXPECT_EQ(MakePerception("learned-rgbd", opt, kModels)->channels(),
            static_cast<unsigned>(kChannelDepth));
  View v;
  v.rgb = cv::imread(kData + "/six_objects/rgb.png", cv::IMREAD_COLOR);
  v.camera = CameraFromJson(
      Json::parse(ReadFile(kData + "/six_objects/labels.json")).at("cameras").at("top"));
  const ParsedScene s = p->Parse(Observe(v, p->channels()));
  EXPECT_EQ(s.layers.size(), 6u);
  EXPECT_NE(s.box_id, 0);
  EXPECT_GE(cv::countNonZero(s.background_part), 1000) << "no compartments found";
  // With the pose dictionary, RGB alone gives every layer a 3-D model (depth from the fitted
  // dictionary models); `learned-flat` keeps the paper's flat layers.
  const PoseDictionary dict =
      PoseDictionary::Load(std::string(SIMIP_SOURCE_DIR) + "/models/posedict");
  opt.dictionary = &dict;
  for (const char* name : {"learned", "learned-flat"}) {
    const auto q = MakePerception(name, opt, kModels);
    EXPECT_EQ(q->name(), name);
    EXPECT_EQ(q->channels(), 0u);
    const ParsedScene sq = q->Parse(Observe(v, q->channels()));
    ASSERT_EQ(sq.layers.size(), 6u) << name;
    for (const Layer& l : sq.layers) {
      EXPECT_EQ(l.model != nullptr, std::string(name) == "learned") << name << " " << l.name;
      if (l.model) {
        EXPECT_GT(l.model->height, 0.02) << l.name;
      }
    }
  }
}

// --- bad weights ----------------------------------------------------------------------------

class BadWeights : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("simip_bad_weights_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(BadWeights, MissingEmptyGarbageTruncatedAndMismatchedAreInputErrors) {
  const std::string missing = (dir_ / "none.pt").string();
  EXPECT_NE(ErrorOf([&] { Detector d(missing); }).find("weights file missing"), std::string::npos);
  const std::string empty = Write("empty.pt", "");
  EXPECT_NE(ErrorOf([&] { Detector d(empty); }).find("empty"), std::string::npos);
  const std::string garbage = Write("garbage.pt", std::string(4096, 'x'));
  EXPECT_NE(ErrorOf([&] { Segmenter s(garbage); }).find("not a readable weights file"),
            std::string::npos);
  const std::string whole = ReadFile(kModels + "/detector.pt");
  const std::string cut = Write("cut.pt", whole.substr(0, whole.size() / 2));
  EXPECT_NE(ErrorOf([&] { Detector d(cut); }).find(cut), std::string::npos);
  // A segmenter file where a detector is expected, and the other way round.
  EXPECT_NE(ErrorOf([&] { Detector d(kModels + "/segmenter.pt"); }).find("mismatched"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { Segmenter s(kModels + "/detector.pt"); }).find("mismatched"),
            std::string::npos);
  // The box segmenter's file is not the object segmenter's, nor the reverse.
  EXPECT_NE(ErrorOf([&] { Segmenter s(kModels + "/box_segmenter.pt"); }).find("a box segmenter"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              Segmenter s(kModels + "/segmenter.pt", true);
            }).find("expected a box segmenter"),
            std::string::npos);
  // The corrected view's segmenters read image coordinates: their files are theirs alone.
  EXPECT_NE(ErrorOf([&] {
              Segmenter s(kModels + "/ipm/segmenter.pt", true);
            }).find("the file holds a segmenter with image coordinates"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              Segmenter s(kModels + "/ipm/box_segmenter.pt");
            }).find("the file holds a box segmenter with image coordinates"),
            std::string::npos);
  // A models folder without the box segmenter names the missing file.
  std::filesystem::create_directories(dir_ / "partial");
  std::filesystem::copy_file(kModels + "/detector.pt", dir_ / "partial" / "detector.pt");
  std::filesystem::copy_file(kModels + "/segmenter.pt", dir_ / "partial" / "segmenter.pt");
  EXPECT_NE(ErrorOf([&] {
              LearnedModels m((dir_ / "partial").string());
            }).find("box_segmenter.pt: weights file missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              LearnedModels m((dir_ / "no_such_dir").string());
            }).find("models folder missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              MakePerception("learnt", PerceptionOptions{}, kModels);
            }).find("unknown perception"),
            std::string::npos);
}

TEST_F(BadWeights, CommandLineSaysErrorAndExits2) {
  Write("detector.pt", "not torch");
  const std::string cmd = std::string(SIMIP_BINARY_DIR) + "/simip plan --rgb " + kData +
                          "/six_objects/rgb.png --camera " + kData +
                          "/six_objects/labels.json --perception learned --models " +
                          dir_.string() + " --out " + (dir_ / "out").string() + " 2> " +
                          (dir_ / "err.txt").string();
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  const std::string err = ReadFile((dir_ / "err.txt").string());
  EXPECT_EQ(err.rfind("error: " + (dir_ / "detector.pt").string() + ": ", 0), 0u) << err;
}

}  // namespace
}  // namespace simip::planner::learned
