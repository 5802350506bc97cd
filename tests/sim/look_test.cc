// The dataset look: it changes colour and never a label; shadows only darken, and darken the
// table on the side of an object away from the light; a texture of --textures appears where
// it is mapped; bad texture folders are clear errors.
#include "sim/render/look.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/errors.h"
#include "core/io.h"
#include "sim/dataset/generator.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/renderer.h"

namespace simip::sim {
namespace {
namespace fs = std::filesystem;

const AssetCatalogue& Cat() { return AssetCatalogue::Default(); }

Renderer& SharedRenderer() {
  static Renderer r(Cat());
  return r;
}

std::vector<BodyState> Settled(const std::string& scene_json) {
  World world(ParseScene(scene_json, "s.json", Cat()), Cat());
  world.Settle();
  return world.State();
}

const std::vector<BodyState>& Scene() {
  static const std::vector<BodyState> s = Settled(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.25, "y": 0.0, "yaw_deg": 0},
    "objects": [{"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.3, "y": -0.2,
                 "yaw_deg": 30, "lying": "vertical"},
                {"name": "yellow_cup", "asset": "yellow_cup", "x": 0.32, "y": 0.18},
                {"name": "blue_bowl", "asset": "blue_bowl", "x": 0.08, "y": 0.2},
                {"name": "red_apple", "asset": "red_apple", "x": 0.1, "y": -0.15},
                {"name": "black_can", "asset": "black_can", "in": "box_a/compartment_1"},
                {"name": "green_cuboid", "asset": "green_cuboid", "x": -0.25, "y": 0.25}]})");
  return s;
}

Look Drawn(const std::string& kinds, uint64_t seed, const TextureSet& set = {},
           bool shadows = false) {
  Look base;
  base.shadows = shadows;
  std::vector<int> ids;
  int box = 0;
  for (const BodyState& s : Scene()) {
    ids.push_back(s.id);
    if (s.is_box) box = s.id;
  }
  return DrawLook(Randomize::Parse(kinds).look, base, seed, set, ids, box);
}

/// Every camera in `look`, with its camera effects, as generate makes them.
Capture Shoot(const Look& look, const Appearance& appearance = {}) {
  Capture c = CaptureState(Scene(), Cat(), SharedRenderer(), CameraRig::Default(), true, appearance,
                           {}, look);
  for (View& v : c.views) {
    if (!look.on) continue;
    ApplyOptics(look, v.rgb);
    ApplyJpeg(look, v.rgb);
  }
  return c;
}

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         std::equal(a.datastart, a.dataend, b.datastart, b.dataend);
}

// Every kind of the look, alone and all together, on every camera: instance, class, depth,
// affordance, compartment and amodal images are byte-identical to the flat look's; the colour
// image is not.
TEST(Look, NeverChangesALabel) {
  const Capture flat = Shoot({});
  for (const std::string kinds :
       {"textures", "materials", "shadows", "background", "blur", "exposure", "jpeg", "all"}) {
    for (uint64_t seed : {1u, 2u}) {
      const Look look = Drawn(kinds, seed, {}, kinds != "shadows");
      const Capture c = Shoot(look);
      ASSERT_EQ(c.views.size(), flat.views.size());
      int rgb_differs = 0;
      for (size_t i = 0; i < c.views.size(); ++i) {
        const View &a = c.views[i], &b = flat.views[i];
        const std::string where = kinds + " seed " + std::to_string(seed) + " " + b.camera.name;
        EXPECT_TRUE(Same(a.instance, b.instance)) << where;
        EXPECT_TRUE(Same(a.class_id, b.class_id)) << where;
        EXPECT_TRUE(Same(a.depth, b.depth)) << where;
        EXPECT_TRUE(Same(a.affordance, b.affordance)) << where;
        EXPECT_TRUE(Same(a.part, b.part)) << where;
        ASSERT_EQ(a.amodal.size(), b.amodal.size()) << where;
        for (const auto& [id, m] : b.amodal) EXPECT_TRUE(Same(a.amodal.at(id), m)) << where;
        rgb_differs += !Same(a.rgb, b.rgb);
      }
      EXPECT_GT(rgb_differs, 0) << kinds;
    }
  }
}

