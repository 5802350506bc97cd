// The shipped example meshes (assets/examples/) through the whole world: exact silhouettes,
// resting heights, cavities that hold, textures, units and duplicates.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "core/io.h"
#include "sim/assets/rest_poses.h"
#include "sim/physics/executor.h"
#include "sim/physics/judge.h"
#include "sim/physics/world.h"
#include "sim/physics/world_gripper.h"
#include "sim/render/renderer.h"
#include "sim/spec/scene_spec.h"
#include "test_util.h"

namespace simip::sim {
namespace {

namespace fs = std::filesystem;

const std::string kExamples = std::string(SIMIP_SOURCE_DIR) + "/assets/examples";

const AssetCatalogue& Examples() {
  static const AssetCatalogue cat = AssetCatalogue::WithUserDirs(kExamples);
  return cat;
}

Eigen::Isometry3d At(double x, double y, double yaw_deg, const AssetDef& a) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, 0);
  X.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X * a.PoseOffset(false);
}

// The file's own triangles, projected at X_WO (a point p of the file is at X_WO · s·p),
// filled: the silhouette anyone can compute from our labels.
cv::Mat ProjectedSilhouette(const AssetDef& a, const Eigen::Isometry3d& X_WO, const Camera& cam) {
  cv::Mat mask(cam.height, cam.width, CV_8U, cv::Scalar(0));
  const MeshFile file = LoadMeshFile(a.mesh->visual.path, 1.0);  // the file's own numbers
  const double s = a.mesh->scale;
  for (const auto& g : file.groups) {
    for (const auto& t : g.triangles) {
      std::vector<cv::Point> poly;
      for (int k = 0; k < 3; ++k) {
        const auto uv = cam.Project(X_WO * (s * g.positions[t[k]]));
        poly.emplace_back(static_cast<int>(std::lround(uv->x() * 16)),
                          static_cast<int>(std::lround(uv->y() * 16)));
      }
      cv::fillConvexPoly(mask, poly, cv::Scalar(255), cv::LINE_8, 4);
    }
  }
  return mask;
}

double IoU(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 0.0;
}

TEST(MeshAssets, ExamplesLoadWithTheirShapes) {
  const AssetDef& mug = Examples().Get("mug");
  EXPECT_EQ(mug.shape, ShapeKind::kMesh);
  EXPECT_TRUE(mug.is_container());
  EXPECT_NEAR(mug.inner_radius(), 0.036, 0.002);  // 72 mm inside
  EXPECT_NEAR(mug.cavity_floor(), 0.006, 0.0015);
  EXPECT_NEAR(mug.cavity_rim(), 0.095, 0.0015);
  EXPECT_GT(mug.mesh->parts.size(), 8u);  // decomposed, not one hull
  EXPECT_EQ(mug.affordances.inside, kHole);
  const AssetDef& tray = Examples().Get("tray");
  EXPECT_FALSE(tray.is_container());  // 12 mm deep: a tray, not a cup
  EXPECT_TRUE(tray.mesh->support);
  EXPECT_EQ(tray.affordances.top, kGrasp | kPlaceOn);
  // y up: its resting height is the file's y extent (16 mm), not its z extent.
  EXPECT_NEAR(tray.RestingHeight(false), 0.016, 1e-4);
  const AssetDef& bottle = Examples().Get("bottle");
  EXPECT_FALSE(bottle.is_container());
  EXPECT_EQ(bottle.mesh->parts.size(), 1u);
  EXPECT_NEAR(bottle.RestingHeight(false), 0.150, 1e-4);
  const AssetDef& crate = Examples().Get("crate");
  EXPECT_NEAR(crate.mesh->volume_m3, 0.12 * 0.07 * 0.05, 1e-9);  // cm file
  ASSERT_FALSE(crate.mesh->visual.materials.empty());
  bool textured = false;
  for (const auto& m : crate.mesh->visual.materials) textured |= m.texture != nullptr;
  EXPECT_TRUE(textured);
}

TEST(MeshAssets, UserAssetsMayNotTakeABuiltInName) {
  const fs::path dir = fs::temp_directory_path() / "simip_mesh_name_clash";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(kExamples + "/bottle.ply", dir / "bottle.ply");
  std::ofstream(dir / "red_apple.json")
      << R"({"format": "simip-asset/1", "name": "red_apple", "class": "apple",
  "shape": {"type": "mesh", "visual": "bottle.ply", "unit": "m"},
  "mass_kg": 0.2, "friction": 0.7})";
  try {
    AssetCatalogue::WithUserDirs(dir.string());
    FAIL() << "a user's red_apple was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("red_apple.json:1: name: \"red_apple\" is taken by"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

class MeshRenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = new Renderer(Examples()); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static Renderer* renderer_;
};
Renderer* MeshRenderTest::renderer_ = nullptr;

