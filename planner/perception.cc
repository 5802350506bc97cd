#include "planner/perception.h"

#include <algorithm>
#include <map>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <queue>

namespace simip::planner {
namespace {

struct Extent {
  int x0 = INT32_MAX, y0 = INT32_MAX, x1 = -1, y1 = -1;
  int count = 0;
  cv::Rect rect() const { return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1); }
};

// The dictionary entry rotated so that its mask best overlaps `target` (mask IoU, 5° steps),
// rendered into a patch of target's size. Empty when the entry overlaps nothing.
Appearance AlignEntry(const PoseEntry& entry, const cv::Mat& target) {
  const cv::Rect tt = cv::boundingRect(target);
  const cv::Point2d tc(tt.x + (tt.width - 1) / 2.0, tt.y + (tt.height - 1) / 2.0);
  Appearance mask_only;
  mask_only.mask = entry.appearance.mask;
  double best_iou = -1.0;
  double best_angle = 0.0;
  for (int angle = 0; angle < 360; angle += 5) {
    cv::Point2d pv;
    const Appearance r = RotateAppearance(mask_only, angle, &pv);
    const cv::Point off(static_cast<int>(std::lround(tc.x - (r.mask.cols - 1) / 2.0)),
                        static_cast<int>(std::lround(tc.y - (r.mask.rows - 1) / 2.0)));
    const cv::Rect placed(off, r.mask.size());
    const cv::Rect inter = placed & cv::Rect(0, 0, target.cols, target.rows);
    int both = 0;
    if (inter.area() > 0) {
      cv::Mat a = r.mask(inter - off) & target(inter);
      both = cv::countNonZero(a);
    }
    const double uni = cv::countNonZero(r.mask) + cv::countNonZero(target) - both;
    const double iou = uni > 0 ? both / uni : 0.0;
    if (iou > best_iou + 1e-9) {
      best_iou = iou;
      best_angle = angle;
    }
  }
  Appearance out;
  out.mask = cv::Mat::zeros(target.size(), CV_8UC1);
  out.rgb = cv::Mat::zeros(target.size(), CV_8UC3);
  out.affordance = cv::Mat::zeros(target.size(), CV_8UC1);
  out.depth = cv::Mat::zeros(target.size(), CV_32FC1);
  if (best_iou <= 0) return out;
  cv::Point2d pv;
  const Appearance r = RotateAppearance(entry.appearance, best_angle, &pv);
  const cv::Point off(static_cast<int>(std::lround(tc.x - (r.mask.cols - 1) / 2.0)),
                      static_cast<int>(std::lround(tc.y - (r.mask.rows - 1) / 2.0)));
  const cv::Rect placed(off, r.mask.size());
  const cv::Rect inter = placed & cv::Rect(0, 0, target.cols, target.rows);
  if (inter.area() == 0) return out;
  const cv::Rect src = inter - off;
  r.mask(src).copyTo(out.mask(inter));
  r.rgb(src).copyTo(out.rgb(inter));
  r.affordance(src).copyTo(out.affordance(inter));
  if (!r.depth.empty()) r.depth(src).copyTo(out.depth(inter));
  return out;
}

// A Completer and what it needs to fill one patch.
struct CompleterCall {
  const Completer* completer;
  const cv::Mat* bgr;
  cv::Rect box;
  ObjectClass cls;
};

// Fills the hidden pixels of an object patch (`hidden` = amodal minus visible).
// With a completer: its BGR and affordances; depth from the aligned entry as without.
void Complete(Appearance& a, const cv::Mat& visible, const cv::Mat& hidden, const PoseEntry* entry,
              double inpaint_radius, const CompleterCall* completer) {
  cv::Mat todo = hidden.clone();
  if (completer) {
    completer->completer->Fill(*completer->bgr, completer->box, completer->cls, visible, hidden, a);
  }
  if (entry) {
    const Appearance al = AlignEntry(*entry, a.mask);
    const cv::Mat use = hidden & al.mask;
    // The dictionary was seen on the table; shift its depth to where the object is.
    std::vector<float> diffs;
    for (int y = 0; y < a.mask.rows; ++y) {
      for (int x = 0; x < a.mask.cols; ++x) {
        if (visible.at<uchar>(y, x) && al.mask.at<uchar>(y, x) && al.depth.at<float>(y, x) > 0) {
          diffs.push_back(a.depth.at<float>(y, x) - al.depth.at<float>(y, x));
        }
      }
    }
    float offset = 0.f;
    if (!diffs.empty()) {
      std::nth_element(diffs.begin(), diffs.begin() + diffs.size() / 2, diffs.end());
      offset = diffs[diffs.size() / 2];
    }
    if (!completer) {
      al.rgb.copyTo(a.rgb, use);
      al.affordance.copyTo(a.affordance, use);
    }
    cv::Mat d = al.depth + offset;
    d.copyTo(a.depth, use);
    todo.setTo(0, use);
  }
  if (cv::countNonZero(todo) == 0) return;
  // Pixels the dictionary could not supply: inpaint from the visible part of the object.
  cv::Mat outside = ~a.mask;
  cv::Mat inpaint_mask = todo | outside;
  if (!completer) {
    cv::Mat filled;
    cv::inpaint(a.rgb, inpaint_mask, filled, inpaint_radius, cv::INPAINT_NS);
    filled.copyTo(a.rgb, todo);
  }
  cv::Mat aff = a.affordance.clone(), depth = a.depth.clone();
  FillNearest({&aff, &depth}, inpaint_mask);
  if (!completer) aff.copyTo(a.affordance, todo);
  depth.copyTo(a.depth, todo);
}

// Inpaints the `mask` pixels of `rgb` into `out` (same size). cv::inpaint costs about 0.25 µs
// per filled pixel and radius², so it runs at half resolution and the result is upsampled; a
// plain table loses nothing visible.
void InpaintRoi(const cv::Mat& rgb, const cv::Mat& mask, double radius, int flags, cv::Mat out) {
  cv::Mat filled;
  if (std::min(rgb.cols, rgb.rows) >= 32) {
    cv::Mat small_rgb, small_mask, small_filled;
    cv::resize(rgb, small_rgb, cv::Size((rgb.cols + 1) / 2, (rgb.rows + 1) / 2), 0, 0,
               cv::INTER_AREA);
    // A half-res pixel is masked if any of its full-res pixels is.
    cv::resize(mask, small_mask, small_rgb.size(), 0, 0, cv::INTER_AREA);
    small_mask = small_mask > 0;
    cv::inpaint(small_rgb, small_mask, small_filled, std::max(1.0, radius / 2), flags);
    cv::resize(small_filled, filled, rgb.size(), 0, 0, cv::INTER_LINEAR);
  } else {
    cv::inpaint(rgb, mask, filled, radius, flags);
  }
  rgb.copyTo(out);
  filled.copyTo(out, mask);
}

}  // namespace

