#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "sim/assets/convex.h"
#include "sim/assets/mesh_file.h"

namespace simip::sim {

/// How a mesh asset asks to be read (the `shape` of a `"type": "mesh"` asset).
struct MeshSpec {
  std::string visual;     ///< the mesh file (resolved)
  double scale = 1.0;     ///< file units → metres
  bool up_y = false;      ///< the file's +y is up (else +z)
  std::string collision;  ///< "hull", "decompose", "hacd", or a resolved file of convex parts
  /// The mesh's pose in the object frame after scaling (a URDF visual's origin): p_O =
  /// origin · (s·p). Identity for a plain mesh asset.
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
};

/// What simip knows of a mesh object: its surface for the renderer, convex parts for physics,
/// and what its geometry affords. Everything is in the object frame O, the mesh file's own
/// frame after scaling (a point p of the file is at s·p in O; at origin · s·p with an
/// origin), except what is named upright:
/// the upright frame U is O turned so that the file's up is +z (p_U = R_up · p_O).
struct MeshModel {
  MeshFile visual;
  double scale = 1.0;  ///< file units → metres, as the asset states it
  std::vector<ConvexPart> parts;
  std::string collision;  ///< "hull", "decompose", "hacd" or "file"
  Eigen::Matrix3d R_up = Eigen::Matrix3d::Identity();
  Eigen::AlignedBox3d bounds;                ///< of the visual surface, in O
  std::vector<Eigen::Vector3d> hull_points;  ///< every part's points, in O

  bool closed = false;  ///< the surface has no open edge
  size_t open_edges = 0;
  /// Closed, and each edge's two triangles wind opposite ways: with `signed_volume_m3` it says
  /// which side of every triangle is outside (the renderer may then cull back faces).
  bool consistently_wound = false;
  double signed_volume_m3 = 0;                    ///< > 0: counter-clockwise seen from outside
  double volume_m3 = 0;                           ///< of the closed surface (else of the parts)
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< centre of mass in O (uniform density)
  Eigen::Matrix3d inertia_per_kg = Eigen::Matrix3d::Identity();  ///< about com, O's axes

  /// The cavity that opens upward (upright frame): present when it is at least 15 mm deep and
  /// its inscribed circle at least 10 mm wide; it makes the object a container.
  bool container = false;
  Eigen::Vector2d cavity_centre = Eigen::Vector2d::Zero();
  double cavity_radius = 0, cavity_floor = 0, cavity_rim = 0;
  /// A level upward face with an inscribed circle of at least 40 mm (a tray): place-on.
  bool support = false;

  /// One entry per triangle, in the order of visual.groups: 0 side (outside), 1 top (faces up,
  /// outside the cavity), 2 inside the cavity.
  std::vector<uint8_t> surface;
};

/// Reads and analyses a mesh asset. Throws InputError for an unreadable file, no triangles,
/// non-finite vertices, or a decomposition that needs a closed surface and has none.
std::shared_ptr<const MeshModel> LoadMeshModel(const MeshSpec& spec);

}  // namespace simip::sim
