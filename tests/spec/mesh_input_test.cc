// Bad mesh assets: one `file:line: field: what` per problem, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/errors.h"
#include "core/io.h"
#include "sim/spec/asset.h"

namespace simip::sim {
namespace {

namespace fs = std::filesystem;

const std::string kExamples = std::string(SIMIP_SOURCE_DIR) + "/assets/examples";

class MeshInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("simip_mesh_input_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  // An asset whose shape is `shape` (line 4 of the file).
  std::string Error(const std::string& shape) {
    Write("a.json",
          "{\n  \"format\": \"simip-asset/1\",\n  \"name\": \"a\", \"class\": \"cup\",\n  "
          "\"shape\": " +
              shape + ",\n  \"mass_kg\": 0.2, \"friction\": 0.7\n}\n");
    try {
      LoadAsset((dir_ / "a.json").string());
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
};

TEST_F(MeshInput, EveryBadMeshIsNamedWithItsLine) {
  const std::string json = (dir_ / "a.json").string();
  EXPECT_NE(Error(R"({"type": "mesh", "visual": "nope.obj", "unit": "mm"})")
                .find(json + ":4: shape.visual: nope.obj: no such mesh file"),
            std::string::npos);
  Write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const std::string points = Error(R"({"type": "mesh", "visual": "points.obj", "unit": "mm"})");
  EXPECT_NE(points.find(json + ":4: shape.visual: points.obj: "), std::string::npos) << points;
  EXPECT_TRUE(points.find("no faces") != std::string::npos ||
              points.find("no triangles") != std::string::npos)
      << points;
  Write("garbage.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  const std::string garbage = Error(R"({"type": "mesh", "visual": "garbage.ply", "unit": "mm"})");
  EXPECT_NE(garbage.find(json + ":4: shape.visual: garbage.ply: "), std::string::npos) << garbage;
  Write("inf.obj", "v 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string inf = Error(R"({"type": "mesh", "visual": "inf.obj", "unit": "mm"})");
  EXPECT_NE(inf.find(json + ":4: shape."), std::string::npos) << inf;
  fs::copy_file(kExamples + "/mug.obj", dir_ / "mug.obj");
  const std::string big = Error(R"({"type": "mesh", "visual": "mug.obj", "unit": "m"})");
  EXPECT_NE(big.find(json + ":4: shape.unit: the mesh is 111.5 m across after its unit"),
            std::string::npos)
      << big;
  fs::copy_file(kExamples + "/bottle.ply", dir_ / "bottle.ply");
  const std::string small = Error(R"({"type": "mesh", "visual": "bottle.ply", "unit": "mm"})");
  EXPECT_NE(small.find(json + ":4: shape.unit: the mesh is 0.00015 m across"), std::string::npos)
      << small;
  EXPECT_NE(Error(R"({"type": "mesh", "visual": "mug.obj", "unit": "inch"})")
                .find(json + ":4: shape.unit: unknown unit \"inch\" (expected m, cm or mm)"),
            std::string::npos);
  EXPECT_NE(Error(R"({"type": "mesh", "visual": "mug.obj"})")
                .find(json + ":4: shape.unit: missing: the mesh file's unit"),
            std::string::npos);
  // An open surface (one triangle fan, no bottom) cannot be decomposed into a solid.
  Write("open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
  const std::string open = Error(R"({"type": "mesh", "visual": "open.obj", "unit": "cm",
                                     "collision": "decompose"})");
  EXPECT_NE(open.find(json + ":5: shape.collision: open.obj: \"decompose\" needs a closed surface"),
            std::string::npos)
      << open;
  EXPECT_NE(
      Error(R"({"type": "mesh", "visual": "open.obj", "unit": "cm", "collision": "parts.obj"})")
          .find(json + ":4: shape.collision: parts.obj: no such mesh file"),
      std::string::npos);
}

TEST_F(MeshInput, AMissingTextureIsAWarningAndTheColourStays) {
  Write("t.obj",
        "mtllib t.mtl\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nvt 0 0\nvt 1 0\nvt 0 1\n"
        "usemtl m\nf 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 2/2 3/3 4/1\nf 3/3 1/1 4/2\n");
  Write("t.mtl", "newmtl m\nKd 0.2 0.4 0.6\nmap_Kd gone.png\n");
  const MeshFile f = LoadMeshFile((dir_ / "t.obj").string(), 1.0);
  ASSERT_EQ(f.warnings.size(), 1u);
  EXPECT_NE(f.warnings[0].find("gone.png is missing"), std::string::npos) << f.warnings[0];
  bool coloured = false;
  for (const auto& m : f.materials)
    coloured |= m.color_from_file && std::abs(m.color.y() - 0.4f) < 1e-6;
  EXPECT_TRUE(coloured);
}

// Mutated bytes of every example mesh: an error or a mesh, never a crash.
TEST_F(MeshInput, MutatedMeshFilesNeverCrash) {
  std::mt19937 rng(7);
  int errors = 0, loaded = 0;
  for (const char* name : {"mug.obj", "bottle.ply", "tray.stl", "crate.obj"}) {
    const std::string bytes = ReadFile(kExamples + "/" + name);
    for (int round = 0; round < 40; ++round) {
      std::string b = bytes;
      const int edits = 1 + static_cast<int>(rng() % 8);
      for (int e = 0; e < edits; ++e) {
        const size_t at = rng() % b.size();
        switch (rng() % 3) {
          case 0:
            b[at] = static_cast<char>(rng());
            break;
          case 1:
            b.erase(at, 1 + rng() % 64);
            break;
          default:
            b.insert(at, static_cast<size_t>(1 + rng() % 16), static_cast<char>(rng()));
            break;
        }
        if (b.empty()) b.push_back('x');  // (not `b = "x"`: a GCC 12 -Wrestrict false positive)
      }
      const fs::path p = dir_ / name;
      std::ofstream(p, std::ios::binary) << b;
      try {
        const MeshFile f = LoadMeshFile(p.string(), 0.001);
        for (const auto& g : f.groups)
          for (const auto& v : g.positions) ASSERT_TRUE(v.allFinite());
        ++loaded;
      } catch (const InputError&) {
        ++errors;
      }
    }
  }
  EXPECT_EQ(errors + loaded, 160);
}

}  // namespace
}  // namespace simip::sim
