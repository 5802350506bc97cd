#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/spec/asset.h"

namespace simip::sim {

struct MeshVertex {
  float p[3];      ///< position in the object frame, metres
  float n[3];      ///< outward normal
  float c[3];      ///< linear RGB
  uint32_t label;  ///< affordance bits | compartment number << 8
  float uv[2];     ///< texture coordinates (0 where there is no texture)
};

/// A run of indices drawn with one texture (or none).
struct MeshRange {
  uint32_t first = 0;
  uint32_t count = 0;
  std::shared_ptr<const TextureImage> texture;
};

/// Triangle mesh of an asset in its object frame, each surface tagged with its affordances.
struct Mesh {
  std::vector<MeshVertex> vertices;
  std::vector<uint32_t> indices;
  /// Runs of `indices` by texture; empty means one untextured run of all of them.
  std::vector<MeshRange> ranges;
  /// Closed and consistently wound (back faces may be culled); a user's mesh may be neither.
  bool closed = true;
  size_t triangles() const { return indices.size() / 3; }
};

/// Tessellation of round shapes (segments around the axis).
constexpr int kRoundSegments = 48;

Mesh BuildAssetMesh(const AssetDef& asset);
/// The table top: a rectangle at z = 0 with no affordance.
Mesh BuildTableMesh(double half_x, double half_y, const Eigen::Vector3f& color);

}  // namespace simip::sim
