#include "planner/imagination.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "planner/polygon.h"

namespace simip::planner {
namespace {

/// The middle of a compartment's free floor in the world, as a top-view pixel: the visible
/// floor (region pixels, unprojected with their depth) grown under the walls' shadow up to the
/// obstruct surfaces (wall tops, dividers, objects) seen around it, on a 1 mm grid. In a
/// perspective view the near side of every wall hides a strip of floor, so the visible floor's
/// centre lies off the compartment's centre by half that strip (≈ 6 mm at 30 cm from the image
/// centre). Returns false when the depth is missing or the centre is not seen.
bool FreeFloorCentre(const ParsedScene& s, const std::vector<cv::Point>& region_px,
                     const cv::Mat& region_mask, cv::Point region_tl, cv::Point* out) {
  if (region_px.size() < 16) return false;
  const Camera& cam = s.camera;
  const Unprojector unproject(cam);
  const cv::Rect image(0, 0, s.width(), s.height());
  cv::Rect bb = cv::boundingRect(region_px);
  const int grow = std::max(bb.width, bb.height) / 3 + 20;
  const cv::Rect around =
      cv::Rect(bb.x - grow, bb.y - grow, bb.width + 2 * grow, bb.height + 2 * grow) & image;
  cv::Mat depth;
  s.ComposeRoi(around, {}, nullptr, nullptr, nullptr, nullptr, &depth);
  std::vector<double> zs;
  std::vector<Eigen::Vector2d> floor_pts;
  for (const cv::Point& p : region_px) {
    const float d = depth.at<float>(p - around.tl());
    if (!(d > 0)) return false;
    const Eigen::Vector3d q = unproject(p.x, p.y, d);
    floor_pts.emplace_back(q.x(), q.y());
    zs.push_back(q.z());
  }
  std::nth_element(zs.begin(), zs.begin() + static_cast<std::ptrdiff_t>(zs.size() / 2), zs.end());
  const double floor_z = zs[zs.size() / 2];
  constexpr double kCell = 0.001;
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const auto& q : floor_pts) {
    x0 = std::min(x0, q.x());
    y0 = std::min(y0, q.y());
    x1 = std::max(x1, q.x());
    y1 = std::max(y1, q.y());
  }
  // The hidden strip is at most (wall height / camera height) × distance ≈ a few cm.
  const double margin = 0.03;
  x0 -= margin;
  y0 -= margin;
  x1 += margin;
  y1 += margin;
  const int gw = static_cast<int>((x1 - x0) / kCell) + 1,
            gh = static_cast<int>((y1 - y0) / kCell) + 1;
  if (gw <= 0 || gh <= 0 || gw * gh > 4000000) return false;
  auto cell = [&](double x, double y) {
    return cv::Point(static_cast<int>((x - x0) / kCell), static_cast<int>((y - y0) / kCell));
  };
  cv::Mat blocked = cv::Mat::zeros(gh, gw, CV_8UC1);
  const cv::Mat aff = s.affordance(around);
  for (int y = 0; y < around.height; ++y) {
    for (int x = 0; x < around.width; ++x) {
      const float d = depth.at<float>(y, x);
      if (!(aff.at<uchar>(y, x) & kObstruct) || !(d > 0)) continue;
      const Eigen::Vector3d q = unproject(around.x + x, around.y + y, d);
      if (q.z() < floor_z + 0.01) continue;
      const cv::Point c = cell(q.x(), q.y());
      if (c.x >= 0 && c.y >= 0 && c.x < gw && c.y < gh) blocked.at<uchar>(c) = 255;
    }
  }
  cv::dilate(blocked, blocked, cv::Mat(), cv::Point(-1, -1), 1);
  cv::Mat seed = cv::Mat::zeros(gh, gw, CV_8UC1);
  for (const auto& q : floor_pts) {
    const cv::Point c = cell(q.x(), q.y());
    if (c.x >= 0 && c.y >= 0 && c.x < gw && c.y < gh) seed.at<uchar>(c) = 255;
  }
  // Close the sampling gaps of the unprojected floor, then grow it under the shadows up to
  // what blocks: a geodesic dilation bounded by `margin`.
  cv::morphologyEx(seed, seed, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8UC1));
  seed.setTo(0, blocked);
  cv::Mat free_space = ~blocked;
  cv::Mat grown = seed.clone();
  for (int i = 0; i < static_cast<int>(margin / kCell); ++i) {
    cv::Mat next;
    cv::dilate(grown, next, cv::Mat());
    next &= free_space;
    grown = next;
  }
  cv::Mat padded;
  cv::copyMakeBorder(grown, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::Mat dist;
  cv::distanceTransform(padded, dist, cv::DIST_L2, 3);
  double maxv = 0;
  cv::minMaxLoc(dist, nullptr, &maxv);
  if (maxv <= 0) return false;
  // Middle of the ridge, as for image regions.
  cv::Point2d mean(0, 0);
  int n = 0;
  for (int y = 0; y < dist.rows; ++y) {
    for (int x = 0; x < dist.cols; ++x) {
      if (dist.at<float>(y, x) >= maxv - 1.0) {
        mean += cv::Point2d(x, y);
        ++n;
      }
    }
  }
  mean *= 1.0 / n;
  const double wx = x0 + (mean.x - 1 + 0.5) * kCell, wy = y0 + (mean.y - 1 + 0.5) * kCell;
  const auto px = cam.Project(Eigen::Vector3d(wx, wy, floor_z));
  if (!px) return false;
  const cv::Point p(static_cast<int>(std::lround(px->x())), static_cast<int>(std::lround(px->y())));
  const cv::Point local = p - region_tl;
  if (local.x < 0 || local.y < 0 || local.x >= region_mask.cols || local.y >= region_mask.rows ||
      !region_mask.at<uchar>(local))
    return false;
  *out = p;
  return true;
}

constexpr uint8_t kPlaceBits = kPlaceOn | kHole;

bool Contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

int ValidityOptions::ThresholdFor(int image_width) const {
  if (!scale_with_resolution) return conflict_threshold_px;
  const double s = image_width / 1024.0;
  return std::max(1, static_cast<int>(std::lround(conflict_threshold_px * s * s)));
}

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kValid:
      return "valid";
    case Verdict::kOutsideImage:
      return "outside_image";
    case Verdict::kNotOnPlace:
      return "not_on_place";
    case Verdict::kConflict:
      return "conflict";
    case Verdict::kOutsideBox:
      return "outside_box";
    case Verdict::kCannotFlip:
      return "cannot_flip";
  }
  return "?";
}

