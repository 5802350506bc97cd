#include "planner/scene.h"

#include <algorithm>
#include <cmath>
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

void Layer::Update() {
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
  for (int id : DrawOrder()) {
    if (std::find(exclude.begin(), exclude.end(), id) != exclude.end()) continue;
    const Layer* l = Find(id);
    const cv::Rect inter = l->bbox & roi;
    if (inter.area() == 0) continue;
    const cv::Rect src = inter - l->bbox.tl();
    const cv::Rect dst = inter - roi.tl();
    const cv::Mat m = l->rendered.mask(src);
    if (rgb) l->rendered.rgb(src).copyTo((*rgb)(dst), m);
    if (aff) l->rendered.affordance(src).copyTo((*aff)(dst), m);
    if (part_out) (*part_out)(dst).setTo(0, m);
    if (instance) (*instance)(dst).setTo(id, m);
    if (depth && !l->rendered.depth.empty()) l->rendered.depth(src).copyTo((*depth)(dst), m);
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

std::vector<int> ParsedScene::OutsideObjects() const {
  std::vector<int> out;
  for (int id : root_order) {
    const Layer* l = Find(id);
    if (l && !InBox(l->centroid)) out.push_back(id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string ParsedScene::CompartmentName(int part_number) const {
  for (const CompartmentLabel& c : compartments) {
    if (c.part == part_number) return c.name;
  }
  return part_number > 0
             ? (box_name.empty() ? "box" : box_name) + "/compartment_" + std::to_string(part_number)
             : "";
}

}  // namespace simip::planner
