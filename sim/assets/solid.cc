#include "sim/assets/solid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <queue>
#include <utility>

namespace simip::sim {
namespace {

// Columns are sampled slightly off the cell centres, so that a grid-aligned mesh (a cuboid
// centred on the origin) never puts a sample exactly on an edge shared by two triangles.
constexpr double kSampleDx = 0.0173, kSampleDy = 0.0291;

struct Crossing {
  float z;
  int8_t step;  // +1 entering (the face looks down), −1 leaving
};

}  // namespace

SolidGrid Voxelize(const std::vector<Eigen::Vector3d>& positions,
                   const std::vector<Eigen::Vector3i>& triangles, int max_cells, bool fit_bounds) {
  SolidGrid g;
  Eigen::AlignedBox3d bounds;
  for (const auto& p : positions) bounds.extend(p);
  const Eigen::Vector3d ext = bounds.sizes();
  g.cell = std::max(ext.maxCoeff() / std::max(max_cells, 1), 1e-4);
  g.origin = bounds.min();
  g.nx = std::max(1, static_cast<int>(std::ceil(ext.x() / g.cell)));
  g.ny = std::max(1, static_cast<int>(std::ceil(ext.y() / g.cell)));
  g.nz = std::max(1, static_cast<int>(std::ceil(ext.z() / g.cell)));
  g.step = Eigen::Vector3d::Constant(g.cell);
  if (fit_bounds) {
    g.step = ext.cwiseQuotient(Eigen::Vector3d(g.nx, g.ny, g.nz)).cwiseMax(1e-4);
  }
  const size_t ncol = static_cast<size_t>(g.nx) * g.ny;
  std::vector<std::vector<Crossing>> cols(ncol);

  for (const auto& t : triangles) {
    const Eigen::Vector3d &A = positions[t[0]], &B = positions[t[1]], &C = positions[t[2]];
    const double area2 = (B.x() - A.x()) * (C.y() - A.y()) - (B.y() - A.y()) * (C.x() - A.x());
    if (std::abs(area2) < 1e-18) continue;  // vertical: no column crosses it
    const double lo_x = std::min({A.x(), B.x(), C.x()}), hi_x = std::max({A.x(), B.x(), C.x()});
    const double lo_y = std::min({A.y(), B.y(), C.y()}), hi_y = std::max({A.y(), B.y(), C.y()});
    const double sx = g.step.x(), sy = g.step.y();
    const int i0 = std::max(0, static_cast<int>(std::floor((lo_x - g.origin.x()) / sx)) - 1);
    const int i1 = std::min(g.nx - 1, static_cast<int>(std::floor((hi_x - g.origin.x()) / sx)));
    const int j0 = std::max(0, static_cast<int>(std::floor((lo_y - g.origin.y()) / sy)) - 1);
    const int j1 = std::min(g.ny - 1, static_cast<int>(std::floor((hi_y - g.origin.y()) / sy)));
    for (int j = j0; j <= j1; ++j) {
      const double y = g.origin.y() + sy * (j + 0.5 + kSampleDy);
      for (int i = i0; i <= i1; ++i) {
        const double x = g.origin.x() + sx * (i + 0.5 + kSampleDx);
        const double w0 = (B.x() - x) * (C.y() - y) - (B.y() - y) * (C.x() - x);
        const double w1 = (C.x() - x) * (A.y() - y) - (C.y() - y) * (A.x() - x);
        const double w2 = area2 - w0 - w1;
        const bool in =
            area2 > 0 ? (w0 >= 0 && w1 >= 0 && w2 >= 0) : (w0 <= 0 && w1 <= 0 && w2 <= 0);
        if (!in) continue;
        const double z = (w0 * A.z() + w1 * B.z() + w2 * C.z()) / area2;
        cols[static_cast<size_t>(j) * g.nx + i].push_back(
            {static_cast<float>(z), static_cast<int8_t>(area2 > 0 ? -1 : 1)});
      }
    }
  }

  g.inside.assign(ncol * g.nz, 0);
  g.top.assign(ncol, std::numeric_limits<float>::quiet_NaN());
  for (size_t c = 0; c < ncol; ++c) {
    auto& xs = cols[c];
    if (xs.empty()) continue;
    ++g.columns_hit;
    std::sort(xs.begin(), xs.end(), [](const Crossing& a, const Crossing& b) { return a.z < b.z; });
    g.top[c] = xs.back().z;
    int total = 0;
    for (const auto& x : xs) total += x.step;
    // Winding closes: inside where it is not zero (either orientation of a closed piece).
    // Otherwise the column crosses an open surface: parity is the better guess.
    const bool closes = total == 0;
    if (!closes) ++g.open_columns;
    size_t k = 0;
    int winding = 0, count = 0;
    for (int z = 0; z < g.nz; ++z) {
      const double zc = g.origin.z() + g.step.z() * (z + 0.5);
      while (k < xs.size() && xs[k].z < zc) {
        winding += xs[k].step;
        ++count;
        ++k;
      }
      const bool in = closes ? winding != 0 : (count % 2) == 1;
      if (in) g.inside[static_cast<size_t>(z) * ncol + c] = 1;
    }
  }
  return g;
}

std::vector<Eigen::AlignedBox3d> MergeIntoBoxes(const SolidGrid& g) {
  std::vector<uint8_t> used(g.inside.size(), 0);
  const size_t ncol = static_cast<size_t>(g.nx) * g.ny;
  auto at = [&](int x, int y, int z) { return (static_cast<size_t>(z) * ncol) + y * g.nx + x; };
  auto free_solid = [&](int x, int y, int z) {
    return g.inside[at(x, y, z)] && !used[at(x, y, z)];
  };
  std::vector<Eigen::AlignedBox3d> boxes;
  for (int z = 0; z < g.nz; ++z) {
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        if (!free_solid(x, y, z)) continue;
        int x1 = x;
        while (x1 + 1 < g.nx && free_solid(x1 + 1, y, z)) ++x1;
        int y1 = y;
        auto row_free = [&](int yy, int zz) {
          for (int xx = x; xx <= x1; ++xx) {
            if (!free_solid(xx, yy, zz)) return false;
          }
          return true;
        };
        while (y1 + 1 < g.ny && row_free(y1 + 1, z)) ++y1;
        int z1 = z;
        auto layer_free = [&](int zz) {
          for (int yy = y; yy <= y1; ++yy) {
            if (!row_free(yy, zz)) return false;
          }
          return true;
        };
        while (z1 + 1 < g.nz && layer_free(z1 + 1)) ++z1;
        for (int zz = z; zz <= z1; ++zz) {
          for (int yy = y; yy <= y1; ++yy) {
            for (int xx = x; xx <= x1; ++xx) used[at(xx, yy, zz)] = 1;
          }
        }
        boxes.emplace_back(g.origin + g.step.cwiseProduct(Eigen::Vector3d(x, y, z)),
                           g.origin + g.step.cwiseProduct(Eigen::Vector3d(x1 + 1, y1 + 1, z1 + 1)));
      }
    }
  }
  return boxes;
}

