// Mesh assets: import + decomposition of a 10k-triangle mesh (fresh and cached), and a top
// frame with five textured 10k-triangle meshes against the same frame of primitives.
// Run: build/bench/asset_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/renderer.h"

namespace simip::sim {
namespace {

namespace fs = std::filesystem;

const fs::path kDir = fs::temp_directory_path() / "simip_asset_bench";

// A mug-like vessel (outer wall, rim, inner wall, floor, bottom) revolved with `segments`
// around z: 12 triangles per segment (10080 with 840).
void WriteVessel(const fs::path& obj, int segments) {
  const double prof[6][2] = {{0, 0}, {40, 0}, {40, 95}, {36, 95}, {36, 6}, {0, 6}};
  std::ofstream f(obj);
  for (const auto& p : prof) {
    for (int k = 0; k < segments; ++k) {
      const double t = 2 * M_PI * k / segments;
      f << "v " << p[0] * std::cos(t) << " " << p[0] * std::sin(t) << " " << p[1] << "\n";
    }
  }
  auto id = [&](int ring, int k) { return ring * segments + (k % segments) + 1; };
  for (int r = 0; r < 6; ++r) {
    const int r1 = (r + 1) % 6;
    for (int k = 0; k < segments; ++k) {
      f << "f " << id(r, k) << " " << id(r1, k) << " " << id(r1, k + 1) << "\n";
      f << "f " << id(r, k) << " " << id(r1, k + 1) << " " << id(r, k + 1) << "\n";
    }
  }
}

// A UV sphere of radius 40 mm standing on z = 0 with `rows` × `cols` faces and texture
// coordinates, textured with the crate's label. Closed, as an exporter writes it: the seam's
// two columns and each pole's vertices are at exactly the same positions.
void WriteTexturedBall(const fs::path& dir, int rows, int cols) {
  fs::copy_file(std::string(SIMIP_SOURCE_DIR) + "/assets/examples/crate.png", dir / "label.png",
                fs::copy_options::overwrite_existing);
  std::ofstream(dir / "ball.mtl") << "newmtl label\nKd 1 1 1\nmap_Kd label.png\n";
  std::ofstream f(dir / "ball.obj");
  f << "mtllib ball.mtl\n";
  for (int i = 0; i <= rows; ++i) {
    for (int j = 0; j <= cols; ++j) {
      const double phi = M_PI * i / rows, th = 2 * M_PI * (j % cols) / cols;
      const double r = (i == 0 || i == rows) ? 0.0 : 40 * std::sin(phi);
      const double z = i == 0 ? 80.0 : i == rows ? 0.0 : 40 + 40 * std::cos(phi);
      f << "v " << r * std::cos(th) << " " << r * std::sin(th) << " " << z << "\n";
      f << "vt " << static_cast<double>(j) / cols * 4 << " " << static_cast<double>(i) / rows * 2
        << "\n";
    }
  }
  f << "usemtl label\n";
  auto id = [&](int i, int j) { return i * (cols + 1) + j + 1; };
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      // A pole's row is one triangle per column (the quad's other half has no area).
      if (i != rows - 1) {
        f << "f " << a << "/" << a << " " << b << "/" << b << " " << c << "/" << c << "\n";
      }
      if (i != 0) {
        f << "f " << a << "/" << a << " " << c << "/" << c << " " << d << "/" << d << "\n";
      }
    }
  }
}

void WriteAsset(const fs::path& dir, const std::string& name, const std::string& visual,
                const std::string& collision) {
  std::ofstream(dir / (name + ".json"))
      << "{\"format\": \"simip-asset/1\", \"name\": \"" << name << "\", \"class\": \"cup\",\n"
      << "\"shape\": {\"type\": \"mesh\", \"visual\": \"" << visual
      << "\", \"unit\": \"mm\", \"collision\": \"" << collision << "\"},\n"
      << "\"mass_kg\": 0.3, \"friction\": 0.7}\n";
}

void BM_ImportDecompose10k(benchmark::State& state) {
  const bool cached = state.range(0) != 0;
  const fs::path dir = kDir / "vessel";
  fs::create_directories(dir);
  WriteVessel(dir / "vessel.obj", 840);
  WriteAsset(dir, "vessel", "vessel.obj", "decompose");
  const fs::path cache = kDir / "cache";
  setenv("SIMIP_CACHE", cache.c_str(), 1);
  fs::remove_all(cache);
  if (cached) LoadAsset((dir / "vessel.json").string());
  size_t parts = 0, triangles = 0;
  for (auto _ : state) {
    if (!cached) {
      state.PauseTiming();
      fs::remove_all(cache);
      state.ResumeTiming();
    }
    const AssetDef a = LoadAsset((dir / "vessel.json").string());
    parts = a.mesh->parts.size();
    triangles = a.mesh->visual.triangles();
  }
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["parts"] = static_cast<double>(parts);
  state.SetLabel(cached ? "cached parts" : "fresh decomposition");
}
BENCHMARK(BM_ImportDecompose10k)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The top view 1024 × 768 with labels and amodal masks of five objects on the table: five
// textured 10k-triangle meshes, or five of the bundled primitives.
void BM_TopFrameFiveObjects(benchmark::State& state) {
  const bool meshes = state.range(0) != 0;
  const fs::path dir = kDir / "ball";
  fs::create_directories(dir);
  WriteTexturedBall(dir, 70, 72);
  WriteAsset(dir, "ball", "ball.obj", "hull");
  const AssetCatalogue cat = AssetCatalogue::WithUserDirs(dir.string());
  const char* primitives[5] = {"yellow_cup", "black_can", "red_apple", "blue_bowl", "green_cuboid"};
  std::vector<Drawable> d;
  for (int i = 0; i < 5; ++i) {
    const std::string asset = meshes ? "ball" : primitives[i];
    const AssetDef& a = cat.Get(asset);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(-0.3 + 0.15 * i, 0.05 * (i % 2), 0);
    d.push_back({asset, X * a.PoseOffset(false), i + 1, a.cls});
  }
  Renderer r(cat);
  r.SetScene(d);
  const Camera cam = CameraRig::Default().top;
  r.Render(cam);
  for (auto _ : state) benchmark::DoNotOptimize(r.Render(cam));
  state.counters["triangles"] = static_cast<double>(r.triangles());
  state.SetLabel(meshes ? "five textured 10k-triangle meshes" : "five primitives");
}
BENCHMARK(BM_TopFrameFiveObjects)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace simip::sim
