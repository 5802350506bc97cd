#include "sim/spec/box_geometry.h"

#include <algorithm>
#include <cmath>

namespace simip::sim {

std::vector<BoxPiece> BoxPieces(const AssetDef& box) {
  std::vector<BoxPiece> pieces;
  const double sx = box.size.x(), sy = box.size.y(), h = box.size.z();
  const double w = box.wall, f = box.bottom;
  const double ix0 = -sx / 2 + w, ix1 = sx / 2 - w, iy0 = -sy / 2 + w, iy1 = sy / 2 - w;

  // Outer walls, full height, standing on the table.
  pieces.push_back({BoxPiece::Kind::kWall, {0, -sy / 2 + w / 2, h / 2}, {sx, w, h}, 0});
  pieces.push_back({BoxPiece::Kind::kWall, {0, sy / 2 - w / 2, h / 2}, {sx, w, h}, 0});
  pieces.push_back({BoxPiece::Kind::kWall, {-sx / 2 + w / 2, 0, h / 2}, {w, sy - 2 * w, h}, 0});
  pieces.push_back({BoxPiece::Kind::kWall, {sx / 2 - w / 2, 0, h / 2}, {w, sy - 2 * w, h}, 0});

  for (size_t i = 0; i < box.compartments.size(); ++i) {
    const auto& c = box.compartments[i];
    const Eigen::Vector2d mid = (c.min_m + c.max_m) / 2, ext = c.max_m - c.min_m;
    pieces.push_back({BoxPiece::Kind::kFloor,
                      {mid.x(), mid.y(), f / 2},
                      {ext.x(), ext.y(), f},
                      static_cast<int>(i + 1)});
  }

  // Dividers: sweep the inner area in y-slabs bounded by compartment edges; whatever no
  // compartment covers inside a slab is divider.
  constexpr double kEps = 1e-5;
  std::vector<double> ys = {iy0, iy1};
  for (const auto& c : box.compartments) {
    ys.push_back(c.min_m.y());
    ys.push_back(c.max_m.y());
  }
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end(), [](double a, double b) { return b - a < kEps; }),
           ys.end());
  for (size_t s = 0; s + 1 < ys.size(); ++s) {
    const double ya = ys[s], yb = ys[s + 1], ym = (ya + yb) / 2;
    if (yb - ya < kEps || ya < iy0 - kEps || yb > iy1 + kEps) continue;
    std::vector<std::pair<double, double>> covered;
    for (const auto& c : box.compartments) {
      if (c.min_m.y() < ym && ym < c.max_m.y()) covered.emplace_back(c.min_m.x(), c.max_m.x());
    }
    std::sort(covered.begin(), covered.end());
    double x = ix0;
    auto emit = [&](double xa, double xb) {
      if (xb - xa < kEps) return;
      pieces.push_back(
          {BoxPiece::Kind::kDivider, {(xa + xb) / 2, ym, h / 2}, {xb - xa, yb - ya, h}, 0});
    };
    for (const auto& [a, b] : covered) {
      emit(x, a);
      x = std::max(x, b);
    }
    emit(x, ix1);
  }
  return pieces;
}

}  // namespace simip::sim
