#include "planner/box_layout.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/view.h"
#include "planner/model_depth.h"
#include "planner/rays.h"

namespace simip::planner {
namespace {

using Span = BoxLayout::Span;
constexpr double kBin = 0.001;          // 1 mm lines
constexpr double kMaxCutM = 0.045;      // a divider and the floor it hides, blurred
constexpr double kMinCellM = 0.025;     // narrower "compartments" are walls
constexpr double kMinAgreement = 0.85;  // share of seen pixels a layout must explain
constexpr double kOuterWallM = 0.010;   // an outer wall's top, and a little

enum Kind : uchar { kFloor, kWall, kHidden };
struct Pt {
  Eigen::Vector2d b;  // box frame
  Kind kind;
};

bool In(const Span& s, double x) { return x >= s.lo && x <= s.hi; }

/// The cuts of coordinate `axis` within `range` (that coordinate) over the points whose other
/// coordinate lies in `other`: runs of 1 mm lines whose seen points are nearly all wall and
/// that are mostly seen. False when a cut is too wide to be a divider.
bool Cuts(const std::vector<Pt>& pts, int axis, const Span& range, const Span& other,
          std::vector<Span>* cuts) {
  cuts->clear();
  const int n = static_cast<int>((range.hi - range.lo) / kBin) + 1;
  if (n < 3) return true;
  std::vector<int> f(n, 0), w(n, 0), h(n, 0);
  for (const Pt& p : pts) {
    if (!In(other, p.b[1 - axis]) || !In(range, p.b[axis])) continue;
    const int i = std::min(n - 1, static_cast<int>((p.b[axis] - range.lo) / kBin));
    (p.kind == kFloor ? f : p.kind == kWall ? w : h)[static_cast<size_t>(i)]++;
  }
  std::vector<int> total(n);
  for (int i = 0; i < n; ++i) total[i] = f[i] + w[i] + h[i];
  std::vector<int> sorted = total;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  const double typical = sorted[static_cast<size_t>(n / 2)];
  std::vector<char> cut(n, 0);
  for (int i = 0; i < n; ++i) {
    const int seen = f[i] + w[i];
    cut[i] =
        total[i] >= 0.25 * typical && total[i] > 0 && seen >= 0.5 * total[i] && f[i] <= 0.3 * seen;
  }
  // Runs, bridging gaps of up to 2 mm; runs at the range's ends are its walls.
  for (int i = 0; i < n; ++i) {
    if (!cut[i]) continue;
    int j = i;
    while (true) {
      int found = -1;
      for (int next = j + 1; next < n && next <= j + 3; ++next) {
        if (cut[next]) found = next;
      }
      if (found < 0) break;
      j = found;
    }
    if (i > 4 && j < n - 5) {
      const Span s{range.lo + i * kBin, range.lo + (j + 1) * kBin};
      if (s.hi - s.lo > kMaxCutM) return false;
      cuts->push_back(s);
    }
    i = j;
  }
  return true;
}

/// The spans between cuts.
std::vector<Span> Between(const Span& range, const std::vector<Span>& cuts) {
  std::vector<Span> out;
  double lo = range.lo;
  for (const Span& c : cuts) {
    out.push_back({lo, c.lo});
    lo = c.hi;
  }
  out.push_back({lo, range.hi});
  return out;
}

/// A divider's footprint from its image on the floor: the face toward the camera's foot `n` is
/// seen where it stands; the far side's edge is its top's edge, which the camera sees on the
/// floor pushed away from `n` by `k` = (camera height − floor) / (camera height − wall top).
Span Footprint(const Span& band, double n, double k) {
  Span f = band;
  if (band.lo < n) f.lo = n + (band.lo - n) / k;
  if (band.hi > n) f.hi = n + (band.hi - n) / k;
  if (f.hi - f.lo < 0.002) {
    const double m = 0.5 * (f.lo + f.hi);
    f = {m - 0.001, m + 0.001};
  }
  return f;
}

/// The layout with the first level cutting coordinate `axis`.
BoxLayout FitWith(const std::vector<Pt>& pts, BoxLayout base, int axis, const Eigen::Vector2d& foot,
                  double k) {
  BoxLayout l = std::move(base);
  const Span& range = axis == 0 ? l.u : l.v;
  const Span& other = axis == 0 ? l.v : l.u;
  std::vector<Span> rows;
  if (!Cuts(pts, axis, range, other, &rows)) return {};
  for (const Span& c : rows) l.walls.push_back({axis == 0, Footprint(c, foot[axis], k), other});
  for (const Span& strip : Between(range, rows)) {
    if (strip.hi - strip.lo < kMinCellM) continue;
    // Only the strip's points: its own cuts, and none of the neighbours'.
    std::vector<Span> cols;
    std::vector<Pt> in_strip;
    for (const Pt& p : pts)
      if (In(strip, p.b[axis])) in_strip.push_back(p);
    if (!Cuts(in_strip, 1 - axis, other, strip, &cols)) return {};
    for (const Span& c : cols)
      l.walls.push_back({axis == 1, Footprint(c, foot[1 - axis], k), strip});
    for (const Span& s : Between(other, cols)) {
      if (s.hi - s.lo < kMinCellM) continue;
      BoxLayout::Cell cell;
      (axis == 0 ? cell.u : cell.v) = strip;
      (axis == 0 ? cell.v : cell.u) = s;
      l.cells.push_back(cell);
    }
  }
  int seen = 0, explained = 0;
  for (const Pt& p : pts) {
    if (p.kind == kHidden) continue;
    ++seen;
    explained += (l.CellAt(p.b) >= 0) == (p.kind == kFloor);
  }
  l.agreement = seen ? static_cast<double>(explained) / seen : 0.0;
  return l;
}

/// Compartment numbers for the cells: LabelCompartments' order (image rows of 60 px, then
/// left to right) of the cells' centres.
std::vector<int> Numbers(const BoxLayout& l, const Camera& camera) {
  struct C {
    size_t i;
    double x, y;
  };
  std::vector<C> cs;
  for (size_t i = 0; i < l.cells.size(); ++i) {
    const BoxLayout::Cell& c = l.cells[i];
    const Eigen::Vector2d w = l.ToWorld({0.5 * (c.u.lo + c.u.hi), 0.5 * (c.v.lo + c.v.hi)});
    const auto px = camera.Project(Eigen::Vector3d(w.x(), w.y(), kBoxFloorTopM));
    cs.push_back({i, px ? px->x() : 0.0, px ? px->y() : 0.0});
  }
  std::sort(cs.begin(), cs.end(), [](const C& a, const C& b) {
    const int ra = static_cast<int>(a.y / 60), rb = static_cast<int>(b.y / 60);
    return ra != rb ? ra < rb : a.x < b.x;
  });
  std::vector<int> number(l.cells.size(), 0);
  for (size_t k = 0; k < cs.size() && k < 250; ++k) number[cs[k].i] = static_cast<int>(k + 1);
  return number;
}

/// The cells' numbers in the box asset format's convention (assets/box_*.json): rows from the
/// box's −y side, each from its −x side. The box's x axis: the axis its dividers within a row
/// cut (a divider that does not run the whole floor), else the floor's longer side; of its two
/// directions the one within a quarter turn of world +x (world +y when perpendicular). A
/// cell's row: the cells with the same extent along the box's y (within 1 cm).
std::vector<int> ConventionNumbers(const BoxLayout& l) {
  const double tol = 0.01;
  bool partial_cuts_u = false, partial_cuts_v = false;
  for (const BoxLayout::Wall& w : l.walls) {
    const BoxLayout::Span& full = w.cuts_u ? l.v : l.u;
    if (w.along.lo > full.lo + tol || w.along.hi < full.hi - tol) {
      (w.cuts_u ? partial_cuts_u : partial_cuts_v) = true;
    }
  }
  bool x_is_u = (l.u.hi - l.u.lo) >= (l.v.hi - l.v.lo);
  if (partial_cuts_u != partial_cuts_v) x_is_u = partial_cuts_u;
  const Eigen::Vector2d u_W(std::cos(l.yaw), std::sin(l.yaw)),
      v_W(-std::sin(l.yaw), std::cos(l.yaw));
  Eigen::Vector2d x_W = x_is_u ? u_W : v_W;
  if (x_W.x() < -1e-9 || (std::abs(x_W.x()) <= 1e-9 && x_W.y() < 0)) x_W = -x_W;
  const Eigen::Vector2d y_W(-x_W.y(), x_W.x());
  struct C {
    size_t i;
    double x, y_lo, y_hi;
  };
  std::vector<C> cs;
  for (size_t i = 0; i < l.cells.size(); ++i) {
    const BoxLayout::Cell& c = l.cells[i];
    const Eigen::Vector2d a = l.ToWorld({c.u.lo, c.v.lo}), b = l.ToWorld({c.u.hi, c.v.hi});
    const double y0 = a.dot(y_W), y1 = b.dot(y_W);
    cs.push_back({i, 0.5 * (a + b).dot(x_W), std::min(y0, y1), std::max(y0, y1)});
  }
  // Rows by their lower edge, then the cells of a row by x.
  std::sort(cs.begin(), cs.end(), [&](const C& a, const C& b) {
    if (std::abs(a.y_lo - b.y_lo) > tol) return a.y_lo < b.y_lo;
    return a.x < b.x;
  });
  std::vector<int> number(l.cells.size(), 0);
  for (size_t k = 0; k < cs.size(); ++k) number[cs[k].i] = static_cast<int>(k + 1);
  return number;
}

/// The filled convex hull of the box's pixels.
cv::Mat BoxHull(const cv::Mat& instance, int box_id) {
  std::vector<cv::Point> pts;
  for (int y = 0; y < instance.rows; ++y) {
    const uint16_t* in = instance.ptr<uint16_t>(y);
    int x0 = -1, x1 = -1;
    for (int x = 0; x < instance.cols; ++x) {
      if (in[x] != box_id) continue;
      if (x0 < 0) x0 = x;
      x1 = x;
    }
    if (x0 >= 0) {
      pts.emplace_back(x0, y);
      pts.emplace_back(x1, y);
    }
  }
  cv::Mat hull = cv::Mat::zeros(instance.size(), CV_8UC1);
  if (pts.size() >= 3) {
    std::vector<cv::Point> h;
    cv::convexHull(pts, h);
    cv::fillConvexPoly(hull, h, 255);
  }
  return hull;
}

}  // namespace

void BoxLayout::SetFrame(const Eigen::Vector2d& o, double yaw_rad) {
  origin = o;
  yaw = yaw_rad;
  cos_ = std::cos(yaw);
  sin_ = std::sin(yaw);
}

Eigen::Vector2d BoxLayout::ToBox(const Eigen::Vector2d& w) const {
  const Eigen::Vector2d d = w - origin;
  return {cos_ * d.x() + sin_ * d.y(), -sin_ * d.x() + cos_ * d.y()};
}

Eigen::Vector2d BoxLayout::ToWorld(const Eigen::Vector2d& b) const {
  return origin + Eigen::Vector2d(cos_ * b.x() - sin_ * b.y(), sin_ * b.x() + cos_ * b.y());
}

int BoxLayout::CellAt(const Eigen::Vector2d& b) const {
  for (size_t i = 0; i < cells.size(); ++i) {
    if (In(cells[i].u, b.x()) && In(cells[i].v, b.y())) return static_cast<int>(i);
  }
  return -1;
}

bool BoxLayout::InBox(const Eigen::Vector2d& b) const {
  return In({u.lo - kOuterWallM, u.hi + kOuterWallM}, b.x()) &&
         In({v.lo - kOuterWallM, v.hi + kOuterWallM}, b.y());
}

bool BoxLayout::Solid(const Eigen::Vector2d& b) const {
  if (!InBox(b)) return false;
  if (!In(u, b.x()) || !In(v, b.y())) return true;
  for (const Wall& w : walls) {
    const double across = w.cuts_u ? b.x() : b.y(), along = w.cuts_u ? b.y() : b.x();
    if (In(w.across, across) && In(w.along, along)) return true;
  }
  return false;
}

BoxLayout FitBoxLayout(const LabelMaps& maps, int box_id, const Camera& camera) {
  if (box_id <= 0 || maps.instance.empty() || maps.affordance.empty()) return {};
  const Rays rays(camera);
  const cv::Mat hull = BoxHull(maps.instance, box_id);
  // Every pixel of the box's hull on the floor's plane: floor, wall or hidden by an object.
  std::vector<cv::Point2f> floor_mm;
  struct Raw {
    Eigen::Vector2d w;
    Kind kind;
  };
  std::vector<Raw> raw;
  std::vector<Eigen::Vector2d> tops;  // the box's pixels on the walls' top plane
  for (int y = 0; y < hull.rows; ++y) {
    const uchar* h = hull.ptr<uchar>(y);
    const uint16_t* in = maps.instance.ptr<uint16_t>(y);
    const uchar* af = maps.affordance.ptr<uchar>(y);
    for (int x = 0; x < hull.cols; ++x) {
      if (!h[x] || !in[x]) continue;
      const Ray ray = rays.Through(cv::Point2d(x, y));
      if (!ray.valid() || ray.DepthAt(kBoxFloorTopM) <= 0) continue;
      const Eigen::Vector2d w = ray.At(kBoxFloorTopM);
      const Kind kind = in[x] != box_id ? kHidden : (af[x] & kPlaceOn) ? kFloor : kWall;
      raw.push_back({w, kind});
      if (kind != kHidden) tops.push_back(ray.At(kBoxWallTopM));
      if (kind == kFloor) {
        floor_mm.emplace_back(static_cast<float>(w.x() * 1000), static_cast<float>(w.y() * 1000));
      }
    }
  }
  if (floor_mm.size() < 2000) return {};
  // The frame: the seen floor's smallest enclosing rectangle, u along an edge within ±45° of x.
  BoxLayout base;
  const cv::RotatedRect r = cv::minAreaRect(floor_mm);
  double yaw = r.angle * CV_PI / 180.0;
  while (yaw > CV_PI / 4) yaw -= CV_PI / 2;
  while (yaw <= -CV_PI / 4) yaw += CV_PI / 2;
  base.SetFrame(Eigen::Vector2d(r.center.x, r.center.y) * 0.001, yaw);
  std::vector<Pt> pts;
  pts.reserve(raw.size());
  std::vector<double> fu, fv;
  for (const Raw& p : raw) {
    pts.push_back({base.ToBox(p.w), p.kind});
    if (p.kind == kFloor) {
      fu.push_back(pts.back().b.x());
      fv.push_back(pts.back().b.y());
    }
  }
  auto extent = [](std::vector<double>& c) {  // the 0.2% and 99.8% order statistics
    const size_t n = c.size();
    const auto lo = c.begin() + static_cast<std::ptrdiff_t>(n / 500);
    const auto hi = c.begin() + static_cast<std::ptrdiff_t>(n - 1 - n / 500);
    std::nth_element(c.begin(), lo, c.end());
    const double low = *lo;
    std::nth_element(lo, hi, c.end());  // what follows lo is not below it
    return Span{low, *hi};
  };
  base.u = extent(fu);
  base.v = extent(fv);
  // A compartment at an end that objects hide whole: the floor's extent reaches over what they
  // hide, up to the outer walls' inner faces (the walls' outline on their top plane, less the
  // thickness of a wall).
  std::vector<double> tu, tv, hu, hv;
  for (const Eigen::Vector2d& t : tops) {
    const Eigen::Vector2d b = base.ToBox(t);
    tu.push_back(b.x());
    tv.push_back(b.y());
  }
  for (const Pt& p : pts) {
    if (p.kind != kHidden) continue;
    hu.push_back(p.b.x());
    hv.push_back(p.b.y());
  }
  if (!hu.empty()) {
    const Span ou = extent(tu), ov = extent(tv);
    const auto [hu0, hu1] = std::minmax_element(hu.begin(), hu.end());
    const auto [hv0, hv1] = std::minmax_element(hv.begin(), hv.end());
    base.u.lo = std::min(base.u.lo, std::max(*hu0, ou.lo + kOuterWallM));
    base.u.hi = std::max(base.u.hi, std::min(*hu1, ou.hi - kOuterWallM));
    base.v.lo = std::min(base.v.lo, std::max(*hv0, ov.lo + kOuterWallM));
    base.v.hi = std::max(base.v.hi, std::min(*hv1, ov.hi - kOuterWallM));
  }
  // The camera's foot in the box frame and the factor by which the walls' top edges seen on
  // the floor stand farther from it than the edges themselves.
  const Eigen::Vector3d c = camera.X_WC.translation();
  const Eigen::Vector2d foot = base.ToBox(c.head<2>());
  const double k = (c.z() - kBoxFloorTopM) / std::max(1e-3, c.z() - kBoxWallTopM);
  BoxLayout best;
  for (int axis : {0, 1}) {
    BoxLayout l = FitWith(pts, base, axis, foot, k);
    if (!l.empty() && l.agreement > best.agreement) best = std::move(l);
  }
  if (best.agreement < kMinAgreement) return {};
  return best;
}

int ApplyBoxLayout(const BoxLayout& layout, int box_id, const Camera& camera, bool with_depth,
                   LabelMaps* maps, BoxBackground* under) {
  if (layout.empty() || maps->affordance.empty()) return -1;
  if (!maps->part.empty()) {
    std::vector<char> had(256, 0);
    for (int y = 0; y < maps->part.rows; ++y) {
      const uchar* p = maps->part.ptr<uchar>(y);
      for (int x = 0; x < maps->part.cols; ++x) had[p[x]] = 1;
    }
    const long n = std::count(had.begin() + 1, had.end(), 1);
    if (static_cast<long>(layout.cells.size()) < n) return -1;
  }
  const std::vector<int> number = Numbers(layout, camera);
  const Rays rays(camera);
  const cv::Size size = maps->instance.size();
  if (maps->part.empty()) maps->part = cv::Mat::zeros(size, CV_8UC1);
  const cv::Mat hull = BoxHull(maps->instance, box_id);
  under->valid = cv::Mat::zeros(size, CV_8UC1);
  under->affordance = cv::Mat::zeros(size, CV_8UC1);
  under->part = cv::Mat::zeros(size, CV_8UC1);
  under->depth = with_depth ? cv::Mat::zeros(size, CV_32FC1) : cv::Mat();
  constexpr int kTopMm = static_cast<int>(kBoxWallTopM * 1000 + 0.5);
  constexpr int kFloorMm = static_cast<int>(kBoxFloorTopM * 1000 + 0.5);
  for (int y = 0; y < size.height; ++y) {
    const uchar* h = hull.ptr<uchar>(y);
    const uint16_t* in = maps->instance.ptr<uint16_t>(y);
    uchar* af = maps->affordance.ptr<uchar>(y);
    uchar* pa = maps->part.ptr<uchar>(y);
    for (int x = 0; x < size.width; ++x) {
      if (!h[x] || !in[x]) continue;
      const Ray ray = rays.Through(cv::Point2d(x, y));
      if (!ray.valid()) continue;
      if (in[x] == box_id) {
        if (!(af[x] & kPlaceOn)) continue;
        const int cell = layout.CellAt(layout.ToBox(ray.At(kBoxFloorTopM)));
        if (cell < 0) {
          af[x] = static_cast<uchar>((af[x] & ~kPlaceOn) | kObstruct);
          pa[x] = 0;
        } else {
          pa[x] = static_cast<uchar>(number[static_cast<size_t>(cell)]);
        }
        continue;
      }
      // Hidden: down from the walls' top until a wall's footprint or the floor; a ray that
      // meets neither and comes down beside the box is the table's (the fill decides).
      int mm = kTopMm;
      while (mm > kFloorMm && !layout.Solid(layout.ToBox(ray.At(mm * 0.001)))) --mm;
      const Eigen::Vector2d at_floor = layout.ToBox(ray.At(kBoxFloorTopM));
      if (mm == kFloorMm && !layout.InBox(at_floor)) continue;
      const int cell = layout.CellAt(at_floor);
      const bool floor = mm == kFloorMm && cell >= 0;
      under->valid.at<uchar>(y, x) = 255;
      under->affordance.at<uchar>(y, x) = floor ? kPlaceOn : kObstruct;
      under->part.at<uchar>(y, x) =
          floor ? static_cast<uchar>(number[static_cast<size_t>(cell)]) : 0;
      if (with_depth) under->depth.at<float>(y, x) = static_cast<float>(ray.DepthAt(mm * 0.001));
    }
  }
  // The part numbers stay in image order (the search's order); their names follow the box
  // format's numbering, so that a target means what physics reports.
  const int n = static_cast<int>(layout.cells.size());
  const std::vector<int> named = ConventionNumbers(layout);
  maps->identity.compartments.clear();
  for (size_t c = 0; c < layout.cells.size(); ++c) {
    maps->identity.compartments[number[c]] = "box/compartment_" + std::to_string(named[c]);
  }
  return n;
}

}  // namespace simip::planner
