#include "planner/model_depth.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <functional>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>

#include "planner/polygon.h"
#include "planner/rays.h"

namespace simip::planner {
namespace {

/// Optical-axis depth at every pixel of `camera` of the plane z = heights(pixel) (0 where the
/// ray misses it).
cv::Mat DepthOfHeights(const Camera& camera, const cv::Mat& heights) {
  cv::Mat d(heights.size(), CV_32FC1);
  // The ray's world z per unit depth is linear in the pixel: row 2 of R·K⁻¹.
  const Eigen::RowVector3d r = (camera.X_WC.linear() * camera.K.inverse()).row(2);
  const double cz = camera.X_WC.translation().z();
  for (int v = 0; v < d.rows; ++v) {
    const float* h = heights.ptr<float>(v);
    float* row = d.ptr<float>(v);
    for (int u = 0; u < d.cols; ++u) {
      const double dz = r(0) * u + r(1) * v + r(2);
      const double t = std::abs(dz) > 1e-9 ? (h[u] - cz) / dz : 0.0;
      row[u] = t > 0 ? static_cast<float>(t) : 0.0f;
    }
  }
  return d;
}

/// World point on the plane z = h seen at pixel `px`.
Eigen::Vector3d OnPlane(const Camera& camera, cv::Point2d px, double h) {
  const Eigen::Vector3d dir =
      camera.X_WC.linear() * (camera.K.inverse() * Eigen::Vector3d(px.x, px.y, 1.0));
  const Eigen::Vector3d c = camera.X_WC.translation();
  const double t = (h - c.z()) / dir.z();
  return c + t * dir;
}

const PoseEntry* EntryFor(const PoseDictionary& dict, const std::string& name, ObjectClass cls,
                          bool vertical) {
  for (bool pose : {vertical, !vertical}) {
    if (const PoseEntry* e = dict.Find(name, pose); e && e->model) return e;
  }
  for (bool pose : {vertical, !vertical}) {
    for (const PoseEntry* e : dict.Entries()) {
      if (e->cls == cls && e->vertical == pose && e->model) return e;
    }
  }
  return nullptr;
}

struct Fit {
  Appearance rendered;
  cv::Rect bbox;
};

Fit RenderAt(const SurfaceModel& m, const Eigen::Vector3d& origin, double yaw) {
  Fit f;
  f.rendered = m.Render(origin, yaw, &f.bbox);
  return f;
}

/// IoU with `mask` (in `mask_box`) of a prismatic model's silhouette at a pose: the convex hull
/// of its footprint at the support and at the top, projected. A cheap stand-in for Render in
/// the yaw search (its silhouette is that hull for prismatic objects).
double PrismIoU(const SurfaceModel& m, const Camera& camera, const Eigen::Vector3d& origin,
                double yaw, const cv::Mat& mask, cv::Rect mask_box) {
  std::vector<cv::Point2f> px;
  for (const cv::Point2f& q : m.FootprintW(origin, yaw)) {
    for (double z : {origin.z(), origin.z() + m.height}) {
      if (const auto uv = camera.Project(Eigen::Vector3d(q.x, q.y, z)))
        px.emplace_back(static_cast<float>(uv->x()), static_cast<float>(uv->y()));
    }
  }
  if (px.size() < 3) return 0.0;
  std::vector<cv::Point2f> hull;
  cv::convexHull(px, hull);
  const cv::Rect hb = cv::boundingRect(hull);
  const cv::Rect u = hb | mask_box;
  cv::Mat a = cv::Mat::zeros(u.size(), CV_8UC1), b = a.clone();
  std::vector<cv::Point> poly;
  for (const cv::Point2f& q : hull) poly.emplace_back(cvRound(q.x) - u.x, cvRound(q.y) - u.y);
  cv::fillConvexPoly(a, poly, 255);
  mask(mask_box).copyTo(b(mask_box - u.tl()));
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 0.0;
}

cv::Point2d Centroid(const cv::Mat& m, cv::Point tl) {
  const cv::Moments mo = cv::moments(m, true);
  if (mo.m00 <= 0) return cv::Point2d(tl);
  return {tl.x + mo.m10 / mo.m00, tl.y + mo.m01 / mo.m00};
}

/// A round object (can, cup, bowl, plate) as a surface of revolution about its model frame's
/// z axis: per 1 mm of height, the outer radius (largest of all its points there) and, for
/// containers, the inner one (largest of its hole points). Any view of a round wall gives its
/// radius, so a dictionary entry captured elsewhere in the image still knows the sides seen
/// here. Empty millimetres take the nearest filled one below (else above).
class RoundProfile {
 public:
  static RoundProfile Of(const SurfaceModel& m) {
    RoundProfile r;
    if (m.height <= 0) return r;
    const int n = static_cast<int>(m.height * 1000) + 1;
    const auto bin = [n](float z) { return std::clamp(static_cast<int>(z * 1000), 0, n - 1); };
    std::vector<float> outer(n, -1.0f), inner(n, -1.0f);
    for (size_t i = 0; i < m.p_O.size(); ++i) {
      const cv::Point3f& q = m.p_O[i];
      const float rad = std::hypot(q.x, q.y);
      outer[bin(q.z)] = std::max(outer[bin(q.z)], rad);
      if (m.aff[i] & kHole) inner[bin(q.z)] = std::max(inner[bin(q.z)], rad);
    }
    if (!Fill(outer)) return r;
    for (float v : outer) {
      r.outer2_.push_back(static_cast<double>(v) * v);
      r.max_outer_ = std::max(r.max_outer_, static_cast<double>(v));
    }
    if (m.hole_floor >= 0 && Fill(inner)) {
      // The opening: the millimetres more than half a millimetre above the hole floor.
      for (int b = 0; b < n; ++b) {
        const bool open = b * 0.001 > m.hole_floor + 0.0005;
        r.inner2_.push_back(open ? static_cast<double>(inner[b]) * inner[b] : -1.0);
      }
    }
    return r;
  }

