#include "synthetic_scene.h"

#include <opencv2/imgproc.hpp>

namespace simip::planner::testing {
namespace {

constexpr int kBoxId = 1;

void DrawShape(const SynthObject& o, double s, cv::Mat& m, cv::Mat* hole) {
  const cv::Point c(static_cast<int>(std::lround(o.centre.x * s)),
                    static_cast<int>(std::lround(o.centre.y * s)));
  switch (o.shape) {
    case Shape::kDisc:
    case Shape::kPlate:
    case Shape::kContainer:
      cv::circle(m, c, static_cast<int>(std::lround(o.radius * s)), 255, cv::FILLED, cv::LINE_8);
      if (hole && o.shape == Shape::kContainer) {
        cv::circle(*hole, c, static_cast<int>(std::lround(o.hole_radius * s)), 255, cv::FILLED,
                   cv::LINE_8);
      }
      break;
    case Shape::kRect: {
      const cv::RotatedRect rr(
          cv::Point2f(static_cast<float>(o.centre.x * s), static_cast<float>(o.centre.y * s)),
          cv::Size2f(static_cast<float>(o.size.width * s), static_cast<float>(o.size.height * s)),
          static_cast<float>(-o.angle_deg));
      cv::Point2f p[4];
      rr.points(p);
      std::vector<cv::Point> pts;
      for (const auto& q : p)
        pts.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
      cv::fillConvexPoly(m, pts, 255, cv::LINE_8);
      break;
    }
  }
}

}  // namespace

SynthScene DefaultBoxScene() {
  SynthScene s;
  s.floors = {cv::Rect(90, 130, 195, 165), cv::Rect(295, 130, 195, 165),
              cv::Rect(90, 305, 195, 165), cv::Rect(295, 305, 80, 165),
              cv::Rect(385, 305, 105, 165)};
  return s;
}

View RenderSynthetic(const SynthScene& scene, SceneLabels* labels) {
  const int W = scene.width, H = scene.height;
  const double s = W / 1024.0;
  View v;
  v.camera = CameraRig::Default(s).top;
  v.rgb = cv::Mat(H, W, CV_8UC3, cv::Scalar(190, 200, 205));
  v.depth = cv::Mat(H, W, CV_32FC1, cv::Scalar(1.0f));
  v.instance = cv::Mat::zeros(H, W, CV_16UC1);
  v.class_id = cv::Mat::zeros(H, W, CV_8UC1);
  v.affordance = cv::Mat::zeros(H, W, CV_8UC1);
  v.part = cv::Mat::zeros(H, W, CV_8UC1);
  auto scale_rect = [&](const cv::Rect& r) {
    return cv::Rect(static_cast<int>(std::lround(r.x * s)), static_cast<int>(std::lround(r.y * s)),
                    static_cast<int>(std::lround(r.width * s)),
                    static_cast<int>(std::lround(r.height * s)));
  };
  if (labels) *labels = SceneLabels{};
  if (scene.with_box) {
    const cv::Rect outer = scale_rect(scene.box_outer);
    v.rgb(outer).setTo(cv::Scalar(40, 70, 100));
    v.depth(outer).setTo(0.92f);
    v.instance(outer).setTo(kBoxId);
    v.class_id(outer).setTo(static_cast<int>(ObjectClass::kBox));
    v.affordance(outer).setTo(kGrasp | kObstruct);
    cv::Mat box_mask = cv::Mat::zeros(H, W, CV_8UC1);
    box_mask(outer).setTo(255);
    v.amodal[kBoxId] = box_mask;
    for (size_t i = 0; i < scene.floors.size(); ++i) {
      const cv::Rect f = scale_rect(scene.floors[i]);
      v.rgb(f).setTo(cv::Scalar(70, 110, 150));
      v.depth(f).setTo(0.99f);
      v.affordance(f).setTo(kPlaceOn);
      v.part(f).setTo(static_cast<int>(i + 1));
      if (labels) {
        labels->compartments.push_back(
            {static_cast<int>(i + 1), "box_a/compartment_" + std::to_string(i + 1)});
      }
    }
    if (labels) {
      ObjectLabel b;
      b.id = kBoxId;
      b.name = "box_a";
      b.cls = ObjectClass::kBox;
      labels->objects.push_back(b);
    }
  }
  int id = kBoxId + 1;
  for (const SynthObject& o : scene.objects) {
    cv::Mat m = cv::Mat::zeros(H, W, CV_8UC1), hole = cv::Mat::zeros(H, W, CV_8UC1);
    DrawShape(o, s, m, &hole);
    v.rgb.setTo(o.color, m);
    v.depth.setTo(1.0f - static_cast<float>(o.height_m), m);
    v.instance.setTo(id, m);
    v.class_id.setTo(static_cast<int>(o.cls), m);
    v.part.setTo(0, m);
    uint8_t aff = kGrasp | kObstruct;
    if (o.shape == Shape::kPlate) aff = kGrasp | kPlaceOn;
    v.affordance.setTo(aff, m);
    if (o.shape == Shape::kContainer) {
      v.affordance.setTo(kHole, hole);
      v.rgb.setTo(o.color * 0.5, hole);
      v.depth.setTo(1.0f - 0.005f, hole);
    }
    v.amodal[id] = m;
    if (labels) {
      ObjectLabel l;
      l.id = id;
      l.name = o.name;
      l.cls = o.cls;
      l.vertical = o.vertical;
      labels->objects.push_back(l);
    }
    ++id;
  }
  return v;
}

}  // namespace simip::planner::testing
