#include "planner/scene.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace simip::planner {
namespace {

template <typename T>
void FillNearestTyped(cv::Mat& img, const cv::Mat& hole, const cv::Mat& labels) {
  // DIST_LABEL_PIXEL gives each zero pixel of the input its own label; map label → pixel.
  std::vector<cv::Point> lut;
  for (int y = 0; y < img.rows; ++y) {
    const uchar* h = hole.ptr<uchar>(y);
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < img.cols; ++x) {
      if (h[x]) continue;
      if (static_cast<size_t>(l[x]) >= lut.size()) lut.resize(static_cast<size_t>(l[x]) + 1);
      lut[static_cast<size_t>(l[x])] = cv::Point(x, y);
    }
  }
  if (lut.empty()) return;
  for (int y = 0; y < img.rows; ++y) {
    const uchar* h = hole.ptr<uchar>(y);
    const int* l = labels.ptr<int>(y);
    T* row = img.ptr<T>(y);
    for (int x = 0; x < img.cols; ++x) {
      if (!h[x]) continue;
      const size_t k = static_cast<size_t>(l[x]);
      if (k < lut.size()) row[x] = img.at<T>(lut[k]);
    }
  }
}

}  // namespace

void FillNearest(const std::vector<cv::Mat*>& images, const cv::Mat& hole) {
  CV_Assert(hole.type() == CV_8UC1);
  const int holes = cv::countNonZero(hole);
  if (holes == 0 || holes == static_cast<int>(hole.total())) return;
  cv::Mat dist, labels;
  cv::distanceTransform(hole, dist, labels, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  for (cv::Mat* img : images) {
    CV_Assert(img->size() == hole.size() && img->channels() == 1);
    switch (img->depth()) {
      case CV_8U:
        FillNearestTyped<uchar>(*img, hole, labels);
        break;
      case CV_16U:
        FillNearestTyped<uint16_t>(*img, hole, labels);
        break;
      case CV_32F:
        FillNearestTyped<float>(*img, hole, labels);
        break;
      default:
        CV_Error(cv::Error::StsUnsupportedFormat, "FillNearest: unsupported depth");
    }
  }
}

void FillNearest(cv::Mat& img, const cv::Mat& hole) { FillNearest({&img}, hole); }

Appearance RotateAppearance(const Appearance& a, double angle_deg, cv::Point2d* pivot) {
  const cv::Point2d c((a.mask.cols - 1) / 2.0, (a.mask.rows - 1) / 2.0);
  double ang = std::fmod(angle_deg, 360.0);
  if (ang < 0) ang += 360.0;
  Appearance out;
  cv::Point2d p = c;
  if (std::abs(ang) < 1e-9 || std::abs(ang - 360.0) < 1e-9) {
    out = a;
  } else {
    cv::Mat M = cv::getRotationMatrix2D(c, ang, 1.0);
    const double w = a.mask.cols, h = a.mask.rows;
    const double cs = std::abs(M.at<double>(0, 0)), sn = std::abs(M.at<double>(0, 1));
    const int nw = static_cast<int>(std::ceil(w * cs + h * sn)) + 2;
    const int nh = static_cast<int>(std::ceil(w * sn + h * cs)) + 2;
    M.at<double>(0, 2) += (nw - 1) / 2.0 - c.x;
    M.at<double>(1, 2) += (nh - 1) / 2.0 - c.y;
    const cv::Size sz(nw, nh);
    cv::warpAffine(a.mask, out.mask, M, sz, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    if (!a.rgb.empty()) {
      cv::warpAffine(a.rgb, out.rgb, M, sz, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    }
    if (!a.affordance.empty()) {
      cv::warpAffine(a.affordance, out.affordance, M, sz, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                     0);
    }
    if (!a.depth.empty()) {
      cv::warpAffine(a.depth, out.depth, M, sz, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    }
    p = cv::Point2d((nw - 1) / 2.0, (nh - 1) / 2.0);
  }
  // Crop to the tight box of the mask.
  cv::Rect tight = cv::boundingRect(out.mask);
  if (tight.area() == 0)
    tight = cv::Rect(0, 0, std::max(1, out.mask.cols), std::max(1, out.mask.rows));
  if (tight != cv::Rect(0, 0, out.mask.cols, out.mask.rows)) {
    out.mask = out.mask(tight);
    if (!out.rgb.empty()) out.rgb = out.rgb(tight);
    if (!out.affordance.empty()) out.affordance = out.affordance(tight);
    if (!out.depth.empty()) out.depth = out.depth(tight);
  }
  if (pivot) *pivot = p - cv::Point2d(tight.x, tight.y);
  return out;
}

cv::Rect PlacedBox(cv::Size size, cv::Point2d centre) {
  return cv::Rect(static_cast<int>(std::lround(centre.x - (size.width - 1) / 2.0)),
                  static_cast<int>(std::lround(centre.y - (size.height - 1) / 2.0)), size.width,
                  size.height);
}

std::shared_ptr<const SurfaceModel> SurfaceModel::FromPatch(const Appearance& a, cv::Point tl,
                                                            const Camera& camera, double support_z,
                                                            ObjectClass cls,
                                                            Eigen::Vector3d* origin_W,
                                                            const Eigen::Vector2d* axis) {
  if (a.depth.empty() || a.mask.empty()) return nullptr;
  auto m = std::make_shared<SurfaceModel>();
  m->camera = camera;
  std::vector<Eigen::Vector3d> pts;
  const Eigen::Matrix3d Kinv = camera.K.inverse();
  const Eigen::Isometry3d& X = camera.X_WC;
  for (int y = 0; y < a.mask.rows; ++y) {
    const uchar* mk = a.mask.ptr<uchar>(y);
    const float* d = a.depth.ptr<float>(y);
    for (int x = 0; x < a.mask.cols; ++x) {
      if (!mk[x] || !(d[x] > 0)) continue;
      pts.push_back(X * (Kinv * Eigen::Vector3d(tl.x + x, tl.y + y, 1.0) * d[x]));
      m->rgb.push_back(a.rgb.empty() ? cv::Vec3b(0, 0, 0) : a.rgb.at<cv::Vec3b>(y, x));
      m->aff.push_back(a.affordance.empty() ? 0 : a.affordance.at<uchar>(y, x));
    }
  }
  if (pts.size() < 20) return nullptr;
  double zmax = -1e9;
  for (const auto& p : pts) zmax = std::max(zmax, p.z());
  // The origin sits on the support under the centre of the top surface (for the shapes here,
  // the footprint centre).
  Eigen::Vector2d c(0, 0);
  int n_top = 0;
  for (const auto& p : pts) {
    if (p.z() >= zmax - 0.002) {
      c += p.head<2>();
      ++n_top;
    }
  }
  c /= std::max(1, n_top);
  if (axis) c = *axis;
  const Eigen::Vector3d origin(c.x(), c.y(), std::min(support_z, zmax - 0.002));
  m->height = static_cast<float>(zmax - origin.z());
  m->extrude = cls != ObjectClass::kApple;
  int votes[16] = {};
  for (uchar v : m->aff) {
    if (v & kObstruct) ++votes[v & 15];
  }
  m->side_aff = static_cast<uchar>(std::max_element(votes, votes + 16) - votes);
  if (votes[m->side_aff] == 0) m->side_aff = kGrasp | kObstruct;
  m->p_O.reserve(pts.size());
  for (const auto& p : pts) {
    const Eigen::Vector3d q = p - origin;
    m->p_O.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()),
                        static_cast<float>(q.z()));
  }
  for (size_t i = 0; i < m->p_O.size(); ++i) {
    if (m->aff[i] & kHole) {
      m->hole_floor = m->hole_floor < 0 ? m->p_O[i].z : std::min(m->hole_floor, m->p_O[i].z);
    }
  }
  std::vector<cv::Point2f> xy;
  xy.reserve(m->p_O.size());
  for (const auto& q : m->p_O) xy.emplace_back(q.x, q.y);
  cv::convexHull(xy, m->footprint_O);
  if (origin_W) *origin_W = origin;
  return m;
}

std::vector<cv::Point2f> SurfaceModel::FootprintW(const Eigen::Vector3d& origin_W,
                                                  double yaw_rad) const {
  const float cs = static_cast<float>(std::cos(yaw_rad)),
              sn = static_cast<float>(std::sin(yaw_rad));
  std::vector<cv::Point2f> out;
  for (const auto& q : footprint_O) {
    out.emplace_back(static_cast<float>(origin_W.x()) + cs * q.x - sn * q.y,
                     static_cast<float>(origin_W.y()) + sn * q.x + cs * q.y);
  }
  return out;
}

Appearance SurfaceModel::Render(const Eigen::Vector3d& origin_W, double yaw_rad,
                                cv::Rect* bbox) const {
  const Eigen::Isometry3d X_CW = camera.X_WC.inverse();
  const Eigen::Matrix3d KR = camera.K * X_CW.linear();
  const Eigen::Vector3d Kt = camera.K * X_CW.translation();
  const double cs = std::cos(yaw_rad), sn = std::sin(yaw_rad);
  const Eigen::Vector3d cam = camera.X_WC.translation();
  const size_t n = p_O.size();
  std::vector<cv::Point2f> uv(n);
  std::vector<float> depth(n);
  std::vector<cv::Point2f> hull_in;
  hull_in.reserve(extrude ? 2 * n : n);
  auto project = [&](double x, double y, double z, float* d) {
    const Eigen::Vector3d h = KR * Eigen::Vector3d(x, y, z) + Kt;
    if (d) *d = static_cast<float>(h.z());
    return cv::Point2f(static_cast<float>(h.x() / h.z()), static_cast<float>(h.y() / h.z()));
  };
  for (size_t i = 0; i < n; ++i) {
    const cv::Point3f& q = p_O[i];
    const double x = origin_W.x() + cs * q.x - sn * q.y;
    const double y = origin_W.y() + sn * q.x + cs * q.y;
    uv[i] = project(x, y, origin_W.z() + q.z, &depth[i]);
    hull_in.push_back(uv[i]);
    // Back faces seen from the new place are culled: walls are taken as facing away from the
    // object's axis (towards it for the inside of a hole), the apple as a sphere.
    // A container's floor faces up wherever it is seen from: never culled.
    const bool floor = (aff[i] & kHole) && hole_floor >= 0 && q.z <= hole_floor + 0.004f;
    if (q.z < height - 0.003f && !floor) {
      Eigen::Vector3d nrm(cs * q.x - sn * q.y, sn * q.x + cs * q.y, 0.0);
      if (!extrude) nrm.z() = q.z - height / 2.0;
      if (aff[i] & kHole) nrm = -nrm;
      const Eigen::Vector3d to_cam = cam - Eigen::Vector3d(x, y, origin_W.z() + q.z);
      if (nrm.dot(to_cam) < 0) depth[i] = -1.0f;
    }
    if (extrude && q.z > 0.004f) hull_in.push_back(project(x, y, origin_W.z(), nullptr));
  }
  // A container's inside is seen through its opening: an inside point (wall or floor) whose
  // projection falls outside the projected rim is behind the wall nearest the camera, which was
  // never seen and so has no points to hide it.
  if (hole_floor >= 0) {
    std::vector<cv::Point2f> rim_uv, opening;
    for (size_t i = 0; i < n; ++i) {
      if (p_O[i].z >= height - 0.003f) rim_uv.push_back(uv[i]);
    }
    if (rim_uv.size() >= 3) cv::convexHull(rim_uv, opening);
    for (size_t i = 0; i < n && opening.size() >= 3; ++i) {
      if (!(aff[i] & kHole) || p_O[i].z >= height - 0.003f || depth[i] < 0) continue;
      if (cv::pointPolygonTest(opening, uv[i], true) < -0.5) depth[i] = -1.0f;
    }
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(hull_in, hull);
  cv::Rect box = cv::boundingRect(hull);
  box.width += 1;
  box.height += 1;
  Appearance a;
  a.mask = cv::Mat::zeros(box.size(), CV_8UC1);
  std::vector<cv::Point> poly;
  for (const auto& p : hull) {
    poly.emplace_back(static_cast<int>(std::lround(p.x)) - box.x,
                      static_cast<int>(std::lround(p.y)) - box.y);
  }
  cv::fillConvexPoly(a.mask, poly, 255);
  a.rgb = cv::Mat::zeros(box.size(), CV_8UC3);
  a.affordance = cv::Mat::zeros(box.size(), CV_8UC1);
  a.depth = cv::Mat::zeros(box.size(), CV_32FC1);
  cv::Mat splat = cv::Mat::zeros(box.size(), CV_8UC1);
  // Z-buffered splat: the nearest point wins a pixel.
  for (size_t i = 0; i < n; ++i) {
    const int x = static_cast<int>(std::lround(uv[i].x)) - box.x;
    const int y = static_cast<int>(std::lround(uv[i].y)) - box.y;
    if (depth[i] < 0 || x < 0 || y < 0 || x >= box.width || y >= box.height) continue;
    float& d = a.depth.at<float>(y, x);
    if (splat.at<uchar>(y, x) && d <= depth[i]) continue;
    d = depth[i];
    splat.at<uchar>(y, x) = 255;
    a.rgb.at<cv::Vec3b>(y, x) = rgb[i];
    a.affordance.at<uchar>(y, x) = aff[i];
  }
  splat &= a.mask;
  a.mask |= splat;
  // Pixels next to splats are sampling gaps; the rest of the silhouette is surface seen only
  // from the new place (walls): nearest colour, darker, with the wall affordance.
  cv::Mat near;
  cv::dilate(splat, near, cv::Mat(), cv::Point(-1, -1), 1);
  const cv::Mat walls = a.mask & ~near;
  // Nearest *splatted* pixel: everything else is a hole for the fill.
  const cv::Mat unsplat = ~splat;
  std::vector<cv::Mat> ch;
  cv::split(a.rgb, ch);
  FillNearest({&a.affordance, &a.depth, &ch[0], &ch[1], &ch[2]}, unsplat);
  cv::merge(ch, a.rgb);
  a.rgb.setTo(0, ~a.mask);
  a.affordance.setTo(0, ~a.mask);
  a.depth.setTo(0, ~a.mask);
  cv::Mat dark;
  a.rgb.convertTo(dark, -1, 0.8);
  dark.copyTo(a.rgb, walls);
  a.affordance.setTo(side_aff, walls);
  // Filled-in walls are guesses: their depth (the nearest seen point's) is stored negated, so
  // that compositing lets them hide other objects but never what rests inside this one (the
  // apple in a cup), and lets a container's guesses never hide its contents.
  cv::Mat neg = -a.depth;
  neg.copyTo(a.depth, walls);
  if (bbox) *bbox = box;
  return a;
}

Eigen::Vector3d OriginForTarget(const Camera& camera, cv::Point2d to, double surface_depth) {
  if (surface_depth > 0) return camera.Unproject(to.x, to.y, surface_depth);
  const auto p = camera.IntersectPlaneZ(to.x, to.y, 0.0);
  return p ? *p : Eigen::Vector3d::Zero();
}

cv::Rect SurfaceModel::ImageBox(const Eigen::Vector3d& origin_W, double yaw_rad,
                                double column_m) const {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  const double top = origin_W.z() + (column_m >= 0 ? column_m : height);
  const Projector project(camera);
  for (const cv::Point2f& q : FootprintW(origin_W, yaw_rad)) {
    for (double z : {origin_W.z(), top}) {
      const auto uv = project(Eigen::Vector3d(q.x, q.y, z));
      if (!uv) continue;
      x0 = std::min(x0, uv->x());
      y0 = std::min(y0, uv->y());
      x1 = std::max(x1, uv->x());
      y1 = std::max(y1, uv->y());
    }
  }
  if (x0 > x1) return {};
  return cv::Rect(
      cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
      cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1));
}

void Layer::Update() {
  if (model) {
    rendered = model->Render(origin_W, yaw_rad, &bbox);
    const cv::Moments m = cv::moments(rendered.mask, true);
    centroid = m.m00 > 0
                   ? cv::Point2d(bbox.x + m.m10 / m.m00, bbox.y + m.m01 / m.m00)
                   : cv::Point2d(bbox.x + (bbox.width - 1) / 2.0, bbox.y + (bbox.height - 1) / 2.0);
    return;
  }
  cv::Point2d pv;
  rendered = RotateAppearance(base, angle_deg, &pv);
  bbox = cv::Rect(static_cast<int>(std::lround(pivot.x - pv.x)),
                  static_cast<int>(std::lround(pivot.y - pv.y)), rendered.mask.cols,
                  rendered.mask.rows);
  const cv::Moments m = cv::moments(rendered.mask, true);
  if (m.m00 > 0) {
    centroid = cv::Point2d(bbox.x + m.m10 / m.m00, bbox.y + m.m01 / m.m00);
  } else {
    centroid = cv::Point2d(bbox.x + (bbox.width - 1) / 2.0, bbox.y + (bbox.height - 1) / 2.0);
  }
}

const Layer* ParsedScene::Find(int id) const {
  for (const Layer& l : layers) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

Layer* ParsedScene::Find(int id) {
  for (Layer& l : layers) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

std::vector<int> ParsedScene::DrawOrder() const {
  std::vector<int> order;
  order.reserve(layers.size());
  std::vector<int> stack(root_order.rbegin(), root_order.rend());
  while (!stack.empty()) {
    const int id = stack.back();
    stack.pop_back();
    order.push_back(id);
    if (const Layer* l = Find(id)) {
      for (auto it = l->children.rbegin(); it != l->children.rend(); ++it) stack.push_back(*it);
    }
  }
  return order;
}

std::vector<int> ParsedScene::Subtree(int id) const {
  std::vector<int> out = {id};
  for (size_t i = 0; i < out.size(); ++i) {
    if (const Layer* l = Find(out[i]))
      out.insert(out.end(), l->children.begin(), l->children.end());
  }
  return out;
}

void ParsedScene::ComposeRoi(cv::Rect roi, const std::vector<int>& exclude, cv::Mat* rgb,
                             cv::Mat* aff, cv::Mat* part_out, cv::Mat* instance,
                             cv::Mat* depth) const {
  roi &= cv::Rect(0, 0, width(), height());
  // Fresh buffers: scenes share pixel data when copied.
  if (rgb) *rgb = background(roi).clone();
  if (aff) *aff = background_affordance(roi).clone();
  if (part_out) *part_out = background_part(roi).clone();
  if (instance) *instance = cv::Mat::zeros(roi.size(), CV_16UC1);
  if (depth) *depth = background_depth(roi).clone();
  // Depth-tested compositing between layers: a layer pixel wins where it is nearer to the
  // camera than another layer's (so a cup's rim hides the apple inside it); pixels without
  // depth fall back to drawing order. The background never hides a layer: under objects it is
  // inpainted, not seen.
  // Guessed pixels (negative depth: walls filled in by SurfaceModel::Render) never hide a
  // layer that rests in the one they belong to.
  cv::Mat zbuf = cv::Mat::zeros(roi.size(), CV_32FC1);
  cv::Mat zid = cv::Mat::zeros(roi.size(), CV_32SC1);
  cv::Mat zguess = cv::Mat::zeros(roi.size(), CV_8UC1);
  auto has = [](const std::vector<int>& v, int id) {
    return std::find(v.begin(), v.end(), id) != v.end();
  };
  for (int id : DrawOrder()) {
    if (std::find(exclude.begin(), exclude.end(), id) != exclude.end()) continue;
    const Layer* l = Find(id);
    const cv::Rect inter = l->bbox & roi;
    if (inter.area() == 0) continue;
    // What this layer rests in, and what rests in it: once per layer, not per pixel.
    std::vector<int> ancestors;
    for (const Layer* c = l; c->parent != 0 && ancestors.size() < 16;) {
      ancestors.push_back(c->parent);
      c = Find(c->parent);
      if (!c) break;
    }
    std::vector<int> contents = Subtree(id);
    contents.erase(contents.begin());
    const cv::Rect src = inter - l->bbox.tl();
    const cv::Rect dst = inter - roi.tl();
    // Flat (paper) layers keep the depth they were seen with, which means nothing after a move.
    const bool has_depth = l->model && !l->rendered.depth.empty();
    for (int y = 0; y < inter.height; ++y) {
      const uchar* m = l->rendered.mask.ptr<uchar>(src.y + y) + src.x;
      const float* ld = has_depth ? l->rendered.depth.ptr<float>(src.y + y) + src.x : nullptr;
      float* z = zbuf.ptr<float>(dst.y + y) + dst.x;
      int* zi = zid.ptr<int>(dst.y + y) + dst.x;
      uchar* zg = zguess.ptr<uchar>(dst.y + y) + dst.x;
      for (int x = 0; x < inter.width; ++x) {
        if (!m[x]) continue;
        const float raw = ld ? ld[x] : 0.0f;
        const bool guess = raw < 0;
        const float d = std::abs(raw);
        const bool over_own_guess = zg[x] && zi[x] != 0 && has(ancestors, zi[x]);
        if (d > 0 && z[x] > 0 && d > z[x] && !over_own_guess) continue;
        if (guess && zi[x] != 0 && has(contents, zi[x])) continue;
        if (d > 0) {
          z[x] = d;
          zi[x] = id;
          zg[x] = guess;
        }
        const int sx = src.x + x, sy = src.y + y, dx = dst.x + x, dy = dst.y + y;
        if (rgb) rgb->at<cv::Vec3b>(dy, dx) = l->rendered.rgb.at<cv::Vec3b>(sy, sx);
        if (aff) aff->at<uchar>(dy, dx) = l->rendered.affordance.at<uchar>(sy, sx);
        if (part_out) part_out->at<uchar>(dy, dx) = 0;
        if (instance) instance->at<uint16_t>(dy, dx) = static_cast<uint16_t>(id);
        if (depth && d > 0) depth->at<float>(dy, dx) = d;
        if (depth && !ld && !l->rendered.depth.empty()) {
          depth->at<float>(dy, dx) = l->rendered.depth.at<float>(sy, sx);
        }
      }
    }
  }
}

cv::Mat ParsedScene::ComposeRgb() const {
  cv::Mat rgb;
  ComposeRoi(cv::Rect(0, 0, width(), height()), {}, &rgb, nullptr, nullptr, nullptr, nullptr);
  return rgb;
}

cv::Mat ParsedScene::ComposeInstance() const {
  cv::Mat inst;
  ComposeRoi(cv::Rect(0, 0, width(), height()), {}, nullptr, nullptr, nullptr, &inst, nullptr);
  return inst;
}

void ParsedScene::Recompose() {
  ComposeRoi(cv::Rect(0, 0, width(), height()), {}, nullptr, &affordance, &part, nullptr, nullptr);
}

void ParsedScene::MoveSubtree(int id, double delta_deg, cv::Point2d to) {
  Layer* root = Find(id);
  if (!root) return;
  const std::vector<int> sub = Subtree(id);
  if (root->model) {
    // 3-D move: the footprint centre goes onto the surface seen at `to` (the scene without the
    // moving objects); what it carries moves rigidly with it.
    const cv::Point tp(static_cast<int>(std::lround(to.x)), static_cast<int>(std::lround(to.y)));
    cv::Mat d;
    ComposeRoi(cv::Rect(tp, cv::Size(1, 1)), sub, nullptr, nullptr, nullptr, nullptr, &d);
    const double depth = d.empty() ? 0.0 : d.at<float>(0, 0);
    Eigen::Vector3d new_origin = OriginForTarget(camera, to, depth);
    // Into a hole: onto the container's floor, on its axis.
    cv::Mat under, under_aff;
    ComposeRoi(cv::Rect(tp, cv::Size(1, 1)), sub, nullptr, &under_aff, nullptr, &under, nullptr);
    if (!under.empty() && (under_aff.at<uchar>(0, 0) & kHole)) {
      const Layer* t = Find(under.at<uint16_t>(0, 0));
      if (t && t->model && t->model->hole_floor >= 0) {
        new_origin = t->origin_W + Eigen::Vector3d(0, 0, t->model->hole_floor);
      }
    }
    const Eigen::Vector3d old_origin = root->origin_W;
    const double t = delta_deg * CV_PI / 180.0;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const cv::Point2d c0 = root->centroid;
    for (int s : sub) {
      Layer* l = Find(s);
      if (l->model) {
        l->origin_W = new_origin + R * (l->origin_W - old_origin);
        l->yaw_rad += t;
      }
      l->angle_deg = std::fmod(l->angle_deg + delta_deg + 360.0, 360.0);
      if (!l->model) l->pivot += to - c0;
      l->Update();
      if (l->model) {
        l->pivot = cv::Point2d(l->bbox.x + (l->bbox.width - 1) / 2.0,
                               l->bbox.y + (l->bbox.height - 1) / 2.0);
      }
    }
    return;
  }
  const cv::Point2d c0(root->bbox.x + (root->bbox.width - 1) / 2.0,
                       root->bbox.y + (root->bbox.height - 1) / 2.0);
  const double t = delta_deg * CV_PI / 180.0;
  const double cs = std::cos(t), sn = std::sin(t);
  for (int s : sub) {
    Layer* l = Find(s);
    const cv::Point2d r = l->pivot - c0;
    // CCW as displayed (image y points down).
    l->pivot = c0 + cv::Point2d(cs * r.x + sn * r.y, -sn * r.x + cs * r.y);
    l->angle_deg = std::fmod(l->angle_deg + delta_deg + 360.0, 360.0);
    l->Update();
  }
  // Integer shift so that the bbox lands exactly where PlacedBox() says.
  const cv::Point2d shift = PlacedBox(root->bbox.size(), to).tl() - root->bbox.tl();
  for (int s : sub) {
    Layer* l = Find(s);
    l->pivot += shift;
    l->Update();
  }
}

void ParsedScene::SetParent(int id, int parent) {
  Layer* l = Find(id);
  if (!l) return;
  if (l->parent != 0) {
    if (Layer* p = Find(l->parent)) std::erase(p->children, id);
  } else {
    std::erase(root_order, id);
  }
  l->parent = parent;
  Layer* p = parent != 0 ? Find(parent) : nullptr;
  if (p) {
    p->children.push_back(id);
  } else {
    l->parent = 0;
    root_order.push_back(id);
  }
}

bool ParsedScene::InBox(cv::Point2d p) const {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  if (box_region.empty() || x < 0 || y < 0 || x >= box_region.cols || y >= box_region.rows) {
    return false;
  }
  return box_region.at<uchar>(y, x) != 0;
}

void ParsedScene::UpdateInsideBox() {
  for (Layer& l : layers) l.inside_box = InBox(l.centroid);
}

bool Layer::IsContainer() const {
  if (IsDistractor(cls)) return false;  // (not the task's: nothing is packed into it)
  if (model && model->hole_floor >= 0) return true;
  return !rendered.affordance.empty() && cv::countNonZero(rendered.affordance & kHole) > 0;
}

std::vector<int> ParsedScene::OutsideObjects() const {
  std::vector<int> out;
  for (const Layer& l : layers) {
    // Top level outside the box, or resting on something that holds nothing (a plate): the
    // task wants every object in a compartment or in a container.
    // Distractors are not the task's.
    if (IsDistractor(l.cls)) continue;
    const Layer* p = l.parent ? Find(l.parent) : nullptr;
    if ((!p && !InBox(l.centroid)) || (p && !p->IsContainer())) out.push_back(l.id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string ParsedScene::CompartmentName(int part_number) const {
  if (auto it = compartments.find(part_number); it != compartments.end()) return it->second;
  return part_number > 0
             ? (box_name.empty() ? "box" : box_name) + "/compartment_" + std::to_string(part_number)
             : "";
}

}  // namespace simip::planner