  bool empty() const { return outer2_.empty(); }

  /// Optical-axis depth where `ray` first meets the object standing with its axis at `axis_W`
  /// (world) on z = `support_z`; 0 if it misses. Marched down in 1 mm: through a container's
  /// opening it meets the inner wall where it leaves the inner radius. With `outer_only`, the
  /// first point inside the outer surface (the silhouette test).
  double Cast(const Ray& ray, const Eigen::Vector3d& axis_W, double support_z,
              bool outer_only = false) const {
    if (!ray.valid()) return 0.0;
    const int n = static_cast<int>(outer2_.size());
    // The ray's xy is linear in z: p(b) = p0 + b * step. Rays that pass farther from the axis
    // than the widest radius miss.
    const Eigen::Vector2d p0 = ray.At(support_z) - axis_W.head<2>();
    const Eigen::Vector2d step = (ray.At(support_z + 0.001) - axis_W.head<2>()) - p0;
    const Eigen::Vector2d seg = step * (n - 1);
    const double len2 = seg.squaredNorm();
    const double t = len2 > 0 ? std::clamp(-p0.dot(seg) / len2, 0.0, 1.0) : 0.0;
    if ((p0 + t * seg).squaredNorm() > max_outer_ * max_outer_) return 0.0;
    const bool hole = !outer_only && !inner2_.empty();
    for (int b = n - 1; b >= 0; --b) {
      const double r2 = (p0 + b * step).squaredNorm();
      if (hole && r2 <= inner2_[b]) continue;
      if (r2 <= outer2_[b]) return ray.DepthAt(support_z + b * 0.001);
    }
    return 0.0;
  }

 private:
  /// Empty millimetres (< 0) take the nearest filled one below, else above; false if none is.
  static bool Fill(std::vector<float>& v) {
    const auto first = std::find_if(v.begin(), v.end(), [](float x) { return x >= 0; });
    if (first == v.end()) return false;
    std::fill(v.begin(), first, *first);
    for (auto it = first + 1; it != v.end(); ++it) {
      if (*it < 0) *it = *(it - 1);
    }
    return true;
  }

