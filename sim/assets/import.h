#pragma once

#include <string>
#include <vector>

namespace simip::sim {

/// `simip assets import FILE --out DIR [--name N] [--class C] [--unit U] [--mass KG]`.
struct ImportOptions {
  std::string out_dir;
  std::string name;    ///< default: the URDF's robot name, else the file's stem
  std::string cls;     ///< required unless the URDF's name says it (e.g. "mug" → cup)
  std::string unit;    ///< bare meshes: m, cm or mm (required); URDF meshes are in metres
  double mass_kg = 0;  ///< 0: the URDF's inertial mass, else 0.1 kg
};

struct ImportResult {
  std::string asset_file;          ///< DIR/N.json, written atomically
  std::vector<std::string> notes;  ///< what was read, one line each
};

/// Writes a `simip-asset/1` mesh asset for a single-link URDF (visual and collision meshes with
/// their scale and origin, the inertial mass, the material's rgba; parsed with urdfdom) or for
/// a bare mesh file. Paths in the asset are relative to DIR. The asset is loaded and checked
/// before it is written: a bad URDF, mesh or asset throws InputError (file:line: what) and
/// writes nothing.
ImportResult ImportAsset(const std::string& file, const ImportOptions& options);

}  // namespace simip::sim
