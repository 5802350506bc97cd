// libFuzzer target: a mesh file (the first byte picks OBJ, PLY, STL, glTF or a URDF naming a
// mesh beside it) must load as a mesh asset or raise one InputError. Any other exception,
// crash, leak or undefined behaviour is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/errors.h"
#include "sim/assets/import.h"
#include "sim/assets/mesh_model.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const fs::path dir =
      fs::temp_directory_path() / ("simip_mesh_fuzz_" + std::to_string(getpid()));
  static const bool made = [] {
    fs::create_directories(dir / "out");
    // The mesh a fuzzed URDF may name.
    std::ofstream(dir / "cup.obj") << "v 0 0 0\nv 40 0 0\nv 0 40 0\nv 0 0 40\n"
                                      "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";
    setenv("SIMIP_CACHE", (dir / "cache").c_str(), 1);
    setenv("SIMIP_MESH_READ_TIMEOUT_S", "5", 1);  // within libFuzzer's -timeout
    return true;
  }();
  (void)made;
  const char* exts[] = {".obj", ".ply", ".stl", ".gltf", ".urdf"};
  const std::string ext = exts[data[0] % 5];
  const fs::path file = dir / ("input" + ext);
  {
    std::ofstream f(file, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    if (ext == ".urdf") {
      simip::sim::ImportOptions o;
      o.out_dir = (dir / "out").string();
      o.cls = "cup";
      simip::sim::ImportAsset(file.string(), o);
    } else {
      simip::sim::MeshSpec spec;
      spec.visual = file.string();
      spec.scale = 0.001;
      spec.collision = (data[0] / 5) % 2 ? "decompose" : "hull";
      simip::sim::LoadMeshModel(spec);
    }
  } catch (const simip::InputError&) {
  }
  return 0;
}
