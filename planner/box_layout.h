#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera.h"
#include "planner/perception.h"

namespace simip::planner {

/// The compartment box's layout recovered from what a camera sees of it. A compartment box is
/// walls around rows of compartments: dividers across the whole inside cut it into rows, and
/// dividers across a row cut the row (assets/box_*.json, `rows` and `widths_mm`) — a two-level
/// guillotine, which is all FitBoxLayout looks for. Coordinates are the box frame (u, v) on the
/// floor's top (z = kBoxFloorTopM), metres.
struct BoxLayout {
  struct Span {
    double lo = 0, hi = 0;
  };
  /// A compartment's floor as the camera sees it: between the dividers' images on the floor
  /// (a divider hides the floor beyond it up to where its top's edge projects).
  struct Cell {
    Span u, v;
  };
  /// A divider's true footprint: `across` is the cut coordinate (u when `cuts_u`), `along` its
  /// extent the other way.
  struct Wall {
    bool cuts_u = false;
    Span across, along;
  };
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< world xy of the frame's origin
  double yaw = 0;                                    ///< the u axis, CCW from world x (SetFrame)
  Span u, v;                                         ///< the seen floor's extent
  std::vector<Cell> cells;
  std::vector<Wall> walls;
  double agreement = 0;  ///< share of the box's seen pixels the layout explains
  bool empty() const { return cells.empty(); }

  void SetFrame(const Eigen::Vector2d& origin_W, double yaw_rad);
  Eigen::Vector2d ToBox(const Eigen::Vector2d& w) const;
  Eigen::Vector2d ToWorld(const Eigen::Vector2d& b) const;
  /// The cell holding box-frame point `b`, −1 when none does (a wall, or outside).
  int CellAt(const Eigen::Vector2d& b) const;
  /// Within the outer walls' outer faces: the floor's extent grown by an outer wall's top.
  bool InBox(const Eigen::Vector2d& b) const;
  /// Inside a divider's footprint, or between the floor's extent and the outer walls' outer
  /// faces.
  bool Solid(const Eigen::Vector2d& b) const;

 private:
  double cos_ = 1, sin_ = 0;
};

/// Fits the layout to label maps: the box's place-on pixels (its floor) and its other pixels
/// (walls) seen through `camera`, with the pixels of objects in front of it as unknown. Cuts
/// are the lines across the floor's extent whose seen pixels are nearly all wall and most of
/// whose pixels are seen; both assignments of the two levels to the box's axes are tried and
/// the one that explains more seen pixels kept. Empty when there is no box, too little floor
/// is seen, a cut is wider than a divider can look, or no layout explains 85% of what is seen.
BoxLayout FitBoxLayout(const LabelMaps& maps, int box_id, const Camera& camera);

/// The box's labels a layout implies. Seen floor pixels take their cell's compartment number
/// (numbered as LabelCompartments does: by image position, rows of 60 px, then left to right);
/// seen floor pixels in no cell — a place-on leak across a divider — become obstruct. The
/// pixels inside the box's hull that objects hide get, in `under`, what the camera would see
/// there without them: each ray followed down from the walls' top until it meets a divider's
/// footprint or the outer walls (obstruct, at that depth) or the floor (place-on, its cell).
/// `under->depth` is filled only when `with_depth`. Returns the number of compartments (and
/// names them in `maps->identity`), or −1 (nothing changed) when the layout is empty or has
/// fewer compartments than `maps->part` already has.
int ApplyBoxLayout(const BoxLayout& layout, int box_id, const Camera& camera, bool with_depth,
                   LabelMaps* maps, BoxBackground* under);

}  // namespace simip::planner
