#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>

#include "app/commands.h"
#include "core/errors.h"
#include "core/io.h"
#include "sim/assets/rest_poses.h"
#include "sim/spec/asset.h"

namespace simip::app {
namespace {

/// A box seen from above, in its own frame (x to the right, y up, as the default top camera
/// sees a box at yaw 0): walls and dividers in wood, each compartment with its number and
/// inner size, the frame's axes at the origin. 1 px = 1 mm plus a margin.
cv::Mat BoxPicture(const sim::AssetDef& a) {
  const int m = 40, s = 2;  // margin px, px per mm
  const int w = static_cast<int>(a.size.x() * 1e3) * s, h = static_cast<int>(a.size.y() * 1e3) * s;
  cv::Mat img(h + 2 * m + 30, w + 2 * m, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x_m, double y_m) {  // box frame → image (y up)
    return cv::Point(m + static_cast<int>(std::lround((x_m + a.size.x() / 2) * 1e3 * s)),
                     m + static_cast<int>(std::lround((a.size.y() / 2 - y_m) * 1e3 * s)));
  };
  cv::rectangle(img, px(-a.size.x() / 2, a.size.y() / 2), px(a.size.x() / 2, -a.size.y() / 2),
                cv::Scalar(120, 170, 205), cv::FILLED);
  for (const auto& c : a.compartments) {
    const cv::Point tl = px(c.min_m.x(), c.max_m.y()), br = px(c.max_m.x(), c.min_m.y());
    cv::rectangle(img, tl, br, cv::Scalar(200, 225, 240), cv::FILLED);
    const std::string num = c.name.substr(c.name.rfind('_') + 1);
    char size[32];
    std::snprintf(size, sizeof size, "%.0f x %.0f", (c.max_m.x() - c.min_m.x()) * 1e3,
                  (c.max_m.y() - c.min_m.y()) * 1e3);
    const cv::Point mid((tl.x + br.x) / 2, (tl.y + br.y) / 2);
    cv::putText(img, num, mid + cv::Point(-10, 4), cv::FONT_HERSHEY_SIMPLEX, 1.1,
                cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
    cv::putText(img, size, mid + cv::Point(-34, 30), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  const cv::Point o = px(0, 0);
  cv::arrowedLine(img, o, o + cv::Point(60, 0), cv::Scalar(0, 0, 200), 2, cv::LINE_AA, 0, 0.2);
  cv::arrowedLine(img, o, o + cv::Point(0, -60), cv::Scalar(0, 150, 0), 2, cv::LINE_AA, 0, 0.2);
  cv::putText(img, "x", o + cv::Point(64, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 200),
              1, cv::LINE_AA);
  cv::putText(img, "y", o + cv::Point(-4, -66), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 150, 0), 1, cv::LINE_AA);
  char title[160];
  std::snprintf(title, sizeof title,
                "%s: %.0f x %.0f mm, compartments numbered row by row from the -x/-y corner "
                "(inner sizes, mm)",
                a.name.c_str(), a.size.x() * 1e3, a.size.y() * 1e3);
  cv::putText(img, title, cv::Point(m, h + 2 * m + 12), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return img;
}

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
    case sim::ShapeKind::kMesh: {
      const sim::MeshModel& m = *a.mesh;
      const Eigen::Vector3d s = a.LocalBounds().sizes() * 1e3;
      std::string out = "mesh " + std::filesystem::path(m.visual.path).filename().string();
      std::snprintf(b, sizeof b, " %.0f x %.0f x %.0f mm, %zu triangles, %zu convex part%s (%s)",
                    s.x(), s.y(), s.z(), m.visual.triangles(), m.parts.size(),
                    m.parts.size() == 1 ? "" : "s", m.collision.c_str());
      out += b;
      if (m.container) {
        std::snprintf(b, sizeof b, ", cavity %.0f mm wide, %.0f mm deep", 2e3 * m.cavity_radius,
                      (m.cavity_rim - m.cavity_floor) * 1e3);
        out += b;
      }
      if (m.support) out += ", flat top to place on";
      return out;
    }
  }
  return b;
}

}  // namespace

int CheckAsset(const std::string& file) {
  const sim::AssetDef a = sim::LoadAsset(file);  // refuses what would break physics or labels
  std::printf("%s: %s, %s\n", a.name.c_str(), ClassName(a.cls), Shape(a).c_str());
  std::printf("mass %.3f kg\n", a.mass_kg);
  if (a.shape != sim::ShapeKind::kMesh) return 0;
  const sim::MeshModel& m = *a.mesh;
  const Eigen::Vector3d s = m.bounds.sizes() * 1e3;
  std::printf("size %.1f x %.1f x %.1f mm (file frame after the unit, scale %g)\n", s.x(), s.y(),
              s.z(), m.scale);
  std::printf("surface: %zu triangles, %zu vertices, %s (%zu open edges)\n", m.visual.triangles(),
              m.visual.vertices(), m.closed ? "watertight" : "open", m.open_edges);
  std::printf("volume %.1f cm3%s; centre of mass (%.1f, %.1f, %.1f) mm\n", m.volume_m3 * 1e6,
              m.closed ? "" : " (of the bounds: the surface is open)", m.com.x() * 1e3,
              m.com.y() * 1e3, m.com.z() * 1e3);
  const Eigen::Matrix3d I = m.inertia_per_kg * a.mass_kg;
  std::printf(
      "inertia about the centre of mass (kg m2): [%.3g %.3g %.3g; %.3g %.3g %.3g; %.3g "
      "%.3g %.3g]\n",
      I(0, 0), I(0, 1), I(0, 2), I(1, 0), I(1, 1), I(1, 2), I(2, 0), I(2, 1), I(2, 2));
  std::printf("collision: %s, %zu convex part%s\n", m.collision.c_str(), m.parts.size(),
              m.parts.size() == 1 ? "" : "s");
  std::printf("rests upright %.1f mm high%s\n", a.RestingHeight(false) * 1e3,
              a.has_vertical ? "; has a vertical pose" : "");
  for (const sim::RestPose& p : sim::FindRestPoses(m)) {
    std::printf("rest pose: %3.0f%% of 48 drops, tilted %5.1f deg from upright, %.1f mm high\n",
                100 * p.fraction, p.tilt_deg, p.height_m * 1e3);
  }
  if (m.container) {
    std::printf("container: cavity %.1f mm across, floor %.1f mm, rim %.1f mm (upright frame)\n",
                2e3 * m.cavity_radius, m.cavity_floor * 1e3, m.cavity_rim * 1e3);
  }
  for (const auto& w : m.visual.warnings) std::printf("warning: %s\n", w.c_str());
  return 0;
}

int RunAssets(const AssetsArgs& args) {
  if (!args.check.empty()) return CheckAsset(args.check);
  if (!args.import_file.empty()) {
    const sim::ImportResult r = sim::ImportAsset(args.import_file, args.import);
    for (const auto& n : r.notes) std::printf("%s\n", n.c_str());
    std::printf("wrote %s\n", r.asset_file.c_str());
    return CheckAsset(r.asset_file);
  }
  const auto& catalogue = Catalogue(args.common);
  if (args.json) {
    for (const auto& [name, a] : catalogue.all()) {
      Json j;
      j["name"] = name;
      j["class"] = ClassName(a.cls);
      j["mass_kg"] = a.mass_kg;
      j["file"] = a.file;
      j["shape"] = Shape(a);
      if (a.mesh) j["mesh"] = a.mesh->visual.path;
      std::printf("%s\n", j.dump().c_str());
    }
    return 0;
  }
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
    if (!args.picture.empty()) {
      WritePngAtomic(args.picture, BoxPicture(*a));
      std::printf("picture: %s\n", args.picture.c_str());
    }
  } else if (!args.picture.empty()) {
    throw InputError("--picture", 0, "", "only a box has a picture of its compartments");
  }
  return 0;
}

}  // namespace simip::app
