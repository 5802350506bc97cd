// Golden test of one bundled scene: label images must match bit for bit (hash of the raw
// pixels), RGB within a small tolerance. Regenerate with SIMIP_UPDATE_GOLDEN=1 after an
// intended change to assets, physics or the renderer.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/io.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip::sim {
namespace {

const std::string kGoldenDir = std::string(SIMIP_SOURCE_DIR) + "/tests/data/golden";

std::string HashOf(const cv::Mat& m) {
  return Sha256Hex(
      std::string_view(reinterpret_cast<const char*>(m.data), m.total() * m.elemSize()));
}

TEST(Golden, DesignExampleLabelsAndRgb) {
  const auto& cat = AssetCatalogue::Default();
  const SceneSpec scene =
      LoadScene(std::string(SIMIP_SOURCE_DIR) + "/scenes/design_example.json", cat);
  World world(scene, cat);
  world.Settle();
  Renderer renderer(cat);
  const Capture c = CaptureState(world.State(), cat, renderer, CameraRig::Default(), false);
  const View& v = c.views[0];
  Json now;
  now["instance"] = HashOf(v.instance);
  now["class"] = HashOf(v.class_id);
  now["affordance"] = HashOf(v.affordance);
  now["part"] = HashOf(v.part);
  const std::string json_path = kGoldenDir + "/design_example.json";
  const std::string rgb_path = kGoldenDir + "/design_example_rgb.png";
  if (std::getenv("SIMIP_UPDATE_GOLDEN")) {
    WriteJsonAtomic(json_path, now);
    WritePngAtomic(rgb_path, v.rgb);
    GTEST_SKIP() << "golden files written";
  }
  const Json golden = Json::parse(ReadFile(json_path));
  for (const char* key : {"instance", "class", "affordance", "part"}) {
    EXPECT_EQ(now[key], golden[key]) << key << " differs from " << json_path;
  }
  const cv::Mat rgb = cv::imread(rgb_path, cv::IMREAD_COLOR);
  ASSERT_EQ(rgb.size(), v.rgb.size());
  cv::Mat diff;
  cv::absdiff(rgb, v.rgb, diff);
  EXPECT_LT(cv::mean(diff)[0], 1.0);
  EXPECT_LT(cv::countNonZero(diff.reshape(1) > 8), static_cast<int>(diff.total() / 1000));
}

}  // namespace
}  // namespace simip::sim
