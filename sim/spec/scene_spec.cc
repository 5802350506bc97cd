#include "sim/spec/scene_spec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <numbers>
#include <set>

#include "core/errors.h"
#include "core/json_doc.h"
#include "sim/spec/in_chain.h"

namespace simip::sim {
namespace {

constexpr double kMaxCoordinate = 10.0;  // metres; anything larger is a typo, not a table
constexpr double kMaxYawDeg = 3600.0;
constexpr int kMaxSteps = 100000;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kStackHeightSlack = 0.01;

std::string Mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", metres * 1000.0);
  return buf;
}

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

// Strings that are kept in the spec are written out again as JSON, which must be UTF-8.
bool IsValidUtf8(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    size_t n = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    }
    if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (i + n >= s.size()) return false;
    for (size_t k = 1; k <= n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    static constexpr uint32_t kMin[4] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp < 0xE000)) return false;
    i += n + 1;
  }
  return true;
}

std::string ObjectField(size_t i) { return "objects[" + std::to_string(i) + "]"; }

// Apparent size of a rectangle footprint in a compartment: yaw 0 or 90 (box frame).
bool RectFits(const Eigen::Vector2d& size, const Eigen::Vector2d& room) {
  return (size.x() <= room.x() && size.y() <= room.y()) ||
         (size.y() <= room.x() && size.x() <= room.y());
}

// Resolved `in` target of one object.
struct Target {
  enum class Kind { kNone, kTable, kCompartment, kObject };
  Kind kind = Kind::kNone;
  size_t object = 0;        // kObject: index into objects
  std::string compartment;  // kCompartment
};

}  // namespace

Eigen::Vector2d Footprint::AabbHalf() const {
  if (round) return Eigen::Vector2d::Constant(radius);
  const double c = std::abs(std::cos(yaw_rad)), s = std::abs(std::sin(yaw_rad));
  return {c * half.x() + s * half.y(), s * half.x() + c * half.y()};
}

Footprint FootprintOf(const AssetDef& asset, double x, double y, double yaw_deg, bool vertical) {
  Footprint f;
  f.center = Eigen::Vector2d(x, y);
  f.yaw_rad = std::fmod(yaw_deg, 360.0) * kDeg;
  if (asset.round() && !(vertical && asset.has_vertical)) {
    f.round = true;
    f.radius = asset.FootprintRadius(vertical);
  } else {
    f.half = asset.FootprintHalfExtents(vertical);
  }
  return f;
}

bool FootprintsClear(const Footprint& a, const Footprint& b, double clearance) {
  if (a.round && b.round) {
    return (a.center - b.center).norm() - a.radius - b.radius >= clearance;
  }
  if (a.round != b.round) {
    const Footprint& c = a.round ? a : b;
    const Footprint& r = a.round ? b : a;
    const Eigen::Rotation2Dd R(r.yaw_rad);
    const Eigen::Vector2d p = R.inverse() * (c.center - r.center);
    const Eigen::Vector2d q = p.cwiseMax(-r.half).cwiseMin(r.half);
    return (p - q).norm() - c.radius >= clearance;
  }
  // Separating axis test: the rectangles are clear if some face normal separates them by at
  // least `clearance`.
  const Eigen::Matrix2d Ra = Eigen::Rotation2Dd(a.yaw_rad).toRotationMatrix();
  const Eigen::Matrix2d Rb = Eigen::Rotation2Dd(b.yaw_rad).toRotationMatrix();
  const Eigen::Vector2d d = b.center - a.center;
  const Eigen::Vector2d axes[4] = {Ra.col(0), Ra.col(1), Rb.col(0), Rb.col(1)};
  for (const auto& n : axes) {
    const double ra =
        a.half.x() * std::abs(Ra.col(0).dot(n)) + a.half.y() * std::abs(Ra.col(1).dot(n));
    const double rb =
        b.half.x() * std::abs(Rb.col(0).dot(n)) + b.half.y() * std::abs(Rb.col(1).dot(n));
    if (std::abs(d.dot(n)) - ra - rb >= clearance) return true;
  }
  return false;
}

bool FootprintOnTable(const Footprint& f) {
  const Eigen::Vector2d h = f.AabbHalf();
  return std::abs(f.center.x()) + h.x() <= kTableHalfX &&
         std::abs(f.center.y()) + h.y() <= kTableHalfY;
}