void DeriveStructure(ParsedScene& scene, const std::map<int, cv::Mat>& visible_in_bbox) {
  const size_t n = scene.layers.size();
  // below[i] holds the layers that layer i is drawn above.
  std::vector<std::vector<size_t>> above_of(n);
  std::vector<int> indegree(n, 0);
  std::vector<std::vector<bool>> over(n, std::vector<bool>(n, false));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const Layer& a = scene.layers[i];
      const Layer& b = scene.layers[j];
      const cv::Rect inter = a.bbox & b.bbox;
      if (inter.area() == 0) continue;
      const cv::Mat& va = visible_in_bbox.at(a.id);
      const cv::Mat& vb = visible_in_bbox.at(b.id);
      // Pixels of b hidden by a, and of a hidden by b.
      const int a_over_b =
          cv::countNonZero(va(inter - a.bbox.tl()) & b.rendered.mask(inter - b.bbox.tl()));
      const int b_over_a =
          cv::countNonZero(vb(inter - b.bbox.tl()) & a.rendered.mask(inter - a.bbox.tl()));
      if (a_over_b == 0 && b_over_a == 0) continue;
      if (a_over_b >= b_over_a) {
        over[i][j] = true;
        above_of[j].push_back(i);
        ++indegree[i];
      } else {
        over[j][i] = true;
        above_of[i].push_back(j);
        ++indegree[j];
      }
    }
  }
  // Kahn's algorithm, smallest id first among the ready ones; cycles broken by id.
  auto cmp = [&](size_t a, size_t b) { return scene.layers[a].id > scene.layers[b].id; };
  std::priority_queue<size_t, std::vector<size_t>, decltype(cmp)> ready(cmp);
  for (size_t i = 0; i < n; ++i) {
    if (indegree[i] == 0) ready.push(i);
  }
  std::vector<size_t> order;
  std::vector<bool> done(n, false);
  while (order.size() < n) {
    if (ready.empty()) {
      size_t pick = n;
      for (size_t i = 0; i < n; ++i) {
        if (!done[i] && (pick == n || scene.layers[i].id < scene.layers[pick].id)) pick = i;
      }
      indegree[pick] = 0;
      ready.push(pick);
    }
    const size_t i = ready.top();
    ready.pop();
    if (done[i]) continue;
    done[i] = true;
    order.push_back(i);
    for (size_t k : above_of[i]) {
      if (!done[k] && --indegree[k] == 0) ready.push(k);
    }
  }
  std::vector<int> rank(n);
  for (size_t r = 0; r < n; ++r) rank[order[r]] = static_cast<int>(r);
  for (Layer& l : scene.layers) {
    l.parent = 0;
    l.children.clear();
  }
  scene.root_order.clear();
  for (size_t r = 0; r < n; ++r) {
    const size_t i = order[r];
    Layer& a = scene.layers[i];
    // Parent: the highest layer below a whose mask holds a's centroid.
    int best = -1;
    for (size_t j = 0; j < n; ++j) {
      if (!over[i][j]) continue;
      const Layer& b = scene.layers[j];
      const cv::Point c(static_cast<int>(std::lround(a.centroid.x)) - b.bbox.x,
                        static_cast<int>(std::lround(a.centroid.y)) - b.bbox.y);
      if (c.x < 0 || c.y < 0 || c.x >= b.bbox.width || c.y >= b.bbox.height) continue;
      if (!b.rendered.mask.at<uchar>(c)) continue;
      if (best < 0 || rank[j] > rank[static_cast<size_t>(best)]) best = static_cast<int>(j);
    }
    if (best >= 0) {
      a.parent = scene.layers[static_cast<size_t>(best)].id;
      scene.layers[static_cast<size_t>(best)].children.push_back(a.id);
    } else {
      scene.root_order.push_back(a.id);
    }
  }
}

