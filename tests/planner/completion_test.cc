// The learned completion (PCNet-M + PCNet-C, models/learned/completion_*.pt) on synthetic
// occlusions rendered from a bundled scene with their exact truth, its building blocks, and its
// weight loading.
#include "planner/learned/completion.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/errors.h"
#include "core/io.h"
#include "error_of.h"
#include "planner/learned/completion_nets.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/spec/scene_spec.h"

namespace simip::planner::learned {
namespace {

using testing::ErrorOf;

const std::string kModels = std::string(SIMIP_SOURCE_DIR) + "/models/learned";
const std::string kScene = std::string(SIMIP_SOURCE_DIR) + "/tests/data/completion/stacks.json";

// A partial convolution ignores what lies under its mask and renormalises what it sees: a
// constant image with a hole gives the same output wherever the window holds a valid pixel.
TEST(PartialConv, IgnoresInvalidInputsAndRenormalises) {
  torch::manual_seed(1);
  PartialConv pc(2, 3, 3, 1, false);
  auto x = torch::ones({1, 2, 8, 8});
  auto m = torch::ones({1, 2, 8, 8});
  m.index_put_(
      {0, torch::indexing::Slice(), torch::indexing::Slice(2, 5), torch::indexing::Slice(2, 5)}, 0);
  {
    torch::NoGradGuard g;  // uniform weights: renormalising by the valid count is then exact
    pc->conv->weight.fill_(0.1f);
  }
  const auto [y1, m1] = pc->forward(x, m);
  auto x2 = x.clone();
  x2.index_put_(
      {0, torch::indexing::Slice(), torch::indexing::Slice(2, 5), torch::indexing::Slice(2, 5)},
      100);
  const auto [y2, m2] = pc->forward(x2, m);
  EXPECT_TRUE(torch::allclose(y1, y2));
  // The hole's centre pixel sees no valid input: invalid output; its neighbours see some and
  // give the same value as a pixel far from the hole.
  EXPECT_EQ(m1[0][0][3][3].item<float>(), 0.f);
  EXPECT_EQ(m1[0][0][2][2].item<float>(), 1.f);
  EXPECT_NEAR(y1[0][0][2][2].item<float>(), y1[0][0][6][6].item<float>(), 1e-4);
}

// Spectral normalisation: after some power iterations the normalised weight's largest singular
// value is 1.
TEST(SnConv, NormalisesTheLargestSingularValue) {
  torch::manual_seed(2);
  SnConv c(4, 8, 3, 1);
  c->train();
  const auto x = torch::randn({1, 4, 8, 8});
  for (int i = 0; i < 30; ++i) c->forward(x);
  const auto w = c->weight.view({8, -1});
  const auto sigma = std::get<1>(torch::svd(w))[0].item<double>();
  torch::NoGradGuard g;
  const auto v = torch::nn::functional::normalize(
      torch::mv(w.t(), c->u), torch::nn::functional::NormalizeFuncOptions().dim(0));
  const double estimate = torch::dot(c->u, torch::mv(w, v)).item<double>();
  EXPECT_NEAR(estimate / sigma, 1.0, 1e-3);
}

// PCNet-C predicts a residual over the inpainted planes of its input, starting at zero: an
// untrained PCNet-C returns the inpainting exactly, whatever the hole.
TEST(PcnetC, StartsAsTheInpainting) {
  torch::manual_seed(3);
  PcnetC net(8);
  net->eval();
  cv::Mat bgr(kCompSize, kCompSize, CV_8UC3),
      visible = cv::Mat::zeros(kCompSize, kCompSize, CV_8UC1);
  cv::randu(bgr, 0, 255);
  cv::circle(visible, {32, 32}, 20, 255, -1);
  const cv::Mat hole = visible.clone();
  hole.colRange(0, 40).setTo(0);
  visible.setTo(0, hole);
  const cv::Mat inpainted = InpaintFromVisible(bgr, visible);
  const auto [x, m] = ContentInput(bgr, visible, hole, inpainted);
  ASSERT_EQ(x.size(0), kCompContentIn);
  torch::NoGradGuard g;
  const auto y = net->forward(x.unsqueeze(0), m.unsqueeze(0))[0];
  EXPECT_TRUE(torch::equal(y, Bgr(inpainted)));
  // The inpainting keeps the visible pixels.
  cv::Mat diff, ch[3];
  cv::absdiff(inpainted, bgr, diff);
  cv::split(diff, ch);
  EXPECT_EQ(cv::countNonZero(((ch[0] | ch[1] | ch[2]) != 0) & (visible != 0)), 0);
}

struct Occlusion {
  std::string name;
  int id = 0;
  cv::Mat visible, hidden, amodal, free;
};

// The bundled stacks rendered as the generator does, with each occluded object's truth: its
// amodal mask and the top view without the other objects.
struct Rendered {
  cv::Mat bgr, instance;
  int box_id = 0;
  std::map<std::string, int> ids;  ///< object name → instance id
  std::vector<Occlusion> occluded;
};

Rendered Render() {
  const auto& catalogue = sim::AssetCatalogue::Default();
  const sim::SceneSpec scene = sim::LoadScene(kScene, catalogue);
  sim::World world(scene, catalogue);
  world.Settle();
  const auto states = world.State();
  sim::Renderer renderer(catalogue);
  const CameraRig rig = CameraRig::Default(1.0);
  const sim::Capture cap = sim::CaptureState(states, catalogue, renderer, rig, false);
  Rendered r;
  r.bgr = cap.views[0].rgb;
  r.instance = cap.views[0].instance;
  for (const auto& s : states) {
    if (s.is_box)
      r.box_id = s.id;
    else
      r.ids[s.name] = s.id;
  }
  for (const auto& [id, amodal] : cap.views[0].amodal) {
    Occlusion o;
    o.id = id;
    for (const auto& s : states) {
      if (s.id == id && !s.is_box) o.name = s.name;
    }
    if (o.name.empty()) continue;
    o.visible = r.instance == id;
    o.amodal = amodal != 0;
    o.hidden = o.amodal & ~o.visible;
    if (cv::countNonZero(o.hidden) < 100) continue;
    std::vector<sim::BodyState> alone;
    for (const auto& s : states) {
      if (s.is_box || s.id == id) alone.push_back(s);
    }
    renderer.SetScene(sim::DrawablesFromState(alone));
    o.free = renderer.Render(cap.views[0].camera, sim::RenderFlags{false, false}).rgb;
    r.occluded.push_back(o);
  }
  return r;
}

double HoleL1(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  return cv::mean(d, mask)[0] / 255.0 / 3 + cv::mean(d, mask)[1] / 255.0 / 3 +
         cv::mean(d, mask)[2] / 255.0 / 3;
}

// On the bundled stacks the shipped networks find what the objects on top hide of the bowl
// and the blue cup and fill it closer to the truth than no completion; the yellow cup and the
// apple, on top, do not grow. (The blue cup's rim also hides a strip of the apple in it: a
// mutual occlusion that PCNet's one order per pair cannot express, so it is not asked for.)
TEST(ShippedCompletion, BeatsNoCompletionOnRenderedStacks) {
  const Rendered r = Render();
  const LearnedCompleter completer(kModels);
  const auto amodal = completer.Amodal(r.bgr, r.instance, r.box_id);
  std::set<std::string> under;
  for (const Occlusion& o : r.occluded) {
    if (o.name != "blue_bowl" && o.name != "blue_cup") continue;
    SCOPED_TRACE(o.name);
    under.insert(o.name);
    const auto it = amodal.find(o.id);
    ASSERT_NE(it, amodal.end()) << "not found under its occluder";
    const cv::Mat grown = it->second & ~o.visible;
    const double iou = cv::countNonZero(grown & o.hidden) /
                       static_cast<double>(cv::countNonZero(grown | o.hidden));
    EXPECT_GE(iou, 0.5);  // no completion: 0
    const cv::Mat filled = completer.CompleteContent(r.bgr, o.visible, o.hidden);
    cv::Mat none = r.bgr.clone();
    none.setTo(cv::Scalar::all(0), o.hidden);
    const double l1 = HoleL1(filled, o.free, o.hidden), l1_none = HoleL1(none, o.free, o.hidden);
    EXPECT_LT(l1, 0.5 * l1_none) << "L1 " << l1 << " vs " << l1_none << " without completion";
    EXPECT_LT(l1, 0.12);
    // PCNet-C refines the inpainting from the visible object: no worse than it.
    const cv::Rect near =
        (cv::boundingRect(o.visible | o.hidden) + cv::Size(16, 16) - cv::Point(8, 8)) &
        cv::Rect(0, 0, r.bgr.cols, r.bgr.rows);
    const cv::Mat inpainted = InpaintFromVisible(r.bgr(near), o.visible(near));
    const double l1_inpaint = HoleL1(inpainted, o.free(near), o.hidden(near));
    EXPECT_LE(l1, l1_inpaint) << "L1 " << l1 << " vs " << l1_inpaint << " inpainted";
  }
  EXPECT_EQ(under.size(), 2u) << "the scene must hide part of the bowl and the blue cup";
  for (const auto& [name, id] : r.ids) {
    if (name != "yellow_cup" && name != "red_apple") continue;
    const auto it = amodal.find(id);
    const int grown = it == amodal.end() ? 0 : cv::countNonZero(it->second & ~(r.instance == id));
    EXPECT_LT(grown, 100) << name << " grew";
  }
}

// PCNet-C runs at the crop side its weights were trained at (`simip train completion-content
// --crop`): an untrained network saved at 128 px is read as one, and is the inpainting there,
// so the hole is filled and nothing else changes.
TEST(ShippedCompletion, ContentRunsAtItsWeightsCropSide) {
  const std::string dir = (std::filesystem::temp_directory_path() / "simip_completion_c").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* f : {"completion_mask.pt", "segmenter.pt"})
    std::filesystem::copy_file(kModels + "/" + f, dir + "/" + f);
  torch::manual_seed(5);
  PcnetC net(8);
  SaveWeights(*net, NetKind::kCompletionContent, 8, dir + "/completion_content.pt", 128);
  const LearnedCompleter completer(dir);
  EXPECT_EQ(completer.content_crop(), 128);
  EXPECT_EQ(
      LearnedCompleter(kModels).content_crop(),
      ReadWeightsCrop(kModels + "/completion_content.pt", NetKind::kCompletionContent, kCompSize));
  cv::Mat bgr(120, 160, CV_8UC3, cv::Scalar(200, 190, 180)),
      visible = cv::Mat::zeros(120, 160, CV_8UC1);
  cv::circle(bgr, {80, 60}, 30, cv::Scalar(40, 90, 220), -1);
  cv::circle(visible, {80, 60}, 30, 255, -1);
  cv::Mat hole = visible.clone();
  hole.colRange(0, 90).setTo(0);
  visible.setTo(0, hole);
  const cv::Mat out = completer.CompleteContent(bgr, visible, hole);
  ASSERT_EQ(out.size(), bgr.size());
  cv::Mat diff;
  cv::absdiff(out, bgr, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(diff & ~hole), 0);  // only the hole is written
  EXPECT_LT(cv::mean(diff, hole)[0], 40);        // with the object's colour, inpainted
  std::filesystem::remove_all(dir);
}

TEST(ShippedCompletion, BadWeightsAreInputErrors) {
  const std::string dir = (std::filesystem::temp_directory_path() / "simip_completion_w").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  EXPECT_NE(ErrorOf([&] { LearnedCompleter c(dir); }).find("weights file missing"),
            std::string::npos);
  // The segmenter's file where PCNet-M's belongs.
  std::filesystem::copy_file(kModels + "/segmenter.pt", dir + "/completion_mask.pt");
  EXPECT_NE(ErrorOf([&] { LearnedCompleter c(dir); }).find("expected a mask completion"),
            std::string::npos);
  // PCNet-C's file where PCNet-M's belongs, and a truncated one.
  std::filesystem::copy_file(kModels + "/completion_content.pt", dir + "/completion_mask.pt",
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_NE(ErrorOf([&] { LearnedCompleter c(dir); }).find("expected a mask completion"),
            std::string::npos);
  const std::string bytes = ReadFile(kModels + "/completion_mask.pt");
  {
    std::ofstream f(dir + "/completion_mask.pt", std::ios::binary | std::ios::trunc);
    f << bytes.substr(0, bytes.size() / 2);
  }
  EXPECT_NE(ErrorOf([&] { LearnedCompleter c(dir); }).find("completion_mask.pt"),
            std::string::npos);
  // Training without data says so.
  TrainOptions o;
  o.kind = "completion-mask";
  o.data_dirs = {dir};
  o.out = dir + "/never.pt";
  EXPECT_NE(ErrorOf([&] { TrainCompletion(o); }).find("annotations"), std::string::npos);
}

// `--completion learned` with a models folder without the completion weights, and an unknown
// completion: exit 2 with a clean error line.
TEST(ShippedCompletion, CommandLineErrorsExit2) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "simip_completion_cli").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/models");
  for (const char* f : {"detector.pt", "segmenter.pt", "box_segmenter.pt"})
    std::filesystem::copy_file(kModels + "/" + f, dir + "/models/" + f);
  const std::string scene = std::string(SIMIP_SOURCE_DIR) + "/scenes/six_objects.json";
  const std::pair<std::string, std::string> cases[] = {
      {"--perception learned --models " + dir + "/models",
       "error: " + dir + "/models/completion_mask.pt: weights file missing"},
      {"--completion sometimes", "error: --completion: expected learned, oracle, off or on"}};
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

}  // namespace
}  // namespace simip::planner::learned
