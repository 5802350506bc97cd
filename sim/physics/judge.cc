#include "sim/physics/judge.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace simip::sim {
namespace {

constexpr int kRimPoints = 24;

double RadToDeg(double r) { return r * 180.0 / std::numbers::pi; }

/// Points of the object's true shape that bound it: the corners of a cuboid, the two rims of
/// a cylinder or tube, the horizontal great circle and the lowest point of a sphere (world).
std::vector<Eigen::Vector3d> HullPoints(const AssetDef& a, const Eigen::Isometry3d& X_WO) {
  std::vector<Eigen::Vector3d> pts;
  switch (a.shape) {
    case ShapeKind::kBox:
    case ShapeKind::kCompartmentBox: {
      const Eigen::AlignedBox3d b = a.LocalBounds();
      for (int i = 0; i < 8; ++i)
        pts.push_back(X_WO * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
      break;
    }
    case ShapeKind::kCylinder:
    case ShapeKind::kTube:
      for (int i = 0; i < kRimPoints; ++i) {
        const double t = 2 * std::numbers::pi * i / kRimPoints;
        const double x = a.radius * std::cos(t), y = a.radius * std::sin(t);
        pts.push_back(X_WO * Eigen::Vector3d(x, y, 0));
        pts.push_back(X_WO * Eigen::Vector3d(x, y, a.height));
      }
      break;
    case ShapeKind::kMesh:
      for (const auto& p : a.CollisionHullPoints()) pts.push_back(X_WO * p);
      break;
    case ShapeKind::kSphere: {
      const Eigen::Vector3d c = X_WO * Eigen::Vector3d(0, 0, a.radius);
      for (int i = 0; i < kRimPoints; ++i) {
        const double t = 2 * std::numbers::pi * i / kRimPoints;
        pts.push_back(c + a.radius * Eigen::Vector3d(std::cos(t), std::sin(t), 0));
      }
      pts.push_back(c - Eigen::Vector3d(0, 0, a.radius));
      break;
    }
  }
  return pts;
}

/// Tilt of the pose's up axis from world z, in degrees, for the given pose. A solid cuboid is
/// the same shape turned over: resting on either face of a pose, it is in that pose (a gripper's
/// roll stands it on whichever end it turns down). Containers keep their sign: upside down is
/// tipped.
double TiltDeg(const AssetDef& a, const Eigen::Isometry3d& X_WO, bool vertical) {
  if (a.shape == ShapeKind::kSphere) return 0.0;
  const Eigen::Matrix3d R_pose = a.PoseOffset(vertical).linear();
  double up = (X_WO.linear() * R_pose.transpose()).col(2).z();
  if (a.shape == ShapeKind::kBox) up = std::abs(up);
  return RadToDeg(std::acos(std::clamp(up, -1.0, 1.0)));
}

/// Index of the compartment whose inner floor rectangle holds (x, y) of the box frame, or -1.
int CompartmentAt(const AssetDef& box, double x, double y, double grow = 0.0) {
  for (size_t i = 0; i < box.compartments.size(); ++i) {
    const Compartment& c = box.compartments[i];
    if (x > c.min_m.x() - grow && x < c.max_m.x() + grow && y > c.min_m.y() - grow &&
        y < c.max_m.y() + grow)
      return static_cast<int>(i);
  }
  return -1;
}

bool InsideOuter(const AssetDef& box, const Eigen::Vector3d& p_B) {
  return std::abs(p_B.x()) < box.size.x() / 2 && std::abs(p_B.y()) < box.size.y() / 2;
}

bool OverInnerArea(const AssetDef& box, const Eigen::Vector3d& p_B) {
  return std::abs(p_B.x()) < box.size.x() / 2 - box.wall &&
         std::abs(p_B.y()) < box.size.y() / 2 - box.wall;
}

}  // namespace

const ObjectVerdict* SceneVerdict::Find(int body) const {
  for (const auto& o : objects) {
    if (o.body == body) return &o;
  }
  return nullptr;
}

SceneVerdict JudgeScene(const std::vector<BodyState>& states, const AssetCatalogue& catalogue,
                        const std::map<int, bool>& expected_vertical, const JudgeOptions& opt) {
  SceneVerdict out;
  const BodyState* box = nullptr;
  for (const auto& s : states) {
    if (s.is_box) box = &s;
  }
  const AssetDef* box_asset = box ? &catalogue.Get(box->asset) : nullptr;
  const Eigen::Isometry3d X_BW = box ? box->X_WO.inverse() : Eigen::Isometry3d::Identity();

  // First pass: where each object is, independently of the others' verdicts.
  std::vector<int> container_of(states.size(), -1);
  for (size_t i = 0; i < states.size(); ++i) {
    const BodyState& s = states[i];
    if (s.is_box || IsDistractor(s.cls)) continue;  // (distractors are not the task's)
    const AssetDef& a = catalogue.Get(s.asset);
    ObjectVerdict v;
    v.body = static_cast<int>(i);
    v.name = s.name;
    v.asset = s.asset;
    v.at_rest = s.lin_speed < opt.rest_lin_speed && s.ang_speed < opt.rest_ang_speed;
    const double tilt_h = TiltDeg(a, s.X_WO, false);
    const double tilt_v = a.has_vertical ? TiltDeg(a, s.X_WO, true) : 180.0;
    v.vertical = a.has_vertical && tilt_v < tilt_h;
    v.tilt_deg = v.vertical ? tilt_v : tilt_h;
    const auto ev = expected_vertical.find(v.body);
    v.expected_vertical = ev == expected_vertical.end() ? v.vertical : ev->second;
    v.in_box_lenient = s.inside_box;

    const std::vector<Eigen::Vector3d> pts = HullPoints(a, s.X_WO);
    const Eigen::Vector3d c_W = s.X_WO * a.LocalBounds().center();
    if (!s.on_table) {
      v.kind = "off_table";
    } else {
      // Inside a container: every hull point within the inner radius of its axis, the lowest
      // point on or above its floor and below its rim; the innermost container wins.
      double best_r = 1e9;
      for (size_t t = 0; t < states.size(); ++t) {
        if (t == i || states[t].is_box || IsDistractor(states[t].cls)) continue;
        const AssetDef& ta = catalogue.Get(states[t].asset);
        if (!ta.is_container() || ta.inner_radius() >= best_r) continue;
        if (TiltDeg(ta, states[t].X_WO, false) > 25.0) continue;  // tipped: holds nothing
        const Eigen::Isometry3d X_TW = (states[t].X_WO * ta.X_OC()).inverse();
        double r_max = 0, z_min = 1e9;
        for (const auto& p : pts) {
          const Eigen::Vector3d p_T = X_TW * p;
          r_max = std::max(r_max, std::hypot(p_T.x(), p_T.y()));
          z_min = std::min(z_min, p_T.z());
        }
        if (r_max <= ta.inner_radius() + opt.wall_tolerance_m &&
            z_min > ta.cavity_floor() - 0.004 && z_min < ta.cavity_rim()) {
          best_r = ta.inner_radius();
          container_of[i] = static_cast<int>(t);
          v.kind = "container";
          v.where = states[t].name;
        }
      }
    }
    if (v.kind.empty() && box) {
      std::vector<Eigen::Vector3d> pb;
      double z_min = 1e9;
      bool any_over = false;
      for (const auto& p : pts) {
        pb.push_back(X_BW * p);
        z_min = std::min(z_min, pb.back().z());
        any_over |= InsideOuter(*box_asset, pb.back());
      }
      const Eigen::Vector3d c_B = X_BW * c_W;
      if (any_over) {
        const int comp = CompartmentAt(*box_asset, c_B.x(), c_B.y());
        bool all_in = comp >= 0;
        for (const auto& p : pb) {
          all_in &= CompartmentAt(*box_asset, p.x(), p.y(), opt.wall_tolerance_m) == comp;
        }
        const double floor_z = box_asset->bottom;
        const double rim_z = box_asset->size.z();
        if (all_in && z_min < floor_z + opt.floor_band_m) {
          v.kind = "compartment";
          v.where = box->name + "/" + box_asset->compartments[static_cast<size_t>(comp)].name;
        } else if (all_in) {
          v.kind = "on_object";  // above the floor of one compartment: on something in it
        } else if (z_min > rim_z - 0.015) {
          v.kind = !OverInnerArea(*box_asset, c_B) ? "on_rim"
                   : comp < 0                      ? "on_divider"
                                                   : "straddling";
        } else {
          v.kind = "straddling";
        }
      }
    }
    if (v.kind.empty()) {
      double z_min = 1e9;
      for (const auto& p : pts) z_min = std::min(z_min, p.z());
      v.kind = z_min < 0.005 ? "table" : "on_object";
      if (v.kind == "table") v.where = "table";
    }
    out.objects.push_back(std::move(v));
  }

  // Second pass: packed, following containers (a chain ends in a compartment).
  auto verdict_of = [&](int body) -> ObjectVerdict* {
    for (auto& o : out.objects) {
      if (o.body == body) return &o;
    }
    return nullptr;
  };
  for (auto& v : out.objects) {
    if (v.kind == "off_table") {
      v.why = "off_table";
      out.nothing_off_table = false;
    } else if (!v.at_rest) {
      v.why = "moving";
    } else if (v.tilt_deg > opt.max_tilt_deg) {
      v.why = "tipped";
    } else if (v.vertical != v.expected_vertical) {
      v.why = "pose";
    } else if (v.kind == "compartment") {
      v.why = "";
    } else if (v.kind == "container") {
      v.why = "container_not_packed";  // decided below
    } else if (v.kind == "table") {
      v.why = "outside";
    } else {
      v.why = v.kind;
    }
  }
  // Containers: packed when the chain of containers ends packed (at most a few levels).
  for (size_t pass = 0; pass < states.size(); ++pass) {
    bool changed = false;
    for (auto& v : out.objects) {
      if (v.why != "container_not_packed") continue;
      const ObjectVerdict* c = verdict_of(container_of[static_cast<size_t>(v.body)]);
      if (c && c->why.empty()) {
        v.why.clear();
        changed = true;
      }
    }
    if (!changed) break;
  }
  out.in_box_lenient = true;
  for (auto& v : out.objects) {
    v.packed = v.why.empty();
    out.packed += v.packed;
    out.in_box_lenient &= v.in_box_lenient && v.kind != "off_table";
  }
  out.all_packed = out.packed == static_cast<int>(out.objects.size()) && out.nothing_off_table;
  return out;
}

PlaceUnder PlaceUnderPoint(const World& world, double x, double y, const std::vector<int>& ignore) {
  PlaceUnder out;
  const RayHit hit = world.RayDown(x, y, ignore);
  if (!hit.hit()) {
    out.kind = "off_table";
    return out;
  }
  if (hit.table) {
    out.kind = "table";
    out.where = "table";
    return out;
  }
  out.body = hit.body;
  const AssetDef& a = world.asset(hit.body);
  const Eigen::Isometry3d X_W = world.Pose(hit.body);
  const Eigen::Vector3d p = X_W.inverse() * hit.p_W;
  if (a.is_box()) {
    const int comp = CompartmentAt(a, p.x(), p.y());
    if (comp >= 0 && p.z() < a.size.z() - 0.01) {
      out.kind = "compartment";
      out.where = world.box_name() + "/" + a.compartments[static_cast<size_t>(comp)].name;
    } else {
      out.kind = OverInnerArea(a, p) ? "on_divider" : "on_rim";
    }
    return out;
  }
  std::vector<BodyState> states = world.State();
  const Eigen::Vector3d p_C = a.X_OC().inverse() * p;
  if (a.is_container() && std::hypot(p_C.x(), p_C.y()) < a.inner_radius()) {
    out.kind = "container";
    out.where = states.at(static_cast<size_t>(hit.body)).name;
  } else {
    out.kind = "on_object";
  }
  return out;
}

std::vector<BodyState> StatesFromRecord(std::vector<BodyState> states,
                                        const AssetCatalogue& catalogue) {
  for (auto& s : states) {
    const AssetDef& a = catalogue.Get(s.asset);
    s.cls = a.cls;
    s.is_box = a.is_box();
  }
  ClassifyContainment(states, catalogue);
  return states;
}

}  // namespace simip::sim