TEST_F(MeshRenderTest, SilhouetteMatchesTheFileAtItsPose) {
  const Camera cam = CameraRig::Default().top;
  for (const char* name : {"mug", "bottle", "tray", "crate"}) {
    SCOPED_TRACE(name);
    const AssetDef& a = Examples().Get(name);
    const Eigen::Isometry3d X = At(0.031, -0.017, 23, a);
    renderer_->SetScene({{name, X, 5, a.cls}});
    const View v = renderer_->Render(cam);
    const cv::Mat amodal = v.amodal.at(5);
    const double iou = IoU(amodal, ProjectedSilhouette(a, X, cam));
    EXPECT_GE(iou, 0.95);
    std::printf("%s: amodal silhouette IoU against the file at X_WO %.4f\n", name, iou);
    // Labels follow the instance exactly.
    EXPECT_EQ(cv::countNonZero((v.class_id == static_cast<int>(a.cls)) != (v.instance == 5)), 0);
  }
}

TEST_F(MeshRenderTest, TheMugsInsideIsAHoleAndItsOutsideGrasp) {
  const Camera cam = CameraRig::Default().top;
  const AssetDef& a = Examples().Get("mug");
  const Eigen::Isometry3d X = At(0, 0, 0, a);
  renderer_->SetScene({{"mug", X, 3, a.cls}});
  const View v = renderer_->Render(cam);
  const auto c = cam.Project(X * a.X_OC() * Eigen::Vector3d(0, 0, a.cavity_floor()));
  EXPECT_EQ(v.affordance.at<uint8_t>(static_cast<int>(c->y()), static_cast<int>(c->x())), kHole);
  EXPECT_GT(cv::countNonZero(v.affordance == (kGrasp | kObstruct)), 100);
}

TEST_F(MeshRenderTest, TheCratesTextureIsVisibleWhereItIsMapped) {
  const Camera cam = CameraRig::Default().top;
  const AssetDef& a = Examples().Get("crate");
  renderer_->SetScene({{"crate", At(0, 0, 0, a), 4, a.cls}});
  const View v = renderer_->Render(cam);
  // The label's stripes: blue (40, 90, 200) and yellow (235, 180, 40) squares, lit.
  int blue = 0, yellow = 0, on = 0;
  for (int r = 0; r < v.rgb.rows; ++r) {
    for (int col = 0; col < v.rgb.cols; ++col) {
      if (v.instance.at<uint16_t>(r, col) != 4) continue;
      ++on;
      const cv::Vec3b bgr = v.rgb.at<cv::Vec3b>(r, col);
      blue += bgr[0] > bgr[2] + 40;
      yellow += bgr[2] > bgr[0] + 60 && bgr[1] > bgr[0] + 40;
    }
  }
  ASSERT_GT(on, 1000);
  EXPECT_GT(blue, on / 5);
  EXPECT_GT(yellow, on / 5);
}

SceneSpec Scene(const std::string& json) { return ParseScene(json, "test.json", Examples()); }

TEST(MeshWorld, EveryExampleRestsOnTheTableWithin3mm) {
  for (const char* name : {"mug", "bottle", "tray", "crate"}) {
    SCOPED_TRACE(name);
    World w(Scene(std::string(R"({"format": "simip-scene/1",
      "box": {"asset": "box_a", "x": -0.25, "y": 0, "yaw_deg": 0},
      "objects": [{"name": "o", "asset": ")") +
                  name + R"(", "x": 0.2, "y": 0.05, "yaw_deg": 30}]})"),
            Examples());
    w.Settle(1500);
    const BodyState s = Find(w.State(), "o");
    const AssetDef& a = Examples().Get(name);
    double lowest = 1e9;
    for (const auto& g : a.mesh->visual.groups)
      for (const auto& p : g.positions) lowest = std::min(lowest, (s.X_WO * p).z());
    EXPECT_GT(lowest, -0.0005);
    EXPECT_LT(lowest, 0.003);
    std::printf("%s: lowest point %.2f mm above the table\n", name, lowest * 1e3);
  }
}