int CountConflict(const cv::Mat& mask, cv::Point tl, const cv::Mat& aff, int limit) {
  const cv::Rect placed(tl, mask.size());
  const cv::Rect inter = placed & cv::Rect(0, 0, aff.cols, aff.rows);
  int count = 0;
  for (int y = inter.y; y < inter.y + inter.height; ++y) {
    const uchar* m = mask.ptr<uchar>(y - tl.y) + (inter.x - tl.x);
    const uchar* a = aff.ptr<uchar>(y) + inter.x;
    int row = 0;
    for (int x = 0; x < inter.width; ++x) row += (m[x] != 0) & ((a[x] >> 2) & 1);
    count += row;
    if (limit >= 0 && count > limit) return count;
  }
  return count;
}

Imagination::Imagination(const ParsedScene& scene, const PoseDictionary* dictionary,
                         ValidityOptions options, uint64_t seed, int jitter_points,
                         PoseCache* cache)
    : scene_(scene),
      dictionary_(dictionary),
      options_(options),
      threshold_(options.ThresholdFor(scene.width())),
      seed_(seed),
      jitter_points_(jitter_points),
      cache_(cache ? cache : &own_cache_) {}

const Appearance& PoseCache::Get(const Appearance& base, double angle_deg) {
  double a = std::fmod(angle_deg, 360.0);
  if (a < 0) a += 360.0;
  const auto key = std::make_pair(static_cast<const void*>(base.mask.data), std::lround(a * 100));
  auto it = poses_.find(key);
  if (it != poses_.end()) return it->second;
  return poses_.emplace(key, RotateAppearance(base, a, nullptr)).first->second;
}

