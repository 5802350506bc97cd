#include "sim/spec/packability.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "sim/spec/in_chain.h"

namespace simip::sim {
namespace {

// Round-off allowance on every comparison (a nanometre): a 170 mm plate with 1 mm per side
// fits a 172 mm compartment.
constexpr double kEps = 1e-9;
// A stacked object may stick out of its container by this much.
constexpr double kStackSlackM = 0.01;
// Search nodes before giving up (never reached with the 8 bundled objects).
constexpr long kNodeBudget = 20'000'000;

constexpr int kTable = -1;  // parent_: on the table
constexpr int kInBox = -2;  // parent_: directly in a compartment

// Full footprint extents (x, y) in the object frame for the pose; a circle's are its diameter.
Eigen::Vector2d Extents(const AssetDef& a, bool vertical) {
  if (a.round() && !(vertical && a.has_vertical)) return Eigen::Vector2d::Constant(2 * a.radius);
  return 2.0 * a.FootprintHalfExtents(vertical);
}

bool RoundPose(const AssetDef& a, bool vertical) {
  return a.round() && !(vertical && a.has_vertical);
}

double Area(const AssetDef& a, bool vertical) {
  const Eigen::Vector2d e = Extents(a, vertical);
  return RoundPose(a, vertical) ? std::numbers::pi * e.x() * e.x() / 4 : e.x() * e.y();
}

class Packer {
 public:
  Packer(const SceneSpec& scene, const AssetCatalogue& catalogue, double clearance)
      : c_(clearance) {
    const size_t n = scene.objects.size();
    box_ = catalogue.Find(scene.box.asset);
    if (!box_ || !box_->is_box()) {
      Invalid("no box asset \"" + scene.box.asset + "\"");
      return;
    }
    comp_items_.resize(box_->compartments.size());
    defs_.assign(n, nullptr);
    parent_.assign(n, kTable);
    vertical_.assign(n, false);
    fixed_.assign(n, false);
    comp_of_.assign(n, -1);
    names_.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const ObjectSpec& o = scene.objects[i];
      names_[i] = o.name;
      vertical_[i] = o.vertical;
      defs_[i] = catalogue.Find(o.asset);
      if (!defs_[i] || defs_[i]->is_box()) {
        Invalid(o.name + ": no object asset \"" + o.asset + "\"");
        return;
      }
      if (o.placed_xy) continue;
      const size_t slash = o.in.find('/');
      if (slash != std::string::npos) {
        const std::string comp = o.in.substr(slash + 1);
        int found = -1;
        for (size_t c = 0; c < box_->compartments.size(); ++c) {
          if (box_->compartments[c].name == comp) found = static_cast<int>(c);
        }
        if (o.in.substr(0, slash) != scene.box.asset || found < 0) {
          Invalid(o.name + ": no compartment \"" + o.in + "\"");
          return;
        }
        parent_[i] = kInBox;
        comp_of_[i] = found;
        fixed_[i] = true;
        comp_items_[static_cast<size_t>(found)].push_back(static_cast<int>(i));
      } else {
        int found = -1;
        for (size_t j = 0; j < n; ++j) {
          if (j != i && scene.objects[j].name == o.in) found = static_cast<int>(j);
        }
        if (found < 0) {
          Invalid(o.name + ": `in` \"" + o.in + "\" is no other object");
          return;
        }
        parent_[i] = found;
      }
    }
    for (size_t i = 0; i < n; ++i) {
      if (Root(i) < 0) {
        Invalid(names_[i] + ": `in` chain is a cycle");
        return;
      }
      if (parent_[i] == kTable) groups_.push_back(static_cast<int>(i));
    }
  }

