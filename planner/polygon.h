#pragma once

#include <opencv2/core/types.hpp>
#include <vector>

namespace simip::planner {

/// Whether `q` lies inside the polygon or on its boundary: the same answer as
/// cv::pointPolygonTest(poly, q, false) >= 0 (the even-odd crossing rule, boundary points
/// included, in the same arithmetic), without its per-call conversion of the polygon.
inline bool InsideOrOnPolygon(const std::vector<cv::Point2f>& poly, cv::Point2f q) {
  if (poly.empty()) return false;
  int crossings = 0;
  cv::Point2f b = poly.back();
  for (const cv::Point2f& next : poly) {
    const cv::Point2f a = b;  // the edge a -> b
    b = next;
    if ((a.y <= q.y && b.y <= q.y) || (a.y > q.y && b.y > q.y) || (a.x < q.x && b.x < q.x)) {
      // The edge does not cross the ray to +x; q may still be its end or lie on it (horizontal).
      if (q.y == b.y && (q.x == b.x || (q.y == a.y && ((a.x <= q.x && q.x <= b.x) ||
                                                       (b.x <= q.x && q.x <= a.x))))) {
        return true;
      }
      continue;
    }
    double side =
        static_cast<double>(q.y - a.y) * (b.x - a.x) - static_cast<double>(q.x - a.x) * (b.y - a.y);
    if (side == 0) return true;
    if (b.y < a.y) side = -side;
    crossings += side > 0;
  }
  return crossings % 2 == 1;
}

}  // namespace simip::planner