// The gripper carries the apple over the mug and opens 15 mm above its rim: with the mug's
// decomposed parts the apple falls into the cavity and rests on the 6 mm floor; with the mug's
// hull as its collision the cavity is solid and the apple stays on top.
double AppleDroppedOverMug(const AssetCatalogue& cat, const std::string& mug_asset,
                           std::string* container) {
  World w(ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.25, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "mug", "asset": ")" +
                         mug_asset + R"(", "x": 0.2, "y": 0.05, "yaw_deg": 0},
                {"name": "red_apple", "asset": "red_apple", "x": 0.1, "y": -0.2}]})",
                     "t.json", cat),
          cat);
  w.Settle(500);
  const auto before = w.State();
  const BodyState &mug = Find(before, "mug"), &apple = Find(before, "red_apple");
  const AssetDef &ma = cat.Get(mug_asset), &aa = cat.Get("red_apple");
  GripperCommand cmd;
  cmd.grasp_W = apple.X_WO * Eigen::Vector3d(0, 0, 2 * aa.radius);
  const Eigen::Vector3d axis_W = mug.X_WO * ma.X_OC() * Eigen::Vector3d(0, 0, ma.cavity_rim());
  cmd.place_gripper_W = axis_W + Eigen::Vector3d(0, 0, 0.015 + 2 * aa.radius);
  cmd.release_height_m = 0.0;
  WorldGripper gripper(w);
  const ExecutionResult r = ExecuteAction(gripper, cmd);
  EXPECT_TRUE(r.grasped);
  EXPECT_TRUE(r.released);
  w.Settle(1500);
  const BodyState after = Find(w.State(), "red_apple");
  *container = after.container;
  return after.X_WO.translation().z();
}

TEST(MeshWorld, AnAppleDroppedIntoTheMugEndsInItsCavityButOnItsHull) {
  std::string container;
  const double z = AppleDroppedOverMug(Examples(), "mug", &container);
  EXPECT_EQ(container, "mug");
  EXPECT_LT(z, 0.012);  // on the 6 mm floor (the apple frame is at its lowest point)
  std::printf("apple dropped into the decomposed mug: lowest point %.1f mm\n", z * 1e3);

  const fs::path dir = fs::temp_directory_path() / "simip_mug_hull";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"mug.obj", "mug.mtl"}) fs::copy_file(kExamples + "/" + f, dir / f);
  std::ofstream(dir / "mug_hull.json")
      << R"({"format": "simip-asset/1", "name": "mug_hull", "class": "cup",
  "shape": {"type": "mesh", "visual": "mug.obj", "unit": "mm", "collision": "hull"},
  "mass_kg": 0.3, "friction": 0.7})";
  const AssetCatalogue hull_cat = AssetCatalogue::WithUserDirs(dir.string());
  const double z_hull = AppleDroppedOverMug(hull_cat, "mug_hull", &container);
  EXPECT_GT(z_hull, 0.09);  // on the hull's top at 95 mm
  std::printf("apple dropped onto the mug's hull: lowest point %.1f mm\n", z_hull * 1e3);
  fs::remove_all(dir);
}

TEST(MeshWorld, TheSameMugInMillimetresAndInMetresIsTheSameScene) {
  const fs::path dir = fs::temp_directory_path() / "simip_mug_m";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Rewrite the OBJ with every coordinate divided by 1000.
  std::ifstream in(kExamples + "/mug.obj");
  std::ofstream out(dir / "mug_m.obj");
  std::string line;
  while (std::getline(in, line)) {
    double x, y, z;
    if (std::sscanf(line.c_str(), "v %lf %lf %lf", &x, &y, &z) == 3) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "v %.7f %.7f %.7f", x / 1000, y / 1000, z / 1000);
      out << buf << "\n";
    } else if (line.rfind("mtllib", 0) != 0) {
      out << line << "\n";
    }
  }
  out.close();
  std::ofstream(dir / "mug_m.json")
      << R"({"format": "simip-asset/1", "name": "mug_m", "class": "cup",
  "shape": {"type": "mesh", "visual": "mug_m.obj", "unit": "m", "collision": "decompose"},
  "color": [0.85, 0.25, 0.2], "mass_kg": 0.3, "friction": 0.7})";
  const AssetCatalogue cat = AssetCatalogue::WithUserDirs(kExamples + ":" + dir.string());
  const AssetDef &mm = cat.Get("mug"), &m = cat.Get("mug_m");
  EXPECT_TRUE(mm.LocalBounds().isApprox(m.LocalBounds(), 1e-6));
  EXPECT_EQ(mm.mesh->parts.size(), m.mesh->parts.size());
  EXPECT_NEAR(mm.mesh->volume_m3, m.mesh->volume_m3, 1e-9);
  EXPECT_NEAR(mm.inner_radius(), m.inner_radius(), 1e-6);
  auto settle = [&](const char* asset) {
    World w(ParseScene(std::string(R"({"format": "simip-scene/1",
      "box": {"asset": "box_a", "x": -0.25, "y": 0, "yaw_deg": 0},
      "objects": [{"name": "o", "asset": ")") +
                           asset + R"(", "x": 0.2, "y": 0.05, "yaw_deg": 30}]})",
                       "t.json", cat),
            cat);
    w.Settle(1000);
    return Find(w.State(), "o").X_WO;
  };
  const Eigen::Isometry3d a = settle("mug"), b = settle("mug_m");
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(), 1e-3);
  fs::remove_all(dir);
}

