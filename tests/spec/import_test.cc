// `simip assets import`: single-link URDF objects and bare meshes become mesh assets.
#include "sim/assets/import.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/errors.h"
#include "core/io.h"
#include "sim/spec/asset.h"

namespace simip::sim {
namespace {

namespace fs = std::filesystem;

const std::string kExamples = std::string(SIMIP_SOURCE_DIR) + "/assets/examples";

class Import : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("simip_import_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "meshes");
    fs::copy_file(kExamples + "/bottle.ply", dir_ / "meshes" / "bottle.ply");
    fs::copy_file(kExamples + "/mug.obj", dir_ / "meshes" / "mug.obj");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Urdf(const std::string& body) {
    const fs::path p = dir_ / "obj.urdf";
    std::ofstream(p) << "<?xml version=\"1.0\"?>\n<robot name=\"jar\">\n" << body << "</robot>\n";
    return p.string();
  }
  std::string Error(const std::string& file, ImportOptions o) {
    try {
      ImportAsset(file, o);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  ImportOptions Out() {
    ImportOptions o;
    o.out_dir = (dir_ / "assets").string();
    o.cls = "can";
    return o;
  }
  fs::path dir_;
};

const char* kLink = R"(  <link name="body">
    <inertial><mass value="0.42"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
    <visual>
      <geometry><mesh filename="package://jar/meshes/bottle.ply" scale="0.5 0.5 0.5"/></geometry>
      <material name="glass"><color rgba="0.2 0.6 0.3 1"/></material>
    </visual>
    <collision><geometry><mesh filename="meshes/bottle.ply" scale="0.5 0.5 0.5"/></geometry></collision>
  </link>
)";

TEST_F(Import, AUrdfsMassScaleAndColourAreRead) {
  const ImportResult r = ImportAsset(Urdf(kLink), Out());
  EXPECT_EQ(fs::path(r.asset_file).filename(), "jar.json");
  const AssetDef a = LoadAsset(r.asset_file);
  EXPECT_EQ(a.name, "jar");
  EXPECT_EQ(a.cls, ObjectClass::kCan);
  EXPECT_DOUBLE_EQ(a.mass_kg, 0.42);
  EXPECT_NEAR(a.RestingHeight(false), 0.075, 1e-6);  // the 150 mm bottle at scale 0.5
  EXPECT_NEAR(a.color.x(), 0.2f, 1e-6);
  EXPECT_NEAR(a.color.y(), 0.6f, 1e-6);
  EXPECT_EQ(a.mesh->collision, "hull");  // the same mesh as the visual
}

TEST_F(Import, AVisualOriginMovesTheMeshInTheObjectFrame) {
  std::string link = kLink;
  link.replace(link.find("<visual>"), 8, "<visual><origin xyz=\"0 0 0.01\" rpy=\"0 0 0\"/>");
  link.replace(link.find("<collision>"), 11, "<collision><origin xyz=\"0 0 0.01\" rpy=\"0 0 0\"/>");
  const AssetDef a = LoadAsset(ImportAsset(Urdf(link), Out()).asset_file);
  EXPECT_NEAR(a.LocalBounds().min().z(), 0.01, 1e-9);
  EXPECT_NEAR(a.RestingHeight(false), 0.075, 1e-6);
}

TEST_F(Import, ABareMeshGetsItsUnitAndADecompositionWhenClosed) {
  ImportOptions o = Out();
  o.cls = "cup";
  o.unit = "mm";
  const AssetDef a = LoadAsset(ImportAsset((dir_ / "meshes" / "mug.obj").string(), o).asset_file);
  EXPECT_EQ(a.name, "mug");
  EXPECT_EQ(a.mesh->collision, "decompose");
  EXPECT_TRUE(a.is_container());
  EXPECT_DOUBLE_EQ(a.mass_kg, 0.1);
}

TEST_F(Import, BadUrdfsNameTheFileAndLineAndWriteNothing) {
  const std::string urdf = (dir_ / "obj.urdf").string();
  EXPECT_NE(Error(Urdf("  <link name=\"a\">\n  </lnk>\n"), Out())
                .find(urdf + ":4: urdf: not well-formed XML"),
            std::string::npos);
  std::string missing = kLink;
  missing.replace(missing.find("package://jar/meshes/bottle.ply"), 31, "meshes/gone.ply");
  EXPECT_NE(Error(Urdf(missing), Out()).find(urdf + ":6: visual: mesh meshes/gone.ply not found"),
            std::string::npos);
  std::string two = std::string(kLink) +
                    "  <link name=\"lid\"/>\n  <joint name=\"j\" type=\"fixed\">"
                    "<parent link=\"body\"/><child link=\"lid\"/></joint>\n";
  EXPECT_NE(Error(Urdf(two), Out()).find(urdf + ":3: urdf: 2 links; simip imports single-link"),
            std::string::npos);
  std::string skew = kLink;
  skew.replace(skew.find("scale=\"0.5 0.5 0.5\""), 19, "scale=\"0.5 0.5 1\"");
  EXPECT_NE(Error(Urdf(skew), Out()).find("visual: non-uniform mesh scale"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "assets" / "jar.json"));
  ImportOptions no_unit = Out();
  EXPECT_NE(
      Error((dir_ / "meshes" / "mug.obj").string(), no_unit).find("--unit: give the mesh's unit"),
      std::string::npos);
}

}  // namespace
}  // namespace simip::sim