// The colour images of every kind of the look (two seeds, every camera) and the procedural
// textures hash to the values recorded with the code before the look's speed changes (one
// program per surface kind instead of uniform branches; the textures' kind chosen once, not per
// pixel): the same pixels, bit for bit. SIMIP_UPDATE_GOLDEN=1 records them again
// after an intended change of the look.
TEST(Look, ColourImagesHoldThePixelsRecordedBeforeTheSpeedChanges) {
  Json now = Json::object();
  for (const std::string kinds :
       {"shadows", "textures", "materials", "textures,materials", "background", "all"}) {
    for (uint64_t seed : {1u, 2u}) {
      const Capture c = Shoot(Drawn(kinds, seed, {}, true));
      for (const View& v : c.views) {
        now[kinds + " seed " + std::to_string(seed) + " " + v.camera.name] = Sha256Hex(
            std::string_view(reinterpret_cast<const char*>(v.rgb.data), v.rgb.total() * 3));
      }
    }
  }
  // And every kind of procedural texture (two variants).
  for (const std::string kind : {"wood", "marble", "fabric", "stripes", "noise"}) {
    for (uint64_t variant : {3u, 17u}) {
      const auto t = ProceduralTexture(kind, variant);
      now["texture " + kind + " " + std::to_string(variant)] =
          Sha256Hex(std::string_view(reinterpret_cast<const char*>(t->rgb.data()), t->rgb.size()));
    }
  }
  const std::string path = std::string(SIMIP_SOURCE_DIR) + "/tests/data/golden/look_pixels.json";
  if (std::getenv("SIMIP_UPDATE_GOLDEN")) {
    WriteJsonAtomic(path, now);
    GTEST_SKIP() << "golden file written";
  }
  const Json golden = Json::parse(ReadFile(path));
  ASSERT_EQ(golden.size(), now.size());
  for (const auto& [key, hash] : now.items()) EXPECT_EQ(hash, golden.value(key, "")) << key;
}

// With everything else the same, the shadows of the key light darken pixels and brighten
// none; on the table beside a standing cuboid, the side away from the light is darker by more
// than a tenth and the side towards it is unchanged.
TEST(Look, ShadowsDarkenTheTableAwayFromTheLightAndBrightenNothing) {
  Look off;
  off.on = true;
  Look on = off;
  on.shadows = true;
  const View a = Shoot(off).views[0], b = Shoot(on).views[0];
  cv::Mat brighter;
  cv::compare(b.rgb, a.rgb, brighter, cv::CMP_GT);
  EXPECT_EQ(cv::countNonZero(brighter.reshape(1)), 0);
  EXPECT_GT(cv::norm(a.rgb, b.rgb, cv::NORM_L1), 0.0);
  const Eigen::Vector3d l = Appearance().light_dir_W.normalized();
  const Eigen::Vector2d away = -l.head<2>().normalized();
  // The standing cuboid (60 mm tall): 50 mm beyond its centre away from the light is in its
  // shadow; as far towards the light is lit.
  const BodyState* cuboid = nullptr;
  for (const BodyState& s : Scene()) {
    if (s.asset == "blue_cuboid") cuboid = &s;
  }
  ASSERT_NE(cuboid, nullptr);
  const Eigen::Vector2d c = cuboid->X_WO.translation().head<2>();
  auto luma = [&](const View& v, const Eigen::Vector2d& p) {
    const auto uv = v.camera.Project(Eigen::Vector3d(p.x(), p.y(), 0.0));
    const cv::Point q(static_cast<int>(uv->x()), static_cast<int>(uv->y()));
    EXPECT_EQ(v.instance.at<uint16_t>(q), 0) << "not the table at " << p.transpose();
    const cv::Vec3b px = v.rgb.at<cv::Vec3b>(q);
    return (px[0] + px[1] + px[2]) / 3.0;
  };
  const Eigen::Vector2d shadow = c + 0.05 * away, lit = c - 0.06 * away;
  EXPECT_LT(luma(b, shadow), 0.9 * luma(a, shadow));
  EXPECT_EQ(luma(b, lit), luma(a, lit));
}

class TextureDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("simip_look_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// A two-colour texture (left half red, right half green) as the only image of --textures:
// the table shows red where its mapping puts the left half and green where it puts the right.
TEST_F(TextureDir, ATextureAppearsWhereItIsMapped) {
  cv::Mat img(64, 64, CV_8UC3, cv::Scalar(0, 0, 255));
  img(cv::Rect(32, 0, 32, 64)).setTo(cv::Scalar(0, 255, 0));
  ASSERT_TRUE(cv::imwrite((dir_ / "halves.png").string(), img));
  const TextureSet set = TextureSet::FromDir(dir_.string());
  const Look look = Drawn("textures", 5, set);
  ASSERT_EQ(look.table.texture_name, "halves.png");
  const View v = Shoot(look).views[0];
  const double size = look.table.texture_size_m;
  int checked = 0, agree = 0;
  for (int y = 0; y < v.rgb.rows; y += 3) {
    for (int x = 0; x < v.rgb.cols; x += 3) {
      if (v.instance.at<uint16_t>(y, x) != 0) continue;
      const auto p = v.camera.IntersectPlaneZ(x, y, 0.0);
      ASSERT_TRUE(p);
      // Triplanar in the table's frame (the world): the top is mapped by x, y.
      const double u = p->x() / size - std::floor(p->x() / size);
      if (std::abs(u - 0.5) < 0.06 || u < 0.06 || u > 0.94) continue;  // (filtered edges)
      const cv::Vec3b px = v.rgb.at<cv::Vec3b>(y, x);
      const bool red = px[2] > px[1];
      ++checked;
      agree += red == (u < 0.5);
    }
  }
  ASSERT_GT(checked, 10000);
  EXPECT_GT(agree, 0.98 * checked) << agree << " of " << checked;
}

TEST_F(TextureDir, BadFoldersAreClearErrors) {
  auto error = [](const std::string& d) {
    try {
      TextureSet::FromDir(d);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error((dir_ / "nope").string()).find("not a folder"), std::string::npos);
  EXPECT_NE(error(dir_.string()).find("no images"), std::string::npos);
  std::ofstream(dir_ / "broken.png") << "not a png";
  const std::string e = error(dir_.string());
  EXPECT_NE(e.find("broken.png"), std::string::npos) << e;
  EXPECT_NE(e.find("not a readable image"), std::string::npos) << e;
}

// The procedural set: each kind is deterministic in its seed, differs between seeds, and
// tiles (its last and first columns and rows are neighbours like any two inside it).
TEST(ProceduralTexture, DeterministicVariedAndTileable) {
  for (const std::string& kind : ProceduralKinds()) {
    const auto a = ProceduralTexture(kind, 3), b = ProceduralTexture(kind, 3),
               c = ProceduralTexture(kind, 4);
    EXPECT_EQ(a->rgb, b->rgb) << kind;
    EXPECT_NE(a->rgb, c->rgb) << kind;
    const cv::Mat m(a->height, a->width, CV_8UC3, const_cast<uint8_t*>(a->rgb.data()));
    cv::Mat f;
    m.convertTo(f, CV_32FC3);
    auto mean_step = [&](const cv::Mat& p, const cv::Mat& q) {
      return cv::norm(p, q, cv::NORM_L1) / static_cast<double>(p.total() * 3);
    };
    // The step across the seam is no larger than the largest step inside (stripes and grain
    // have sharp edges inside too).
    const int n = a->width;
    double cols = 0, rows = 0;
    for (int i = 0; i + 1 < n; ++i) {
      cols = std::max(cols, mean_step(f.col(i), f.col(i + 1)));
      rows = std::max(rows, mean_step(f.row(i), f.row(i + 1)));
    }
    EXPECT_LE(mean_step(f.col(n - 1), f.col(0)), cols + 1) << kind;
    EXPECT_LE(mean_step(f.row(n - 1), f.row(0)), rows + 1) << kind;
  }
}

// The geometry channels: the table's normal is the world's up seen from the camera, every
// object pixel's NOCS value is its surface point in the object's frame, normalised by the
// object's bounding box; asking for them changes no other image.
TEST(Channels, NormalsAndNocsFollowTheGeometry) {
  Renderer& r = SharedRenderer();
  r.SetScene(DrawablesFromState(Scene()));
  const Camera cam = CameraRig::Default().top;
  const View plain = r.Render(cam);
  RenderFlags flags;
  flags.normals = flags.nocs = true;
  const View v = r.Render(cam, flags);
  EXPECT_TRUE(Same(v.rgb, plain.rgb));
  EXPECT_TRUE(Same(v.instance, plain.instance));
  EXPECT_TRUE(Same(v.depth, plain.depth));
  ASSERT_EQ(v.normals.type(), CV_16UC3);
  ASSERT_EQ(v.nocs.type(), CV_16UC3);
  const Eigen::Matrix3d R_CW = cam.X_WC.linear().transpose();
  const Eigen::Vector3d up_C = R_CW * Eigen::Vector3d::UnitZ();
  auto decode = [](const cv::Vec<uint16_t, 3>& p) -> Eigen::Vector3d {  // stored (z, y, x)
    return Eigen::Vector3d(p[2], p[1], p[0]) / 65535.0;
  };
  int table = 0, table_ok = 0, object = 0, object_ok = 0;
  for (int y = 0; y < v.rgb.rows; y += 2) {
    for (int x = 0; x < v.rgb.cols; x += 2) {
      const int id = v.instance.at<uint16_t>(y, x);
      const Eigen::Vector3d n =
          decode(v.normals.at<cv::Vec<uint16_t, 3>>(y, x)) * 2.0 - Eigen::Vector3d::Ones();
      const Eigen::Vector3d q = decode(v.nocs.at<cv::Vec<uint16_t, 3>>(y, x));
      if (id == 0) {
        ++table;
        table_ok += (n - up_C).norm() < 0.01 && q.isZero();
        continue;
      }
      const BodyState* body = nullptr;
      for (const BodyState& s : Scene()) {
        if (s.id == id) body = &s;
      }
      ASSERT_NE(body, nullptr);
      const Eigen::AlignedBox3d b = Cat().Get(body->asset).LocalBounds();
      const Eigen::Vector3d p_O =
          body->X_WO.inverse() * cam.Unproject(x, y, v.depth.at<float>(y, x));
      const Eigen::Vector3d want =
          (p_O - b.center()) / b.diagonal().norm() + Eigen::Vector3d::Constant(0.5);
      ++object;
      object_ok += (q - want).cwiseAbs().maxCoeff() < 0.01 && std::abs(n.norm() - 1.0) < 0.01;
    }
  }
  ASSERT_GT(table, 10000);
  ASSERT_GT(object, 5000);
  EXPECT_GT(table_ok, 0.999 * table) << table_ok << " of " << table;
  EXPECT_GT(object_ok, 0.98 * object) << object_ok << " of " << object;
}

// The held-out set draws procedural variants the built-in set never draws.
TEST(TextureSet, HeldOutTexturesAreNoneOfTheBuiltIns) {
  const TextureSet builtin = TextureSet::FromArg("builtin"),
                   held_out = TextureSet::FromArg("builtin:held-out");
  std::set<std::string> a, b;
  for (uint64_t seed = 0; seed < 2000; ++seed) {
    a.insert(builtin.Draw(seed).first);
    b.insert(held_out.Draw(seed).first);
  }
  EXPECT_EQ(a.size(), ProceduralKinds().size() * 16);
  EXPECT_EQ(b.size(), ProceduralKinds().size() * 16);
  for (const std::string& name : b) EXPECT_EQ(a.count(name), 0u) << name;
}

}  // namespace
}  // namespace simip::sim