// Rest poses by physics: the crate (12 x 7 x 5 cm) dropped 48 times rests flat (either face,
// 5 cm high) or on a side (7 or 12 cm high); "poses": "auto" makes its most frequent side pose
// its vertical pose, which the scene's "lying" and the world's state then use.
TEST(MeshWorld, RestPosesComeFromDroppingTheObject) {
  const AssetDef& crate = Examples().Get("crate");
  const std::vector<RestPose> poses = FindRestPoses(*crate.mesh);
  ASSERT_FALSE(poses.empty());
  double total = 0, flat = 0, side = 0;
  for (const auto& p : poses) {
    total += p.fraction;
    std::printf("crate rest pose: %.0f%% tilt %.1f deg height %.1f mm\n", 100 * p.fraction,
                p.tilt_deg, p.height_m * 1e3);
    if ((p.tilt_deg < 10 || p.tilt_deg > 170) && std::abs(p.height_m - 0.05) < 0.002)
      flat += p.fraction;
    if (std::abs(p.tilt_deg - 90) < 10 &&
        (std::abs(p.height_m - 0.07) < 0.002 || std::abs(p.height_m - 0.12) < 0.002))
      side += p.fraction;
  }
  EXPECT_NEAR(total, 1.0, 1e-9);
  EXPECT_GT(flat, 0.3);  // the largest faces win most drops
  EXPECT_GT(side, 0.0);
  EXPECT_NEAR(flat + side, 1.0, 1e-9);  // nothing rests on an edge
  ASSERT_TRUE(crate.has_vertical);
  const double h = crate.RestingHeight(true);
  EXPECT_TRUE(std::abs(h - 0.07) < 0.002 || std::abs(h - 0.12) < 0.002) << h;
  // Cached: the second call reads the same poses back.
  const std::vector<RestPose> again = FindRestPoses(*crate.mesh);
  ASSERT_EQ(again.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) EXPECT_EQ(again[i].R, poses[i].R);

  World w(Scene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.25, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "crate", "asset": "crate", "x": 0.2, "y": 0.0, "lying": "vertical"}]})"),
          Examples());
  w.Settle(1500);
  const BodyState s = Find(w.State(), "crate");
  EXPECT_TRUE(s.vertical);
  double top = -1e9;
  for (const auto& p : crate.mesh->hull_points) top = std::max(top, (s.X_WO * p).z());
  EXPECT_NEAR(top, h, 0.002);  // still standing on its side
}

TEST(MeshWorld, TwoIdenticalBottlesAreTwoBodiesAndTwoInstances) {
  const SceneSpec s = Scene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.25, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "bottle_1", "asset": "bottle", "x": 0.1, "y": -0.2},
                {"name": "bottle_2", "asset": "bottle", "x": 0.3, "y": -0.2}]})");
  World w(s, Examples());
  w.Settle(500);
  const auto states = w.State();
  const BodyState &a = Find(states, "bottle_1"), &b = Find(states, "bottle_2");
  EXPECT_EQ(a.asset, b.asset);
  EXPECT_NEAR((a.X_WO.translation() - b.X_WO.translation()).norm(), 0.2, 0.002);
  Renderer r(Examples());
  std::vector<Drawable> d;
  int id = 1;
  for (const auto& st : states) d.push_back({st.asset, st.X_WO, id++, st.cls});
  r.SetScene(d);
  const View v = r.Render(CameraRig::Default().top);
  for (int i = 1; i < id; ++i) EXPECT_GT(cv::countNonZero(v.instance == i), 500) << i;
}

}  // namespace
}  // namespace simip::sim