  PackabilityResult Run() {
    PackabilityResult r;
    r.groups_outside = static_cast<int>(groups_.size());
    if (!ok_) {
      r.why = "invalid scene: " + invalid_;
      return r;
    }
    if (groups_.empty()) {
      r.packable = true;
      r.why = "already packed";
      return r;
    }
    // Largest first: the smaller footprint area over the group's poses, descending.
    std::stable_sort(groups_.begin(), groups_.end(),
                     [&](int a, int b) { return MinArea(a) > MinArea(b); });
    // A group with no place even in the starting state needs no search.
    for (int g : groups_) {
      if (!HasAnyPlace(g)) {
        r.why = names_[static_cast<size_t>(g)] +
                " fits no compartment (alone or beside what is in it) and no free container";
        return r;
      }
    }
    if (Search(0)) {
      r.packable = true;
      r.why = Assignment();
      return r;
    }
    if (exhausted_) {
      r.why = "search budget exhausted";
    } else {
      r.why = "no assignment: at most " + std::to_string(deepest_) + " of " +
              std::to_string(groups_.size()) + " groups placed, then " +
              names_[static_cast<size_t>(groups_[static_cast<size_t>(deepest_)])] +
              " found no place";
    }
    return r;
  }

 private:
  void Invalid(std::string why) {
    ok_ = false;
    invalid_ = std::move(why);
    groups_.clear();
  }

  int Root(size_t i) const { return ChainRoot(parent_, i); }
  // True if j is i or (transitively) in i.
  bool InGroupOf(size_t j, size_t i) const { return InChainOf(parent_, j, i); }
  bool HoldsSomething(size_t j) const { return sim::HoldsSomething(parent_, j); }

  std::vector<bool> Poses(size_t i) const {
    if (!fixed_[i] && defs_[i]->has_vertical) return {vertical_[i], !vertical_[i]};
    return {vertical_[i]};
  }

  double MinArea(int g) const {
    double a = std::numeric_limits<double>::infinity();
    for (bool v : Poses(static_cast<size_t>(g)))
      a = std::min(a, Area(*defs_[static_cast<size_t>(g)], v));
    return a;
  }

  // The compartment's items (existing and assigned) fit by the rule in the header.
  bool CompartmentOk(size_t c) const {
    const std::vector<int>& items = comp_items_[c];
    const Compartment& comp = box_->compartments[c];
    if (items.size() == 1) {
      const size_t i = static_cast<size_t>(items[0]);
      if (fixed_[i]) return true;
      for (bool v : Poses(i)) {
        if (FitsCompartmentAnyYaw(*defs_[i], v, comp, c_)) return true;
      }
      return false;
    }
    const Eigen::Vector2d room = comp.max_m - comp.min_m;
    for (int axis = 0; axis < 2; ++axis) {
      const double length = room[axis], width = room[1 - axis];
      double sum = 0;
      bool ok = true;
      for (int item : items) {
        const size_t i = static_cast<size_t>(item);
        double best = std::numeric_limits<double>::infinity();
        for (bool v : Poses(i)) {
          const Eigen::Vector2d e = Extents(*defs_[i], v);
          if (e.y() + 2 * c_ <= width + kEps) best = std::min(best, e.x());
          if (e.x() + 2 * c_ <= width + kEps) best = std::min(best, e.y());
        }
        if (!std::isfinite(best)) {
          ok = false;
          break;
        }
        sum += best + 2 * c_;
      }
      if (ok && sum <= length + kEps) return true;
    }
    return false;
  }

  bool CanStackNow(size_t i, size_t j) const {
    return j != i && defs_[j]->is_container() && !HoldsSomething(j) && !InGroupOf(j, i) &&
           StacksInto(*defs_[i], *defs_[j], c_);
  }

  bool HasAnyPlace(int g) {
    const size_t i = static_cast<size_t>(g);
    for (size_t c = 0; c < comp_items_.size(); ++c) {
      comp_items_[c].push_back(g);
      const bool ok = CompartmentOk(c);
      comp_items_[c].pop_back();
      if (ok) return true;
    }
    for (size_t j = 0; j < defs_.size(); ++j) {
      if (CanStackNow(i, j)) return true;
    }
    return false;
  }