  std::vector<double> outer2_, inner2_;  // squared radii per millimetre; inner2_ empty: no hole
  double max_outer_ = 0;
};

/// The box's wall pixels (not place-on) at their true depth, where `depth` has them all at the
/// wall tops: a wall's inner face seen in perspective would otherwise stand 70 mm high over the
/// compartment next to it, a phantom obstacle up to centimetres wide (and an outer face over the
/// table). A solid column cannot stand where the ground under it is seen, so each wall pixel's
/// ray is followed down from the wall tops until it leaves the seen ground: a grid (1 mm, or a
/// pixel's footprint when larger) of the floor pixels on z = floor and the table pixels on
/// z = 0. A wall top stops at once, a face where it meets the floor or the table.
void BoxWallDepth(const std::vector<cv::Point>& box_px, const cv::Mat& inst, const cv::Mat& aff,
                  const Camera& camera, const Rays& rays, cv::Mat& depth) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const cv::Point& p : box_px) {
    const Ray ray = rays.Through(p);
    if (!ray.valid()) return;
    for (double h : {0.0, kBoxWallTopM}) {
      const Eigen::Vector2d w = ray.At(h);
      x0 = std::min(x0, w.x());
      y0 = std::min(y0, w.y());
      x1 = std::max(x1, w.x());
      y1 = std::max(y1, w.y());
    }
  }
  if (box_px.empty() || !(x1 - x0 < 4.0 && y1 - y0 < 4.0)) return;  // no box a camera here sees
  // Grid cells of 1 mm, or of a pixel's footprint on the floor when that is larger (low
  // resolutions), so that the seen floor has no gaps the closing below cannot fill.
  const Ray mid = rays.Through(box_px[box_px.size() / 2]);
  const double px_m = mid.DepthAt(kBoxFloorTopM) * mid.d.norm() / camera.K(0, 0);
  const double kCell = std::max(0.001, px_m);
  const int gw = static_cast<int>((x1 - x0) / kCell) + 2;
  const int gh = static_cast<int>((y1 - y0) / kCell) + 2;
  const auto cell = [&](const Eigen::Vector2d& w) {
    return cv::Point(static_cast<int>(std::floor((w.x() - x0) / kCell)),
                     static_cast<int>(std::floor((w.y() - y0) / kCell)));
  };
  const cv::Rect grid(0, 0, gw, gh);
  cv::Mat floor_seen = cv::Mat::zeros(gh, gw, CV_8UC1), table_seen = floor_seen.clone();
  for (const cv::Point& p : box_px) {
    if (!(aff.at<uchar>(p) & kPlaceOn)) continue;
    const cv::Point c = cell(rays.Through(p).At(kBoxFloorTopM));
    if (grid.contains(c)) floor_seen.at<uchar>(c) = 255;
  }
  // Table pixels near the box: those whose point on z = 0 falls in the grid.
  const cv::Rect near = cv::boundingRect(box_px);
  const cv::Rect around = cv::Rect(near.x - near.width / 4, near.y - near.height / 4,
                                   near.width * 3 / 2, near.height * 3 / 2) &
                          cv::Rect(0, 0, inst.cols, inst.rows);
  for (int y = around.y; y < around.y + around.height; ++y) {
    const uint16_t* in = inst.ptr<uint16_t>(y);
    for (int x = around.x; x < around.x + around.width; ++x) {
      if (in[x]) continue;
      const cv::Point c = cell(rays.Through(cv::Point(x, y)).At(0.0));
      if (grid.contains(c)) table_seen.at<uchar>(c) = 255;
    }
  }
  const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  cv::morphologyEx(floor_seen, floor_seen, cv::MORPH_CLOSE, k3);
  cv::morphologyEx(table_seen, table_seen, cv::MORPH_CLOSE, k3);
  constexpr int kWallTopMm = static_cast<int>(kBoxWallTopM * 1000 + 0.5);
  constexpr int kFloorMm = static_cast<int>(kBoxFloorTopM * 1000 + 0.5);
  for (const cv::Point& p : box_px) {
    if (aff.at<uchar>(p) & kPlaceOn) continue;
    const Ray ray = rays.Through(p);
    const Eigen::Vector2d top = ray.At(kBoxWallTopM), step = ray.At(kBoxWallTopM - 0.001) - top;
    int mm = kWallTopMm;
    for (Eigen::Vector2d w = top; mm > 0; --mm, w += step) {
      const cv::Point c = cell(w);
      if (!grid.contains(c)) break;
      if (floor_seen.at<uchar>(c)) {
        if (mm <= kFloorMm) break;
      } else if (!table_seen.at<uchar>(c)) {
        break;
      }
    }
    depth.at<float>(p) = static_cast<float>(ray.DepthAt(mm * 0.001));
  }
}

/// An object of the label maps: its mask, what it rests on and its dictionary entry.
struct Obj {
  cv::Rect box;  // the mask's bounding box grown by 6 px
  cv::Mat mask;  // box-sized
  int support = 0;
  double support_z = 0, top_z = 0, hole_z = -1, surface_z = 0;
  const PoseEntry* entry = nullptr;
  bool done = false;
};