bool FitsInCompartment(const AssetDef& object, bool vertical, const Compartment& compartment,
                       double clearance, double object_scale, double compartment_scale) {
  const Eigen::Vector2d size = 2.0 * object.FootprintHalfExtents(vertical) * object_scale +
                               Eigen::Vector2d::Constant(2.0 * clearance);
  const Eigen::Vector2d room = (compartment.max_m - compartment.min_m) * compartment_scale;
  return RectFits(size, room);
}

bool FitsInContainer(const AssetDef& object, bool vertical, const AssetDef& container) {
  return container.is_container() &&
         container.inner_radius() > object.FootprintRadius(vertical) + kClearance;
}

bool CanStack(const AssetDef& object, const AssetDef& container) {
  return object.round() && !object.is_box() && FitsInContainer(object, false, container) &&
         object.RestingHeight(false) <= container.height + kStackHeightSlack;
}

const ObjectSpec* SceneSpec::FindObject(const std::string& name) const {
  for (const auto& o : objects) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

std::vector<const ObjectSpec*> SceneSpec::PlacementOrder() const {
  std::vector<const ObjectSpec*> order;
  std::vector<int> state(objects.size(), 0);  // 0 new, 1 in progress, 2 done
  std::function<void(size_t)> visit = [&](size_t i) {
    if (state[i] != 0) return;  // done, or a cycle (ParseScene rejects those)
    state[i] = 1;
    const ObjectSpec& o = objects[i];
    if (!o.placed_xy && o.in.find('/') == std::string::npos) {
      for (size_t j = 0; j < objects.size(); ++j) {
        if (objects[j].name == o.in) visit(j);
      }
    }
    state[i] = 2;
    order.push_back(&o);
  };
  for (size_t i = 0; i < objects.size(); ++i) visit(i);
  return order;
}

namespace {

class SceneParser {
 public:
  SceneParser(const JsonNode& root, const std::string& file, const AssetCatalogue& catalogue)
      : root_(root), file_(file), cat_(catalogue) {}

  SceneSpec Parse() {
    scene_.file = file_;
    JsonObjectReader r(root_, file_, "", problems_);
    if (!r.ok()) problems_.ThrowIfAny();
    if (auto format = r.String("format", true); format && *format != "simip-scene/1") {
      r.Problem("format", "expected \"simip-scene/1\", got " + Quote(*format));
    }
    if (auto d = r.String("description", false)) {
      scene_.description = *d;
      if (!IsValidUtf8(*d)) r.Problem("description", "not valid UTF-8");
    }
    if (const JsonNode* assets = r.Node("assets", false, JsonNode::Type::kArray)) {
      for (size_t i = 0; i < assets->items.size(); ++i) {
        const JsonNode& a = assets->items[i];
        if (a.type != JsonNode::Type::kString || a.string.empty()) {
          problems_.Add(file_, a.line, "assets[" + std::to_string(i) + "]",
                        "expected a folder name (relative to the scene file)");
        } else {
          scene_.assets.push_back(a.string);
        }
      }
    }
    if (const JsonNode* box = r.Node("box", true, JsonNode::Type::kObject)) ParseBox(*box);
    if (const JsonNode* objs = r.Node("objects", true, JsonNode::Type::kArray)) {
      for (size_t i = 0; i < objs->items.size(); ++i) ParseObject(objs->items[i], i);
    }
    if (const JsonNode* e = r.Node("expect", false, JsonNode::Type::kObject)) ParseExpect(*e);
    r.Finish();
    CheckDuplicates();
    ResolveTargets();
    CheckTable();
    problems_.ThrowIfAny();
    return std::move(scene_);
  }

 private:
  void ParseBox(const JsonNode& node) {
    JsonObjectReader r(node, file_, "box", problems_);
    BoxSpec& b = scene_.box;
    b.line = node.line;
    if (auto asset = r.String("asset", true)) {
      b.asset = *asset;
      const AssetDef* def = cat_.Find(*asset);
      if (!def) {
        r.Problem("asset", "unknown asset " + Quote(*asset));
      } else if (!def->is_box()) {
        r.Problem("asset", Quote(*asset) + " is an object, not a box");
      } else {
        box_def_ = def;
      }
    }
    auto x = r.Number("x", true, -kMaxCoordinate, kMaxCoordinate);
    auto y = r.Number("y", true, -kMaxCoordinate, kMaxCoordinate);
    auto yaw = r.Number("yaw_deg", false, -kMaxYawDeg, kMaxYawDeg);
    b.x = x.value_or(0);
    b.y = y.value_or(0);
    b.yaw_deg = yaw.value_or(0);
    box_pose_ok_ = x && y && (yaw || !r.Has("yaw_deg"));
    r.Finish();
  }

  void ParseObject(const JsonNode& node, size_t i) {
    const std::string field = ObjectField(i);
    JsonObjectReader r(node, file_, field, problems_);
    ObjectSpec o;
    o.line = node.line;
    const AssetDef* def = nullptr;
    if (auto asset = r.String("asset", true)) {
      o.asset = *asset;
      def = cat_.Find(*asset);
      if (!def) {
        r.Problem("asset", "unknown asset " + Quote(*asset));
      } else if (def->is_box()) {
        r.Problem("asset", Quote(*asset) + " is a box; the box goes in \"box\"");
        def = nullptr;
      }
    }
    if (auto name = r.String("name", false)) {
      o.name = *name;
      if (name->empty()) r.Problem("name", "must not be empty");
      if (name->find('/') != std::string::npos) r.Problem("name", "must not contain '/'");
      if (!IsValidUtf8(*name)) r.Problem("name", "not valid UTF-8");
    } else if (!r.Has("name")) {
      o.name = o.asset;
    }
    auto x = r.Number("x", false, -kMaxCoordinate, kMaxCoordinate);
    auto y = r.Number("y", false, -kMaxCoordinate, kMaxCoordinate);
    auto yaw = r.Number("yaw_deg", false, -kMaxYawDeg, kMaxYawDeg);
    auto in = r.String("in", false);
    auto lying = r.String("lying", false);
    o.yaw_deg = yaw.value_or(0);
    bool pose_ok = !r.Has("yaw_deg") || yaw.has_value();
    if (lying) {
      if (*lying == "vertical") {
        o.vertical = true;
        if (def && !def->has_vertical) {
          r.Problem("lying", Quote(o.asset) + " has no vertical pose");
        }
      } else if (*lying != "horizontal") {
        r.Problem("lying", "expected \"horizontal\" or \"vertical\", got " + Quote(*lying));
      }
    }
    const bool has_x = r.Has("x"), has_y = r.Has("y");
    if (r.Has("in")) {
      o.placed_xy = false;
      if (in) o.in = *in;
      if (has_x || has_y) {
        r.Problem("in", "cannot be combined with x/y: an object is either at x, y or in something");
      } else if (in && in->empty()) {
        r.Problem("in", "must not be empty");
      }
    } else if (!has_x && !has_y) {
      r.Problem("", "needs either x and y or in");
    } else if (!has_x || !has_y) {
      r.Problem(has_x ? "y" : "x", "missing (x and y go together)");
    } else {
      o.x = x.value_or(0);
      o.y = y.value_or(0);
      pose_ok = pose_ok && x && y;
    }
    r.Finish();
    scene_.objects.push_back(std::move(o));
    defs_.push_back(def);
    pose_ok_.push_back(pose_ok);
  }

  void ParseExpect(const JsonNode& node) {
    scene_.has_expect = true;
    ParseExpectBlock(node, "expect", scene_.expect, true);
  }

  void ParseExpectBlock(const JsonNode& node, const std::string& context, ExpectSpec& e, bool top) {
    JsonObjectReader r(node, file_, context, problems_);
    if (auto s = r.String("plan_status", false)) {
      static const std::set<std::string> kStatuses = {"solved", "already_packed", "no_valid_action",
                                                      "timeout"};
      if (kStatuses.count(*s) == 0) {
        r.Problem("plan_status",
                  "expected solved, already_packed, no_valid_action or timeout, got " + Quote(*s));
      } else {
        e.plan_status = *s;
      }
    }
    e.max_steps = r.Int("max_steps", false, 0, kMaxSteps);
    e.min_steps = r.Int("min_steps", false, 0, kMaxSteps);
    e.executed_success = r.Bool("executed_success", false);
    if (auto k = r.String("known_failure", false)) {
      static const std::set<std::string> kKinds = {"planning", "physics", "judge", "perception"};
      const std::string kind = k->substr(0, k->find(':'));
      if (kKinds.count(kind) == 0) {
        r.Problem("known_failure",
                  "expected a failure class (planning, physics:<reason>, judge:<why>, "
                  "perception), got " +
                      Quote(*k));
      } else {
        e.known_failure = *k;
      }
    }
    if (const JsonNode* p = node.Find("objects_packed")) {
      if (p->type == JsonNode::Type::kNumber) {
        e.objects_packed_min = r.Int("objects_packed", false, 0, 64);
      } else if (p->type == JsonNode::Type::kArray) {
        r.Node("objects_packed", false, JsonNode::Type::kArray);
        for (const JsonNode& item : p->items) {
          if (item.type != JsonNode::Type::kString || !scene_.FindObject(item.string)) {
            r.Problem("objects_packed", "expected names of objects of this scene, got " +
                                            (item.type == JsonNode::Type::kString
                                                 ? Quote(item.string)
                                                 : std::string(JsonNode::TypeName(item.type))));
          } else {
            e.objects_packed_names.push_back(item.string);
          }
        }
      } else {
        r.Node("objects_packed", false, p->type);
        r.Problem("objects_packed", "expected a number or a list of object names");
      }
    }
    if (const JsonNode* pl = r.Node("placements", false, JsonNode::Type::kObject)) {
      for (const auto& [name, value] : pl->members) {
        const std::string field = "placements." + name;
        if (!scene_.FindObject(name)) {
          problems_.Add(file_, value.line, context + "." + field,
                        "no object " + Quote(name) + " in this scene");
          continue;
        }
        const bool ok_form = value.type == JsonNode::Type::kString &&
                             (value.string == "upright" || value.string == "on table" ||
                              (value.string.rfind("in ", 0) == 0 && value.string.size() > 3));
        if (!ok_form) {
          problems_.Add(file_, value.line, context + "." + field,
                        "expected \"in <compartment or object>\", \"on table\" or "
                        "\"upright\"");
          continue;
        }
        e.placements.emplace_back(name, value.string);
      }
    }
    e.max_plan_ms = r.Number("max_plan_ms", false, 0.0, 1e9);
    if (top) {
      if (const JsonNode* ms = r.Node("methods", false, JsonNode::Type::kObject)) {
        for (const auto& [name, block] : ms->members) {
          if (block.type != JsonNode::Type::kObject) {
            problems_.Add(file_, block.line, context + ".methods." + name, "expected an object");
            continue;
          }
          ParseExpectBlock(block, context + ".methods." + name, e.methods[name], false);
        }
      }
    }
    if (e.max_steps && e.min_steps && *e.min_steps > *e.max_steps) {
      r.Problem("min_steps", "min_steps " + std::to_string(*e.min_steps) + " exceeds max_steps " +
                                 std::to_string(*e.max_steps));
    }
    r.Finish();
  }

  int LineOfObjectKey(size_t i, std::string_view key) const {
    const JsonNode* objs = root_.Find("objects");
    if (!objs || i >= objs->items.size()) return scene_.objects[i].line;
    const JsonNode& n = objs->items[i];
    for (size_t k = 0; k < n.members.size(); ++k) {
      if (n.members[k].first == key) return n.member_lines[k];
    }
    return n.line;
  }

  void ObjectProblem(size_t i, std::string_view key, std::string what) {
    std::string field = ObjectField(i);
    if (!key.empty()) field += "." + std::string(key);
    problems_.Add(file_, key.empty() ? scene_.objects[i].line : LineOfObjectKey(i, key),
                  std::move(field), std::move(what));
  }

  std::string Describe(size_t j) const {
    return ObjectField(j) + " (" + Quote(scene_.objects[j].name) + ")";
  }

  void CheckDuplicates() {
    // One asset may appear many times, under distinct names.
    std::map<std::string, size_t> names;
    for (size_t i = 0; i < scene_.objects.size(); ++i) {
      const ObjectSpec& o = scene_.objects[i];
      if (o.name.empty()) continue;
      auto [it, fresh] = names.emplace(o.name, i);
      if (!fresh) {
        ObjectProblem(
            i, "name",
            "duplicate name " + Quote(o.name) + " (also " + ObjectField(it->second) + ")");
      }
    }
  }

  void ResolveTargets() {
    const size_t n = scene_.objects.size();
    targets_.assign(n, Target{});
    std::map<std::string, size_t> holder;  // compartment or container → first object in it
    for (size_t i = 0; i < n; ++i) {
      const ObjectSpec& o = scene_.objects[i];
      Target& t = targets_[i];
      if (o.placed_xy) {
        t.kind = Target::Kind::kTable;
        continue;
      }
      if (o.in.empty()) continue;
      const size_t slash = o.in.find('/');
      if (slash != std::string::npos) {
        const std::string box = o.in.substr(0, slash), comp = o.in.substr(slash + 1);
        if (box != scene_.box.asset) {
          ObjectProblem(i, "in",
                        "no box " + Quote(box) + " in this scene (the box is " +
                            Quote(scene_.box.asset) + ")");
          continue;
        }
        if (!box_def_) continue;  // already reported
        const Compartment* c = box_def_->FindCompartment(comp);
        if (!c) {
          ObjectProblem(i, "in",
                        Quote(box) + " has no compartment " + Quote(comp) + " (it has " +
                            "compartment_1 … compartment_" +
                            std::to_string(box_def_->compartments.size()) + ")");
          continue;
        }
        t.kind = Target::Kind::kCompartment;
        t.compartment = comp;
        if (defs_[i] && !FitsInCompartment(*defs_[i], o.vertical, *c)) {
          const Eigen::Vector2d s = 2.0 * defs_[i]->FootprintHalfExtents(o.vertical);
          ObjectProblem(i, "in",
                        Quote(o.asset) + " (" + Mm(s.x()) + " x " + Mm(s.y()) +
                            " mm) does not fit in " + o.in + " (" +
                            Mm(c->max_m.x() - c->min_m.x()) + " x " +
                            Mm(c->max_m.y() - c->min_m.y()) + " mm) with " + Mm(kClearance) +
                            " mm clearance");
        }
      } else {
        size_t j = n;
        for (size_t k = 0; k < n; ++k) {
          if (scene_.objects[k].name == o.in) {
            j = k;
            break;
          }
        }
        if (j == n) {
          ObjectProblem(i, "in", "no object named " + Quote(o.in));
          continue;
        }
        if (j == i) {
          ObjectProblem(i, "in", "an object cannot be in itself");
          continue;
        }
        t.kind = Target::Kind::kObject;
        t.object = j;
        const AssetDef* c = defs_[j];
        if (c && !c->is_container()) {
          ObjectProblem(
              i, "in",
              Describe(j) + " is a " + ClassName(c->cls) + ", not a container (can, cup, bowl)");
        } else if (c && defs_[i] && !FitsInContainer(*defs_[i], o.vertical, *c)) {
          ObjectProblem(i, "in",
                        Quote(o.asset) + " (footprint radius " +
                            Mm(defs_[i]->FootprintRadius(o.vertical)) + " mm) does not fit in " +
                            Describe(j) + " (inner radius " + Mm(c->inner_radius()) +
                            " mm, needs " + Mm(kClearance) + " mm clearance)");
        }
      }
      const std::string key =
          t.kind == Target::Kind::kObject ? "#" + std::to_string(t.object) : t.compartment;
      auto [it, fresh] = holder.emplace(key, i);
      if (!fresh) {
        const std::string what = t.kind == Target::Kind::kObject ? Describe(t.object) : o.in;
        ObjectProblem(i, "in",
                      what + " already holds " + Describe(it->second) +
                          "; at most one object goes directly in each");
      }
    }
    // Cycles: follow each chain; report a cycle once, at its first object in file order.
    for (size_t i = 0; i < n; ++i) {
      std::vector<size_t> chain{i};
      size_t cur = i;
      bool cycle = false;
      while (targets_[cur].kind == Target::Kind::kObject) {
        cur = targets_[cur].object;
        if (std::find(chain.begin(), chain.end(), cur) != chain.end()) {
          cycle = cur == i;
          break;
        }
        chain.push_back(cur);
      }
      if (!cycle) continue;
      if (*std::min_element(chain.begin(), chain.end()) != i) continue;
      std::string path;
      for (size_t k : chain) path += Quote(scene_.objects[k].name) + " -> ";
      path += Quote(scene_.objects[i].name);
      ObjectProblem(i, "in", "objects are inside each other in a cycle: " + path);
    }
  }

  void CheckTable() {
    std::optional<Footprint> box_fp;
    if (box_def_ && box_pose_ok_) {
      box_fp = FootprintOf(*box_def_, scene_.box.x, scene_.box.y, scene_.box.yaw_deg, false);
      if (!FootprintOnTable(*box_fp)) {
        problems_.Add(file_, scene_.box.line, "box",
                      "the box's footprint leaves the table (|x| <= " + Mm(kTableHalfX) +
                          " mm, |y| <= " + Mm(kTableHalfY) + " mm)");
      }
    }
    std::vector<std::pair<size_t, Footprint>> placed;
    for (size_t i = 0; i < scene_.objects.size(); ++i) {
      const ObjectSpec& o = scene_.objects[i];
      if (!o.placed_xy || !defs_[i] || !pose_ok_[i]) continue;
      const Footprint f = FootprintOf(*defs_[i], o.x, o.y, o.yaw_deg, o.vertical);
      if (!FootprintOnTable(f)) {
        ObjectProblem(i, "",
                      "footprint leaves the table (|x| <= " + Mm(kTableHalfX) +
                          " mm, |y| <= " + Mm(kTableHalfY) + " mm)");
      }
      if (box_fp && !FootprintsClear(f, *box_fp, kClearance)) {
        ObjectProblem(i, "",
                      "overlaps the box " + Quote(scene_.box.asset) + " (or is closer than " +
                          Mm(kClearance) + " mm to it)");
      }
      for (const auto& [j, g] : placed) {
        if (!FootprintsClear(f, g, kClearance)) {
          ObjectProblem(
              i, "",
              "overlaps " + Describe(j) + " (or is closer than " + Mm(kClearance) + " mm to it)");
        }
      }
      placed.emplace_back(i, f);
    }
  }

  const JsonNode& root_;
  const std::string& file_;
  const AssetCatalogue& cat_;
  ProblemList problems_;
  SceneSpec scene_;
  const AssetDef* box_def_ = nullptr;
  bool box_pose_ok_ = false;
  std::vector<const AssetDef*> defs_;  // nullptr when the asset is unknown or a box
  std::vector<bool> pose_ok_;
  std::vector<Target> targets_;
};

}  // namespace

SceneSpec ParseScene(const std::string& text, const std::string& file,
                     const AssetCatalogue& catalogue) {
  const JsonNode root = ParseJson(text, file);
  return SceneParser(root, file, catalogue).Parse();
}

std::vector<std::string> SceneAssetDirs(const std::string& scene_path) {
  std::vector<std::string> dirs;
  try {
    const JsonNode root = LoadJsonFile(scene_path);
    const JsonNode* assets = root.Find("assets");
    if (!assets || assets->type != JsonNode::Type::kArray) return dirs;
    const std::filesystem::path base = std::filesystem::path(scene_path).parent_path();
    for (const JsonNode& a : assets->items) {
      if (a.type != JsonNode::Type::kString || a.string.empty()) continue;
      const std::filesystem::path p(a.string);
      dirs.push_back((p.is_relative() ? base / p : p).lexically_normal().string());
    }
  } catch (const std::exception&) {
  }
  return dirs;
}

SceneSpec LoadScene(const std::string& path, const AssetCatalogue& catalogue) {
  const JsonNode root = LoadJsonFile(path);
  return SceneParser(root, path, catalogue).Parse();
}

ExpectSpec ExpectSpec::For(const std::string& method) const {
  ExpectSpec e = *this;
  e.methods.clear();
  const auto it = methods.find(method);
  if (it == methods.end()) return e;
  const ExpectSpec& m = it->second;
  if (m.plan_status) e.plan_status = m.plan_status;
  if (m.max_steps) e.max_steps = m.max_steps;
  if (m.min_steps) e.min_steps = m.min_steps;
  if (m.executed_success) e.executed_success = m.executed_success;
  if (m.known_failure) e.known_failure = m.known_failure;
  if (m.objects_packed_min) e.objects_packed_min = m.objects_packed_min;
  if (!m.objects_packed_names.empty()) e.objects_packed_names = m.objects_packed_names;
  if (!m.placements.empty()) e.placements = m.placements;
  if (m.max_plan_ms) e.max_plan_ms = m.max_plan_ms;
  return e;
}

namespace {

Json ExpectToJson(const ExpectSpec& x) {
  Json e = Json::object();
  if (x.plan_status) e["plan_status"] = *x.plan_status;
  if (x.max_steps) e["max_steps"] = *x.max_steps;
  if (x.min_steps) e["min_steps"] = *x.min_steps;
  if (x.executed_success) e["executed_success"] = *x.executed_success;
  if (x.known_failure) e["known_failure"] = *x.known_failure;
  if (x.objects_packed_min) e["objects_packed"] = *x.objects_packed_min;
  if (!x.objects_packed_names.empty()) e["objects_packed"] = x.objects_packed_names;
  for (const auto& [name, where] : x.placements) e["placements"][name] = where;
  if (x.max_plan_ms) e["max_plan_ms"] = *x.max_plan_ms;
  for (const auto& [name, m] : x.methods) e["methods"][name] = ExpectToJson(m);
  return e;
}

}  // namespace

Json SceneToJson(const SceneSpec& scene) {
  Json j;
  j["format"] = "simip-scene/1";
  if (!scene.description.empty()) j["description"] = scene.description;
  if (!scene.assets.empty()) j["assets"] = scene.assets;
  j["box"] = {{"asset", scene.box.asset},
              {"x", scene.box.x},
              {"y", scene.box.y},
              {"yaw_deg", scene.box.yaw_deg}};
  Json objects = Json::array();
  for (const auto& o : scene.objects) {
    Json jo;
    jo["name"] = o.name;
    jo["asset"] = o.asset;
    if (o.placed_xy) {
      jo["x"] = o.x;
      jo["y"] = o.y;
    } else {
      jo["in"] = o.in;
    }
    jo["yaw_deg"] = o.yaw_deg;
    if (o.vertical) jo["lying"] = "vertical";
    objects.push_back(std::move(jo));
  }
  j["objects"] = std::move(objects);
  if (scene.has_expect) j["expect"] = ExpectToJson(scene.expect);
  return j;
}

namespace {

// Backtracking search of EstimatePackable; see the header for the rule.
class PackEstimator {
 public:
  PackEstimator(const SceneSpec& scene, const AssetCatalogue& catalogue) {
    const size_t n = scene.objects.size();
    box_ = catalogue.Find(scene.box.asset);
    ok_ = box_ && box_->is_box();
    defs_.resize(n, nullptr);
    parent_.assign(n, kTable);
    vertical_.assign(n, false);
    yaw_.assign(n, 0.0);
    box_yaw_ = scene.box.yaw_deg;
    comp_of_.assign(n, -1);
    if (!ok_) return;
    comp_used_.assign(box_->compartments.size(), false);
    for (size_t i = 0; i < n; ++i) {
      const ObjectSpec& o = scene.objects[i];
      defs_[i] = catalogue.Find(o.asset);
      if (!defs_[i]) ok_ = false;
      vertical_[i] = o.vertical;
      yaw_[i] = o.yaw_deg;
      if (o.placed_xy) continue;
      const size_t slash = o.in.find('/');
      if (slash != std::string::npos) {
        parent_[i] = kInBox;
        for (size_t c = 0; c < box_->compartments.size(); ++c) {
          if (box_->compartments[c].name == o.in.substr(slash + 1)) comp_used_[c] = true;
        }
      } else {
        parent_[i] = kTable;
        for (size_t j = 0; j < n; ++j) {
          if (scene.objects[j].name == o.in && j != i) parent_[i] = static_cast<int>(j);
        }
        if (parent_[i] == kTable) ok_ = false;  // dangling `in`: not a valid scene
      }
    }
  }

  bool Run() {
    if (!ok_) return false;
    const size_t n = parent_.size();
    // Cycles (invalid scenes) cannot be packed.
    for (size_t i = 0; i < n; ++i) {
      if (Root(i) < 0) return false;
    }
    for (size_t i = 0; i < n; ++i) {
      if (parent_[i] == kTable) items_.push_back(i);
    }
    // Most constrained first: fewest compartments that could take the object alone.
    std::stable_sort(items_.begin(), items_.end(),
                     [&](size_t a, size_t b) { return StaticOptions(a) < StaticOptions(b); });
    return Search(0);
  }

 private:
  static constexpr int kTable = -1;
  static constexpr int kInBox = -2;

  // Root of i's chain, or -1 on a cycle.
  int Root(size_t i) const { return ChainRoot(parent_, i); }
  bool InGroupOf(size_t j, size_t i) const { return InChainOf(parent_, j, i); }
  bool HasChild(size_t j) const { return HoldsSomething(parent_, j); }

  // Height of i and everything inside it above i's base.
  double GroupHeight(size_t i, bool vertical, int depth = 0) const {
    double h = defs_[i]->RestingHeight(vertical);
    if (depth > static_cast<int>(parent_.size())) return h;
    for (size_t c = 0; c < parent_.size(); ++c) {
      if (parent_[c] == static_cast<int>(i)) {
        h = std::max(h, defs_[i]->cavity_floor() + GroupHeight(c, vertical_[c], depth + 1));
      }
    }
    return h;
  }

  /// The planner's action model: turns in 15° steps from the object's heading (from the pose
  /// dictionary's heading, world yaw 0, after a flip), footprint checked in 3-D with a few mm of
  /// clearance. So an elongated object fits a narrow compartment only if some 15° step brings
  /// it close enough to the compartment's axes.
  bool FitsCompartment(size_t i, bool vertical, size_t c) const {
    const AssetDef& a = *defs_[i];
    if (GroupHeight(i, vertical) >= kEstimateCameraHeight) return false;
    const Compartment& comp = box_->compartments[c];
    const Eigen::Vector2d room =
        comp.max_m - comp.min_m - Eigen::Vector2d::Constant(2 * kPlannerClearance);
    if (a.round()) return 2 * a.FootprintRadius(vertical) <= std::min(room.x(), room.y());
    const Eigen::Vector2d half = a.FootprintHalfExtents(vertical);
    const double heading = (vertical == vertical_[i] ? yaw_[i] : 0.0) - box_yaw_;
    for (int k = 0; k < 24; ++k) {
      const double t = (heading + 15.0 * k) * std::numbers::pi / 180.0;
      const double cs = std::abs(std::cos(t)), sn = std::abs(std::sin(t));
      const Eigen::Vector2d size(2 * (half.x() * cs + half.y() * sn),
                                 2 * (half.x() * sn + half.y() * cs));
      if (size.x() <= room.x() && size.y() <= room.y()) return true;
    }
    return false;
  }

  std::vector<bool> Poses(size_t i) const {
    if (defs_[i]->has_vertical) return {vertical_[i], !vertical_[i]};
    return {vertical_[i]};
  }

  int StaticOptions(size_t i) const {
    int count = 0;
    for (size_t c = 0; c < box_->compartments.size(); ++c) {
      if (comp_used_[c]) continue;
      for (bool v : Poses(i)) {
        if (FitsCompartment(i, v, c)) {
          ++count;
          break;
        }
      }
    }
    return count;
  }

  // With every group placed, the groups that went into compartments may have grown taller
  // (something was stacked into them later): check them again.
  bool Verify() const {
    for (size_t i = 0; i < parent_.size(); ++i) {
      if (comp_of_[i] >= 0 && !FitsCompartment(i, vertical_[i], static_cast<size_t>(comp_of_[i]))) {
        return false;
      }
    }
    return true;
  }

  bool Search(size_t k) {
    if (k == items_.size()) return Verify();
    const size_t i = items_[k];
    for (size_t c = 0; c < comp_used_.size(); ++c) {
      if (comp_used_[c]) continue;
      const bool original = vertical_[i];
      for (bool v : Poses(i)) {
        if (!FitsCompartment(i, v, c)) continue;
        comp_used_[c] = true;
        comp_of_[i] = static_cast<int>(c);
        parent_[i] = kInBox;
        vertical_[i] = v;
        const bool found = Search(k + 1);
        comp_used_[c] = false;
        comp_of_[i] = -1;
        parent_[i] = kTable;
        vertical_[i] = original;
        if (found) return true;
      }
    }
    for (size_t j = 0; j < parent_.size(); ++j) {
      if (j == i || !defs_[j]->is_container() || HasChild(j) || InGroupOf(j, i)) continue;
      if (!CanStack(*defs_[i], *defs_[j])) continue;
      parent_[i] = static_cast<int>(j);
      const bool found = Search(k + 1);
      parent_[i] = kTable;
      if (found) return true;
    }
    return false;
  }

  const AssetDef* box_ = nullptr;
  bool ok_ = true;
  std::vector<const AssetDef*> defs_;
  std::vector<int> parent_;  // object index, kTable or kInBox
  std::vector<bool> vertical_;
  std::vector<double> yaw_;
  double box_yaw_ = 0;
  std::vector<int> comp_of_;  // compartment assigned by the search, -1 if none
  std::vector<bool> comp_used_;
  std::vector<size_t> items_;
};

}  // namespace

bool EstimatePackable(const SceneSpec& scene, const AssetCatalogue& catalogue) {
  return PackEstimator(scene, catalogue).Run();
}

}  // namespace simip::sim
