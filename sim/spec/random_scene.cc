#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {
namespace {

// Metres kept free along the table edge. The top camera sees ±0.512 × ±0.384 m at z = 0 but
// only (1 − h) of that at height h, so a 16 cm tall object must stay ~6 cm inside to be seen
// whole.
constexpr double kEdgeMargin = 0.065;
constexpr double kObjectGap = 0.015;  // gap between random footprints on the table
constexpr int kPlacementTries = 300;
constexpr double kBoxYawJitterDeg = 10.0;

// Rounded so that files are readable; every check runs on the rounded values.
double RoundTo(double v, double step) { return std::round(v / step) * step; }
double RoundM(double v) { return RoundTo(v, 1e-4); }
double RoundDeg(double v) { return RoundTo(v, 0.1); }

}  // namespace

std::vector<std::string> ParseObjectList(const std::string& list, const AssetCatalogue& catalogue) {
  std::vector<std::string> out;
  size_t at = 0;
  while (at <= list.size()) {
    const size_t end = std::min(list.find(',', at), list.size());
    std::string item = list.substr(at, end - at);
    at = end + 1;
    if (item.empty()) continue;
    int count = 1;
    if (const size_t star = item.find('*'); star != std::string::npos) {
      const std::string n = item.substr(star + 1);
      char* stop = nullptr;
      const long c = std::strtol(n.c_str(), &stop, 10);
      if (n.empty() || *stop != '\0' || c < 1 || c > 32) {
        throw InputError("--objects", 0, "", "\"" + item + "\": a count is 1 to 32 (jar*3)");
      }
      count = static_cast<int>(c);
      item = item.substr(0, star);
    }
    const AssetDef* a = catalogue.Find(item);
    if (!a)
      throw InputError("--objects", 0, "",
                       "unknown asset \"" + item + "\" (simip assets lists them)");
    if (a->is_box()) throw InputError("--objects", 0, "", "\"" + item + "\" is a box");
    for (int k = 0; k < count; ++k) out.push_back(item);
  }
  if (out.empty()) throw InputError("--objects", 0, "", "names no asset");
  return out;
}