CavityShape FindCavity(const SolidGrid& g, double min_depth_m) {
  CavityShape out;
  const int nx = g.nx, ny = g.ny;
  const size_t n = static_cast<size_t>(nx) * ny;
  const double ground = g.origin.z();
  std::vector<double> h(n), fill(n, std::numeric_limits<double>::infinity());
  for (size_t c = 0; c < n; ++c) h[c] = std::isnan(g.top[c]) ? ground : g.top[c];
  // Priority flood: water comes in from the table around the object.
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      if (x == 0 || y == 0 || x == nx - 1 || y == ny - 1) {
        const size_t c = static_cast<size_t>(y) * nx + x;
        fill[c] = std::max(h[c], ground);
        q.emplace(fill[c], c);
      }
    }
  }
  while (!q.empty()) {
    const auto [level, c] = q.top();
    q.pop();
    if (level > fill[c]) continue;
    const int x = static_cast<int>(c % nx), y = static_cast<int>(c / nx);
    const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int xx = x + dx[k], yy = y + dy[k];
      if (xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
      const size_t d = static_cast<size_t>(yy) * nx + xx;
      const double f = std::max(h[d], level);
      if (f < fill[d]) {
        fill[d] = f;
        q.emplace(f, d);
      }
    }
  }
  cv::Mat pool(ny, nx, CV_8U, cv::Scalar(0));
  for (size_t c = 0; c < n; ++c) {
    if (fill[c] - h[c] > 0.25 * min_depth_m)
      pool.at<uint8_t>(static_cast<int>(c / nx), static_cast<int>(c % nx)) = 255;
  }
  cv::Mat labels;
  const int count = cv::connectedComponents(pool, labels, 4, CV_32S);
  for (int label = 1; label < count; ++label) {
    cv::Mat mask = labels == label;
    cv::Mat padded;
    cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::Mat dist;
    cv::distanceTransform(padded, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    double best = 0;
    cv::Point at;
    cv::minMaxLoc(dist, nullptr, &best, nullptr, &at);
    const int cx = at.x - 1, cy = at.y - 1;
    const double radius = (best - 0.5) * g.cell;
    if (radius <= out.radius) continue;
    std::vector<double> floor;
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        if (std::hypot(x - cx, y - cy) * g.cell <= radius && mask.at<uint8_t>(y, x)) {
          floor.push_back(h[static_cast<size_t>(y) * nx + x]);
        }
      }
    }
    if (floor.empty()) continue;
    std::nth_element(floor.begin(), floor.begin() + floor.size() / 2, floor.end());
    const double floor_z = floor[floor.size() / 2];
    const double rim = fill[static_cast<size_t>(cy) * nx + cx];
    if (rim - floor_z < min_depth_m) continue;
    out.found = true;
    out.centre = g.ColumnCentre(cx, cy);
    out.radius = radius;
    out.floor = floor_z;
    out.rim = rim;
    out.mask.assign(mask.data, mask.data + n);
  }
  return out;
}

double FlatTopRadius(const SolidGrid& g, double tolerance_m) {
  const int nx = g.nx, ny = g.ny;
  std::vector<double> levels;
  for (float t : g.top) {
    if (!std::isnan(t)) levels.push_back(std::round(t / tolerance_m) * tolerance_m);
  }
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  double best = 0;
  for (double level : levels) {
    cv::Mat mask(ny + 2, nx + 2, CV_8U, cv::Scalar(0));
    int hits = 0;
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        const float t = g.top[static_cast<size_t>(y) * nx + x];
        if (!std::isnan(t) && std::abs(t - level) <= tolerance_m) {
          mask.at<uint8_t>(y + 1, x + 1) = 255;
          ++hits;
        }
      }
    }
    if (hits < 4) continue;
    cv::Mat dist;
    cv::distanceTransform(mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    double m = 0;
    cv::minMaxLoc(dist, nullptr, &m);
    best = std::max(best, (m - 0.5) * g.cell);
  }
  return best;
}

}  // namespace simip::sim