bool Imagination::CanFlip(int id) const {
  const Layer* l = scene_.Find(id);
  return l && l->children.empty() && dictionary_ &&
         dictionary_->Find(l->dictionary_key(), !l->vertical);
}

const Appearance& Imagination::Pose(int id, bool flip, int rotate_deg) {
  const Layer* l = scene_.Find(id);
  CV_Assert(l);
  if (flip) {
    const PoseEntry* e =
        dictionary_ ? dictionary_->Find(l->dictionary_key(), !l->vertical) : nullptr;
    CV_Assert(e);
    return cache_->Get(e->appearance, rotate_deg);
  }
  return cache_->Get(l->base, l->angle_deg + rotate_deg);
}

const cv::Mat& Imagination::AffordanceWithout(int id) {
  auto it = aff_without_.find(id);
  if (it != aff_without_.end()) return it->second;
  const Without& w = WithoutMaps(id);
  cv::Mat aff = scene_.affordance.clone();
  if (w.roi.area() > 0) w.affordance.copyTo(aff(w.roi));
  return aff_without_.emplace(id, std::move(aff)).first->second;
}

void Imagination::ComposeWhole() const {
  if (!whole_depth_.empty()) return;
  scene_.ComposeRoi(cv::Rect(0, 0, scene_.width(), scene_.height()), {}, nullptr, nullptr, nullptr,
                    &whole_instance_, &whole_depth_);
}

const Imagination::Without& Imagination::WithoutMaps(int id) const {
  auto it = without_.find(id);
  if (it != without_.end()) return it->second;
  const std::vector<int> sub = scene_.Subtree(id);
  Without w;
  for (int s : sub) {
    if (const Layer* l = scene_.Find(s)) w.roi = w.roi.area() ? (w.roi | l->bbox) : l->bbox;
  }
  w.roi &= cv::Rect(0, 0, scene_.width(), scene_.height());
  if (w.roi.area() > 0) {
    scene_.ComposeRoi(w.roi, sub, nullptr, &w.affordance, nullptr, &w.instance, &w.depth);
  }
  return without_.emplace(id, std::move(w)).first->second;
}

cv::Mat Imagination::DepthWithoutRoi(int id, cv::Rect roi) const {
  ComposeWhole();
  cv::Mat out = whole_depth_(roi).clone();
  const Without& w = WithoutMaps(id);
  const cv::Rect inter = roi & w.roi;
  if (inter.area() > 0) w.depth(inter - w.roi.tl()).copyTo(out(inter - roi.tl()));
  return out;
}

double Imagination::DepthWithout(int id, cv::Point p) const {
  if (!cv::Rect(0, 0, scene_.width(), scene_.height()).contains(p)) return 0.0;
  const Without& w = WithoutMaps(id);
  if (w.roi.contains(p)) return w.depth.at<float>(p - w.roi.tl());
  ComposeWhole();
  return whole_depth_.at<float>(p);
}

int Imagination::InstanceWithout(int id, cv::Point p) const {
  const Without& w = WithoutMaps(id);
  if (w.roi.contains(p)) return w.instance.at<uint16_t>(p - w.roi.tl());
  ComposeWhole();
  return whole_instance_.at<uint16_t>(p);
}

