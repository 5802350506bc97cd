// Building blocks of the learned perception's networks on tensors: the image-position planes of
// segmenters with coordinates, and what training refuses.
#include "planner/learned/nets.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "error_of.h"
#include "planner/learned/train.h"

namespace simip::planner::learned {
namespace {

using testing::ErrorOf;

// Each crop pixel carries its centre's image position, −1 at the image's left/top edge and +1
// at its right/bottom edge, whatever the crop's scale; pixels outside the image go beyond.
TEST(Nets, CoordPlanesArePixelCentresInImageUnits) {
  const auto whole = CoordPlanes(cv::Rect(0, 0, 8, 4), cv::Size(8, 4), 4);
  ASSERT_EQ(whole.sizes(), (std::vector<int64_t>{kSegCoords, 4, 4}));
  const float xs[4] = {-0.75f, -0.25f, 0.25f, 0.75f};
  for (int k = 0; k < 4; ++k) {
    EXPECT_FLOAT_EQ(whole[0][2][k].item<float>(), xs[k]);  // x varies along a row
    EXPECT_FLOAT_EQ(whole[1][k][2].item<float>(), xs[k]);  // y down a column
    EXPECT_FLOAT_EQ(whole[0][k][1].item<float>(), xs[1]);  // x constant down a column
  }
  // A 2×2 crop at the image's bottom-right corner of a 100×100 image, read at 4×4.
  const auto corner = CoordPlanes(cv::Rect(98, 98, 2, 2), cv::Size(100, 100), 4);
  EXPECT_NEAR(corner[0][0][0].item<float>(), 2.0 * 98.25 / 100 - 1, 1e-6);
  EXPECT_NEAR(corner[1][3][3].item<float>(), 2.0 * 99.75 / 100 - 1, 1e-6);
  const auto outside = CoordPlanes(cv::Rect(-10, 0, 10, 10), cv::Size(100, 100), 2);
  EXPECT_LT(outside[0][0][1].item<float>(), -1.0f);
}

// Fine-tuning a segmenter with coordinates from one without (`--init`): the widened network
// computes the logits the file's did, whatever the coordinate planes hold; a file of another
// kind is refused.
TEST(Nets, WidenedSegmenterComputesWhatItsInitialWeightsDid) {
  const std::string models = std::string(SIMIP_SOURCE_DIR) + "/models/learned";
  const std::string path = models + "/segmenter.pt";
  const int w = ReadWeightsWidth(path, NetKind::kSegmenter);
  SegmenterNet plain(w), xy(w, kSegIn + kSegCoords);
  LoadWeights(*plain, NetKind::kSegmenter, path);
  InitWeights(*xy, NetKind::kSegmenterXY, w, kSegIn + kSegCoords, path);
  plain->eval();
  xy->eval();
  torch::manual_seed(4);
  const auto x = torch::rand({2, kSegIn, kSegSize, kSegSize});
  const auto c = 3 * torch::randn({2, kSegCoords, kSegSize, kSegSize});
  torch::NoGradGuard g;
  const auto a = plain->forward(x), b = xy->forward(torch::cat({x, c}, 1));
  EXPECT_LT((a - b).abs().max().item<float>(), 1e-4f);
  EXPECT_NE(ErrorOf([&] {
              InitWeights(*xy, NetKind::kSegmenterXY, w, kSegIn + kSegCoords,
                          models + "/box_segmenter.pt");
            }).find("mismatched weights"),
            std::string::npos);
}

TEST(Nets, OnlySegmentersReadImageCoordinates) {
  TrainOptions o;
  o.kind = "detector";
  o.coords = true;
  o.data_dirs = {"/nonexistent"};
  o.out = "/nonexistent/never.pt";
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("only the segmenters read image coordinates"),
            std::string::npos);
}

// The loss weights belong to one network each; any other is refused before data is read.
TEST(Nets, LossWeightsBelongToTheirNetwork) {
  TrainOptions o;
  o.data_dirs = {"/nonexistent"};
  o.out = "/nonexistent/never.pt";
  o.kind = "completion-mask";
  o.hole_l2 = 10;
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("--hole-l2: only completion-content"),
            std::string::npos);
  o.hole_l2 = 0;
  o.kind = "segmenter";
  o.wrong_weight = 4;
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("--wrong-weight: only the IPM correction"),
            std::string::npos);
  o.kind = "ipm";  // accepted: fails on the data instead
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("/nonexistent"), std::string::npos);
  o.wrong_weight = 0;
  o.crop = 128;
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("--crop: only completion-content"), std::string::npos);
  o.kind = "completion-content";
  o.crop = 100;
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("--crop: must be 64, 128, 192 or 256"),
            std::string::npos);
  o.crop = 128;  // accepted: fails on the data instead
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("/nonexistent"), std::string::npos);
}

// The crop side a network was trained at travels in its weights; files without it read as the
// fallback, and a side no network reads is refused.
TEST(Nets, WeightsRecordTheirCropSide) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "simip_crop_weights.pt").string();
  torch::nn::Linear net(2, 2);
  SaveWeights(*net, NetKind::kCompletionContent, 16, path, 128);
  EXPECT_EQ(ReadWeightsCrop(path, NetKind::kCompletionContent, 64), 128);
  SaveWeights(*net, NetKind::kCompletionContent, 16, path);
  EXPECT_EQ(ReadWeightsCrop(path, NetKind::kCompletionContent, 64), 64);
  EXPECT_NE(ErrorOf([&] {
              ReadWeightsCrop(path, NetKind::kCompletionMask, 64);
            }).find("expected a mask completion"),
            std::string::npos);
  SaveWeights(*net, NetKind::kCompletionContent, 16, path, 100);
  EXPECT_NE(ErrorOf([&] {
              ReadWeightsCrop(path, NetKind::kCompletionContent, 64);
            }).find("bad crop size 100"),
            std::string::npos);
  std::filesystem::remove(path);
}

// A checkpoint remembers the rate it was trained with: resuming with another one is refused,
// with the same one it resumes.
TEST(Nets, CheckpointOfAnotherRateIsRefused) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "simip_lr_ckpt.pt.ckpt").string();
  torch::nn::Linear net(2, 2);
  torch::optim::Adam optim(net->parameters(), torch::optim::AdamOptions(1e-4));
  const auto config = [](double lr) {
    return torch::tensor({int64_t{1}, int64_t{5}, LrKey(lr)}, torch::kInt64);
  };
  SaveCheckpoint(path, config(1.5e-4), 3, *net, optim);
  EXPECT_EQ(LoadCheckpoint(path, config(1.5e-4), *net, optim), 3);
  EXPECT_NE(LrKey(1.5e-4), LrKey(1.4e-4));
  EXPECT_NE(ErrorOf([&] {
              LoadCheckpoint(path, config(2e-4), *net, optim);
            }).find("checkpoint of another configuration"),
            std::string::npos);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace simip::planner::learned