namespace {

/// Height (m) of the highest surface of `mask` (image coordinates) above `support_z`: the
/// 90th percentile of the unprojected z of its pixels.
double TopHeight(const Camera& camera, const cv::Mat& depth, const cv::Mat& mask, cv::Point tl,
                 double support_z) {
  std::vector<double> z;
  const Unprojector unproject(camera);
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      const float d = depth.at<float>(y, x);
      if (d > 0) z.push_back(unproject(tl.x + x, tl.y + y, d).z());
    }
  }
  if (z.empty()) return 0.0;
  const size_t k = z.size() * 9 / 10;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(k), z.end());
  return z[k] - support_z;
}

}  // namespace

bool EstimateVertical(const PoseDictionary* dictionary, const std::string& name,
                      const Camera& camera, double observed_height_m) {
  if (!dictionary) return false;
  const PoseEntry* h = dictionary->Find(name, false);
  const PoseEntry* v = dictionary->Find(name, true);
  if (!h || !v || h->tl.x < 0 || v->tl.x < 0) return false;
  const double hh = TopHeight(camera, h->appearance.depth, h->appearance.mask, h->tl, 0.0);
  const double hv = TopHeight(camera, v->appearance.depth, v->appearance.mask, v->tl, 0.0);
  return std::abs(observed_height_m - hv) < std::abs(observed_height_m - hh);
}

