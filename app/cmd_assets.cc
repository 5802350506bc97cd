#include <algorithm>
#include <cstdio>
#include <string>

#include "app/commands.h"
#include "core/errors.h"
#include "sim/spec/asset.h"

namespace simip::app {
namespace {

/// Levenshtein distance, for "did you mean".
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t prev = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cur = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
      prev = cur;
    }
  }
  return row[b.size()];
}

std::string Shape(const sim::AssetDef& a) {
  char b[128];
  switch (a.shape) {
    case sim::ShapeKind::kBox:
      std::snprintf(b, sizeof b, "box %.0f x %.0f x %.0f mm%s", a.size.x() * 1e3, a.size.y() * 1e3,
                    a.size.z() * 1e3, a.has_vertical ? ", lies or stands" : "");
      break;
    case sim::ShapeKind::kCylinder:
      std::snprintf(b, sizeof b, "cylinder diameter %.0f mm, %.0f mm high", 2e3 * a.radius,
                    a.height * 1e3);
      break;
    case sim::ShapeKind::kSphere:
      std::snprintf(b, sizeof b, "sphere diameter %.0f mm", 2e3 * a.radius);
      break;
    case sim::ShapeKind::kTube:
      std::snprintf(b, sizeof b, "open tube diameter %.0f mm, %.0f mm high (inside %.0f mm)",
                    2e3 * a.radius, a.height * 1e3, 2e3 * a.inner_radius());
      break;
    case sim::ShapeKind::kCompartmentBox:
      std::snprintf(b, sizeof b, "compartment box %.0f x %.0f x %.0f mm, %zu compartments",
                    a.size.x() * 1e3, a.size.y() * 1e3, a.size.z() * 1e3, a.compartments.size());
      break;
  }
  return b;
}

}  // namespace

int RunAssets(const AssetsArgs& args) {
  const auto& catalogue = Catalogue(args.common);
  for (const auto& [name, a] : catalogue.all()) {
    std::printf("%-14s %-7s %s\n", name.c_str(), ClassName(a.cls), Shape(a).c_str());
  }
  return 0;
}

int RunDescribe(const DescribeArgs& args) {
  const auto& catalogue = Catalogue(args.common);
  const sim::AssetDef* a = catalogue.Find(args.asset);
  if (!a) {
    std::string best;
    size_t best_d = 1000;
    for (const auto& [name, def] : catalogue.all()) {
      const size_t d = EditDistance(args.asset, name);
      if (d < best_d) {
        best_d = d;
        best = name;
      }
    }
    throw InputError("ASSET", 0, "",
                     "unknown asset '" + args.asset + "'" +
                         (best_d <= 3 ? "; did you mean '" + best + "'?" : std::string()) +
                         " (simip assets lists them)");
  }
  std::printf("%s: %s, %s\n", a->name.c_str(), ClassName(a->cls), Shape(*a).c_str());
  if (a->is_box()) {
    std::printf(
        "walls %.0f mm, floor %.0f mm, dividers %.0f mm; compartments in the box frame "
        "(origin at the bottom centre, x along the long side), numbered row by row from "
        "the -x/-y corner:\n",
        a->wall * 1e3, a->bottom * 1e3, a->divider * 1e3);
    for (const auto& c : a->compartments) {
      std::printf("  %-14s %4.0f x %4.0f mm   x %+5.0f … %+5.0f mm, y %+5.0f … %+5.0f mm\n",
                  c.name.c_str(), (c.max_m.x() - c.min_m.x()) * 1e3,
                  (c.max_m.y() - c.min_m.y()) * 1e3, c.min_m.x() * 1e3, c.max_m.x() * 1e3,
                  c.min_m.y() * 1e3, c.max_m.y() * 1e3);
    }
  }
  return 0;
}

}  // namespace simip::app