ActionCheck Imagination::Check(const Action& a, bool exact) {
  ActionCheck c;
  const Layer* l = scene_.Find(a.object_id);
  CV_Assert(l);
  if (a.flip && !CanFlip(a.object_id)) {
    c.verdict = Verdict::kCannotFlip;
    return c;
  }
  const cv::Rect image(0, 0, scene_.width(), scene_.height());
  if (!image.contains(a.target_px)) {
    c.verdict = Verdict::kOutsideImage;
    return c;
  }
  const cv::Mat& aff = AffordanceWithout(a.object_id);
  const uchar v = aff.at<uchar>(a.target_px);
  c.target_layer = InstanceWithout(a.object_id, a.target_px);
  c.target_part = c.target_layer ? 0 : scene_.background_part.at<uchar>(a.target_px);
  c.into_hole = c.target_layer != 0 && (v & kHole);
  cv::Point2d centroid;
  // Perspective-aware layers (SurfaceModel) are checked where the object would really be;
  // flat layers as in the paper, by shifting the patch.
  Eigen::Vector3d origin;
  double yaw = 0;
  if (const SurfaceModel* model = Placed(a, c, &origin, &yaw)) {
    c.placed_bbox = model->ImageBox(origin, yaw);
    if ((c.placed_bbox & image) != c.placed_bbox) {
      c.verdict = Verdict::kOutsideImage;
      return c;
    }
    c.conflict_px = CountConflict3D(*model, origin, yaw, c.placed_bbox, a.object_id, aff,
                                    exact ? -1 : threshold_, options_.clearance_m);
    const auto o = scene_.camera.Project(origin);
    centroid = o ? cv::Point2d(o->x(), o->y()) : cv::Point2d(a.target_px);
  } else {
    const Appearance& pose = Pose(a.object_id, a.flip, a.rotate_deg);
    c.placed_bbox = PlacedBox(pose.mask.size(), a.target_px);
    if ((c.placed_bbox & image) != c.placed_bbox) {
      c.verdict = Verdict::kOutsideImage;
      return c;
    }
    c.conflict_px = CountConflict(pose.mask, c.placed_bbox.tl(), aff, exact ? -1 : threshold_);
    const cv::Moments m = cv::moments(pose.mask, true);
    centroid = cv::Point2d(c.placed_bbox.tl()) +
               (m.m00 > 0 ? cv::Point2d(m.m10 / m.m00, m.m01 / m.m00)
                          : cv::Point2d((pose.mask.cols - 1) / 2.0, (pose.mask.rows - 1) / 2.0));
  }
  if (!(v & kPlaceBits) || (v & kObstruct)) {
    c.verdict = Verdict::kNotOnPlace;
    return c;
  }
  if (c.conflict_px >= threshold_) {
    c.verdict = Verdict::kConflict;
    return c;
  }
  if (!c.into_hole && !scene_.InBox(centroid)) {
    c.verdict = Verdict::kOutsideBox;
    return c;
  }
  return c;
}

const SurfaceModel* Imagination::Placed(const Action& a, const ActionCheck& c,
                                        Eigen::Vector3d* origin, double* yaw) const {
  const Layer* l = scene_.Find(a.object_id);
  *yaw = a.rotate_deg * CV_PI / 180.0;
  if (!l->model) return nullptr;
  const SurfaceModel* model = l->model.get();
  if (a.flip) {
    model = dictionary_->Find(l->dictionary_key(), !l->vertical)->model.get();
  } else {
    *yaw += l->yaw_rad;
  }
  *origin = OriginForTarget(scene_.camera, cv::Point2d(a.target_px),
                            DepthWithout(a.object_id, a.target_px));
  if (c.into_hole) {
    // Into a container: onto its floor, on its axis (ParsedScene::MoveSubtree does the same).
    const Layer* t = scene_.Find(c.target_layer);
    if (t && t->model && t->model->hole_floor >= 0) {
      *origin = t->origin_W + Eigen::Vector3d(0, 0, t->model->hole_floor);
    }
  }
  return model;
}

int Imagination::Room(const Action& a, const ActionCheck& c) {
  if (options_.room_m <= 0) return 0;
  Eigen::Vector3d origin;
  double yaw = 0;
  const SurfaceModel* model = Placed(a, c, &origin, &yaw);
  if (!model) return c.conflict_px;
  return CountConflict3D(*model, origin, yaw, c.placed_bbox, a.object_id,
                         AffordanceWithout(a.object_id), threshold_, options_.room_m);
}