  bool Search(size_t k) {
    if (++nodes_ > kNodeBudget) {
      exhausted_ = true;
      return false;
    }
    if (k == groups_.size()) return true;
    deepest_ = std::max(deepest_, k);
    const int g = groups_[k];
    const size_t i = static_cast<size_t>(g);
    std::vector<Eigen::Vector2d> empty_tried;  // empty compartments of these sizes failed
    for (size_t c = 0; c < comp_items_.size() && !exhausted_; ++c) {
      const Compartment& comp = box_->compartments[c];
      const Eigen::Vector2d room = comp.max_m - comp.min_m;
      const bool empty = comp_items_[c].empty();
      if (empty &&
          std::any_of(empty_tried.begin(), empty_tried.end(), [&](const Eigen::Vector2d& r) {
            return (r - room).cwiseAbs().maxCoeff() < kEps;
          })) {
        continue;  // an identical empty compartment was already tried
      }
      comp_items_[c].push_back(g);
      if (CompartmentOk(c)) {
        parent_[i] = kInBox;
        comp_of_[i] = static_cast<int>(c);
        if (Search(k + 1)) return true;
        parent_[i] = kTable;
        comp_of_[i] = -1;
      }
      comp_items_[c].pop_back();
      if (empty) empty_tried.push_back(room);
    }
    for (size_t j = 0; j < defs_.size() && !exhausted_; ++j) {
      if (!CanStackNow(i, j)) continue;
      parent_[i] = static_cast<int>(j);
      if (Search(k + 1)) return true;
      parent_[i] = kTable;
    }
    return false;
  }

  std::string Assignment() const {
    std::string out;
    for (int g : groups_) {
      const size_t i = static_cast<size_t>(g);
      if (!out.empty()) out += "; ";
      out += names_[i] + " -> ";
      if (parent_[i] >= 0) {
        out += "in " + names_[static_cast<size_t>(parent_[i])];
        continue;
      }
      const size_t c = static_cast<size_t>(comp_of_[i]);
      out += box_->name + "/" + box_->compartments[c].name;
      const size_t count = comp_items_[c].size();
      if (count > 1) out += " (shared by " + std::to_string(count) + ")";
    }
    return out;
  }

  double c_;
  const AssetDef* box_ = nullptr;
  bool ok_ = true;
  std::string invalid_;
  std::vector<const AssetDef*> defs_;
  std::vector<std::string> names_;
  std::vector<int> parent_;  // object index, kTable or kInBox
  std::vector<bool> vertical_;
  std::vector<bool> fixed_;  // already in a compartment in the scene
  std::vector<int> comp_of_;
  std::vector<std::vector<int>> comp_items_;  // objects directly in each compartment
  std::vector<int> groups_;
  long nodes_ = 0;
  bool exhausted_ = false;
  size_t deepest_ = 0;
};

}  // namespace

bool RectFitsAnyYaw(const Eigen::Vector2d& size, const Eigen::Vector2d& room) {
  const double p = size.maxCoeff(), q = size.minCoeff();
  const double a = room.maxCoeff(), b = room.minCoeff();
  if (q < 0 || b < 0) return false;
  if (q > b) return false;
  if (p <= a) return true;
  // p > a >= b >= q: only a tilted placement can work.
  const double d2 = p * p + q * q;
  return b >= (2 * p * q * a + (p * p - q * q) * std::sqrt(d2 - a * a)) / d2;
}

bool RectFitsAnyYawSampled(const Eigen::Vector2d& size, const Eigen::Vector2d& room,
                           double step_deg) {
  const double p = size.maxCoeff(), q = size.minCoeff();
  const double a = room.maxCoeff(), b = room.minCoeff();
  const int steps = static_cast<int>(std::ceil(90.0 / step_deg));
  for (int k = 0; k <= steps; ++k) {
    const double t = std::min(90.0, k * step_deg) * std::numbers::pi / 180.0;
    const double cs = std::cos(t), sn = std::sin(t);
    if (p * cs + q * sn <= a && p * sn + q * cs <= b) return true;
  }
  return false;
}

bool FitsCompartmentAnyYaw(const AssetDef& object, bool vertical, const Compartment& compartment,
                           double clearance_m) {
  const Eigen::Vector2d room =
      compartment.max_m - compartment.min_m - Eigen::Vector2d::Constant(2 * clearance_m - kEps);
  const Eigen::Vector2d e = Extents(object, vertical);
  if (RoundPose(object, vertical)) return e.x() <= room.minCoeff();
  return RectFitsAnyYaw(e, room);
}

