#include "sim/spec/asset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "core/errors.h"
#include "core/json_doc.h"
#include "sim/assets/rest_poses.h"

namespace simip::sim {
namespace {

constexpr double kMm = 1e-3;
constexpr double kMinSizeMm = 1.0;
constexpr double kMaxSizeMm = 1000.0;
constexpr double kLayoutToleranceMm = 0.5;
constexpr int kMinCompartments = 4;
constexpr int kMaxCompartments = 6;

std::string FileStem(const std::string& file) {
  return std::filesystem::path(file).stem().string();
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string Mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f mm", v);
  return buf;
}

std::optional<uint8_t> ParseAffordanceList(JsonObjectReader& r, std::string_view key,
                                           bool required) {
  const JsonNode* list = r.Node(key, required, JsonNode::Type::kArray);
  if (!list) return std::nullopt;
  uint8_t bits = 0;
  for (size_t i = 0; i < list->items.size(); ++i) {
    const JsonNode& item = list->items[i];
    const std::string field = r.Field(key) + "[" + std::to_string(i) + "]";
    if (item.type != JsonNode::Type::kString) {
      r.problems().Add(r.file(), item.line, field, "expected a string");
      continue;
    }
    uint8_t bit = 0;
    if (item.string == "grasp") {
      bit = kGrasp;
    } else if (item.string == "place-on") {
      bit = kPlaceOn;
    } else if (item.string == "obstruct") {
      bit = kObstruct;
    } else if (item.string == "hole") {
      bit = kHole;
    } else {
      r.problems().Add(r.file(), item.line, field,
                       "unknown affordance \"" + item.string +
                           "\" (expected grasp, place-on, obstruct or hole)");
      continue;
    }
    if (bits & bit) {
      r.problems().Add(r.file(), item.line, field, "affordance \"" + item.string + "\" repeated");
    }
    bits |= bit;
  }
  return bits;
}

std::optional<Eigen::Vector3f> ParseColor(JsonObjectReader& r, std::string_view key,
                                          bool required) {
  auto c = r.Numbers(key, required, 3, 0.0, 1.0);
  if (!c) return std::nullopt;
  return Eigen::Vector3f(static_cast<float>((*c)[0]), static_cast<float>((*c)[1]),
                         static_cast<float>((*c)[2]));
}

// Reads a compartment_box layout; fills def.compartments (metres, box frame).
void ParseCompartmentLayout(JsonObjectReader& shape, AssetDef& def) {
  auto size = shape.Numbers("size_mm", true, 3, kMinSizeMm, kMaxSizeMm);
  auto wall = shape.Number("wall_mm", true, kMinSizeMm, kMaxSizeMm);
  auto floor = shape.Number("floor_mm", true, kMinSizeMm, kMaxSizeMm);
  auto divider = shape.Number("divider_mm", true, kMinSizeMm, kMaxSizeMm);
  const JsonNode* rows = shape.Node("rows", true, JsonNode::Type::kArray);

  struct Row {
    double depth = 0;
    std::vector<double> widths;
    int line = 0;
    std::string field;
    bool ok = false;
  };
  std::vector<Row> parsed;
  if (rows) {
    if (rows->items.empty()) shape.Problem("rows", "needs at least one row");
    for (size_t i = 0; i < rows->items.size(); ++i) {
      Row row;
      row.field = shape.Field("rows") + "[" + std::to_string(i) + "]";
      row.line = rows->items[i].line;
      JsonObjectReader rr(rows->items[i], shape.file(), row.field, shape.problems());
      auto depth = rr.Number("depth_mm", true, kMinSizeMm, kMaxSizeMm);
      const JsonNode* widths = rr.Node("widths_mm", true, JsonNode::Type::kArray);
      bool ok = rr.ok() && depth && widths;
      if (widths) {
        if (widths->items.empty()) rr.Problem("widths_mm", "needs at least one width");
        for (size_t k = 0; k < widths->items.size(); ++k) {
          const JsonNode& w = widths->items[k];
          const std::string wf = rr.Field("widths_mm") + "[" + std::to_string(k) + "]";
          if (w.type != JsonNode::Type::kNumber) {
            shape.problems().Add(shape.file(), w.line, wf, "expected a number");
            ok = false;
          } else if (!(w.number >= kMinSizeMm && w.number <= kMaxSizeMm)) {
            shape.problems().Add(shape.file(), w.line, wf, "width outside [1, 1000] mm");
            ok = false;
          } else {
            row.widths.push_back(w.number);
          }
        }
        if (widths->items.empty()) ok = false;
      }
      rr.Finish();
      if (depth) row.depth = *depth;
      row.ok = ok;
      parsed.push_back(std::move(row));
    }
  }
  if (!size || !wall || !floor || !divider) return;
  const double sx = (*size)[0], sy = (*size)[1], sz = (*size)[2];
  def.size = Eigen::Vector3d(sx, sy, sz) * kMm;
  def.height = sz * kMm;
  def.wall = *wall * kMm;
  def.bottom = *floor * kMm;
  def.divider = *divider * kMm;
  bool geometry_ok = true;
  if (2 * *wall >= sx || 2 * *wall >= sy) {
    shape.Problem("wall_mm", "walls leave no inside (2 x " + Mm(*wall) + " >= outer size)");
    geometry_ok = false;
  }
  if (*floor >= sz) {
    shape.Problem("floor_mm", "floor " + Mm(*floor) + " must be lower than the height " + Mm(sz));
    geometry_ok = false;
  }
  if (!rows || rows->items.empty()) return;
  bool rows_ok = std::all_of(parsed.begin(), parsed.end(), [](const Row& r) { return r.ok; });
  if (!rows_ok || !geometry_ok) return;

  const double inner_x = sx - 2 * *wall, inner_y = sy - 2 * *wall;
  double depth_sum = *divider * static_cast<double>(parsed.size() - 1);
  size_t count = 0;
  for (const Row& row : parsed) {
    depth_sum += row.depth;
    count += row.widths.size();
    double width_sum = *divider * static_cast<double>(row.widths.size() - 1);
    for (double w : row.widths) width_sum += w;
    if (std::abs(width_sum - inner_x) > kLayoutToleranceMm) {
      shape.problems().Add(shape.file(), row.line, row.field + ".widths_mm",
                           "widths plus dividers are " + Mm(width_sum) + " but the inside is " +
                               Mm(inner_x) + " wide");
      geometry_ok = false;
    }
  }
  if (std::abs(depth_sum - inner_y) > kLayoutToleranceMm) {
    shape.Problem("rows", "row depths plus dividers are " + Mm(depth_sum) + " but the inside is " +
                              Mm(inner_y) + " deep");
    geometry_ok = false;
  }
  if (count < static_cast<size_t>(kMinCompartments) ||
      count > static_cast<size_t>(kMaxCompartments)) {
    shape.Problem("rows", std::to_string(count) + " compartments; a box has 4 to 6");
    geometry_ok = false;
  }
  if (!geometry_ok) return;

  double y = -sy / 2 + *wall;
  int n = 0;
  for (const Row& row : parsed) {
    double x = -sx / 2 + *wall;
    for (double w : row.widths) {
      Compartment c;
      c.name = "compartment_" + std::to_string(++n);
      c.min_m = Eigen::Vector2d(x, y) * kMm;
      c.max_m = Eigen::Vector2d(x + w, y + row.depth) * kMm;
      def.compartments.push_back(std::move(c));
      x += w + *divider;
    }
    y += row.depth + *divider;
  }
}

constexpr double kMinMeshSizeM = 0.005;
constexpr double kMaxMeshSizeM = 1.5;

// `{"type": "mesh", "visual": FILE, "unit" | "scale", "collision", "up"}`; paths relative to
// the asset file. A problem of the mesh file is reported at the key that names it.
void ParseMeshShape(JsonObjectReader& s, AssetDef& def, bool& shape_ok) {
  namespace fs = std::filesystem;
  def.shape = ShapeKind::kMesh;
  const fs::path dir = fs::path(s.file()).parent_path();
  auto resolve = [&](const std::string& f) {
    fs::path p(f);
    return (p.is_relative() ? dir / p : p).lexically_normal().string();
  };
  MeshSpec spec;
  auto visual = s.String("visual", true);
  if (visual) spec.visual = resolve(*visual);
  const bool has_unit = s.Has("unit"), has_scale = s.Has("scale");
  if (has_unit && has_scale) s.Problem("scale", "give \"unit\" or \"scale\", not both");
  if (auto unit = s.String("unit", false)) {
    if (*unit == "m") {
      spec.scale = 1.0;
    } else if (*unit == "cm") {
      spec.scale = 0.01;
    } else if (*unit == "mm") {
      spec.scale = 0.001;
    } else {
      s.Problem("unit", "unknown unit \"" + *unit + "\" (expected m, cm or mm)");
    }
  }
  if (auto scale = s.Number("scale", false, 1e-6, 1e3)) spec.scale = *scale;
  if (!has_unit && !has_scale) s.Problem("unit", "missing: the mesh file's unit, m, cm or mm");
  if (auto up = s.String("up", false)) {
    if (*up == "y") {
      spec.up_y = true;
    } else if (*up != "z") {
      s.Problem("up", "expected \"z\" or \"y\", got \"" + *up + "\"");
    }
  }
  if (const JsonNode* origin = s.Node("origin", false, JsonNode::Type::kObject)) {
    JsonObjectReader o(*origin, s.file(), s.Field("origin"), s.problems());
    const auto xyz = o.Numbers("xyz", true, 3, -10.0, 10.0);
    const auto rpy = o.Numbers("rpy", true, 3, -10.0, 10.0);
    o.Finish();
    if (xyz && rpy) {
      spec.origin.translation() = Eigen::Vector3d((*xyz)[0], (*xyz)[1], (*xyz)[2]);
      spec.origin.linear() = (Eigen::AngleAxisd((*rpy)[2], Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd((*rpy)[1], Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd((*rpy)[0], Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
    }
  }
  spec.collision = "hull";
  if (auto c = s.String("collision", false)) {
    spec.collision = (*c == "hull" || *c == "decompose" || *c == "hacd") ? *c : resolve(*c);
  }
  if (!s.ok() || !visual) {
    shape_ok = false;
    return;
  }
  try {
    def.mesh = LoadMeshModel(spec);
  } catch (const InputError& e) {
    for (const auto& p : e.problems()) {
      s.Problem(p.field == "collision" ? "collision" : "visual",
                fs::path(p.file).filename().string() + ": " + p.what);
    }
    shape_ok = false;
    return;
  }
  const double size = def.mesh->bounds.sizes().maxCoeff();
  if (!(size >= kMinMeshSizeM && size <= kMaxMeshSizeM)) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the mesh is %.4g m across after its unit; objects are 5 mm to 1.5 m (is "
                  "\"unit\" right?)",
                  size);
    s.Problem(has_scale ? "scale" : "unit", buf);
    shape_ok = false;
  }
  if (def.mesh->volume_m3 < 1e-9) {
    s.Problem("visual", "degenerate mass: the surface encloses no volume");
    shape_ok = false;
  }
}

void ParseShape(JsonObjectReader& top, AssetDef& def, bool& shape_ok) {
  shape_ok = false;
  const JsonNode* node = top.Node("shape", true, JsonNode::Type::kObject);
  if (!node) return;
  JsonObjectReader s(*node, top.file(), "shape", top.problems());
  auto type = s.String("type", true);
  if (!type) {
    s.Finish();
    return;
  }
  shape_ok = true;
  auto need = [&](std::string_view key) {
    auto v = s.Number(key, true, kMinSizeMm, kMaxSizeMm);
    if (!v) shape_ok = false;
    return v.value_or(0.0);
  };
  if (*type == "box") {
    def.shape = ShapeKind::kBox;
    auto size = s.Numbers("size_mm", true, 3, kMinSizeMm, kMaxSizeMm);
    if (size) {
      def.size = Eigen::Vector3d((*size)[0], (*size)[1], (*size)[2]) * kMm;
    } else {
      shape_ok = false;
    }
  } else if (*type == "cylinder") {
    def.shape = ShapeKind::kCylinder;
    def.radius = need("radius_mm") * kMm;
    def.height = need("height_mm") * kMm;
  } else if (*type == "sphere") {
    def.shape = ShapeKind::kSphere;
    def.radius = need("radius_mm") * kMm;
  } else if (*type == "tube") {
    def.shape = ShapeKind::kTube;
    const double r = need("radius_mm"), h = need("height_mm");
    const double w = need("wall_mm"), b = need("bottom_mm");
    def.radius = r * kMm;
    def.height = h * kMm;
    def.wall = w * kMm;
    def.bottom = b * kMm;
    if (shape_ok && w >= r) {
      s.Problem("wall_mm", "wall " + Mm(w) + " must be thinner than the radius " + Mm(r));
      shape_ok = false;
    }
    if (shape_ok && b >= h) {
      s.Problem("bottom_mm", "bottom " + Mm(b) + " must be lower than the height " + Mm(h));
      shape_ok = false;
    }
  } else if (*type == "mesh") {
    ParseMeshShape(s, def, shape_ok);
  } else if (*type == "compartment_box") {
    def.shape = ShapeKind::kCompartmentBox;
    const size_t before = def.compartments.size();
    ParseCompartmentLayout(s, def);
    shape_ok = def.compartments.size() > before;
  } else {
    s.Problem("type", "unknown shape \"" + *type +
                          "\" (expected box, cylinder, sphere, tube, mesh or compartment_box)");
    shape_ok = false;
  }
  s.Finish();
  if (!s.ok()) shape_ok = false;
}

// Table I from geometry: grasp and obstruct outside, a hole where a cavity opens upward, and
// place-on on a level face wide enough to stand on.
SurfaceAffordances AutoAffordances(const MeshModel& m) {
  SurfaceAffordances a;
  a.side = kGrasp | kObstruct;
  a.top = m.support ? kGrasp | kPlaceOn : kGrasp | kObstruct;
  a.inside = m.container ? kHole : 0;
  return a;
}

// `"poses": "auto"` on a mesh: its vertical pose is the most frequent way it comes to rest on
// its side (tilted 30° to 150° from upright) when dropped (FindRestPoses).
void AutoPoses(JsonObjectReader& top, AssetDef& def) {
  if (def.shape != ShapeKind::kMesh) {
    top.Problem("poses", "\"auto\" is for meshes (rest poses found by dropping them)");
    return;
  }
  if (!def.mesh) return;
  for (const RestPose& p : FindRestPoses(*def.mesh)) {
    if (p.tilt_deg > 30.0 && p.tilt_deg < 150.0) {
      def.has_vertical = true;
      def.R_vertical = p.R * def.mesh->R_up.transpose();
      return;
    }
  }
}

void ParsePoses(const JsonNode& root, JsonObjectReader& top, AssetDef& def, bool shape_ok) {
  if (const JsonNode* any = root.Find("poses"); any && any->type == JsonNode::Type::kString) {
    const auto v = top.String("poses", false);
    if (v && *v != "auto") {
      top.Problem("poses",
                  "expected \"auto\" or {\"vertical\": {\"axis\": ..., \"angle_deg\": ...}}");
    } else if (v && shape_ok) {
      AutoPoses(top, def);
    }
    return;
  }
  const JsonNode* node = top.Node("poses", false, JsonNode::Type::kObject);
  if (!node) return;
  JsonObjectReader poses(*node, top.file(), "poses", top.problems());
  const JsonNode* v = poses.Node("vertical", true, JsonNode::Type::kObject);
  if (v) {
    JsonObjectReader vr(*v, top.file(), "poses.vertical", top.problems());
    auto axis = vr.String("axis", true);
    auto angle = vr.Number("angle_deg", true, -360, 360);
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    if (axis) {
      if (*axis == "x") {
        a = Eigen::Vector3d::UnitX();
      } else if (*axis == "y") {
        a = Eigen::Vector3d::UnitY();
      } else {
        vr.Problem("axis", "expected \"x\" or \"y\", got \"" + *axis + "\"");
      }
    }
    vr.Finish();
    if (shape_ok && def.shape != ShapeKind::kBox && def.shape != ShapeKind::kMesh) {
      top.Problem("poses", "only box shapes (cuboids) and meshes have a vertical pose");
    } else if (vr.ok() && a != Eigen::Vector3d::Zero()) {
      def.has_vertical = true;
      def.R_vertical = Eigen::AngleAxisd(*angle * std::numbers::pi / 180.0, a).toRotationMatrix();
    }
  }
  poses.Finish();
}

}  // namespace

Eigen::AlignedBox3d AssetDef::LocalBounds() const {
  switch (shape) {
    case ShapeKind::kBox:
    case ShapeKind::kCompartmentBox:
      return Eigen::AlignedBox3d(Eigen::Vector3d(-size.x() / 2, -size.y() / 2, 0),
                                 Eigen::Vector3d(size.x() / 2, size.y() / 2, size.z()));
    case ShapeKind::kCylinder:
    case ShapeKind::kTube:
      return Eigen::AlignedBox3d(Eigen::Vector3d(-radius, -radius, 0),
                                 Eigen::Vector3d(radius, radius, height));
    case ShapeKind::kSphere:
      return Eigen::AlignedBox3d(Eigen::Vector3d(-radius, -radius, 0),
                                 Eigen::Vector3d(radius, radius, 2 * radius));
    case ShapeKind::kMesh:
      return mesh ? mesh->bounds
                  : Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  }
  return {};
}

double AssetDef::inner_radius() const {
  if (shape == ShapeKind::kTube) return radius - wall;
  if (is_container()) return mesh->cavity_radius;
  return 0.0;
}

Eigen::Isometry3d AssetDef::X_OC() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (shape != ShapeKind::kMesh || !mesh) return X;
  X.linear() = mesh->R_up.transpose();
  X.translation() =
      mesh->R_up.transpose() * Eigen::Vector3d(mesh->cavity_centre.x(), mesh->cavity_centre.y(), 0);
  return X;
}

double AssetDef::cavity_floor() const {
  return shape == ShapeKind::kMesh && mesh ? mesh->cavity_floor : bottom;
}

double AssetDef::cavity_rim() const {
  return shape == ShapeKind::kMesh && mesh ? mesh->cavity_rim : height;
}

std::vector<Eigen::Vector3d> AssetDef::CollisionHullPoints() const {
  if (shape == ShapeKind::kMesh && mesh) return mesh->hull_points;
  std::vector<Eigen::Vector3d> out;
  const Eigen::AlignedBox3d b = LocalBounds();
  for (int i = 0; i < 8; ++i)
    out.push_back(b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
  return out;
}

namespace {

// Bounds of the shape after rotation R (about O), as an axis-aligned box.
Eigen::AlignedBox3d RotatedBounds(const AssetDef& a, const Eigen::Matrix3d& R) {
  if (a.shape == ShapeKind::kMesh && a.mesh) {
    Eigen::AlignedBox3d out;
    for (const auto& p : a.mesh->hull_points) out.extend(R * p);
    return out;
  }
  const Eigen::AlignedBox3d b = a.LocalBounds();
  if (a.round() && R.isIdentity()) return b;
  Eigen::AlignedBox3d out;
  for (int i = 0; i < 8; ++i) {
    out.extend(R * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
  }
  return out;
}

// The pose's rotation of O: a mesh is first stood upright (its file's up to +z).
Eigen::Matrix3d PoseRotation(const AssetDef& a, bool vertical) {
  const Eigen::Matrix3d up =
      a.shape == ShapeKind::kMesh && a.mesh ? a.mesh->R_up : Eigen::Matrix3d::Identity();
  return (vertical && a.has_vertical ? a.R_vertical : Eigen::Matrix3d::Identity()) * up;
}

}  // namespace

Eigen::Vector2d AssetDef::FootprintHalfExtents(bool vertical) const {
  const Eigen::AlignedBox3d b = RotatedBounds(*this, PoseRotation(*this, vertical));
  return (b.sizes() / 2).head<2>();
}

double AssetDef::FootprintRadius(bool vertical) const {
  if (round() && !(vertical && has_vertical)) return radius;
  return FootprintHalfExtents(vertical).norm();
}

double AssetDef::RestingHeight(bool vertical) const {
  return RotatedBounds(*this, PoseRotation(*this, vertical)).sizes().z();
}

Eigen::Isometry3d AssetDef::PoseOffset(bool vertical) const {
  const Eigen::Matrix3d R = PoseRotation(*this, vertical);
  const Eigen::AlignedBox3d b = RotatedBounds(*this, R);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  const Eigen::Vector3d c = b.center();
  X.translation() = Eigen::Vector3d(-c.x(), -c.y(), -b.min().z());
  return X;
}

const Compartment* AssetDef::FindCompartment(const std::string& compartment_name) const {
  for (const auto& c : compartments) {
    if (c.name == compartment_name) return &c;
  }
  return nullptr;
}

namespace {

AssetDef AssetFromJson(const JsonNode& root, const std::string& file) {
  ProblemList problems;
  JsonObjectReader r(root, file, "", problems);
  AssetDef def;
  def.file = file;
  if (!r.ok()) problems.ThrowIfAny();

  if (auto format = r.String("format", true); format && *format != "simip-asset/1") {
    r.Problem("format", "expected \"simip-asset/1\", got \"" + *format + "\"");
  }
  if (auto name = r.String("name", true)) {
    def.name = *name;
    if (name->empty()) {
      r.Problem("name", "must not be empty");
    } else if (EndsWith(file, ".json") && *name != FileStem(file)) {
      r.Problem("name", "\"" + *name + "\" must equal the file name \"" + FileStem(file) + "\"");
    }
  }
  auto cls_name = r.String("class", true);
  if (cls_name) {
    // A built-in class, or a class of the user's own ("mug"): classes are data.
    try {
      def.cls = RegisterClass(*cls_name);
    } catch (const InputError& e) {
      r.Problem("class", e.problems().front().what);
    }
  }
  bool shape_ok = false;
  ParseShape(r, def, shape_ok);
  if (shape_ok && def.cls != ObjectClass::kNone) {
    const bool box_class = def.cls == ObjectClass::kBox;
    if (box_class != def.is_box()) {
      r.Problem("class", box_class ? "class \"box\" needs shape type \"compartment_box\""
                                   : "shape \"compartment_box\" needs class \"box\"");
    }
  }
  const bool is_mesh = def.shape == ShapeKind::kMesh;
  if (is_mesh) def.color = Eigen::Vector3f::Constant(0.6f);
  if (auto c = ParseColor(r, "color", !is_mesh)) def.color = *c;
  def.inside_color = def.color;
  if (auto c = ParseColor(r, "inside_color", false)) def.inside_color = *c;
  if (auto m = r.Number("mass_kg", true, 0.001, 50)) def.mass_kg = *m;
  if (auto f = r.Number("friction", true, 0, 5)) def.friction = *f;
  if (auto f = r.Number("rolling_friction", false, 0, 5)) def.rolling_friction = *f;
  if (auto e = r.Number("restitution", false, 0, 1)) def.restitution = *e;

  // A mesh's affordances are "auto" (from its geometry) unless listed.
  const JsonNode* aff_any = root.Find("affordances");
  const bool auto_aff = is_mesh && (!aff_any || aff_any->type == JsonNode::Type::kString);
  if (auto_aff) {
    if (aff_any) {
      if (auto v = r.String("affordances", false); v && *v != "auto") {
        r.Problem("affordances", "expected \"auto\" or lists {\"top\": [...], \"side\": [...]}");
      }
    }
    if (def.mesh) def.affordances = AutoAffordances(*def.mesh);
  }
  if (const JsonNode* aff =
          auto_aff ? nullptr : r.Node("affordances", true, JsonNode::Type::kObject)) {
    JsonObjectReader ar(*aff, file, "affordances", problems);
    def.affordances.top = ParseAffordanceList(ar, "top", true).value_or(0);
    def.affordances.side = ParseAffordanceList(ar, "side", true).value_or(0);
    def.affordances.inside = ParseAffordanceList(ar, "inside", false).value_or(0);
    ar.Finish();
  }
  ParsePoses(root, r, def, shape_ok);
  r.Finish();
  problems.ThrowIfAny();
  return def;
}

}  // namespace

AssetDef ParseAsset(const std::string& text, const std::string& file) {
  return AssetFromJson(ParseJson(text, file), file);
}

AssetDef LoadAsset(const std::string& path) { return AssetFromJson(LoadJsonFile(path), path); }

void AssetCatalogue::Add(AssetDef def) {
  std::string key = def.name;
  assets_.insert_or_assign(std::move(key), std::move(def));
}

const AssetDef* AssetCatalogue::Find(const std::string& name) const {
  auto it = assets_.find(name);
  return it == assets_.end() ? nullptr : &it->second;
}

const AssetDef& AssetCatalogue::Get(const std::string& name) const {
  const AssetDef* a = Find(name);
  if (!a) throw std::out_of_range("no asset named \"" + name + "\"");
  return *a;
}

std::vector<std::string> AssetCatalogue::ObjectNames() const {
  std::vector<std::string> out;
  for (const auto& [name, def] : assets_) {
    if (!def.is_box()) out.push_back(name);
  }
  return out;
}

std::vector<std::string> AssetCatalogue::BoxNames() const {
  std::vector<std::string> out;
  for (const auto& [name, def] : assets_) {
    if (def.is_box()) out.push_back(name);
  }
  return out;
}

AssetCatalogue AssetCatalogue::LoadDir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir, 0, "", "no such asset folder");
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "", "is not a folder");
  std::vector<std::string> files;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() == ".json") files.push_back(it->path().string());
  }
  if (ec) throw InputError(dir, 0, "", "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(dir, 0, "", "no *.json asset files");

  AssetCatalogue cat;
  std::vector<InputProblem> problems;
  for (const auto& f : files) {
    try {
      cat.Add(LoadAsset(f));
    } catch (const InputError& e) {
      problems.insert(problems.end(), e.problems().begin(), e.problems().end());
    }
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return cat;
}

std::string AssetCatalogue::BuiltinDir() { return std::string(SIMIP_SOURCE_DIR) + "/assets"; }

std::vector<std::string> AssetCatalogue::Dirs(const std::string& user_dirs) {
  std::vector<std::string> dirs = {BuiltinDir()};
  // One folder named two ways (a scene's "../../assets/examples" and --assets) is read once.
  auto same = [](const std::string& a, const std::string& b) {
    std::error_code ec;
    const auto ca = std::filesystem::weakly_canonical(a, ec);
    const auto cb = std::filesystem::weakly_canonical(b, ec);
    return a == b || (!ca.empty() && ca == cb);
  };
  auto add = [&](const std::string& list) {
    size_t at = 0;
    while (at <= list.size()) {
      const size_t end = std::min(list.find(':', at), list.size());
      const std::string d = list.substr(at, end - at);
      at = end + 1;
      if (d.empty()) continue;
      if (std::none_of(dirs.begin(), dirs.end(), [&](const std::string& x) { return same(x, d); }))
        dirs.push_back(d);
    }
  };
  if (const char* env = std::getenv("SIMIP_ASSETS"); env && *env) add(env);
  add(user_dirs);
  return dirs;
}

AssetCatalogue AssetCatalogue::WithUserDirs(const std::string& user_dirs) {
  const std::vector<std::string> dirs = Dirs(user_dirs);
  AssetCatalogue cat = LoadDir(dirs[0]);
  std::vector<InputProblem> problems;
  for (size_t i = 1; i < dirs.size(); ++i) {
    try {
      const AssetCatalogue more = LoadDir(dirs[i]);
      for (const auto& [name, def] : more.all()) {
        if (const AssetDef* taken = cat.Find(name)) {
          problems.push_back(
              {def.file, 1, "name",
               "\"" + name + "\" is taken by " + taken->file +
                   (i == 1 && dirs[0] == BuiltinDir() && taken->file.rfind(BuiltinDir(), 0) == 0
                        ? " (a built-in asset); choose another name"
                        : "; choose another name")});
          continue;
        }
        AssetDef mine = def;
        mine.user = true;
        cat.Add(std::move(mine));
      }
    } catch (const InputError& e) {
      problems.insert(problems.end(), e.problems().begin(), e.problems().end());
    }
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return cat;
}

const AssetCatalogue& AssetCatalogue::Default() {
  static const AssetCatalogue kDefault = WithUserDirs("");
  return kDefault;
}

}  // namespace simip::sim