/// What the fitting and painting read of the image.
struct Image {
  const Camera& camera;
  const Rays& rays;
  const cv::Mat& inst;
  const cv::Mat& aff;
  int box_id;
};

struct ModelPose {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world, on the support
  double yaw = 0;
};

/// Moves `origin` so that a silhouette centroid `at` lands on the mask's `seen` (both on the
/// plane halfway up the object).
void Recentre(const Image& im, const Obj& o, const SurfaceModel& m, cv::Point2d at,
              cv::Point2d seen, Eigen::Vector3d& origin) {
  const Eigen::Vector3d a = OnPlane(im.camera, at, o.support_z + m.height / 2);
  const Eigen::Vector3d b = OnPlane(im.camera, seen, o.support_z + m.height / 2);
  origin.x() += b.x() - a.x();
  origin.y() += b.y() - a.y();
}

/// The entry's model placed on the mask: its rendered silhouette's centroid on the mask's, yaw
/// (cuboids, `turns`) the prism silhouette's best IoU in 6° steps, then ±3° in 1°.
ModelPose FitByEntry(const Image& im, int id, const Obj& o, const SurfaceModel& m, bool turns) {
  const cv::Mat full_mask = im.inst == id;
  const cv::Point2d seen = Centroid(o.mask, o.box.tl());
  ModelPose pose;
  pose.origin = OnPlane(im.camera, seen, o.support_z + m.height / 2);
  pose.origin.z() = o.support_z;
  const auto recentre = [&] {
    const Fit f = RenderAt(m, pose.origin, pose.yaw);
    Recentre(im, o, m, Centroid(f.rendered.mask, f.bbox.tl()), seen, pose.origin);
  };
  const auto best_yaw = [&](int from_deg, int to_deg, int step_deg, double base) {
    double best_iou = -1, yaw = pose.yaw;
    for (int deg = from_deg; deg < to_deg; deg += step_deg) {
      const double y = base + deg * M_PI / 180;
      const double iou = PrismIoU(m, im.camera, pose.origin, y, full_mask, o.box);
      if (iou > best_iou) {
        best_iou = iou;
        yaw = y;
      }
    }
    return yaw;
  };
  recentre();
  if (turns) pose.yaw = best_yaw(0, 180, 6, 0.0);
  for (int it = 0; it < 2; ++it) recentre();
  if (turns) {
    // The current yaw first: it stays unless another is strictly better.
    const double y0 = pose.yaw;
    const double iou0 = PrismIoU(m, im.camera, pose.origin, y0, full_mask, o.box);
    const double y = best_yaw(-3, 4, 1, y0);
    if (PrismIoU(m, im.camera, pose.origin, y, full_mask, o.box) > iou0) pose.yaw = y;
  }
  return pose;
}

/// Round objects: the profile's own silhouette recentred on the mask, three times (the entry's
/// silhouette lacks the sides seen only here, which pulls the centroid off by up to a
/// centimetre). Its pixels over other objects and the box's walls are left out of its
/// centroid: they may hide it. Over the table or what it rests on, nothing does.
Eigen::Vector3d RefitRound(const Image& im, int id, const Obj& o, const SurfaceModel& m,
                           const RoundProfile& profile, const ModelPose& pose) {
  const cv::Rect full(0, 0, im.inst.cols, im.inst.rows);
  const cv::Point2d seen = Centroid(o.mask, o.box.tl());
  const auto may_hide = [&](int owner, uchar bits) {
    if (owner == 0 || owner == id) return false;
    if (owner == im.box_id) return !(bits & kPlaceOn);
    return owner != o.support;
  };
  Eigen::Vector3d origin = pose.origin;
  for (int it = 0; it < 3; ++it) {
    cv::Rect roi = m.ImageBox(origin, pose.yaw) | o.box;
    roi = cv::Rect(roi.x - 4, roi.y - 4, roi.width + 8, roi.height + 8) & full;
    cv::Mat sil = cv::Mat::zeros(roi.size(), CV_8UC1);
    for (int y = 0; y < roi.height; ++y) {
      const uint16_t* in = im.inst.ptr<uint16_t>(roi.y + y) + roi.x;
      const uchar* bits = im.aff.ptr<uchar>(roi.y + y) + roi.x;
      for (int x = 0; x < roi.width; ++x) {
        if (!may_hide(in[x], bits[x]) &&
            profile.Cast(im.rays.Through(cv::Point(roi.x + x, roi.y + y)), origin, o.support_z,
                         /*outer_only=*/true) > 0)
          sil.at<uchar>(y, x) = 255;
      }
    }
    if (cv::countNonZero(sil) == 0) break;
    Recentre(im, o, m, Centroid(sil, roi.tl()), seen, origin);
  }
  return origin;
}