bool StacksInto(const AssetDef& object, const AssetDef& container, double clearance_m) {
  return object.round() && container.is_container() &&
         object.FootprintRadius(false) + clearance_m <= container.inner_radius() + kEps &&
         object.RestingHeight(false) <= container.height + kStackSlackM + kEps;
}

PackabilityResult CheckPackable(const SceneSpec& scene, const AssetCatalogue& catalogue,
                                double clearance_m) {
  return Packer(scene, catalogue, clearance_m).Run();
}

int GroupsOutside(const SceneSpec& scene, const AssetCatalogue& /*catalogue*/) {
  return static_cast<int>(std::count_if(scene.objects.begin(), scene.objects.end(),
                                        [](const ObjectSpec& o) { return o.placed_xy; }));
}

int PaperTargetLength(uint64_t seed) {
  constexpr double kGolden = 0.6180339887498948482;  // (√5 − 1) / 2
  double total = 0;
  for (double c : kPaperPlanLengthCounts) total += c;
  // (seed mod 2^32) keeps the product exact enough in a double.
  const double x = (static_cast<double>(seed & 0xffffffffull) + 0.5) * kGolden;
  const double u = (x - std::floor(x)) * total;
  double cum = 0;
  for (int l = 0; l < 8; ++l) {
    cum += kPaperPlanLengthCounts[l];
    if (u < cum) return l;
  }
  return 7;
}

SceneSpec PaperScene(uint64_t seed, const AssetCatalogue& catalogue, PaperSceneInfo* info) {
  const int target = PaperTargetLength(seed);
  auto draw = [&](int a) {
    const uint64_t sub = Rng::Derive(Rng::Derive(seed, kBenchStreamSalt), static_cast<uint64_t>(a));
    Rng rng(sub);
    const int n = std::min(8, std::max(target, 1) + static_cast<int>(rng.Below(3)));
    const double p = static_cast<double>(n - target) / n;
    RandomSceneOptions o;
    o.min_objects = n;
    o.max_objects = n;
    o.p_in_box = 0.8 * p;
    o.p_stacked = p > 0 ? 0.2 * p / (1 - 0.8 * p) : 0.0;
    return RandomScene(Rng::Derive(sub, 1), catalogue, o);
  };
  PaperSceneInfo local;
  PaperSceneInfo& out = info ? *info : local;
  out = PaperSceneInfo{};
  out.target = target;
  int best = -1, best_l = 0;
  auto closer = [&](int l) {
    const int d = std::abs(l - target), bd = std::abs(best_l - target);
    return best < 0 || d < bd || (d == bd && l < best_l);
  };
  for (int a = 0; a < kPaperSceneDraws; ++a) {
    SceneSpec s = draw(a);
    out.draws = a + 1;
    const int l = GroupsOutside(s, catalogue);
    if (l != target && !closer(l)) continue;
    if (!CheckPackable(s, catalogue).packable) continue;
    if (l == target) {
      out.groups_outside = l;
      out.exact = out.packable = true;
      return s;
    }
    best = a;
    best_l = l;
  }
  SceneSpec s = draw(best < 0 ? 0 : best);
  out.groups_outside = GroupsOutside(s, catalogue);
  out.packable = best >= 0;
  return s;
}

SceneSpec RandomPackableScene(uint64_t seed, const AssetCatalogue& catalogue,
                              const std::vector<std::string>& objects) {
  RandomSceneOptions with;
  with.objects = objects;
  for (int a = 0; a < kPackableSceneDraws; ++a) {
    SceneSpec s =
        RandomScene(Rng::Derive(Rng::Derive(seed, kBenchStreamSalt), static_cast<uint64_t>(a)),
                    catalogue, with);
    if (CheckPackable(s, catalogue).packable) return s;
  }
  RandomSceneOptions o;
  o.min_objects = 0;
  o.max_objects = 0;
  return RandomScene(seed, catalogue, o);
}

}  // namespace simip::sim
