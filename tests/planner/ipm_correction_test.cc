// The shipped IPM correction (models/learned/ipm_correction.pt) on bundled held-out pairs, its
// weight loading, and `--view` errors on the command line.
#include "planner/learned/ipm_correction.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/camera.h"
#include "core/errors.h"
#include "core/io.h"
#include "core/view.h"
#include "error_of.h"
#include "loop/metrics.h"
#include "planner/learned/learned_perception.h"
#include "sim/render/ipm.h"

namespace simip::planner::learned {
namespace {

using testing::ErrorOf;

const std::string kModels = std::string(SIMIP_SOURCE_DIR) + "/models/learned";
const std::string kData = std::string(SIMIP_SOURCE_DIR) + "/tests/data/ipm";

struct Pair {
  std::vector<cv::Mat> sides;
  cv::Mat blend, top, objects;
};

Pair LoadPair(const std::string& id) {
  Pair p;
  const std::string dir = kData + "/" + id;
  for (int k = 0; k < 4; ++k)
    p.sides.push_back(cv::imread(dir + "/side" + std::to_string(k) + ".png", cv::IMREAD_COLOR));
  p.blend = cv::imread(dir + "/blend.png", cv::IMREAD_COLOR);
  p.top = cv::imread(dir + "/top.png", cv::IMREAD_COLOR);
  p.objects = cv::imread(dir + "/instance.png", cv::IMREAD_UNCHANGED) != 0;
  cv::dilate(p.objects, p.objects, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
  return p;
}

class ShippedCorrection : public ::testing::TestWithParam<const char*> {};

// Two pairs of the held-out IPM test set (seed 32): the corrected view is closer to the true
// top view than the plain IPM, on the whole image and on the objects, in PSNR and SSIM.
TEST_P(ShippedCorrection, ImprovesPsnrAndSsim) {
  const Pair p = LoadPair(GetParam());
  ASSERT_FALSE(p.top.empty());
  ASSERT_EQ(p.top.size(), cv::Size(kIpmW, kIpmH));
  const IpmCorrector corrector(kModels + "/ipm_correction.pt");
  const cv::Mat out = corrector.Correct(p.sides, p.blend);
  ASSERT_EQ(out.size(), p.top.size());
  ASSERT_EQ(out.type(), CV_8UC3);
  const double psnr0 = loop::PsnrDb(p.blend, p.top), psnr1 = loop::PsnrDb(out, p.top);
  EXPECT_GT(psnr1, psnr0 + 3.0) << GetParam();
  EXPECT_GT(loop::Ssim(out, p.top), loop::Ssim(p.blend, p.top) + 0.02) << GetParam();
  EXPECT_GT(loop::PsnrDbMasked(out, p.top, p.objects),
            loop::PsnrDbMasked(p.blend, p.top, p.objects) + 3.0)
      << GetParam();
  // Another size is resized to the network's and back.
  std::vector<cv::Mat> big;
  for (const auto& s : p.sides) {
    cv::Mat b;
    cv::resize(s, b, {1024, 768});
    big.push_back(b);
  }
  cv::Mat blend_big;
  cv::resize(p.blend, blend_big, {1024, 768});
  EXPECT_EQ(corrector.Correct(big, blend_big).size(), cv::Size(1024, 768));
}

// The mirror images the correction averages over are the rig's: each side camera mirrored is
// the camera MirroredSideCamera names, the top view flipped is the mirrored table, and so each
// side camera's warped coverage flipped is the named camera's coverage.
TEST(IpmCorrection, MirroredSideCamerasAreTheRigsMirrorImages) {
  const CameraRig rig = CameraRig::Default(0.5);
  const Eigen::Vector3d kMirror[3] = {{-1, 1, 1}, {1, -1, 1}, {-1, -1, 1}};  // kAllFlips' order
  const int kCvFlip[3] = {1, 0, -1};
  std::vector<Camera> cams(std::begin(rig.side), std::end(rig.side));
  const sim::IpmMapper mapper(cams, rig.top);
  std::vector<View> white;
  for (const Camera& c : cams) {
    View v;
    v.camera = c;
    v.rgb = cv::Mat(c.height, c.width, CV_8UC3, cv::Scalar::all(255));
    white.push_back(v);
  }
  const std::vector<cv::Mat> covered = mapper.Warp(white);
  for (int f = 0; f < 3; ++f) {
    for (int c = 0; c < 4; ++c) {
      const int m = MirroredSideCamera(f, c);
      EXPECT_EQ(MirroredSideCamera(f, m), c);  // a mirror undoes itself
      const Eigen::Vector3d p = rig.side[c].X_WC.translation().cwiseProduct(kMirror[f]);
      EXPECT_LT((p - rig.side[m].X_WC.translation()).norm(), 1e-9) << f << " " << c;
      cv::Mat flipped, differ;
      cv::flip(covered[static_cast<size_t>(c)], flipped, kCvFlip[f]);
      cv::compare(flipped, covered[static_cast<size_t>(m)], differ, cv::CMP_NE);
      cv::cvtColor(differ, differ, cv::COLOR_BGR2GRAY);
      // Only the coverage's one-pixel rim may differ (bilinear taps at the image edge).
      EXPECT_LT(cv::countNonZero(differ), 0.005 * static_cast<double>(differ.total()))
          << f << " " << c;
    }
    const Eigen::Vector3d q(0.21, -0.13, 0);
    const auto a = rig.top.Project(q), b = rig.top.Project(q.cwiseProduct(kMirror[f]));
    ASSERT_TRUE(a && b);
    const double w = rig.top.width - 1, h = rig.top.height - 1;
    EXPECT_NEAR(b->x(), f == 1 ? a->x() : w - a->x(), 1e-9);
    EXPECT_NEAR(b->y(), f == 0 ? a->y() : h - a->y(), 1e-9);
  }
  EXPECT_THROW(MirroredSideCamera(3, 0), std::out_of_range);
}

// Averaged over the rig's mirror images, the correction of a mirrored capture is the mirrored
// correction (to rounding: the four outputs are summed in another order).
TEST(IpmCorrection, CorrectionOfAMirroredCaptureIsMirrored) {
  const IpmCorrector corrector(kModels + "/ipm_correction.pt");
  const Pair p = LoadPair("000117");
  const cv::Mat out = corrector.Correct(p.sides, p.blend);
  for (int f = 0; f < 3; ++f) {
    const int code = f == 0 ? 1 : f == 1 ? 0 : -1;
    std::vector<cv::Mat> sides(4);
    for (int c = 0; c < 4; ++c)
      cv::flip(p.sides[static_cast<size_t>(c)],
               sides[static_cast<size_t>(MirroredSideCamera(f, c))], code);
    cv::Mat blend, expect, diff;
    cv::flip(p.blend, blend, code);
    cv::flip(out, expect, code);
    cv::absdiff(corrector.Correct(sides, blend), expect, diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LE(worst, 1) << f;
  }
}

// Mean over the true objects of the IoU with the predicted instance overlapping it most.
double InstanceMiou(const cv::Mat& predicted, const cv::Mat& truth) {
  double sum = 0;
  int n = 0;
  for (int id = 1; id < 256; ++id) {
    const cv::Mat g = truth == id;
    const int ga = cv::countNonZero(g);
    if (ga == 0) continue;
    std::map<int, int> overlap;
    for (int y = 0; y < truth.rows; ++y) {
      for (int x = 0; x < truth.cols; ++x) {
        if (g.at<uchar>(y, x) && predicted.at<uint16_t>(y, x))
          ++overlap[predicted.at<uint16_t>(y, x)];
      }
    }
    double best = 0;
    for (const auto& [pid, inter] : overlap) {
      const int pa = cv::countNonZero(predicted == pid);
      best = std::max(best, static_cast<double>(inter) / (ga + pa - inter));
    }
    sum += best;
    ++n;
  }
  return n ? sum / n : 0;
}

// The networks trained on corrected views (models/learned/ipm, `--view ipm-corrected`) parse
// the held-out corrected views better than the networks trained on true top views: instance
// mIoU against the true top view's labels, on both pairs and on their mean.
TEST(IpmCorrection, ViewNetworksParseCorrectedViewsBetter) {
  const IpmCorrector corrector(kModels + "/ipm_correction.pt");
  const LearnedModels top_models(kModels), view_models(kModels + "/ipm");
  double top_sum = 0, view_sum = 0;
  for (const char* id : {"000003", "000117"}) {
    const Pair p = LoadPair(id);
    const cv::Mat truth = cv::imread(kData + "/" + id + "/instance.png", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(truth.type(), CV_16UC1);
    const cv::Mat corrected = corrector.Correct(p.sides, p.blend);
    const double top_nets = InstanceMiou(top_models.Run(corrected).instance, truth);
    const double view_nets = InstanceMiou(view_models.Run(corrected).instance, truth);
    EXPECT_GT(view_nets, top_nets) << id;
    std::printf("%s: instance mIoU %.3f (top-view networks) → %.3f\n", id, top_nets, view_nets);
    top_sum += top_nets;
    view_sum += view_nets;
  }
  EXPECT_GT(view_sum / 2, top_sum / 2 + 0.02);
  EXPECT_GT(view_sum / 2, 0.7);
}

INSTANTIATE_TEST_SUITE_P(HeldOut, ShippedCorrection, ::testing::Values("000003", "000117"));

TEST(IpmCorrection, BadWeightsAndInputsAreInputErrors) {
  EXPECT_NE(
      ErrorOf([] { IpmCorrector c(kModels + "/detector.pt"); }).find("expected an IPM correction"),
      std::string::npos);
  EXPECT_NE(ErrorOf([] { IpmCorrector c("/nonexistent/ipm.pt"); }).find("weights file missing"),
            std::string::npos);
  const IpmCorrector c(kModels + "/ipm_correction.pt");
  const Pair p = LoadPair("000003");
  EXPECT_NE(ErrorOf([&] { c.Correct({p.sides[0]}, p.blend); }).find("four side views"),
            std::string::npos);
  cv::Mat small;
  cv::resize(p.blend, small, {64, 48});
  EXPECT_NE(ErrorOf([&] { c.Correct(p.sides, small); }).find("one size"), std::string::npos);
  // Training on a dataset without IPM pairs says how to make one.
  TrainOptions o;
  o.kind = "ipm";
  o.data_dirs = {std::string(SIMIP_SOURCE_DIR) + "/tests/data/no_such_dataset"};
  o.out = (std::filesystem::temp_directory_path() / "ipm_never.pt").string();
  EXPECT_NE(ErrorOf([&] { TrainIpmCorrection(o); }).find("annotations"), std::string::npos);
}

DatasetImage BundledImage(const std::string& id) {
  DatasetImage im;
  const std::string dir = kData + "/" + id;
  im.rgb = dir + "/top.png";
  im.ipm_rgb = dir + "/blend.png";
  for (int k = 0; k < 4; ++k) im.ipm_sides.push_back(dir + "/side" + std::to_string(k) + ".png");
  return im;
}

// What a dataset image shows the networks under each view (`simip train|eval --view`): the top
// render, the blend, or the blend corrected exactly as the loop corrects it.
TEST(IpmCorrection, ViewImageOfADatasetImage) {
  const DatasetImage im = BundledImage("000003");
  const Pair p = LoadPair("000003");
  const IpmCorrector c(kModels + "/ipm_correction.pt");
  EXPECT_EQ(cv::norm(ViewImage(im, "top", nullptr), p.top, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(ViewImage(im, "ipm", nullptr), p.blend, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(ViewImage(im, "ipm-corrected", &c), c.Correct(p.sides, p.blend), cv::NORM_INF),
            0);
  EXPECT_NE(ErrorOf([&] { ViewImage(im, "ipm-corrected", nullptr); }).find("correction weights"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ViewImage(im, "sideways", &c); }).find("unknown view 'sideways'"),
            std::string::npos);
  DatasetImage top_only = im;
  top_only.ipm_sides.clear();
  EXPECT_NE(ErrorOf([&] { ViewImage(top_only, "ipm", nullptr); }).find("--cameras all"),
            std::string::npos);
  // Only the perception networks are trained on another view.
  TrainOptions o;
  o.kind = "ipm";
  o.view = "ipm-corrected";
  o.data_dirs = {kData};
  o.out = (std::filesystem::temp_directory_path() / "ipm_never.pt").string();
  EXPECT_NE(ErrorOf([&] { Train(o); }).find("only the detector and the segmenters"),
            std::string::npos);
}

// `--view ipm` with a perception that reads label images is refused (exit 2), as is an unknown
// view; a clean error line, no crash.
TEST(IpmCorrection, ViewOptionErrorsExit2) {
  const std::string dir = (std::filesystem::temp_directory_path() / "simip_view_cli").string();
  std::filesystem::create_directories(dir);
  const std::string scene = std::string(SIMIP_SOURCE_DIR) + "/scenes/six_objects.json";
  const std::pair<const char*, const char*> cases[] = {
      {"--view ipm --perception oracle", "error: --view: the ipm view is made from side cameras"},
      {"--view sideways --perception learned", "error: --view: unknown view 'sideways'"},
      {"--view ipm-corrected --perception learned --models /nonexistent",
       "error: /nonexistent/ipm: the networks for --view ipm-corrected are missing"}};
  for (const auto& [args, expect] : cases) {
    const std::string cmd = std::string(SIMIP_BINARY_DIR) + "/simip plan " + scene + " " + args +
                            " --out " + dir + "/out 2> " + dir + "/err.txt";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc));
    EXPECT_EQ(WEXITSTATUS(rc), 2) << args;
    const std::string err = ReadFile(dir + "/err.txt");
    EXPECT_EQ(err.rfind(expect, 0), 0u) << err;
  }
}

// A run on the corrected IPM view keeps what the planner saw (planner_view.png: the camera's
// size, not the top render) and records the view in run.json.
TEST(IpmCorrection, RunOnCorrectedViewWritesWhatThePlannerSaw) {
  const std::string dir = (std::filesystem::temp_directory_path() / "simip_view_run").string();
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(SIMIP_BINARY_DIR) + "/simip run " + SIMIP_SOURCE_DIR +
                          "/scenes/one_object.json --perception learned --view ipm-corrected "
                          "--no-timing --quiet --out " +
                          dir;
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  ASSERT_EQ(WEXITSTATUS(rc), 0);
  const cv::Mat seen = cv::imread(dir + "/planner_view.png", cv::IMREAD_COLOR);
  const cv::Mat top = cv::imread(dir + "/step_00.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(seen.empty());
  ASSERT_EQ(seen.size(), cv::Size(1024, 768));
  ASSERT_EQ(top.size(), seen.size());
  EXPECT_LT(loop::PsnrDb(seen, top), 40.0);  // made from the side cameras, not a copy
  EXPECT_GT(loop::PsnrDb(seen, top), 18.0);  // but the same scene
  const Json run = Json::parse(ReadFile(dir + "/run.json"));
  EXPECT_EQ(run.at("view"), "ipm-corrected");
  EXPECT_EQ(run.at("perception"), "learned");
}

}  // namespace
}  // namespace simip::planner::learned
