#include "sim/spec/distractors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace simip::sim {
namespace {

constexpr int kProcedural = 24;
constexpr double kDistractorGap = 0.02;
constexpr double kDistractorEdge = 0.04;
constexpr int kTries = 200;

/// The asset file of procedural distractor `k` (parsed as a user's would be).
std::string DistractorJson(int k) {
  Rng rng(Rng::Derive(0xD157AC7, static_cast<uint64_t>(k)));
  char name[32];
  std::snprintf(name, sizeof name, "distractor_%02d", k);
  const double r = rng.Uniform(0.15, 0.95), g = rng.Uniform(0.15, 0.95),
               b = rng.Uniform(0.15, 0.95);
  std::string shape;
  char buf[160];
  switch (k % 3) {
    case 0:
      std::snprintf(buf, sizeof buf, R"({"type": "box", "size_mm": [%.0f, %.0f, %.0f]})",
                    rng.Uniform(20, 90), rng.Uniform(20, 90), rng.Uniform(15, 60));
      break;
    case 1:
      std::snprintf(buf, sizeof buf,
                    R"({"type": "cylinder", "radius_mm": %.0f, "height_mm": %.0f})",
                    rng.Uniform(12, 40), rng.Uniform(30, 100));
      break;
    default:
      std::snprintf(buf, sizeof buf,
                    R"({"type": "cylinder", "radius_mm": %.0f, "height_mm": %.0f})",
                    rng.Uniform(25, 45), rng.Uniform(6, 15));
      break;
  }
  shape = buf;
  char color[96];
  std::snprintf(color, sizeof color, "[%.3f, %.3f, %.3f]", r, g, b);
  return std::string(R"({"format": "simip-asset/1", "name": ")") + name +
         R"(", "class": "distractor", "shape": )" + shape + R"(, "color": )" + color +
         R"(, "mass_kg": 0.1, "friction": 0.8, "rolling_friction": 0.01, "restitution": 0.05,
         "affordances": {"top": ["obstruct"], "side": ["obstruct"]}})";
}

}  // namespace

std::vector<AssetDef> ProceduralDistractors() {
  std::vector<AssetDef> out;
  for (int k = 0; k < kProcedural; ++k) {
    out.push_back(ParseAsset(DistractorJson(k), "(built-in distractor)"));
  }
  return out;
}

std::vector<std::string> DistractorPool(AssetCatalogue& catalogue) {
  for (AssetDef& a : ProceduralDistractors()) {
    if (!catalogue.Find(a.name)) catalogue.Add(std::move(a));
  }
  return DistractorNames(catalogue);
}

std::vector<std::string> DistractorNames(const AssetCatalogue& catalogue) {
  std::vector<std::string> names;
  for (const auto& [name, a] : catalogue.all()) {
    if (!a.is_box() && IsDistractor(a.cls)) names.push_back(name);
  }
  return names;
}

void AddDistractors(SceneSpec& scene, const AssetCatalogue& catalogue,
                    const std::vector<std::string>& pool, int count, Rng& rng) {
  if (pool.empty()) return;
  std::vector<Footprint> taken;
  taken.push_back(FootprintOf(catalogue.Get(scene.box.asset), scene.box.x, scene.box.y,
                              scene.box.yaw_deg, false));
  for (const ObjectSpec& o : scene.objects) {
    if (o.placed_xy) {
      taken.push_back(FootprintOf(catalogue.Get(o.asset), o.x, o.y, o.yaw_deg, o.vertical));
    }
  }
  int added = 0;
  for (int k = 0; k < count; ++k) {
    ObjectSpec o;
    o.asset = pool[rng.Below(pool.size())];
    o.name = "distractor_" + std::to_string(++added);
    const AssetDef& a = catalogue.Get(o.asset);
    bool placed = false;
    for (int t = 0; t < kTries && !placed; ++t) {
      o.x = std::round(rng.Uniform(-kTableHalfX, kTableHalfX) * 1e4) / 1e4;
      o.y = std::round(rng.Uniform(-kTableHalfY, kTableHalfY) * 1e4) / 1e4;
      o.yaw_deg = std::round(rng.Uniform(-180, 180) * 10) / 10;
      const Footprint f = FootprintOf(a, o.x, o.y, o.yaw_deg, false);
      Footprint grown = f;
      grown.radius += kDistractorEdge;
      grown.half += Eigen::Vector2d::Constant(kDistractorEdge);
      if (!FootprintOnTable(grown)) continue;
      placed = std::all_of(taken.begin(), taken.end(), [&](const Footprint& g) {
        return FootprintsClear(f, g, kDistractorGap);
      });
      if (placed) taken.push_back(f);
    }
    if (!placed) {
      --added;
      continue;
    }
    scene.objects.push_back(std::move(o));
  }
}

}  // namespace simip::sim
