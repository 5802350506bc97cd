#include "planner/search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "core/rng.h"

namespace simip::planner {
namespace {

using Clock = std::chrono::steady_clock;

bool Contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Rotations that give distinct masks (a disc needs one, a rectangle twelve of 24).
class AngleSets {
 public:
  explicit AngleSets(int step) : step_(std::max(1, step)) {}

  const std::vector<int>& For(Imagination& im, int id, bool flip) {
    // Round things (cans, cups, bowls, plates, apples) look and fit the same at every angle:
    // turning them is never proposed (a polygonal footprint would otherwise pick a turn for a
    // pixel less of conflict).
    if (const Layer* l = im.scene().Find(id); l && IsRound(l->cls)) return zero_;
    const Appearance& a0 = im.Pose(id, flip, 0);
    const auto key = std::make_pair(static_cast<const void*>(a0.mask.data), flip);
    auto it = sets_.find(key);
    if (it != sets_.end()) return it->second;
    std::vector<int> angles;
    std::vector<const cv::Mat*> kept;
    for (int ang = 0; ang < 360; ang += step_) {
      const cv::Mat& m = im.Pose(id, flip, ang).mask;
      bool dup = false;
      for (const cv::Mat* k : kept) {
        if (std::abs(k->cols - m.cols) > 1 || std::abs(k->rows - m.rows) > 1) continue;
        const cv::Rect common(0, 0, std::min(k->cols, m.cols), std::min(k->rows, m.rows));
        const int x = cv::countNonZero((*k)(common) ^ m(common));
        const int area = std::max(1, cv::countNonZero(m));
        if (x <= 0.03 * area) {
          dup = true;
          break;
        }
      }
      if (dup) continue;
      angles.push_back(ang);
      kept.push_back(&m);
    }
    return sets_.emplace(key, std::move(angles)).first->second;
  }

 private:
  static bool IsRound(ObjectClass c) {
    return c == ObjectClass::kCan || c == ObjectClass::kCup || c == ObjectClass::kBowl ||
           c == ObjectClass::kPlate || c == ObjectClass::kApple;
  }
  int step_;
  std::map<std::pair<const void*, bool>, std::vector<int>> sets_;
  const std::vector<int> zero_ = {0};
};

struct Context {
  const PoseDictionary* dict;
  const PlannerOptions& opt;
  PoseCache cache;
  AngleSets angles;
  std::map<int, cv::Rect> part_boxes;
  /// Backtracking: scenes already expanded without success, keyed by which object went onto
  /// which target (the same placements in another order lead to the same scene).
  std::set<std::string> failed;
  /// dfs: objects with no valid placement in the start scene (left out of the goal).
  std::set<int> given_up;
  int64_t checks = 0;
  int nodes = 0;
  /// The search stops: its budget is spent (`exhausted`) or dfs's present run reached its cutoff
  /// of expanded scenes (`node_limit`; RunBacktracking restarts it).
  bool timed_out = false;
  bool exhausted = false;
  int node_limit = 0;
  /// dfs: the random choices of the present run (opt.seed, then one per restart).
  uint64_t seed = 0;

  Context(const PoseDictionary* d, const PlannerOptions& o)
      : dict(d), opt(o), angles(o.rotation_step_deg), node_limit(o.max_nodes), seed(o.seed) {}