std::string CompletionName(const PerceptionOptions& options) {
  return !options.completion ? "off" : options.completer ? "learned" : "oracle";
}

ParsedScene OraclePerception::Parse(const Observation& observation) const {
  const View& view = observation.view;
  LabelMaps maps;
  maps.instance = view.instance;
  maps.class_id = view.class_id;
  maps.affordance = view.affordance;
  maps.part = view.part;
  maps.depth = view.depth;
  maps.amodal = &view.amodal;
  maps.identity = observation.identity;
  return BuildParsedScene(view.rgb, view.camera, maps, options_);
}

ParsedScene BuildParsedScene(const cv::Mat& rgb, const Camera& camera, const LabelMaps& maps,
                             const PerceptionOptions& options) {
  const Identity& identity = maps.identity;
  CV_Assert(!rgb.empty() && rgb.type() == CV_8UC3);
  CV_Assert(maps.instance.type() == CV_16UC1 && maps.class_id.type() == CV_8UC1);
  const int W = rgb.cols, H = rgb.rows;
  const cv::Rect full(0, 0, W, H);
  ParsedScene scene;
  scene.camera = camera;
  scene.compartments = identity.compartments;

  // One pass: extent of every instance id and the box id (most pixels of class box).
  std::map<int, Extent> extents;
  std::map<int, int> box_votes;
  for (int y = 0; y < H; ++y) {
    const uint16_t* inst = maps.instance.ptr<uint16_t>(y);
    const uchar* cls = maps.class_id.ptr<uchar>(y);
    for (int x = 0; x < W; ++x) {
      if (!inst[x]) continue;
      if (cls[x] == static_cast<uchar>(ObjectClass::kBox)) {
        ++box_votes[inst[x]];
        continue;
      }
      Extent& e = extents[inst[x]];
      e.x0 = std::min(e.x0, x);
      e.y0 = std::min(e.y0, y);
      e.x1 = std::max(e.x1, x);
      e.y1 = std::max(e.y1, y);
      ++e.count;
    }
  }
  for (const auto& [id, votes] : box_votes) {
    if (scene.box_id == 0 || votes > box_votes[scene.box_id]) scene.box_id = id;
  }
  extents.erase(scene.box_id);
  scene.box_name = identity.box.empty() ? "box" : identity.box;
  scene.box_region = cv::Mat::zeros(H, W, CV_8UC1);
  {
    // The hull only needs each row's outermost box pixels.
    std::vector<cv::Point> pts;
    for (int y = 0; y < H; ++y) {
      const uchar* cls = maps.class_id.ptr<uchar>(y);
      int x0 = -1, x1 = -1;
      for (int x = 0; x < W; ++x) {
        if (cls[x] == static_cast<uchar>(ObjectClass::kBox)) {
          if (x0 < 0) x0 = x;
          x1 = x;
        }
      }
      if (x0 >= 0) {
        pts.emplace_back(x0, y);
        pts.emplace_back(x1, y);
      }
    }
    if (pts.size() >= 3) {
      std::vector<cv::Point> hull;
      cv::convexHull(pts, hull);
      cv::fillConvexPoly(scene.box_region, hull, 255);
    }
  }

  // Background: the scene with its movable objects removed, processed in regions around the
  // objects (merged where they overlap) so the cost follows the objects, not the image.
  cv::Mat removed = cv::Mat::zeros(H, W, CV_8UC1);
  const int margin = static_cast<int>(options.inpaint_radius_px) + 8 + options.mask_margin_px;
  std::vector<cv::Rect> regions;
  for (const auto& [id, e] : extents) {
    const cv::Rect r = e.rect();
    removed(r).setTo(255, maps.instance(r) == id);
    regions.push_back(
        cv::Rect(r.x - margin, r.y - margin, r.width + 2 * margin, r.height + 2 * margin) & full);
  }
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < regions.size() && !merged; ++i) {
      for (size_t j = i + 1; j < regions.size(); ++j) {
        if ((regions[i] & regions[j]).area() > 0) {
          regions[i] |= regions[j];
          regions.erase(regions.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
          break;
        }
      }
    }
  }
  // What is filled under the objects: their masks, grown by the margin when masks are uncertain
  // (a learned mask one pixel short of a bowl's rim leaves rim depth for the fill to spread);
  // the inpainted RGB one pixel more.
  cv::Mat removed_fill = removed;
  if (options.mask_margin_px > 0) {
    cv::dilate(removed, removed_fill, cv::Mat(), cv::Point(-1, -1), options.mask_margin_px);
  }
  cv::Mat removed_dilated;
  cv::dilate(removed_fill, removed_dilated, cv::Mat(), cv::Point(-1, -1), 1);
  const bool have_empty =
      !options.empty_background.empty() && options.empty_background.size() == rgb.size();
  // Inpainting rather than an empty-table render by default: it needs no extra data and works
  // on real images too; the table is plain, so the fill is faithful (see PerceptionOptions for
  // why Navier–Stokes rather than Telea).
  const int inpaint_flags =
      options.inpaint == PerceptionOptions::Inpaint::kTelea ? cv::INPAINT_TELEA : cv::INPAINT_NS;
  scene.background = have_empty ? options.empty_background.clone() : rgb.clone();
  scene.background_affordance =
      maps.affordance.empty() ? cv::Mat::zeros(H, W, CV_8UC1) : maps.affordance.clone();
  scene.background_part = maps.part.empty() ? cv::Mat::zeros(H, W, CV_8UC1) : maps.part.clone();
  scene.background_depth = maps.depth.empty() ? cv::Mat::zeros(H, W, CV_32FC1) : maps.depth.clone();
  for (const cv::Rect& roi : regions) {
    if (!have_empty) {
      InpaintRoi(rgb(roi), removed_dilated(roi), options.inpaint_radius_px, inpaint_flags,
                 scene.background(roi));
    }
    cv::Mat a = scene.background_affordance(roi), p = scene.background_part(roi),
            d = scene.background_depth(roi);
    FillNearest({&a, &p, &d}, removed_fill(roi));
  }
  if (const BoxBackground* u = maps.box_under; u && u->valid.size() == rgb.size()) {
    const cv::Mat where = u->valid & removed_fill;
    u->affordance.copyTo(scene.background_affordance, where);
    u->part.copyTo(scene.background_part, where);
    if (!u->depth.empty()) u->depth.copyTo(scene.background_depth, where);
  }

  // Object layers.
  std::map<int, cv::Mat> visible_in_bbox;
  std::map<int, cv::Mat> completed_amodal;
  const std::map<int, cv::Mat>* amodal_masks = maps.amodal;
  if (options.completion && options.completer) {
    completed_amodal = options.completer->Amodal(rgb, maps.instance, scene.box_id);
    amodal_masks = &completed_amodal;
  }
  for (const auto& [id, e] : extents) {
    const cv::Rect vis_box = e.rect();
    cv::Rect box = vis_box;
    const cv::Mat* amodal = nullptr;
    if (options.completion) {
      if (auto it =
              amodal_masks ? amodal_masks->find(id) : std::map<int, cv::Mat>::const_iterator();
          amodal_masks && it != amodal_masks->end() && !it->second.empty() &&
          it->second.size() == rgb.size()) {
        amodal = &it->second;
        box |= cv::boundingRect(*amodal);
      }
    }
    Layer l;
    l.id = id;
    {
      // Majority class of the visible pixels (any id: a user's classes and kUnknown too).
      int votes[256] = {};
      for (int y = vis_box.y; y < vis_box.y + vis_box.height; ++y) {
        for (int x = vis_box.x; x < vis_box.x + vis_box.width; ++x) {
          if (maps.instance.at<uint16_t>(y, x) == id) ++votes[maps.class_id.at<uchar>(y, x)];
        }
      }
      l.cls = static_cast<ObjectClass>(std::max_element(votes, votes + 256) - votes);
      const auto named = identity.objects.find(id);
      l.name = named != identity.objects.end()
                   ? named->second
                   : std::string(ClassName(l.cls)) + "_" + std::to_string(id);
      const auto kind = identity.assets.find(id);
      l.asset = kind != identity.assets.end() ? kind->second : l.name;
    }
    if (const auto known = maps.vertical.find(id); known != maps.vertical.end()) {
      l.vertical = known->second;
    } else if (!maps.depth.empty()) {
      // Lying or standing: the object's height over what it rests on, against the
      // dictionary's two poses.
      const cv::Point c(vis_box.x + vis_box.width / 2, vis_box.y + vis_box.height / 2);
      const float bd = scene.background_depth.at<float>(c);
      const double support_z = bd > 0 ? camera.Unproject(c.x, c.y, bd).z() : 0.0;
      const cv::Mat vis = maps.instance(vis_box) == id;
      const double h = TopHeight(camera, maps.depth(vis_box), vis, vis_box.tl(), support_z);
      l.vertical = EstimateVertical(options.dictionary, l.dictionary_key(), camera, h);
    }
    cv::Mat visible = maps.instance(box) == id;
    if (options.mask_margin_px > 0 && !maps.depth.empty()) {
      // An uncertain mask's pixels that lie on the surface under the object (within 3 mm of the
      // filled background depth) are table, not object: dropped, or the 3-D model's footprint
      // grows by what the perspective makes of a one-pixel halo.
      const cv::Mat on_support = (scene.background_depth(box) - maps.depth(box)) < 0.003f;
      visible.setTo(0, on_support);
    }
    Appearance& a = l.base;
    a.mask = visible.clone();
    if (amodal) a.mask |= (*amodal)(box);
    a.rgb = cv::Mat::zeros(box.size(), CV_8UC3);
    rgb(box).copyTo(a.rgb, visible);
    a.affordance = cv::Mat::zeros(box.size(), CV_8UC1);
    if (!maps.affordance.empty()) maps.affordance(box).copyTo(a.affordance, visible);
    a.depth = cv::Mat::zeros(box.size(), CV_32FC1);
    if (!maps.depth.empty()) maps.depth(box).copyTo(a.depth, visible);
    const cv::Mat hidden = a.mask & ~visible;
    if (cv::countNonZero(hidden) > 0) {
      const PoseEntry* entry =
          options.dictionary ? options.dictionary->Find(l.name, l.vertical) : nullptr;
      const CompleterCall call{options.completer.get(), &rgb, box, l.cls};
      Complete(a, visible, hidden, entry, options.inpaint_radius_px,
               options.completer ? &call : nullptr);
    }
    l.pivot = cv::Point2d(box.x + (box.width - 1) / 2.0, box.y + (box.height - 1) / 2.0);
    l.Update();
    if (options.perspective) {
      // The surface it rests on: the background (objects removed) under the patch centre.
      const cv::Point c(box.x + box.width / 2, box.y + box.height / 2);
      const float bd = scene.background_depth.at<float>(c);
      const double support_z = bd > 0 ? scene.camera.Unproject(c.x, c.y, bd).z() : 0.0;
      const auto axis = maps.axis.find(id);
      l.model =
          SurfaceModel::FromPatch(l.base, box.tl(), scene.camera, support_z, l.cls, &l.origin_W,
                                  axis != maps.axis.end() ? &axis->second : nullptr);
    }
    cv::Mat vis_patch = cv::Mat::zeros(l.bbox.size(), CV_8UC1);
    const cv::Rect inter = l.bbox & full;
    cv::Mat vis_inter = maps.instance(inter) == id;
    vis_inter.copyTo(vis_patch(inter - l.bbox.tl()));
    visible_in_bbox[id] = vis_patch;
    scene.layers.push_back(std::move(l));
  }
  DeriveStructure(scene, visible_in_bbox);
  scene.UpdateInsideBox();
  scene.Recompose();
  return scene;
}

}  // namespace simip::planner
