#pragma once

#include <Eigen/Core>
#include <vector>

#include "sim/spec/asset.h"

namespace simip::sim {

/// One solid cuboid of a compartment box, in the box frame.
struct BoxPiece {
  enum class Kind { kFloor, kWall, kDivider };
  Kind kind = Kind::kWall;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  int compartment = 0;  ///< 1…n for floor pieces, 0 otherwise
};

/// The solid pieces of a box asset: one floor slab per compartment, the four outer walls, and
/// the dividers (the inner area not covered by any compartment). Shared by physics and the
/// renderer so both see the same geometry.
std::vector<BoxPiece> BoxPieces(const AssetDef& box);

}  // namespace simip::sim
