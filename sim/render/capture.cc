#include "sim/render/capture.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <exception>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "core/errors.h"
#include "core/io.h"
#include "sim/render/ipm.h"

namespace simip::sim {

std::vector<Drawable> DrawablesFromState(const std::vector<BodyState>& states) {
  std::vector<Drawable> out;
  for (const auto& s : states) {
    if (!s.on_table && s.X_WO.translation().z() < -0.5) continue;
    out.push_back({s.asset, s.X_WO, s.id, s.cls});
  }
  return out;
}

SceneLabels MakeLabels(const std::vector<BodyState>& states, const AssetCatalogue& catalogue,
                       const std::vector<View>& views) {
  SceneLabels labels;
  for (const auto& v : views) labels.cameras.push_back(v.camera);
  const View* top = views.empty() ? nullptr : &views[0];
  // Visible pixels and bounding box of every instance id, in one pass over the top view.
  struct Extent {
    int n = 0, x0 = INT_MAX, y0 = INT_MAX, x1 = -1, y1 = -1;
  };
  std::unordered_map<int, Extent> extent;
  if (top && !top->instance.empty()) {
    for (int y = 0; y < top->instance.rows; ++y) {
      const uint16_t* row = top->instance.ptr<uint16_t>(y);
      int x = 0;
      while (x < top->instance.cols) {
        const uint16_t id = row[x];
        int end = x + 1;
        while (end < top->instance.cols && row[end] == id) ++end;
        if (id) {
          Extent& e = extent[id];
          e.n += end - x;
          e.x0 = std::min(e.x0, x);
          e.x1 = std::max(e.x1, end - 1);
          e.y0 = std::min(e.y0, y);
          e.y1 = std::max(e.y1, y);
        }
        x = end;
      }
    }
  }
  for (const auto& s : states) {
    ObjectLabel o;
    o.id = s.id;
    o.name = s.name;
    o.asset = s.asset;
    o.cls = s.cls;
    o.vertical = s.vertical;
    o.X_WO = s.X_WO;
    o.inside_box = s.inside_box;
    o.container = s.container;
    if (auto it = extent.find(s.id); it != extent.end()) {
      const Extent& e = it->second;
      o.visible_px = e.n;
      o.bbox[0] = e.x0;
      o.bbox[1] = e.y0;
      o.bbox[2] = e.x1 - e.x0 + 1;
      o.bbox[3] = e.y1 - e.y0 + 1;
    }
    labels.objects.push_back(o);
    if (s.is_box) {
      const AssetDef& box = catalogue.Get(s.asset);
      for (size_t i = 0; i < box.compartments.size(); ++i) {
        labels.compartments.push_back(
            {static_cast<int>(i + 1), s.name + "/" + box.compartments[i].name});
      }
    }
  }
  return labels;
}

Capture CaptureState(const std::vector<BodyState>& states, const AssetCatalogue& catalogue,
                     Renderer& renderer, const CameraRig& rig, bool all_cameras,
                     const Appearance& appearance, const RenderFlags& flags, const Look& look) {
  Capture c;
  renderer.SetScene(DrawablesFromState(states), appearance, look);
  c.views.push_back(renderer.Render(rig.top, flags));
  if (all_cameras) {
    for (const auto& cam : rig.side) c.views.push_back(renderer.Render(cam, flags));
  }
  c.labels = MakeLabels(states, catalogue, c.views);
  return c;
}

namespace {

/// A colour for label value v (0 = black): well apart for neighbouring values, fixed forever.
cv::Vec3b LabelColour(int v) {
  if (v == 0) return {0, 0, 0};
  const uint32_t h = static_cast<uint32_t>(v) * 2654435761u;
  return {static_cast<uchar>(64 + (h >> 8) % 192), static_cast<uchar>(64 + (h >> 16) % 192),
          static_cast<uchar>(64 + (h >> 24) % 192)};
}

/// Label image (uint8/uint16) as colours a viewer shows; the label PNGs themselves look black.
cv::Mat Preview(const cv::Mat& label) {
  cv::Mat out(label.size(), CV_8UC3);
  for (int y = 0; y < label.rows; ++y) {
    for (int x = 0; x < label.cols; ++x) {
      const int v = label.depth() == CV_16U ? label.at<uint16_t>(y, x) : label.at<uchar>(y, x);
      out.at<cv::Vec3b>(y, x) = LabelColour(v);
    }
  }
  return out;
}

/// Affordance bits as mixed colours: grasp red, place-on green, obstruct blue, hole yellow.
cv::Mat AffordancePreview(const cv::Mat& aff) {
  cv::Mat out(aff.size(), CV_8UC3);
  for (int y = 0; y < aff.rows; ++y) {
    for (int x = 0; x < aff.cols; ++x) {
      const uchar b = aff.at<uchar>(y, x);
      int r = 0, g = 0, bl = 0;
      if (b & kGrasp) r += 200;
      if (b & kPlaceOn) g += 200;
      if (b & kObstruct) bl += 220;
      if (b & kHole) r += 230, g += 200;
      out.at<cv::Vec3b>(y, x) = {static_cast<uchar>(std::min(bl, 255)),
                                 static_cast<uchar>(std::min(g, 255)),
                                 static_cast<uchar>(std::min(r, 255))};
    }
  }
  return out;
}

}  // namespace

std::vector<std::pair<std::string, cv::Mat>> LabelPreviews(const View& view) {
  std::vector<std::pair<std::string, cv::Mat>> out;
  if (view.depth.empty()) return out;
  cv::Mat near;
  cv::normalize(view.depth, near, 0, 255, cv::NORM_MINMAX, CV_8UC1, view.depth > 0);
  cv::Mat depth_vis;
  cv::applyColorMap(255 - near, depth_vis, cv::COLORMAP_VIRIDIS);
  depth_vis.setTo(cv::Scalar(0, 0, 0), view.depth <= 0);
  out.emplace_back("depth", depth_vis);
  out.emplace_back("instance", Preview(view.instance));
  out.emplace_back("class", Preview(view.class_id));
  if (!view.part.empty()) out.emplace_back("part", Preview(view.part));
  out.emplace_back("affordance", AffordancePreview(view.affordance));
  return out;
}

void WriteView(const std::string& dir, const View& view) {
  WritePngAtomic(dir + "/rgb.png", view.rgb);
  if (!view.depth.empty()) {
    cv::Mat mm;
    view.depth.convertTo(mm, CV_16UC1, 1000.0);
    WritePngAtomic(dir + "/depth.png", mm);
    WritePngAtomic(dir + "/instance.png", view.instance);
    WritePngAtomic(dir + "/class.png", view.class_id);
    WritePngAtomic(dir + "/affordance.png", view.affordance);
    WritePngAtomic(dir + "/part.png", view.part);
    for (const auto& [kind, vis] : LabelPreviews(view)) {
      WritePngAtomic(dir + "/" + kind + "_vis.png", vis);
    }
  }
  for (const auto& [id, mask] : view.amodal) {
    WritePngAtomic(dir + "/amodal/" + std::to_string(id) + ".png", mask);
  }
  if (!view.normals.empty()) WritePngAtomic(dir + "/normals.png", view.normals);
  if (!view.nocs.empty()) WritePngAtomic(dir + "/nocs.png", view.nocs);
}

void ParseChannels(const std::string& list, RenderFlags* flags) {
  size_t at = 0;
  while (at <= list.size()) {
    const size_t end = std::min(list.find(',', at), list.size());
    const std::string item = list.substr(at, end - at);
    at = end + 1;
    if (item == "normals") {
      flags->normals = true;
    } else if (item == "nocs") {
      flags->nocs = true;
    } else if (!item.empty()) {
      throw InputError("--channels", 0, "", "unknown '" + item + "' (normals, nocs)");
    }
  }
}

void WriteIpm(const std::string& dir, const Capture& capture) {
  if (capture.views.size() < 2) throw std::invalid_argument("IPM needs the side views");
  const std::vector<View> sides(capture.views.begin() + 1, capture.views.end());
  const IpmMapper mapper(CamerasOf(sides), capture.views[0].camera);
  const IpmView ipm = mapper.Map(sides);
  MakeDirs(dir + "/ipm");
  WritePngAtomic(dir + "/ipm/rgb.png", ipm.rgb);
  WritePngAtomic(dir + "/ipm/instance.png", ipm.instance);
  // A picture, not a count image that looks black (IpmMapper::CoveragePicture).
  WritePngAtomic(dir + "/ipm/views.png", mapper.CoveragePicture());
}

void WriteCapture(const std::string& dir, const Capture& capture) {
  MakeDirs(dir);
  // PNG encoding dominates; two writers keep both cores busy. Each file is independent, so
  // the bytes do not depend on the order.
  const size_t n = capture.views.size();
  auto write_every_other = [&](size_t first) {
    for (size_t i = first; i < n; i += 2) {
      WriteView(dir + "/" + capture.views[i].camera.name, capture.views[i]);
    }
  };
  std::exception_ptr failure;
  std::thread helper([&] {
    try {
      write_every_other(1);
    } catch (...) {
      failure = std::current_exception();
    }
  });
  try {
    write_every_other(0);
  } catch (...) {
    helper.join();
    throw;
  }
  helper.join();
  if (failure) std::rethrow_exception(failure);
  WriteJsonAtomic(dir + "/labels.json", LabelsToJson(capture.labels));
}

}  // namespace simip::sim
