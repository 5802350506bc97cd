#pragma once

#include <Eigen/Geometry>
#include <vector>

namespace simip::sim {

/// A mesh sampled in vertical columns of a regular grid, in its upright frame (z up): which
/// voxels are inside the solid, and the height of its top surface in every column.
struct SolidGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< corner of voxel (0, 0, 0)
  double cell = 0;  ///< the longest side / cells (the step of an isotropic grid)
  Eigen::Vector3d step = Eigen::Vector3d::Zero();  ///< voxel size per axis
  int nx = 0, ny = 0, nz = 0;
  std::vector<uint8_t> inside;  ///< nx·ny·nz, x fastest
  std::vector<float> top;       ///< nx·ny, top surface z; NaN where the column meets nothing
  int open_columns = 0;         ///< columns whose crossings do not close (an open surface)
  int columns_hit = 0;

  bool Inside(int x, int y, int z) const {
    return inside[(static_cast<size_t>(z) * ny + y) * nx + x] != 0;
  }
  /// Closed enough to have an inside: at most 1 % of the hit columns do not close.
  bool closed() const { return open_columns * 100 <= columns_hit; }
  Eigen::Vector2d ColumnCentre(int x, int y) const {
    return origin.head<2>() + step.head<2>().cwiseProduct(Eigen::Vector2d(x + 0.5, y + 0.5));
  }
};

/// Samples the triangles (upright frame) on a grid of at most `max_cells` along the longest
/// side; with `fit_bounds` each axis's step is stretched so that the grid ends exactly at the
/// bounds (faces on the bounds stay exact), else the grid is isotropic. Inside is decided by the
/// winding of the crossings along each column (so overlapping closed pieces, a handle through a
/// wall, stay solid) and by their parity where the winding does not close.
SolidGrid Voxelize(const std::vector<Eigen::Vector3d>& positions,
                   const std::vector<Eigen::Vector3i>& triangles, int max_cells,
                   bool fit_bounds = false);

/// The inside voxels merged greedily into axis-aligned boxes (along x, then y, then z): a
/// decomposition of the solid into convex parts that keeps every cavity wider than a voxel.
std::vector<Eigen::AlignedBox3d> MergeIntoBoxes(const SolidGrid& grid);

/// The deepest cavity that opens upward, read from the top surface: where water poured over the
/// object would stay (priority flood from outside), the largest such pool.
struct CavityShape {
  bool found = false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< of its largest inscribed circle
  double radius = 0;                                 ///< of that circle
  double floor = 0;           ///< top surface height inside the circle (median)
  double rim = 0;             ///< the level at which it would spill
  std::vector<uint8_t> mask;  ///< nx·ny: columns of the pool
};
CavityShape FindCavity(const SolidGrid& grid, double min_depth_m);

/// The largest flat, upward, level region of the top surface: its inscribed circle's radius.
double FlatTopRadius(const SolidGrid& grid, double tolerance_m);

}  // namespace simip::sim