  bool Spend() {
    if (++checks > opt.max_checks) timed_out = exhausted = true;
    return !timed_out;
  }
};

std::vector<bool> Flips(Imagination& im, const PlannerOptions& opt, int id) {
  std::vector<bool> f = {false};
  if (opt.allow_flip && im.CanFlip(id)) f.push_back(true);
  return f;
}

std::map<int, cv::Rect> PartBoxes(const ParsedScene& s) {
  std::map<int, std::vector<cv::Point>> pts;
  for (int y = 0; y < s.height(); ++y) {
    const uchar* p = s.background_part.ptr<uchar>(y);
    for (int x = 0; x < s.width(); ++x) {
      if (p[x]) pts[p[x]].emplace_back(x, y);
    }
  }
  std::map<int, cv::Rect> out;
  for (auto& [k, v] : pts) out[k] = cv::boundingRect(v);
  return out;
}

Eigen::Vector3d WorldAt(const Camera& cam, cv::Point2d p, double depth) {
  if (depth > 0) return cam.Unproject(p.x, p.y, depth);
  if (auto q = cam.IntersectPlaneZ(p.x, p.y, 0.0)) return *q;
  return Eigen::Vector3d::Zero();
}

// Above the middle of a modelled layer's 3-D footprint, when nothing rests in it and the object
// itself is seen where that point projects: a ray straight down there hits the object with the
// most room for error (an empty cup's floor, not its few-millimetre rim). The point is where that
// ray touches: the top of a solid object, the floor of an empty container (its model's hole
// floor), so that the plan's contact point is the one the gripper will find.
// Returns its pixel and optical-axis depth (Camera::Project).
std::optional<Eigen::Vector3d> FootprintMiddle(const ParsedScene& s, const Layer& l,
                                               const cv::Mat& inst, cv::Point tl) {
  if (!l.model || !l.children.empty()) return std::nullopt;
  const std::vector<cv::Point2f> foot = l.model->FootprintW(l.origin_W, l.yaw_rad);
  if (foot.size() < 3) return std::nullopt;
  const cv::Moments m = cv::moments(foot);
  if (m.m00 <= 0) return std::nullopt;
  const double z =
      l.IsContainer() && l.model->hole_floor >= 0 ? l.model->hole_floor : l.model->height;
  const Eigen::Vector3d p(m.m10 / m.m00, m.m01 / m.m00, l.origin_W.z() + z);
  const auto px = s.camera.Project(p);
  if (!px) return std::nullopt;
  const cv::Point q(static_cast<int>(std::lround(px->x())) - tl.x,
                    static_cast<int>(std::lround(px->y())) - tl.y);
  if (!cv::Rect(0, 0, inst.cols, inst.rows).contains(q) || inst.at<uint16_t>(q) != l.id)
    return std::nullopt;
  return px;
}

// Where the gripper should take the object, in the image with its optical-axis depth (0: none):
// above the middle of its 3-D footprint (FootprintMiddle); without a model, its bbox centre when
// nothing rests in it and its top is seen there; else the middle of its highest visible band
// (the rim of a can that holds a cup), so that a ray straight down hits the object and not what
// rests in it.
cv::Point2d GraspPixel(const ParsedScene& s, const Layer& l, double* depth) {
  const cv::Rect img(0, 0, s.width(), s.height());
  const cv::Rect roi = l.bbox & img;
  const cv::Point2d centre(l.bbox.x + (l.bbox.width - 1) / 2.0,
                           l.bbox.y + (l.bbox.height - 1) / 2.0);
  *depth = 0;
  if (roi.area() == 0) return centre;
  cv::Mat inst, d;
  s.ComposeRoi(roi, {}, nullptr, nullptr, nullptr, &inst, &d);
  if (const auto px = FootprintMiddle(s, l, inst, roi.tl())) {
    *depth = px->z();
    return cv::Point2d(px->x(), px->y());
  }
  const cv::Point c(static_cast<int>(std::lround(centre.x)),
                    static_cast<int>(std::lround(centre.y)));
  float top = 1e9f;
  for (int y = 0; y < inst.rows; ++y) {
    for (int x = 0; x < inst.cols; ++x) {
      if (inst.at<uint16_t>(y, x) == l.id && d.at<float>(y, x) > 0)
        top = std::min(top, d.at<float>(y, x));
    }
  }
  // The bbox centre when it is on the object's top: seen in perspective, a tall object's bbox
  // centre can be on its side, where a ray straight down only grazes it.
  if (l.children.empty() && roi.contains(c) && inst.at<uint16_t>(c - roi.tl()) == l.id &&
      (top > 1e8f || d.at<float>(c - roi.tl()) < top + 0.003f)) {
    *depth = d.at<float>(c - roi.tl());
    return centre;
  }
  if (top > 1e8f) return centre;
  // The middle of the highest band (within 3 mm of the top; the pixels farthest from its
  // edges: a rim's mid line, away from the outer wall), and on it the point farthest from
  // anything else seen inside the bbox (what rests in it, a tall thing leaning over the rim).
  cv::Mat own = (inst == l.id) & (d > 0) & (d < top + 0.003f);
  cv::Mat padded, dist;
  cv::copyMakeBorder(own, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::distanceTransform(padded, dist, cv::DIST_L2, 3);
  double max_d = 0;
  cv::minMaxLoc(dist, nullptr, &max_d, nullptr, nullptr, padded);
  const cv::Mat others = (inst != l.id) & (inst != 0);
  cv::Mat away;
  if (cv::countNonZero(others) > 0) cv::distanceTransform(~others, away, cv::DIST_L2, 3);
  float best_d = -1;
  cv::Point best(-1, -1);
  for (int y = 0; y < inst.rows; ++y) {
    for (int x = 0; x < inst.cols; ++x) {
      if (!own.at<uchar>(y, x)) continue;
      const float mid = dist.at<float>(y + 1, x + 1);
      if (mid < max_d - 0.75) continue;
      const float score = away.empty() ? mid : away.at<float>(y, x);
      if (score > best_d) {
        best_d = score;
        best = cv::Point(x, y);
      }
    }
  }
  if (best.x < 0) return centre;
  *depth = d.at<float>(best);
  return cv::Point2d(best.x + roi.x, best.y + roi.y);
}

// The perceived object as a prism: its footprint polygon at its support and at its top.
std::vector<Eigen::Vector3d> PrismW(const SurfaceModel& m, const Eigen::Vector3d& origin,
                                    double yaw) {
  std::vector<Eigen::Vector3d> out;
  for (const cv::Point2f& q : m.FootprintW(origin, yaw)) {
    out.emplace_back(q.x, q.y, origin.z());
    out.emplace_back(q.x, q.y, origin.z() + m.height);
  }
  return out;
}

double Wrap(double deg, double period) {
  double d = std::fmod(deg, period);
  if (d > period / 2) d -= period;
  if (d <= -period / 2) d += period;
  return d;
}

// The gripper's side of a step, from the perceived object only: where the contact point goes,
// the wrist's turn and, with a flip, the roll's axis. Without a flip the object turns rigidly
// about the contact point, as the imagination moved it; a flip rolls the perceived prism 90°
// about the footprint axis that gives the imagined pose's height, then turns it so that its
// footprint lies as imagined, and puts that footprint's centre where the imagination did.
void SetGripperPoses(const Imagination& im, const Layer& l, const Action& a, const ActionCheck& c,
                     PlanStep& st) {
  const Eigen::Vector3d g = st.grasp_world;
  st.object_world = l.model ? l.origin_W : g;
  st.rotate_deg = a.rotate_deg;
  st.imagined_rotate_deg = a.rotate_deg;
  Eigen::Vector3d origin = st.place_world;
  double yaw = 0;
  const SurfaceModel* placed = a.flip && l.model ? im.Placed(a, c, &origin, &yaw) : nullptr;
  const std::vector<Eigen::Vector3d> before =
      placed ? PrismW(*l.model, l.origin_W, l.yaw_rad) : std::vector<Eigen::Vector3d>{};
  const std::vector<Eigen::Vector3d> after =
      placed ? PrismW(*placed, origin, yaw) : std::vector<Eigen::Vector3d>{};
  if (before.empty() || after.empty()) {
    st.place_gripper_world = DerivedContactTarget(st.place_world, a.rotate_deg, g, st.object_world);
    return;
  }
  const Footprint fb = FootprintOf(before), fa = FootprintOf(after);
  double best_err = 1e18;
  Footprint rolled;
  for (const double axis_rad : {fb.long_angle_rad, fb.long_angle_rad + CV_PI / 2}) {
    const Eigen::Vector3d axis(std::cos(axis_rad), std::sin(axis_rad), 0.0);
    const Eigen::Matrix3d R = WristRotation(0, true, axis);
    std::vector<Eigen::Vector3d> r;
    double lo = 1e18, hi = -1e18;
    for (const auto& p : before) {
      r.push_back(g + R * (p - g));
      lo = std::min(lo, r.back().z());
      hi = std::max(hi, r.back().z());
    }
    const double err = std::abs((hi - lo) - placed->height);
    if (err < best_err - 1e-6) {
      best_err = err;
      st.flip_axis = axis;
      rolled = FootprintOf(r);
    }
  }
  // Turn the rolled footprint's long side onto the imagined one's (a rectangle looks the same
  // after a half turn, a square after a quarter).
  const double period = fa.long_m - fa.short_m < 0.005 ? 90.0 : 180.0;
  const double turn = Wrap((fa.long_angle_rad - rolled.long_angle_rad) * 180.0 / CV_PI, period);
  st.rotate_deg = std::round(turn * 10.0) / 10.0;
  st.place_gripper_world =
      ContactTarget(before, g, WristRotation(st.rotate_deg, true, st.flip_axis),
                    Eigen::Vector3d(fa.centre.x(), fa.centre.y(), origin.z()));
}

PlanStep MakeStep(Context& ctx, Imagination& im, const Action& a, const ActionCheck& c,
                  size_t index) {
  const ParsedScene& s = im.scene();
  const Layer* l = s.Find(a.object_id);
  PlanStep st;
  st.object_id = a.object_id;
  st.object = l->name;
  st.cls = l->cls;
  st.flip = a.flip;
  st.grasp_bbox = l->bbox;
  st.placed_bbox = c.placed_bbox;
  st.place_px = a.target_px;
  st.target_layer = c.target_layer;
  if (const Layer* t = c.target_layer ? s.Find(c.target_layer) : nullptr) {
    st.target = t->name;
    st.target_class = ClassName(t->cls);
    st.place_bbox = t->bbox;
  } else if (c.target_part) {
    st.target = s.CompartmentName(c.target_part);
    st.target_class = "compartment";
    if (ctx.part_boxes.empty()) ctx.part_boxes = PartBoxes(s);
    st.place_bbox = ctx.part_boxes[c.target_part];
  } else {
    st.target = "table";
    st.target_class = "table";
  }
  const cv::Rect img(0, 0, s.width(), s.height());
  // The count the validity decision used (3-D footprint when the layer has a surface model,
  // the paper's 2-D mask overlap otherwise), counted to the end.
  st.conflict_px = im.Check(a, /*exact=*/true).conflict_px;
  st.conflict_rule = l->model ? "footprint_3d" : "mask_2d";
  st.valid = c.valid();
  st.verdict = VerdictName(c.verdict);
  const double dplace = img.contains(a.target_px) ? im.DepthWithout(a.object_id, a.target_px) : 0;
  st.place_world = WorldAt(s.camera, a.target_px, dplace);
  if (c.into_hole) {
    // Into a container: the planner imagined it on the container's axis, on its floor (its
    // 3-D model from the depth image); the plan says so, so that the robot does the same.
    const Layer* t = s.Find(c.target_layer);
    if (t && t->model && t->model->hole_floor >= 0) {
      st.place_world = t->origin_W + Eigen::Vector3d(0, 0, t->model->hole_floor);
      if (const auto px = s.camera.Project(st.place_world)) {
        st.place_px = cv::Point(static_cast<int>(std::lround(px->x())),
                                static_cast<int>(std::lround(px->y())));
      }
    }
  }
  double dgrasp = 0;
  const cv::Point2d gc = GraspPixel(s, *l, &dgrasp);
  st.grasp_world = WorldAt(s.camera, gc, dgrasp);
  SetGripperPoses(im, *l, a, c, st);
  // The object's own size: its footprint seen in 3-D (long × short side), not the perspective
  // bbox (a can's side makes that 40 % too large); flat layers: the bbox at the grasp depth.
  const std::vector<cv::Point2f> foot =
      l->model ? l->model->FootprintW(l->origin_W, l->yaw_rad) : std::vector<cv::Point2f>{};
  if (foot.size() >= 3) {
    const cv::Size2f r = cv::minAreaRect(foot).size;
    st.size_mm =
        Eigen::Vector2d(std::max(r.width, r.height) * 1000.0, std::min(r.width, r.height) * 1000.0);
  } else {
    const double fx = s.camera.K(0, 0) > 0 ? s.camera.K(0, 0) : 1.0;
    const double dz = dgrasp > 0 ? dgrasp : 1.0;
    st.size_mm =
        Eigen::Vector2d(l->bbox.width * dz / fx * 1000.0, l->bbox.height * dz / fx * 1000.0);
  }
  char name[32];
  std::snprintf(name, sizeof(name), "step_%02zu.png", index + 1);
  st.image = name;
  return st;
}

std::vector<std::string> Names(const ParsedScene& s, const std::vector<int>& ids) {
  std::vector<std::string> out;
  for (int id : ids) {
    if (const Layer* l = s.Find(id)) out.push_back(l->name);
  }
  return out;
}

// Nudged copies of place point `p`: 8 directions at two distances (≈ 3 and 6 mm at the
// reference resolution), nearest first.
std::vector<cv::Point> Nudges(const Imagination& im, cv::Point p) {
  const double s = std::max(1.0, im.scene().width() / 1024.0 * 3.0);
  std::vector<cv::Point> out;
  for (int r = 1; r <= 2; ++r) {
    for (int k = 0; k < 8; ++k) {
      const double a = k * CV_PI / 4;
      out.emplace_back(p.x + static_cast<int>(std::lround(r * s * std::cos(a))),
                       p.y + static_cast<int>(std::lround(r * s * std::sin(a))));
    }
  }
  return out;
}

// Whether valid check `a` is a better pick than `b`: with `least_conflict`, more room first (the
// footprint grown by ValidityOptions::room_m touching less), then fewer conflict pixels.
bool Roomier(const ActionCheck& a, const ActionCheck& b) {
  if (a.room_px != b.room_px) return a.room_px < b.room_px;
  return a.conflict_px < b.conflict_px;
}

// Whether valid placement `a` goes before `b` across targets, with `least_conflict`: into a
// compartment before into a container (stacking frees compartments; it stays the fallback, as
// in best-first), then the one with more room, then the one that does not turn the object over
// (a flip is one more manipulation, and what it stands up tips), then fewer conflict pixels.
bool BetterTarget(const std::pair<Action, ActionCheck>& a,
                  const std::pair<Action, ActionCheck>& b) {
  const bool sa = a.second.target_layer != 0, sb = b.second.target_layer != 0;
  if (sa != sb) return !sa;
  if (a.second.room_px != b.second.room_px) return a.second.room_px < b.second.room_px;
  if (a.first.flip != b.first.flip) return !a.first.flip;
  return a.second.conflict_px < b.second.conflict_px;
}

// The valid placement of `id` at point `p` over flips × angles: the first one, or with
// `least_conflict` the roomiest (Roomier), then moved a few millimetres where it still touches
// something (same target, never into a container: that goes on its axis).
std::optional<std::pair<Action, ActionCheck>> ValidAt(Context& ctx, Imagination& im, int id,
                                                      cv::Point p, const std::vector<bool>& flips,
                                                      std::pair<Action, ActionCheck>* best_fail,
                                                      int* best_fail_conflict) {
  std::optional<std::pair<Action, ActionCheck>> best;
  for (bool flip : flips) {
    for (int ang : ctx.angles.For(im, id, flip)) {
      if (!ctx.Spend()) return std::nullopt;
      const Action a{id, ang, flip, p};
      ActionCheck c = im.Check(a);
      if (c.valid()) {
        if (!ctx.opt.least_conflict) return std::make_pair(a, c);
        c.room_px = im.Room(a, c);
        if (!best || Roomier(c, best->second)) best = std::make_pair(a, c);
        if (c.room_px == 0 && c.conflict_px == 0) return best;
        continue;
      }
      if (best_fail && c.verdict != Verdict::kOutsideImage && c.conflict_px < *best_fail_conflict) {
        *best_fail_conflict = c.conflict_px;
        *best_fail = {a, c};
      }
    }
  }
  if (!best || best->second.into_hole) return best;
  for (const cv::Point& q : Nudges(im, p)) {
    if (best->second.room_px == 0 && best->second.conflict_px == 0) break;
    if (!ctx.Spend()) return std::nullopt;
    const Action a{id, best->first.rotate_deg, best->first.flip, q};
    ActionCheck c = im.Check(a);
    if (!c.valid() || c.target_layer != best->second.target_layer ||
        c.target_part != best->second.target_part)
      continue;
    c.room_px = im.Room(a, c);
    if (Roomier(c, best->second)) best = std::make_pair(a, c);
  }
  return best;
}

// First valid placement of `id` over regions (in the given order) × points × flips × angles
// (see ValidAt for how a point's placement is chosen); with `least_conflict` the first in a
// compartment with room and without a flip, else the best by BetterTarget. `best_fail` receives the
// attempt with the smallest conflict.
std::optional<std::pair<Action, ActionCheck>> FirstValid(
    Context& ctx, Imagination& im, int id, const std::vector<PlaceRegion>& regions,
    std::pair<Action, ActionCheck>* best_fail) {
  const std::vector<bool> flips = Flips(im, ctx.opt, id);
  int best_conflict = INT32_MAX;
  std::optional<std::pair<Action, ActionCheck>> best;
  for (const PlaceRegion& r : regions) {
    for (const cv::Point& p : r.points) {
      auto found = ValidAt(ctx, im, id, p, flips, best_fail, &best_conflict);
      if (ctx.timed_out) return std::nullopt;
      if (!found) continue;
      if (!ctx.opt.least_conflict ||
          (found->second.target_layer == 0 && found->second.room_px == 0 && !found->first.flip))
        return found;
      if (!best || BetterTarget(*found, *best)) best = found;
    }
  }
  return best;
}

void Record(Plan& plan, int step, const std::shared_ptr<const ParsedScene>& before, const Action& a,
            const ActionCheck& c, bool chosen) {
  TreeBranch b;
  b.step = step;
  b.action = a;
  if (const Layer* l = before->Find(a.object_id)) b.object = l->name;
  b.conflict_px = c.conflict_px;
  b.valid = c.valid();
  b.chosen = chosen;
  b.verdict = VerdictName(c.verdict);
  b.before = before;
  plan.tree.push_back(std::move(b));
}

void Finish(Plan& plan, const ParsedScene& last) {
  plan.remaining = Names(last, last.OutsideObjects());
}

void RunGreedy(Context& ctx, Plan& plan) {
  std::shared_ptr<const ParsedScene> state = plan.scenes.front();
  for (int step = 0;; ++step) {
    const std::vector<int> outside = state->OutsideObjects();
    if (outside.empty()) {
      plan.status = step == 0 ? PlanStatus::kAlreadyPacked : PlanStatus::kSolved;
      break;
    }
    ++ctx.nodes;
    Imagination im(*state, ctx.dict, ctx.opt.validity, Rng::Derive(ctx.opt.seed, 2 * step + 1),
                   ctx.opt.jitter_points, &ctx.cache);
    Rng rng(Rng::Derive(ctx.opt.seed, 2 * step + 2));
    std::vector<int> order = outside;
    rng.Shuffle(order);
    std::optional<std::pair<Action, ActionCheck>> chosen;
    for (int id : order) {
      std::vector<PlaceRegion> regions = im.RegionsFor(id);
      rng.Shuffle(regions);
      std::pair<Action, ActionCheck> fail{Action{id, 0, false, {}}, ActionCheck{}};
      fail.second.verdict = Verdict::kNotOnPlace;
      chosen = FirstValid(ctx, im, id, regions, &fail);
      if (ctx.timed_out) break;
      if (chosen) break;
      if (!regions.empty()) Record(plan, step, state, fail.first, fail.second, false);
    }
    if (ctx.timed_out) {
      plan.status = PlanStatus::kTimeout;
      break;
    }
    if (!chosen) {
      plan.status = PlanStatus::kNoValidAction;
      break;
    }
    Record(plan, step, state, chosen->first, chosen->second, true);
    plan.steps.push_back(MakeStep(ctx, im, chosen->first, chosen->second, plan.steps.size()));
    state = std::make_shared<const ParsedScene>(im.Apply(chosen->first));
    plan.tree.back().after = state;
    plan.scenes.push_back(state);
  }
  Finish(plan, *plan.scenes.back());
}

void RunRandom(Context& ctx, Plan& plan) {
  std::shared_ptr<const ParsedScene> state = plan.scenes.front();
  const size_t n = state->OutsideObjects().size();
  if (n == 0) {
    plan.status = PlanStatus::kAlreadyPacked;
    Finish(plan, *state);
    return;
  }
  Rng rng(Rng::Derive(ctx.opt.seed, 7));
  bool all_valid = true;
  bool stuck = false;
  for (size_t step = 0; step < n; ++step) {
    const std::vector<int> outside = state->OutsideObjects();
    if (outside.empty()) break;
    ++ctx.nodes;
    Imagination im(*state, ctx.dict, ctx.opt.validity, Rng::Derive(ctx.opt.seed, 2 * step + 1), 0,
                   &ctx.cache);
    const int id = outside[rng.Below(outside.size())];
    const cv::Mat& aff = im.AffordanceWithout(id);
    std::vector<cv::Point> pool;
    for (int y = 0; y < aff.rows; ++y) {
      const uchar* a = aff.ptr<uchar>(y);
      for (int x = 0; x < aff.cols; ++x) {
        if ((a[x] & (kPlaceOn | kHole)) && !(a[x] & kObstruct)) pool.emplace_back(x, y);
      }
    }
    if (pool.empty()) {
      stuck = true;
      break;
    }
    const Action a{id, 0, false, pool[rng.Below(pool.size())]};
    ++ctx.checks;
    const ActionCheck c = im.Check(a, true);
    all_valid = all_valid && c.valid();
    Record(plan, static_cast<int>(step), state, a, c, true);
    plan.steps.push_back(MakeStep(ctx, im, a, c, plan.steps.size()));
    state = std::make_shared<const ParsedScene>(im.Apply(a));
    plan.tree.back().after = state;
    plan.scenes.push_back(state);
  }
  const bool packed = state->OutsideObjects().empty();
  plan.status = (packed && all_valid && !stuck) ? PlanStatus::kSolved : PlanStatus::kNoValidAction;
  Finish(plan, *state);
}

struct Partial {
  std::vector<PlanStep> steps;
  std::vector<std::shared_ptr<const ParsedScene>> path;
  std::vector<size_t> chosen;
  std::vector<std::string> placements;  ///< per step: which object went onto which target
};

// The path of a backtracking search: the steps taken so far, the imagined scenes after each and
// their tree branches; `deepest` keeps the longest path seen, so a failed search still packs as
// much as it can.
struct SearchPath {
  Partial current;
  Partial deepest;
};

using ExpandFn = bool (*)(Context&, Plan&, const std::shared_ptr<const ParsedScene>&, int,
                          SearchPath&);

// Node bookkeeping shared by the backtracking searches; false when the budget is spent.
bool EnterNode(Context& ctx, SearchPath& sp) {
  if (sp.current.steps.size() > sp.deepest.steps.size()) sp.deepest = sp.current;
  if (++ctx.nodes > ctx.opt.max_nodes) {
    ctx.timed_out = ctx.exhausted = true;
    return false;
  }
  if (ctx.nodes > ctx.node_limit) {
    ctx.timed_out = true;
    return false;
  }
  return true;
}

std::string PlacementKey(const Action& a, const ActionCheck& c) {
  const std::string target = c.target_layer  ? "o" + std::to_string(c.target_layer)
                             : c.target_part ? "c" + std::to_string(c.target_part)
                                             : "table";
  return std::to_string(a.object_id) + ">" + target;
}

// Takes action `a` (recorded as a tree branch), expands the scene it leads to, and undoes the
// step again when that fails. A set of placements that already failed in another order is not
// expanded again.
bool Descend(Context& ctx, Plan& plan, Imagination& im,
             const std::shared_ptr<const ParsedScene>& state, int depth, const Action& a,
             const ActionCheck& c, SearchPath& sp, ExpandFn expand) {
  Partial& cur = sp.current;
  std::vector<std::string> placed = cur.placements;
  placed.push_back(PlacementKey(a, c));
  std::sort(placed.begin(), placed.end());
  std::string key;
  for (const std::string& k : placed) key += k + ";";
  if (ctx.failed.count(key)) return false;
  const size_t branch = plan.tree.size();
  Record(plan, depth, state, a, c, false);
  cur.steps.push_back(MakeStep(ctx, im, a, c, cur.steps.size()));
  cur.placements.push_back(PlacementKey(a, c));
  auto next = std::make_shared<const ParsedScene>(im.Apply(a));
  plan.tree[branch].after = next;
  cur.path.push_back(next);
  cur.chosen.push_back(branch);
  if (expand(ctx, plan, next, depth + 1, sp)) return true;
  if (!ctx.timed_out) ctx.failed.insert(key);
  cur.steps.pop_back();
  cur.placements.pop_back();
  cur.path.pop_back();
  cur.chosen.pop_back();
  return false;
}

// The paper's randomised depth-first search with backtracking. Objects in random order, each
// object's place regions in random order, the first valid (point, flip, rotation) in a region is
// taken at once and the search goes deeper. Its first descent is exactly `greedy`; where that
// ends with objects left over, the search returns to the latest choice and tries the next
// region, then the next object.
bool ExpandDfs(Context& ctx, Plan& plan, const std::shared_ptr<const ParsedScene>& state, int depth,
               SearchPath& sp) {
  std::vector<int> order;
  for (int id : state->OutsideObjects()) {
    if (!ctx.given_up.count(id)) order.push_back(id);
  }
  if (order.empty()) return true;
  if (!EnterNode(ctx, sp)) return false;
  Imagination im(*state, ctx.dict, ctx.opt.validity, Rng::Derive(ctx.seed, 2 * depth + 1),
                 ctx.opt.jitter_points, &ctx.cache);
  Rng rng(Rng::Derive(ctx.seed, 2 * depth + 2));
  rng.Shuffle(order);
  // Forward check: every object outside needs one valid placement here, or this scene is a dead
  // end. At the start scene an object without any is given up (the plan packs the others).
  struct Candidates {
    std::vector<PlaceRegion> regions;
    size_t first = 0;  ///< index of the first region with a valid placement
    std::optional<std::pair<Action, ActionCheck>> found;
  };
  std::vector<Candidates> cand(order.size());
  std::vector<int> keep;
  for (size_t i = 0; i < order.size(); ++i) {
    const int id = order[i];
    Candidates& c = cand[i];
    c.regions = im.RegionsFor(id);
    rng.Shuffle(c.regions);
    std::pair<Action, ActionCheck> fail{Action{id, 0, false, {}}, ActionCheck{}};
    fail.second.verdict = Verdict::kNotOnPlace;
    for (; c.first < c.regions.size() && !c.found; ++c.first) {
      c.found = FirstValid(ctx, im, id, {c.regions[c.first]}, &fail);
      if (ctx.timed_out) return false;
    }
    if (c.found) {
      --c.first;
      continue;
    }
    if (!c.regions.empty()) Record(plan, depth, state, fail.first, fail.second, false);
    if (depth > 0) return false;
    ctx.given_up.insert(id);
  }
  for (size_t i = 0; i < order.size(); ++i) {
    Candidates& c = cand[i];
    if (!c.found) continue;
    // Regions in their shuffled order; with `least_conflict` by BetterTarget, as greedy picks
    // (then all of the object's regions are checked before the first descent).
    std::vector<std::pair<Action, ActionCheck>> options;
    for (size_t r = c.first; r < c.regions.size(); ++r) {
      auto found = r == c.first ? c.found : FirstValid(ctx, im, order[i], {c.regions[r]}, nullptr);
      if (ctx.timed_out) return false;
      if (!found) continue;
      if (ctx.opt.least_conflict) {
        options.push_back(*found);
      } else if (Descend(ctx, plan, im, state, depth, found->first, found->second, sp, ExpandDfs)) {
        return true;
      }
      if (ctx.timed_out) return false;
    }
    std::stable_sort(options.begin(), options.end(),
                     [](const auto& a, const auto& b) { return BetterTarget(a, b); });
    for (const auto& [a, check] : options) {
      if (Descend(ctx, plan, im, state, depth, a, check, sp, ExpandDfs)) return true;
      if (ctx.timed_out) return false;
    }
  }
  return false;
}

// Best-first with backtracking: at each scene, every (object, region) pair gets its first valid
// placement; objects with fewer options go first (most constrained, larger first on ties), and
// within an object compartments go before stacking and the region that leaves the least free
// area (best fit) goes first, keeping large compartments for large objects. A dead end (an
// object with no option left) backtracks.
struct Option {
  Action action;
  ActionCheck check;
  int object_options = 0;
  int object_area = 0;
  double leftover = 0;
};

bool ExpandBestFirst(Context& ctx, Plan& plan, const std::shared_ptr<const ParsedScene>& state,
                     int depth, SearchPath& sp) {
  const std::vector<int> outside = state->OutsideObjects();
  if (outside.empty()) return true;
  if (!EnterNode(ctx, sp)) return false;
  Imagination im(*state, ctx.dict, ctx.opt.validity, Rng::Derive(ctx.opt.seed, 2 * depth + 1),
                 ctx.opt.jitter_points, &ctx.cache);
  std::vector<Option> options;
  for (int id : outside) {
    const std::vector<PlaceRegion> regions = im.RegionsFor(id);
    const int area = cv::countNonZero(im.Pose(id, false, 0).mask);
    const size_t first = options.size();
    std::pair<Action, ActionCheck> fail{Action{id, 0, false, {}}, ActionCheck{}};
    fail.second.verdict = Verdict::kNotOnPlace;
    for (const PlaceRegion& r : regions) {
      auto found = FirstValid(ctx, im, id, {r}, &fail);
      if (ctx.timed_out) return false;
      if (!found) continue;
      Option o;
      o.action = found->first;
      o.check = found->second;
      o.object_area = area;
      o.leftover = r.area_px - area;
      options.push_back(o);
    }
    const int n = static_cast<int>(options.size() - first);
    for (size_t k = first; k < options.size(); ++k) options[k].object_options = n;
    if (n == 0) {
      // Dead end: this object cannot go anywhere in this scene.
      if (!regions.empty()) Record(plan, depth, state, fail.first, fail.second, false);
      return false;
    }
  }
  std::stable_sort(options.begin(), options.end(), [](const Option& a, const Option& b) {
    if (a.object_options != b.object_options) return a.object_options < b.object_options;
    if (a.object_area != b.object_area) return a.object_area > b.object_area;
    if (a.action.object_id != b.action.object_id) return a.action.object_id < b.action.object_id;
    // Compartments before stacking onto objects (stacking stays as a fallback).
    const bool sa = a.check.target_layer != 0, sb = b.check.target_layer != 0;
    if (sa != sb) return !sa;
    return a.leftover < b.leftover;
  });
  // Alternatives for the tree: the best option of every object (each object's first entry).
  std::vector<int> shown;
  for (size_t i = 1; i < options.size(); ++i) {
    const int id = options[i].action.object_id;
    if (id == options[0].action.object_id || Contains(shown, id)) continue;
    shown.push_back(id);
    Record(plan, depth, state, options[i].action, options[i].check, false);
  }
  for (const Option& o : options) {
    if (Descend(ctx, plan, im, state, depth, o.action, o.check, sp, ExpandBestFirst)) return true;
    if (ctx.timed_out) return false;
  }
  return false;
}

/// Luby's sequence at `i` (0, 1, …): 1 1 2 1 1 2 4 1 1 2 1 1 2 4 8 …
int Luby(int i) {
  // Luby: for i + 1 = 2^k − 1 the run is 2^(k−1); else the sequence from its start again.
  int n = i + 1;
  for (;;) {
    int k = 1;
    while ((1 << k) - 1 < n) ++k;
    if ((1 << k) - 1 == n) return 1 << (k - 1);
    n -= (1 << (k - 1)) - 1;
  }
}

void RunBacktracking(Context& ctx, Plan& plan, ExpandFn expand) {
  std::shared_ptr<const ParsedScene> start = plan.scenes.front();
  if (start->OutsideObjects().empty()) {
    plan.status = PlanStatus::kAlreadyPacked;
    Finish(plan, *start);
    return;
  }
  SearchPath sp;
  // dfs restarts (Gomes et al.'s randomised restarts): a run that reaches its cutoff starts
  // again from the first scene with other random choices, within the same budget; placements
  // that failed stay failed. Its first run's first descent is still greedy's.
  const int unit = expand == ExpandDfs ? ctx.opt.restart_unit : 0;
  if (unit > 0) ctx.node_limit = unit * Luby(0);
  bool ok = expand(ctx, plan, start, 0, sp);
  for (int run = 1; unit > 0 && !ok && ctx.timed_out && !ctx.exhausted; ++run) {
    ctx.timed_out = false;
    ctx.seed = Rng::Derive(ctx.opt.seed, 0x5E5747 + static_cast<uint64_t>(run));
    ctx.node_limit = ctx.nodes + unit * Luby(run);
    plan.restarts = run;
    ok = expand(ctx, plan, start, 0, sp);
  }
  if (ok && ctx.given_up.empty()) {
    plan.status = PlanStatus::kSolved;
  } else {
    plan.status = ctx.timed_out ? PlanStatus::kTimeout : PlanStatus::kNoValidAction;
    if (!ok) sp.current = sp.deepest;
  }
  plan.steps = sp.current.steps;
  for (auto& p : sp.current.path) plan.scenes.push_back(p);
  for (size_t b : sp.current.chosen) plan.tree[b].chosen = true;
  Finish(plan, *plan.scenes.back());
}

}  // namespace

const char* SearchMethodName(SearchMethod m) {
  switch (m) {
    case SearchMethod::kGreedy:
      return "greedy";
    case SearchMethod::kDfs:
      return "dfs";
    case SearchMethod::kBestFirst:
      return "best-first";
    case SearchMethod::kRandom:
      return "random";
  }
  return "?";
}

std::optional<SearchMethod> SearchMethodFromName(const std::string& name) {
  for (SearchMethod m : {SearchMethod::kGreedy, SearchMethod::kDfs, SearchMethod::kBestFirst,
                         SearchMethod::kRandom}) {
    if (name == SearchMethodName(m)) return m;
  }
  return std::nullopt;
}

const char* PlanStatusName(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved:
      return "solved";
    case PlanStatus::kAlreadyPacked:
      return "already_packed";
    case PlanStatus::kNoValidAction:
      return "no_valid_action";
    case PlanStatus::kTimeout:
      return "timeout";
  }
  return "?";
}

bool Plan::imagined_success() const {
  if (scenes.empty() || !scenes.back()->OutsideObjects().empty()) return false;
  return std::all_of(steps.begin(), steps.end(), [](const PlanStep& s) { return s.valid; });
}

Plan RunPlanner(const ParsedScene& scene, const PoseDictionary* dictionary,
                const PlannerOptions& options) {
  const auto t0 = Clock::now();
  Plan plan;
  plan.method = SearchMethodName(options.method);
  plan.seed = options.seed;
  plan.dictionary = dictionary;
  plan.threshold_px = options.validity.ThresholdFor(scene.width());
  auto start = std::make_shared<ParsedScene>(scene);
  start->UpdateInsideBox();
  if (start->affordance.empty()) start->Recompose();
  plan.scenes.push_back(start);
  plan.objects_outside = Names(*start, start->OutsideObjects());
  Context ctx(dictionary, options);
  switch (options.method) {
    case SearchMethod::kGreedy:
      RunGreedy(ctx, plan);
      break;
    case SearchMethod::kDfs:
      RunBacktracking(ctx, plan, ExpandDfs);
      break;
    case SearchMethod::kBestFirst:
      RunBacktracking(ctx, plan, ExpandBestFirst);
      break;
    case SearchMethod::kRandom:
      RunRandom(ctx, plan);
      break;
  }
  plan.checks = ctx.checks;
  plan.nodes = ctx.nodes;
  plan.timing_ms.search = MsSince(t0);
  plan.timing_ms.total = plan.timing_ms.search;
  return plan;
}

Plan PlanView(const Observation& observation, const Perception& perception,
              const PoseDictionary* dictionary, const PlannerOptions& options) {
  const auto t0 = Clock::now();
  const ParsedScene scene = perception.Parse(observation);
  const double perception_ms = MsSince(t0);
  Plan plan = RunPlanner(scene, dictionary, options);
  plan.perception = perception.name();
  plan.completion = perception.completion();
  plan.timing_ms.perception = perception_ms;
  plan.timing_ms.total = MsSince(t0);
  return plan;
}

Eigen::Vector3d GraspPoint(const ParsedScene& scene, const Layer& l) {
  double depth = 0;
  const cv::Point2d p = GraspPixel(scene, l, &depth);
  return WorldAt(scene.camera, p, depth);
}

int ImaginedOutsideCount(const Plan& plan) {
  if (plan.scenes.empty()) return -1;
  return static_cast<int>(plan.scenes.back()->OutsideObjects().size());
}

int FirstInvalidStep(const Plan& plan, const PlannerOptions& options) {
  if (plan.scenes.empty()) return plan.steps.empty() ? -1 : 0;
  ParsedScene state = *plan.scenes.front();
  for (size_t k = 0; k < plan.steps.size(); ++k) {
    const PlanStep& st = plan.steps[k];
    Imagination im(state, plan.dictionary, options.validity, 0, 0);
    const Action a{st.object_id, st.imagined_rotate_deg, st.flip, st.place_px};
    if (!im.Check(a).valid()) return static_cast<int>(k);
    state = im.Apply(a);
  }
  return -1;
}

cv::Mat ImaginedInstance(const Plan& plan, size_t k) {
  if (k >= plan.scenes.size()) return {};
  return plan.scenes[k]->ComposeInstance();
}

std::map<std::string, cv::Mat> ImaginedMasks(const Plan& plan, size_t k) {
  std::map<std::string, cv::Mat> out;
  if (k >= plan.scenes.size()) return out;
  const ParsedScene& s = *plan.scenes[k];
  const cv::Rect image(0, 0, s.width(), s.height());
  for (const Layer& l : s.layers) {
    cv::Mat m = cv::Mat::zeros(s.height(), s.width(), CV_8UC1);
    const cv::Rect inter = l.bbox & image;
    if (inter.area() > 0) l.rendered.mask(inter - l.bbox.tl()).copyTo(m(inter));
    out[l.name] = m;
  }
  return out;
}

}  // namespace simip::planner
