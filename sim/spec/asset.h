#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/view.h"
#include "sim/assets/mesh_model.h"

namespace simip::sim {

/// The primitive an asset is made of. Every object asset is one primitive; a box asset is
/// built from its compartment layout (floor, outer walls, dividers).
enum class ShapeKind {
  kBox,             ///< solid cuboid, `size` = full extents (x, y, z)
  kCylinder,        ///< solid cylinder about z, `radius`, `height`
  kSphere,          ///< `radius`
  kTube,            ///< open-top hollow cylinder (cup, can, bowl): `radius` outer, `wall`, `bottom`
  kCompartmentBox,  ///< a box: see AssetDef::compartments and the box_* fields
  kMesh,            ///< a user's mesh file: see AssetDef::mesh
};

/// Affordance bits (core/view.h AffordanceBit) of each kind of surface of an asset.
struct SurfaceAffordances {
  uint8_t top = 0;     ///< upward faces: cuboid/cylinder top, tube rim, box wall tops
  uint8_t side = 0;    ///< outer side faces (and the bottom)
  uint8_t inside = 0;  ///< tube inner wall and inner floor; box compartment floors
};

/// One compartment of a box, in the box frame (origin at the box's bottom centre, z up).
struct Compartment {
  std::string name;       ///< "compartment_1" …, numbered row by row from the −x/−y corner
  Eigen::Vector2d min_m;  ///< inner floor rectangle
  Eigen::Vector2d max_m;
};

/// One asset file of `assets/`. Lengths in metres (files are in mm), mass in kg.
/// The object frame O has its origin at the centre of the shape's bottom face, z up, so an
/// object resting horizontally on the table at yaw 0 has X_WO = translation (x, y, 0).
struct AssetDef {
  std::string name;
  std::string file;   ///< where it was loaded from
  bool user = false;  ///< from a user's folder (--assets, $SIMIP_ASSETS), not the bundled ones
  ObjectClass cls = ObjectClass::kNone;

  ShapeKind shape = ShapeKind::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< kBox extents; kCompartmentBox outer size
  double radius = 0;                               ///< kCylinder, kSphere, kTube outer radius
  double height = 0;                               ///< kCylinder, kTube
  double wall = 0;     ///< kTube wall; kCompartmentBox outer wall thickness
  double bottom = 0;   ///< kTube floor thickness; kCompartmentBox floor thickness
  double divider = 0;  ///< kCompartmentBox divider thickness
  std::vector<Compartment> compartments;  ///< kCompartmentBox only
  /// kMesh only: the surface, convex parts and what the geometry affords. The object frame O of
  /// a mesh is the file's own frame after scaling; its upright pose turns the file's up to +z.
  std::shared_ptr<const MeshModel> mesh;

  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.5f);         ///< linear RGB in [0, 1]
  Eigen::Vector3f inside_color = Eigen::Vector3f::Constant(0.5f);  ///< tube inside / box floor
  SurfaceAffordances affordances;

  double mass_kg = 0.1;
  double friction = 0.6;
  double rolling_friction = 0.002;
  double restitution = 0.05;

  /// Objects with two poses (cuboids): rotation of the object frame for the vertical pose,
  /// applied before yaw. Identity and false when the asset has one pose.
  bool has_vertical = false;
  Eigen::Matrix3d R_vertical = Eigen::Matrix3d::Identity();

  /// A tube, or a mesh with a cavity that opens upward.
  bool is_container() const {
    return shape == ShapeKind::kTube || (shape == ShapeKind::kMesh && mesh && mesh->container);
  }
  bool is_box() const { return shape == ShapeKind::kCompartmentBox; }
  /// Inner radius of a container (radius − wall; a mesh's inscribed cavity circle); 0 otherwise.
  double inner_radius() const;
  /// The cavity frame C of a container in O: z up (the upright pose), origin on the cavity's
  /// axis at O's height 0 for a tube, at the upright frame's height 0 for a mesh.
  Eigen::Isometry3d X_OC() const;
  /// Height in C of a container's inner floor and of its rim.
  double cavity_floor() const;
  double cavity_rim() const;
  /// Axis-aligned bounds of the shape in the object frame O.
  Eigen::AlignedBox3d LocalBounds() const;
  /// Radius of the smallest circle about O's z axis that contains the footprint.
  double FootprintRadius(bool vertical) const;
  /// Half extents of the footprint rectangle in O after the pose rotation (before yaw).
  Eigen::Vector2d FootprintHalfExtents(bool vertical) const;
  /// Height of the top above the resting surface in the given pose.
  double RestingHeight(bool vertical) const;
  /// Rotation of the pose (identity or R_vertical) followed by a shift so that the shape's
  /// lowest point is at z = 0 and its footprint centred on O's z axis.
  Eigen::Isometry3d PoseOffset(bool vertical) const;
  /// Round footprint (cylinder, sphere, tube) as opposed to rectangular.
  /// Points of the collision shape in O whose hull is the shape (a mesh's convex parts).
  std::vector<Eigen::Vector3d> CollisionHullPoints() const;
  bool round() const {
    return shape == ShapeKind::kCylinder || shape == ShapeKind::kSphere ||
           shape == ShapeKind::kTube;
  }
  const Compartment* FindCompartment(const std::string& name) const;
};

/// Every asset of `assets/`, by name.
class AssetCatalogue {
 public:
  /// Loads every `*.json` in `dir` (sorted by file name) and validates each. Throws
  /// InputError listing every problem (file:line: field: what).
  static AssetCatalogue LoadDir(const std::string& dir);
  /// The bundled assets and the user's: the source tree's assets/, then every folder of
  /// $SIMIP_ASSETS (colon-separated).
  static const AssetCatalogue& Default();
  /// The bundled assets, $SIMIP_ASSETS, then the folders of `user_dirs` (colon-separated, as
  /// `--assets` gives them). A user asset may not take a name that is already taken.
  static AssetCatalogue WithUserDirs(const std::string& user_dirs);
  /// Every folder WithUserDirs reads, in order.
  static std::vector<std::string> Dirs(const std::string& user_dirs);
  static std::string BuiltinDir();

  void Add(AssetDef def);
  const AssetDef* Find(const std::string& name) const;
  const AssetDef& Get(const std::string& name) const;  ///< throws std::out_of_range
  const std::map<std::string, AssetDef>& all() const { return assets_; }
  std::vector<std::string> ObjectNames() const;  ///< non-box assets, sorted
  std::vector<std::string> BoxNames() const;     ///< box assets, sorted

 private:
  std::map<std::string, AssetDef> assets_;
};

/// Parses one asset file's text. `file` is for messages.
AssetDef ParseAsset(const std::string& text, const std::string& file);
AssetDef LoadAsset(const std::string& path);

}  // namespace simip::sim