SceneSpec RandomScene(uint64_t seed, const AssetCatalogue& catalogue,
                      const RandomSceneOptions& options) {
  Rng rng(seed);
  SceneSpec scene;
  scene.file = "random-scene:" + std::to_string(seed);
  scene.description = "random scene, seed " + std::to_string(seed);

  std::vector<std::string> boxes;
  for (const std::string& b : catalogue.BoxNames()) {
    if (!catalogue.Get(b).user) boxes.push_back(b);
  }
  std::string box_name = options.box_asset;
  if (box_name.empty()) {
    if (boxes.empty()) throw InputError("random-scene", 0, "box_asset", "no box in the catalogue");
    box_name = boxes[rng.Below(boxes.size())];
  }
  const AssetDef* box = catalogue.Find(box_name);
  if (!box || !box->is_box()) {
    throw InputError("random-scene", 0, "box_asset", "no box asset \"" + box_name + "\"");
  }
  scene.box.asset = box_name;
  scene.box.yaw_deg = RoundDeg(90.0 * static_cast<double>(rng.Below(4)) +
                               rng.Uniform(-kBoxYawJitterDeg, kBoxYawJitterDeg));
  {
    const Eigen::Vector2d h = FootprintOf(*box, 0, 0, scene.box.yaw_deg, false).AabbHalf();
    const double rx = std::max(0.0, kTableHalfX - h.x() - kEdgeMargin);
    const double ry = std::max(0.0, kTableHalfY - h.y() - kEdgeMargin);
    scene.box.x = RoundM(rng.Uniform(-rx, rx));
    scene.box.y = RoundM(rng.Uniform(-ry, ry));
  }
  std::vector<Footprint> on_table = {
      FootprintOf(*box, scene.box.x, scene.box.y, scene.box.yaw_deg, false)};

  std::vector<std::string> names;
  if (!options.objects.empty()) {
    names = options.objects;
    rng.Shuffle(names);
  } else {
    for (const std::string& n : catalogue.ObjectNames()) {
      const AssetDef& a = catalogue.Get(n);
      if (!a.user && !IsDistractor(a.cls)) names.push_back(n);  // (the bundled task objects)
    }
    rng.Shuffle(names);
    const int total = static_cast<int>(names.size());
    const int lo = std::clamp(options.min_objects, 0, total);
    const int hi = std::clamp(options.max_objects, lo, total);
    const int count = lo + static_cast<int>(rng.Below(static_cast<uint64_t>(hi - lo + 1)));
    names.resize(static_cast<size_t>(count));
  }
  // A repeated asset's instances are asset_1, asset_2, … in drawing order.
  std::map<std::string, int> copies, seen;
  for (const auto& n : names) ++copies[n];

  std::vector<bool> compartment_used(box->compartments.size(), false);
  std::vector<bool> container_used;  // per scene.objects entry

  for (const std::string& name : names) {
    const AssetDef& def = catalogue.Get(name);
    ObjectSpec o;
    o.name = copies[name] > 1 ? name + "_" + std::to_string(++seen[name]) : name;
    o.asset = name;
    o.vertical = def.has_vertical && rng.Chance(options.p_vertical);
    const bool want_box = rng.Chance(options.p_in_box);
    const bool want_stack = !want_box && rng.Chance(options.p_stacked);

    auto try_box = [&]() {
      std::vector<size_t> free;
      for (size_t c = 0; c < box->compartments.size(); ++c) {
        if (!compartment_used[c] && FitsInCompartment(def, o.vertical, box->compartments[c])) {
          free.push_back(c);
        }
      }
      if (free.empty()) return false;
      const size_t c = free[rng.Below(free.size())];
      compartment_used[c] = true;
      o.placed_xy = false;
      o.in = box_name + "/" + box->compartments[c].name;
      // Aligned with the compartment: along it if the footprint fits that way, else across.
      const Compartment& comp = box->compartments[c];
      const Eigen::Vector2d size =
          2.0 * def.FootprintHalfExtents(o.vertical) + Eigen::Vector2d::Constant(2 * kClearance);
      const Eigen::Vector2d room = comp.max_m - comp.min_m;
      const bool along = size.x() <= room.x() && size.y() <= room.y();
      o.yaw_deg = def.round() ? RoundDeg(rng.Uniform(-180, 180))
                              : RoundDeg(scene.box.yaw_deg + (along ? 0.0 : 90.0));
      return true;
    };
    auto try_stack = [&]() {
      std::vector<size_t> free;
      for (size_t j = 0; j < scene.objects.size(); ++j) {
        if (container_used[j]) continue;
        const AssetDef& c = catalogue.Get(scene.objects[j].asset);
        if (CanStack(def, c)) free.push_back(j);
      }
      if (free.empty()) return false;
      const size_t j = free[rng.Below(free.size())];
      container_used[j] = true;
      o.placed_xy = false;
      o.in = scene.objects[j].name;
      o.yaw_deg = RoundDeg(rng.Uniform(-180, 180));
      return true;
    };
    auto try_table = [&]() {
      for (int t = 0; t < kPlacementTries; ++t) {
        const double x = RoundM(rng.Uniform(-kTableHalfX, kTableHalfX));
        const double y = RoundM(rng.Uniform(-kTableHalfY, kTableHalfY));
        const double yaw = RoundDeg(rng.Uniform(-180, 180));
        const Footprint f = FootprintOf(def, x, y, yaw, o.vertical);
        Footprint shrunk = f;
        // Keep a margin to the table edge: test a slightly larger footprint.
        shrunk.radius += kEdgeMargin;
        shrunk.half += Eigen::Vector2d::Constant(kEdgeMargin);
        if (!FootprintOnTable(shrunk)) continue;
        const bool clear = std::all_of(on_table.begin(), on_table.end(), [&](const Footprint& g) {
          return FootprintsClear(f, g, kObjectGap);
        });
        if (!clear) continue;
        o.placed_xy = true;
        o.x = x;
        o.y = y;
        o.yaw_deg = yaw;
        on_table.push_back(f);
        return true;
      }
      return false;
    };

    bool placed = false;
    if (want_box) placed = try_box();
    if (!placed && want_stack) placed = try_stack();
    if (!placed) placed = try_table();
    // A crowded table: the object still joins the scene if it fits in the box or a container.
    if (!placed) placed = try_box() || try_stack();
    if (!placed) continue;
    scene.objects.push_back(std::move(o));
    container_used.push_back(false);
  }
  return scene;
}

}  // namespace simip::sim