/// A round object's mask pixels cast against its profile, the entry's points aside (they were
/// seen from elsewhere: a wall hidden there is missing, a wall hidden here may show).
void PaintRound(const Image& im, int id, const Obj& o, const RoundProfile& profile,
                const Eigen::Vector3d& origin, cv::Mat& depth) {
  for (int y = o.box.y; y < o.box.y + o.box.height; ++y) {
    const uint16_t* in = im.inst.ptr<uint16_t>(y);
    float* row = depth.ptr<float>(y);
    for (int x = o.box.x; x < o.box.x + o.box.width; ++x) {
      if (in[x] != id) continue;
      const double cd = profile.Cast(im.rays.Through(cv::Point(x, y)), origin, o.support_z);
      if (cd > 0) row[x] = static_cast<float>(cd);
    }
  }
}

/// Any other object: the entry's model rendered at its pose. An outer wall the model guessed
/// (seen here, not where the entry was captured: negative depth, or none) and mask pixels its
/// silhouette leaves out are where the pixel's ray enters the footprint's prism, sampled
/// top-down in 1 mm; a hole's pixels go down from the rim until the ray leaves the hole's
/// prism (the inner wall) or reaches its floor.
void PaintModel(const Image& im, int id, const Obj& o, const SurfaceModel& m, const ModelPose& pose,
                cv::Mat& depth) {
  const Eigen::Vector3d& origin = pose.origin;
  const Fit best = RenderAt(m, origin, pose.yaw);
  const cv::Rect r = best.bbox & cv::Rect(0, 0, im.inst.cols, im.inst.rows);
  const std::vector<cv::Point2f> foot = m.FootprintW(origin, pose.yaw);
  float fx0 = 1e9f, fy0 = 1e9f, fx1 = -1e9f, fy1 = -1e9f;
  for (const cv::Point2f& q : foot) {
    fx0 = std::min(fx0, q.x);
    fy0 = std::min(fy0, q.y);
    fx1 = std::max(fx1, q.x);
    fy1 = std::max(fy1, q.y);
  }
  const auto wall_depth = [&](cv::Point px) -> float {
    if (foot.size() < 3 || !m.extrude) return 0.0f;
    const Ray ray = im.rays.Through(px);
    if (!ray.valid()) return 0.0f;
    const Eigen::Vector2d a = ray.At(o.support_z + m.height), b = ray.At(o.support_z);
    // Rays whose path over the object's height misses the footprint's box miss it.
    if (std::max(a.x(), b.x()) < fx0 || std::min(a.x(), b.x()) > fx1 ||
        std::max(a.y(), b.y()) < fy0 || std::min(a.y(), b.y()) > fy1)
      return 0.0f;
    for (double z = o.support_z + m.height; z > o.support_z; z -= 0.001) {
      const Eigen::Vector2d w = ray.At(z);
      if (InsideOrOnPolygon(foot,
                            cv::Point2f(static_cast<float>(w.x()), static_cast<float>(w.y()))))
        return static_cast<float>(ray.DepthAt(z));
    }
    return 0.0f;
  };
  std::vector<cv::Point2f> hole;
  if (m.hole_floor >= 0) {
    const double cs = std::cos(pose.yaw), sn = std::sin(pose.yaw);
    std::vector<cv::Point2f> pts;
    for (size_t i = 0; i < m.p_O.size(); ++i) {
      if (!(m.aff[i] & kHole)) continue;
      const cv::Point3f& q = m.p_O[i];
      pts.emplace_back(static_cast<float>(origin.x() + cs * q.x - sn * q.y),
                       static_cast<float>(origin.y() + sn * q.x + cs * q.y));
    }
    if (pts.size() >= 3) cv::convexHull(pts, hole);
  }
  const auto hole_depth = [&](cv::Point px) -> float {
    if (hole.size() < 3) return wall_depth(px);
    const Ray ray = im.rays.Through(px);
    if (!ray.valid()) return 0.0f;
    const double floor = o.support_z + m.hole_floor;
    double z = o.support_z + m.height;
    for (; z > floor; z -= 0.001) {
      const Eigen::Vector2d w = ray.At(z);
      if (!InsideOrOnPolygon(hole,
                             cv::Point2f(static_cast<float>(w.x()), static_cast<float>(w.y()))))
        break;
    }
    return static_cast<float>(ray.DepthAt(std::max(z, floor)));
  };
  const cv::Rect all = r | o.box;
  for (int y = all.y; y < all.y + all.height; ++y) {
    const uint16_t* in = im.inst.ptr<uint16_t>(y);
    float* row = depth.ptr<float>(y);
    for (int x = all.x; x < all.x + all.width; ++x) {
      if (in[x] != id) continue;
      const cv::Point q(x - best.bbox.x, y - best.bbox.y);
      if (!r.contains({x, y}) || !best.rendered.mask.at<uchar>(q)) {
        const float wd = wall_depth({x, y});
        if (wd > 0) row[x] = wd;
        continue;
      }
      float rd = best.rendered.depth.at<float>(q);
      if (rd <= 0) {
        rd = (best.rendered.affordance.at<uchar>(q) & kHole) ? hole_depth({x, y})
                                                             : wall_depth({x, y});
      }
      if (rd > 0) row[x] = rd;
    }
  }
}

}  // namespace