int Imagination::CountConflict3D(const SurfaceModel& model, const Eigen::Vector3d& origin,
                                 double yaw, cv::Rect roi, int id, const cv::Mat& aff, int limit,
                                 double clearance_m) const {
  // The paper's conflict area, measured where the object really is: obstruct pixels whose 3-D
  // point (depth image + camera) lies inside the object's footprint (grown by the clearance)
  // and above its support. A tall object seen over a low wall in the image is no conflict;
  // touching the wall is.
  // Obstacles inside the footprint may be tall (a wall seen at 7 cm projects further out than
  // the footprint at the floor): look at the image of the footprint's column up to 25 cm.
  roi |= model.ImageBox(origin, yaw, 0.25);
  roi = cv::Rect(roi.x - 2, roi.y - 2, roi.width + 4, roi.height + 4) &
        cv::Rect(0, 0, scene_.width(), scene_.height());
  if (roi.area() == 0) return 0;
  const cv::Mat depth = DepthWithoutRoi(id, roi);
  std::vector<cv::Point2f> foot = model.FootprintW(origin, yaw);
  if (clearance_m > 0 && !foot.empty()) {
    cv::Point2f c(0, 0);
    for (const auto& q : foot) c += q;
    c *= 1.0f / static_cast<float>(foot.size());
    for (auto& q : foot) {
      const cv::Point2f d = q - c;
      const float n = std::sqrt(d.dot(d));
      if (n > 1e-6f) q += d * (static_cast<float>(clearance_m) / n);
    }
  }
  float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
  for (const auto& q : foot) {
    x0 = std::min(x0, q.x);
    y0 = std::min(y0, q.y);
    x1 = std::max(x1, q.x);
    y1 = std::max(y1, q.y);
  }
  const Eigen::Matrix3d M = scene_.camera.X_WC.linear() * scene_.camera.K.inverse();
  const Eigen::Vector3d o = scene_.camera.X_WC.translation();
  // Anything solid above the support inside the footprint is in the way, however tall: an
  // obstruct surface, and also a place-on one (a plate's edge under one corner is no floor —
  // the object would stand on two levels and tip). Only a container's hole is left out: its
  // floor is below its rim, which is obstruct.
  constexpr uchar kSolid = kObstruct | kPlaceOn | kGrasp;
  const double z_lo = origin.z() + 0.002;
  int count = 0;
  constexpr uint64_t kSolid8 = 0x0101010101010101ull * kSolid;
  for (int y = 0; y < roi.height; ++y) {
    const uchar* a = aff.ptr<uchar>(roi.y + y) + roi.x;
    const float* d = depth.ptr<float>(y);
    for (int x = 0; x < roi.width; ++x) {
      // Eight pixels with nothing solid (table, holes) at once.
      uint64_t eight;
      while (x + 8 <= roi.width && (std::memcpy(&eight, a + x, 8), (eight & kSolid8) == 0)) {
        x += 8;
      }
      if (x >= roi.width) break;
      if (!(a[x] & kSolid) || !(d[x] > 0)) continue;
      const Eigen::Vector3d p = o + M * Eigen::Vector3d(roi.x + x, roi.y + y, 1.0) * d[x];
      const cv::Point2f q(static_cast<float>(p.x()), static_cast<float>(p.y()));
      if (p.z() < z_lo) continue;
      if (q.x < x0 || q.x > x1 || q.y < y0 || q.y > y1) continue;
      if (!InsideOrOnPolygon(foot, q)) continue;
      if (++count > limit && limit >= 0) return count;
    }
  }
  return count;
}

ParsedScene Imagination::Apply(const Action& a) const {
  ParsedScene s = scene_;
  Layer* l = s.Find(a.object_id);
  CV_Assert(l);
  cv::Mat inst;
  s.ComposeRoi(cv::Rect(a.target_px, cv::Size(1, 1)), s.Subtree(a.object_id), nullptr, nullptr,
               nullptr, &inst, nullptr);
  const int parent = inst.empty() ? 0 : inst.at<uint16_t>(0, 0);
  if (a.flip && CanFlip(a.object_id)) {
    const PoseEntry* e = dictionary_->Find(l->dictionary_key(), !l->vertical);
    l->base = e->appearance;
    l->vertical = !l->vertical;
    l->angle_deg = 0.0;
    if (l->model) l->model = e->model;
    l->yaw_rad = 0.0;
    l->Update();
  }
  s.MoveSubtree(a.object_id, a.rotate_deg, cv::Point2d(a.target_px));
  s.SetParent(a.object_id, parent);
  s.UpdateInsideBox();
  s.Recompose();
  return s;
}

