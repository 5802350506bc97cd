#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/assets/mesh_file.h"

namespace simip::sim {

/// One convex piece of an object's collision shape: the vertices of its hull, in the frame of
/// the mesh file (scaled). A body is the union of its parts (a btCompoundShape of hulls).
struct ConvexPart {
  std::vector<Eigen::Vector3d> points;
};

/// The parts' hull vertices only (Bullet's btConvexHullComputer), so a 10k-vertex scan gives a
/// part of a few hundred points.
ConvexPart HullOf(const std::vector<Eigen::Vector3d>& points);

/// `"collision": "hull"`: one convex hull of every vertex.
std::vector<ConvexPart> SingleHull(const MeshFile& mesh);

/// `"collision": FILE`: one part per group of the file (an OBJ `o`/`g`), the PyBullet/ManiSkill
/// convention for decomposed collision meshes.
std::vector<ConvexPart> PartsPerGroup(const MeshFile& mesh);

enum class DecomposeMethod {
  /// `"collision": "decompose"`: the solid (inside decided per vertical column by the winding
  /// of the surface, in the upright frame `R_up`) sampled on an 80-voxel grid and merged into
  /// boxes. Keeps every cavity wider than a voxel; needs a closed surface (empty result if not).
  kSolid,
  /// `"collision": "hacd"`: Bullet's HACD (hierarchical approximate convex decomposition) of the
  /// welded surface. Good for solid non-convex shapes; it fills a thin-walled vessel's cavity
  /// (the hull of the inner surface is the cavity).
  kHacd,
};

/// The parts of a decomposition, cached under ConvexCacheDir() by the mesh's content hash, the
/// scale, the up rotation and the method, so a second load reads them back bit for bit.
std::vector<ConvexPart> Decompose(const MeshFile& mesh, double scale, const Eigen::Matrix3d& R_up,
                                  DecomposeMethod method);

/// $SIMIP_CACHE/convex, else $XDG_CACHE_HOME/simip/convex, else ~/.cache/simip/convex.
std::string ConvexCacheDir();

}  // namespace simip::sim