cv::Mat DepthFromModels(const LabelMaps& maps, const Camera& camera,
                        const PoseDictionary& dictionary, std::map<int, Eigen::Vector2d>* axes,
                        int threads) {
  const cv::Mat& inst = maps.instance;
  const cv::Size size = inst.size();
  const cv::Rect full(cv::Point(0, 0), size);
  const Rays rays(camera);
  // Surface heights: table, box floor and wall tops.
  cv::Mat height = cv::Mat::zeros(size, CV_32FC1);
  std::map<int, std::vector<cv::Point>> pixels;
  std::map<int, int> box_votes;
  for (int y = 0; y < size.height; ++y) {
    const uint16_t* in = inst.ptr<uint16_t>(y);
    const uchar* cl = maps.class_id.ptr<uchar>(y);
    for (int x = 0; x < size.width; ++x) {
      if (!in[x]) continue;
      pixels[in[x]].emplace_back(x, y);
      if (cl[x] == static_cast<uchar>(ObjectClass::kBox)) ++box_votes[in[x]];
    }
  }
  int box_id = 0;
  for (const auto& [id, n] : box_votes)
    if (!box_id || n > box_votes[box_id]) box_id = id;
  const cv::Mat aff = maps.affordance.empty() ? cv::Mat::zeros(size, CV_8UC1) : maps.affordance;
  if (box_id) {
    for (const cv::Point& p : pixels[box_id]) {
      height.at<float>(p) = (aff.at<uchar>(p) & kPlaceOn) ? static_cast<float>(kBoxFloorTopM)
                                                          : static_cast<float>(kBoxWallTopM);
    }
  }
  // What each object rests on: the most frequent owner of a 4 px ring around its mask (table
  // 0, the box, or another object — then only its hole or place-on pixels count).
  std::map<int, Obj> objs;
  for (const auto& [id, px] : pixels) {
    if (id == box_id) continue;
    Obj o;
    o.box = cv::boundingRect(px);
    cv::Rect grown(o.box.x - 6, o.box.y - 6, o.box.width + 12, o.box.height + 12);
    grown &= full;
    o.box = grown;
    o.mask = inst(o.box) == id;
    cv::Mat ring;
    cv::dilate(o.mask, ring, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    ring &= ~o.mask;
    std::map<int, int> votes;
    for (int y = 0; y < ring.rows; ++y) {
      for (int x = 0; x < ring.cols; ++x) {
        if (!ring.at<uchar>(y, x)) continue;
        const cv::Point p(x + o.box.x, y + o.box.y);
        const int owner = inst.at<uint16_t>(p);
        if (owner && owner != box_id && !(aff.at<uchar>(p) & (kHole | kPlaceOn))) continue;
        ++votes[owner];
      }
    }
    int best = 0, best_n = -1;
    for (const auto& [owner, n] : votes) {
      if (n > best_n) {
        best = owner;
        best_n = n;
      }
    }
    o.support = best;
    const auto kind = maps.identity.assets.find(id);
    const auto named = maps.identity.objects.find(id);
    const std::string name = kind != maps.identity.assets.end()     ? kind->second
                             : named != maps.identity.objects.end() ? named->second
                                                                    : "";
    const auto pose = maps.vertical.find(id);
    const cv::Point c = px[px.size() / 2];
    o.entry = EntryFor(dictionary, name, static_cast<ObjectClass>(maps.class_id.at<uchar>(c)),
                       pose != maps.vertical.end() && pose->second);
    if (o.entry) {
      o.top_z = o.entry->model->height;
      o.hole_z = o.entry->model->hole_floor;
    }
    objs[id] = std::move(o);
  }
  // Support heights in stacking order (cycles broken by resting on the table).
  std::set<int> visiting;
  std::function<double(int)> surface_of = [&](int id) -> double {
    Obj& o = objs[id];
    if (o.done) return o.surface_z;
    if (visiting.count(id)) return 0.0;
    visiting.insert(id);
    if (o.support == 0) {
      o.support_z = 0;
    } else if (o.support == box_id) {
      o.support_z = kBoxFloorTopM;
    } else if (objs.count(o.support)) {
      const Obj& s = objs[o.support];
      const double base = surface_of(o.support);
      o.support_z = s.hole_z >= 0 ? base - s.top_z + s.hole_z : base;
    }
    visiting.erase(id);
    o.surface_z = o.support_z + o.top_z;  // where what rests on it sits
    o.done = true;
    return o.surface_z;
  };
  for (auto& [id, o] : objs) surface_of(id);

  // Under every object, the surface it rests on; then each model rendered over its mask.
  cv::Mat under = height.clone();
  for (const auto& [id, o] : objs) under(o.box).setTo(static_cast<float>(o.support_z), o.mask);
  cv::Mat depth = DepthOfHeights(camera, under);
  const std::vector<cv::Point>& box_px = pixels[box_id];
  const Image image{camera, rays, inst, aff, box_id};
  // The box's walls and the objects' fits (neither reads the depth image, nor writes the
  // other's pixels) in parallel, then the objects painted in id order, as one thread would.
  struct Fitted {
    int id;
    const Obj* o;
    RoundProfile profile;
    ModelPose pose;
  };
  std::vector<Fitted> fits;
  for (const auto& [id, o] : objs) {
    if (o.entry) fits.push_back({id, &o, {}, {}});
  }
  const auto fit = [&](Fitted& f) {
    const SurfaceModel& m = *f.o->entry->model;
    const ObjectClass cls = f.o->entry->cls;
    const bool round = cls == ObjectClass::kCan || cls == ObjectClass::kCup ||
                       cls == ObjectClass::kBowl || cls == ObjectClass::kPlate;
    if (round) f.profile = RoundProfile::Of(m);
    f.pose = FitByEntry(image, f.id, *f.o, m, cls == ObjectClass::kCuboid);
    if (!f.profile.empty()) f.pose.origin = RefitRound(image, f.id, *f.o, m, f.profile, f.pose);
  };
  const size_t workers = std::min(fits.size(), static_cast<size_t>(std::max(1, threads) - 1));
  std::atomic<size_t> next{0};
  // The first exception of any thread reaches the caller, after every thread has stopped.
  std::vector<std::exception_ptr> errors(workers + 1);
  const auto drain = [&](size_t slot) {
    try {
      for (size_t k; (k = next++) < fits.size();) fit(fits[k]);
    } catch (...) {
      errors[slot] = std::current_exception();
      next = fits.size();
    }
  };
  std::vector<std::thread> pool;
  for (size_t w = 0; w < workers; ++w) pool.emplace_back(drain, w + 1);
  try {
    if (box_id) BoxWallDepth(box_px, inst, aff, camera, rays, depth);
  } catch (...) {
    errors[0] = std::current_exception();
    next = fits.size();
  }
  if (!errors[0]) drain(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  for (const Fitted& f : fits) {
    if (axes) (*axes)[f.id] = f.pose.origin.head<2>();
    if (!f.profile.empty()) {
      PaintRound(image, f.id, *f.o, f.profile, f.pose.origin, depth);
    } else {
      PaintModel(image, f.id, *f.o, *f.o->entry->model, f.pose, depth);
    }
  }
  return depth;
}

}  // namespace simip::planner