void Imagination::BuildRegions() {
  regions_built_ = true;
  const int W = scene_.width(), H = scene_.height();
  const cv::Rect image(0, 0, W, H);
  // Place-on and hole pixels lie on the box or on objects: work on those rectangles only.
  std::vector<cv::Rect> rois;
  if (!scene_.box_region.empty()) {
    const cv::Rect b = cv::boundingRect(scene_.box_region);
    if (b.area() > 0) rois.push_back(b);
  }
  for (const Layer& l : scene_.layers) {
    if (l.rendered.affordance.empty()) continue;
    bool any = false;
    for (int y = 0; y < l.rendered.affordance.rows && !any; ++y) {
      const uchar* a = l.rendered.affordance.ptr<uchar>(y);
      for (int x = 0; x < l.rendered.affordance.cols; ++x) {
        if (a[x] & kPlaceBits) {
          any = true;
          break;
        }
      }
    }
    if (any) rois.push_back(l.bbox);
  }
  for (cv::Rect& r : rois) r = cv::Rect(r.x - 2, r.y - 2, r.width + 4, r.height + 4) & image;
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < rois.size() && !merged; ++i) {
      for (size_t j = i + 1; j < rois.size(); ++j) {
        if ((rois[i] & rois[j]).area() > 0) {
          rois[i] |= rois[j];
          rois.erase(rois.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
          break;
        }
      }
    }
  }
  std::sort(rois.begin(), rois.end(), [](const cv::Rect& a, const cv::Rect& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  for (const cv::Rect& roi : rois) BuildRegionsIn(roi);
}

void Imagination::BuildRegionsIn(cv::Rect roi) {
  const int W = roi.width, H = roi.height;
  cv::Mat inst;
  scene_.ComposeRoi(roi, {}, nullptr, nullptr, nullptr, &inst, nullptr);
  const cv::Mat aff = scene_.affordance(roi);
  const cv::Mat part = scene_.background_part(roi);
  const cv::Point off = roi.tl();
  // Owner key per pixel: layer id or compartment, and hole or not.
  cv::Mat keys(H, W, CV_32SC1);
  cv::Mat placeable(H, W, CV_8UC1);
  for (int y = 0; y < H; ++y) {
    const uchar* a = aff.ptr<uchar>(y);
    const uint16_t* in = inst.ptr<uint16_t>(y);
    const uchar* pa = part.ptr<uchar>(y);
    int* k = keys.ptr<int>(y);
    uchar* p = placeable.ptr<uchar>(y);
    for (int x = 0; x < W; ++x) {
      p[x] = ((a[x] & kPlaceBits) && !(a[x] & kObstruct)) ? 255 : 0;
      k[x] = (in[x] ? in[x] : 100000 + pa[x]) * 2 + ((a[x] & kHole) ? 1 : 0);
    }
  }
  // One-pixel seams where the owner changes, so that each region has one owner.
  cv::Mat seamed = placeable.clone();
  for (int y = 0; y < H; ++y) {
    const uchar* p = placeable.ptr<uchar>(y);
    const uchar* pu = y > 0 ? placeable.ptr<uchar>(y - 1) : nullptr;
    const int* k = keys.ptr<int>(y);
    const int* ku = y > 0 ? keys.ptr<int>(y - 1) : nullptr;
    uchar* out = seamed.ptr<uchar>(y);
    for (int x = 0; x < W; ++x) {
      if (!p[x]) continue;
      if ((x > 0 && p[x - 1] && k[x - 1] != k[x]) || (pu && pu[x] && ku[x] != k[x])) out[x] = 0;
    }
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(seamed, labels, stats, centroids, 4, CV_32S);
  const double s = scene_.width() / 1024.0;
  const int min_area = std::max(4, static_cast<int>(std::lround(20 * s * s)));
  for (int k = 1; k < n; ++k) {
    const int area = stats.at<int>(k, cv::CC_STAT_AREA);
    if (area < min_area) continue;
    const cv::Rect bb(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                      stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
    cv::Mat m;
    cv::copyMakeBorder(labels(bb) == k, m, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
    cv::Mat dist;
    cv::distanceTransform(m, dist, cv::DIST_L2, 3);
    double maxv = 0;
    cv::minMaxLoc(dist, nullptr, &maxv, nullptr, nullptr);
    // The maximum is often a ridge (a rectangle's mid line): take the ridge point nearest to
    // the ridge's mean, i.e. the middle of the compartment.
    std::vector<cv::Point> ridge;
    cv::Point2d mean(0, 0);
    for (int y = 0; y < dist.rows; ++y) {
      const float* d = dist.ptr<float>(y);
      for (int x = 0; x < dist.cols; ++x) {
        if (d[x] >= maxv - 1.0) {
          ridge.emplace_back(x, y);
          mean += cv::Point2d(x, y);
        }
      }
    }
    mean *= 1.0 / static_cast<double>(ridge.size());
    cv::Point maxp = ridge.front();
    double best = 1e300;
    for (const cv::Point& q : ridge) {
      const double d2 = (q.x - mean.x) * (q.x - mean.x) + (q.y - mean.y) * (q.y - mean.y);
      if (d2 < best) {
        best = d2;
        maxp = q;
      }
    }
    PlaceRegion r;
    r.area_px = area;
    r.bbox = bb + off;
    r.inscribed_px = maxv;
    cv::Point centre_roi = maxp - cv::Point(1, 1) + bb.tl();
    const bool perspective = std::any_of(scene_.layers.begin(), scene_.layers.end(),
                                         [](const Layer& l) { return l.model != nullptr; });
    if (perspective && part.at<uchar>(centre_roi) && !inst.at<uint16_t>(centre_roi) &&
        !scene_.background_depth.empty()) {
      // A compartment: its centre in the world, not in the image (perspective shadows).
      std::vector<cv::Point> px;
      const cv::Mat mk = labels(bb) == k;
      for (int y = 0; y < mk.rows; ++y) {
        for (int x = 0; x < mk.cols; ++x) {
          if (mk.at<uchar>(y, x)) px.emplace_back(x + bb.x + off.x, y + bb.y + off.y);
        }
      }
      cv::Point c;
      if (FreeFloorCentre(scene_, px, mk, bb.tl() + off, &c)) centre_roi = c - off;
    }
    const cv::Point centre = centre_roi + off;
    r.points.push_back(centre);
    r.owner_layer = inst.at<uint16_t>(centre_roi);
    r.part = r.owner_layer ? 0 : part.at<uchar>(centre_roi);
    r.hole = (aff.at<uchar>(centre_roi) & kHole) != 0;
    // The top of an object that holds nothing (a plate) is place-on but never where an object
    // ends up packed: not a target.
    if (r.owner_layer && !r.hole) continue;
    if (jitter_points_ > 0) {
      std::vector<cv::Point> pool;
      for (int y = 0; y < dist.rows; ++y) {
        const float* d = dist.ptr<float>(y);
        for (int x = 0; x < dist.cols; ++x) {
          if (d[x] >= 0.5 * maxv && d[x] > 0 && cv::Point(x, y) != maxp) {
            pool.emplace_back(x - 1 + bb.x + off.x, y - 1 + bb.y + off.y);
          }
        }
      }
      Rng rng(Rng::Derive(seed_, static_cast<uint64_t>(regions_.size())));
      for (int j = 0; j < jitter_points_ && !pool.empty(); ++j) {
        const size_t pick = rng.Below(pool.size());
        r.points.push_back(pool[pick]);
        pool[pick] = pool.back();
        pool.pop_back();
      }
    }
    regions_.push_back(std::move(r));
  }
}

std::vector<PlaceRegion> Imagination::RegionsFor(int id) {
  if (!regions_built_) BuildRegions();
  const std::vector<int> sub = scene_.Subtree(id);
  std::vector<PlaceRegion> out;
  for (const PlaceRegion& r : regions_) {
    if (r.owner_layer && Contains(sub, r.owner_layer)) continue;
    out.push_back(r);
  }
  return out;
}

}  // namespace simip::planner
