// The cached reading of a mesh file: the same MeshFile as a fresh one, and never used once the
// file or anything it refers to (its MTL, its textures) has changed.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "sim/assets/mesh_file.h"

namespace simip::sim {
namespace {

namespace fs = std::filesystem;

class MeshCache : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("simip_mesh_cache_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "cache");
    setenv("SIMIP_CACHE", (dir_ / "cache").c_str(), 1);
    // A textured square and its material.
    std::ofstream(dir_ / "sq.obj") << "mtllib sq.mtl\n"
                                      "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\n"
                                      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl m\n"
                                      "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    WriteMtl("0.2 0.4 0.6");
    WriteTexture(cv::Scalar(10, 20, 30));
  }
  void TearDown() override {
    unsetenv("SIMIP_CACHE");
    fs::remove_all(dir_);
  }
  void WriteMtl(const std::string& kd) {
    std::ofstream(dir_ / "sq.mtl") << "newmtl m\nKd " << kd << "\nmap_Kd tex.png\n";
  }
  void WriteTexture(const cv::Scalar& bgr) {
    cv::imwrite((dir_ / "tex.png").string(), cv::Mat(4, 4, CV_8UC3, bgr));
  }
  MeshFile Load() { return LoadMeshFile((dir_ / "sq.obj").string(), 1.0); }
  size_t CacheEntries() {
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir_ / "cache" / "mesh")) n += e.is_regular_file();
    return n;
  }
  fs::path dir_;
};

void ExpectSame(const MeshFile& a, const MeshFile& b) {
  ASSERT_EQ(a.groups.size(), b.groups.size());
  for (size_t i = 0; i < a.groups.size(); ++i) {
    EXPECT_EQ(a.groups[i].positions, b.groups[i].positions);
    EXPECT_EQ(a.groups[i].normals, b.groups[i].normals);
    EXPECT_EQ(a.groups[i].uvs, b.groups[i].uvs);
    EXPECT_EQ(a.groups[i].triangles, b.groups[i].triangles);
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].color, b.materials[i].color);
    ASSERT_EQ(a.materials[i].texture != nullptr, b.materials[i].texture != nullptr);
    if (a.materials[i].texture) {
      EXPECT_EQ(a.materials[i].texture->rgb, b.materials[i].texture->rgb);
    }
  }
  EXPECT_EQ(a.sha256, b.sha256);
  EXPECT_EQ(a.sources, b.sources);
  EXPECT_EQ(a.warnings, b.warnings);
}

// The square's material (the file's `m`, whose colour the MTL states).
const MeshMaterial& Textured(const MeshFile& m) {
  for (const auto& mat : m.materials) {
    if (mat.color_from_file) return mat;
  }
  ADD_FAILURE() << "no material from the MTL";
  return m.materials.front();
}

TEST_F(MeshCache, ACachedReadingIsTheFreshOne) {
  const MeshFile fresh = Load();
  EXPECT_EQ(CacheEntries(), 1u);
  // The reading records the MTL and the texture it looked at.
  bool mtl = false, tex = false;
  for (const auto& s : fresh.sources) {
    mtl |= fs::path(s).filename() == "sq.mtl";
    tex |= fs::path(s).filename() == "tex.png";
  }
  EXPECT_TRUE(mtl && tex);
  ExpectSame(fresh, Load());
}

TEST_F(MeshCache, AChangedTextureOrMaterialIsReadAgain) {
  Load();
  WriteTexture(cv::Scalar(200, 100, 50));
  const MeshFile t = Load();
  EXPECT_EQ(Textured(t).texture->rgb[0], 50);  // RGB of BGR (200, 100, 50)
  WriteMtl("0.9 0.1 0.1");
  const MeshFile m = Load();
  EXPECT_FLOAT_EQ(Textured(m).color.x(), 0.9f);
}

TEST_F(MeshCache, ATextureThatAppearsIsUsed) {
  fs::remove(dir_ / "tex.png");
  const MeshFile without = Load();
  EXPECT_EQ(Textured(without).texture, nullptr);
  ASSERT_FALSE(without.warnings.empty());
  WriteTexture(cv::Scalar(1, 2, 3));
  const MeshFile with = Load();
  ASSERT_NE(Textured(with).texture, nullptr);
  EXPECT_TRUE(with.warnings.empty());
}

TEST_F(MeshCache, ADamagedEntryIsNotUsed) {
  const MeshFile fresh = Load();
  for (const auto& e : fs::directory_iterator(dir_ / "cache" / "mesh")) {
    fs::resize_file(e.path(), fs::file_size(e.path()) / 2);
  }
  ExpectSame(fresh, Load());
  for (const auto& e : fs::directory_iterator(dir_ / "cache" / "mesh")) {
    std::ofstream(e.path(), std::ios::binary) << "simip-mesh/2\ngarbage";
  }
  ExpectSame(fresh, Load());
}

// A reading cached through a relative path (from the file's folder) and loaded again through
// the absolute one names the file as the second caller does: a test in another folder once got
// the relative name, which it could not open.
TEST_F(MeshCache, ACachedReadingNamesTheFileAsItsCallerDoes) {
  const fs::path here = fs::current_path();
  fs::current_path(dir_);
  const MeshFile relative = LoadMeshFile("sq.obj", 1.0);
  fs::current_path(here);
  EXPECT_EQ(relative.path, "sq.obj");
  EXPECT_EQ(CacheEntries(), 1u);
  const MeshFile absolute = Load();
  EXPECT_EQ(CacheEntries(), 1u);  // (the same entry: the key is the absolute path)
  EXPECT_EQ(absolute.path, (dir_ / "sq.obj").string());
}

}  // namespace
}  // namespace simip::sim
