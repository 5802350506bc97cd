#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sim/spec/asset.h"

namespace simip::sim {

struct MeshVertex {
  float p[3];      ///< position in the object frame, metres
  float n[3];      ///< outward normal
  float c[3];      ///< linear RGB
  uint32_t label;  ///< affordance bits | compartment number << 8
};

/// Triangle mesh of an asset in its object frame, each surface tagged with its affordances.
struct Mesh {
  std::vector<MeshVertex> vertices;
  std::vector<uint32_t> indices;
  size_t triangles() const { return indices.size() / 3; }
};

/// Tessellation of round shapes (segments around the axis).
constexpr int kRoundSegments = 48;

Mesh BuildAssetMesh(const AssetDef& asset);
/// The table top: a rectangle at z = 0 with no affordance.
Mesh BuildTableMesh(double half_x, double half_y, const Eigen::Vector3f& color);

}  // namespace simip::sim
