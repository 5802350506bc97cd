#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace simip::sim {

/// An RGB8 image (row 0 at the top), the diffuse texture of a material.
struct TextureImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  ///< width × height × 3, sRGB
  std::string source;        ///< the file it came from ("file.glb#0" when embedded)
};

/// A texture from an OpenCV image (BGR, BGRA or grey; 8 or 16 bit); null for an empty one.
std::shared_ptr<const TextureImage> TextureFromImage(const cv::Mat& bgr, const std::string& source);

/// One material of a mesh file: its base colour, and its texture if it has one.
struct MeshMaterial {
  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.5f);  ///< linear RGB
  bool color_from_file = false;  ///< the file states a colour (else the asset's `color`)
  std::shared_ptr<const TextureImage> texture;
};

/// One group of a mesh file (an OBJ `o`/`g`, a glTF mesh primitive, a PLY/STL body), after the
/// node transforms, the unit and nothing else: positions are in the file's own frame, scaled.
struct MeshGroup {
  std::string name;
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector3f> normals;  ///< per vertex, unit
  std::vector<Eigen::Vector2f> uvs;      ///< per vertex, empty without UVs
  std::vector<Eigen::Vector3f> colors;   ///< per vertex (linear), empty without vertex colours
  std::vector<Eigen::Vector3i> triangles;
  int material = 0;  ///< index into MeshFile::materials
};

/// A mesh file as simip reads it.
struct MeshFile {
  std::string path;
  std::vector<MeshGroup> groups;
  std::vector<MeshMaterial> materials;
  std::vector<std::string> warnings;  ///< e.g. a texture file that is missing
  std::string sha256;                 ///< of the file's bytes (the cache key of its parts)
  /// Every other file the reading looked at (an MTL, a glTF's buffers, textures, found or not),
  /// absolute: the cached reading (LoadMeshFile) is checked against them.
  std::vector<std::string> sources;

  size_t triangles() const;
  size_t vertices() const;
};

/// Reads a mesh file with Assimp (OBJ+MTL, PLY, STL, glTF/GLB and what else Assimp reads) and
/// scales its positions by `scale`. Throws InputError (`file:0: mesh: what`) when the file is
/// missing or unreadable, has no triangles, or has a vertex that is not finite. A texture that
/// cannot be read becomes a warning and the material keeps its colour. A reading is cached in
/// CacheDir("mesh") by the file's path, bytes and scale, and used while the file and every
/// one of its `sources` are unchanged.
MeshFile LoadMeshFile(const std::string& path, double scale);

}  // namespace simip::sim
