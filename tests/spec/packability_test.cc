#include "sim/spec/packability.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/rng.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {
namespace {

const AssetCatalogue& Cat() { return AssetCatalogue::Default(); }

std::string Scenes() { return std::string(SIMIP_SOURCE_DIR) + "/scenes/"; }

AssetDef Cuboid(const std::string& name, double x_mm, double y_mm, double z_mm) {
  AssetDef a;
  a.name = name;
  a.cls = ObjectClass::kCuboid;
  a.shape = ShapeKind::kBox;
  a.size = Eigen::Vector3d(x_mm, y_mm, z_mm) * 1e-3;
  return a;
}

AssetDef Disk(const std::string& name, double radius_mm) {
  AssetDef a;
  a.name = name;
  a.cls = ObjectClass::kPlate;
  a.shape = ShapeKind::kCylinder;
  a.radius = radius_mm * 1e-3;
  a.height = 0.02;
  return a;
}

Compartment Comp(const std::string& name, double x_mm, double y_mm) {
  Compartment c;
  c.name = name;
  c.min_m = Eigen::Vector2d::Zero();
  c.max_m = Eigen::Vector2d(x_mm, y_mm) * 1e-3;
  return c;
}

// A box asset with the given compartments (only what CheckPackable reads).
AssetDef TestBox(const std::string& name, const std::vector<Compartment>& compartments) {
  AssetDef a;
  a.name = name;
  a.cls = ObjectClass::kBox;
  a.shape = ShapeKind::kCompartmentBox;
  a.size = Eigen::Vector3d(0.4, 0.3, 0.07);
  a.compartments = compartments;
  return a;
}

ObjectSpec OnTable(const std::string& asset, double x = 0.3, double y = 0.2) {
  ObjectSpec o;
  o.name = asset;
  o.asset = asset;
  o.x = x;
  o.y = y;
  return o;
}

ObjectSpec In(const std::string& asset, const std::string& in) {
  ObjectSpec o;
  o.name = asset;
  o.asset = asset;
  o.placed_xy = false;
  o.in = in;
  return o;
}

SceneSpec Scene(const std::string& box, std::vector<ObjectSpec> objects) {
  SceneSpec s;
  s.file = "test";
  s.box.asset = box;
  s.objects = std::move(objects);
  return s;
}

TEST(PackRect, AnalyticAgreesWithFineSampling) {
  Rng rng(7);
  int tilted = 0;
  for (int k = 0; k < 4000; ++k) {
    const double a = rng.Uniform(0.05, 0.3), b = rng.Uniform(0.03, a);
    // Mostly the interesting band: longer than the room, shorter than its diagonal.
    const double p = rng.Uniform(0.8 * a, std::hypot(a, b)), q = rng.Uniform(0.002, b);
    const Eigen::Vector2d size = k % 2 ? Eigen::Vector2d(p, q) : Eigen::Vector2d(q, p);
    const Eigen::Vector2d room = k % 3 ? Eigen::Vector2d(a, b) : Eigen::Vector2d(b, a);
    const bool exact = RectFitsAnyYaw(size, room);
    const bool sampled = RectFitsAnyYawSampled(size, room, 0.01);
    if (sampled) {
      EXPECT_TRUE(exact) << p << " x " << q << " in " << a << " x " << b;
    }
    if (exact && !sampled) {
      // Only a sliver of angles works: a hair more room must let the sampling find it.
      EXPECT_TRUE(RectFitsAnyYawSampled(size, room * 1.002, 0.01))
          << p << " x " << q << " in " << a << " x " << b;
    }
    if (exact && p > a) ++tilted;
  }
  EXPECT_GT(tilted, 200);
  // 0.1° sampling (the brief's step) agrees with the exact test on the synthetic cases below.
  const Eigen::Vector2d room(0.098, 0.058);
  EXPECT_TRUE(RectFitsAnyYaw({0.104, 0.010}, room));
  EXPECT_TRUE(RectFitsAnyYawSampled({0.104, 0.010}, room));
  EXPECT_FALSE(RectFitsAnyYaw({0.106, 0.010}, room));
  EXPECT_FALSE(RectFitsAnyYawSampled({0.106, 0.010}, room));
  EXPECT_TRUE(RectFitsAnyYaw({0.098, 0.058}, room));   // exactly
  EXPECT_FALSE(RectFitsAnyYaw({0.099, 0.058}, room));  // too wide to tilt
  EXPECT_FALSE(RectFitsAnyYaw({0.059, 0.059}, room));  // wider than the room
  EXPECT_TRUE(RectFitsAnyYaw({0.058, 0.098}, room));   // orientation does not matter
}

TEST(PackRect, CuboidFitsOnlyRotated) {
  const Compartment comp = Comp("compartment_1", 100, 60);
  const AssetDef fits = Cuboid("stick", 104, 10, 10);     // 104 > 98 straight, fits tilted
  const AssetDef too_long = Cuboid("pole", 106, 10, 10);  // no angle works
  EXPECT_TRUE(FitsCompartmentAnyYaw(fits, false, comp));
  EXPECT_FALSE(FitsInCompartment(fits, false, comp, 0.001));  // yaw 0/90 rule says no
  EXPECT_FALSE(FitsCompartmentAnyYaw(too_long, false, comp));
  // More clearance closes the window.
  EXPECT_FALSE(FitsCompartmentAnyYaw(fits, false, comp, 0.004));

  AssetCatalogue cat;
  cat.Add(fits);
  cat.Add(too_long);
  cat.Add(TestBox("test_box", {comp}));
  PackabilityResult r = CheckPackable(Scene("test_box", {OnTable("stick")}), cat);
  EXPECT_TRUE(r.packable) << r.why;
  EXPECT_EQ(r.groups_outside, 1);
  EXPECT_EQ(r.why, "stick -> test_box/compartment_1");
  r = CheckPackable(Scene("test_box", {OnTable("pole")}), cat);
  EXPECT_FALSE(r.packable);
  EXPECT_NE(r.why.find("pole"), std::string::npos) << r.why;
}

TEST(PackRect, RealCompartmentsPlateAndCuboids) {
  std::set<std::string> plate_fits;
  for (const std::string& box : Cat().BoxNames()) {
    for (const Compartment& c : Cat().Get(box).compartments) {
      const Eigen::Vector2d room = (c.max_m - c.min_m) * 1e3;
      std::printf("%s/%s %3.0f x %3.0f mm:", box.c_str(), c.name.c_str(), room.x(), room.y());
      for (const char* name : {"blue_plate", "blue_cuboid", "green_cuboid"}) {
        const AssetDef& a = Cat().Get(name);
        for (bool v : {false, true}) {
          if (v && !a.has_vertical) continue;
          const bool any = FitsCompartmentAnyYaw(a, v, c);
          const bool straight = FitsInCompartment(a, v, c, 0.001);
          std::printf("  %s%s %s", name, v ? "(v)" : "",
                      any ? (straight ? "yes" : "tilted") : "no");
          if (std::string(name) == "blue_plate" && any) plate_fits.insert(box + "/" + c.name);
          // The exact test is never stricter than the straight one.
          if (straight) {
            EXPECT_TRUE(any) << name << " " << box << "/" << c.name;
          }
        }
      }
      std::printf("\n");
    }
  }
  // 160 mm plate + 2 × 1 mm: box_a's 186 × 170 and box_b's 220 × 172 mm compartments only
  // (5 and 6 mm to spare per side), none of box_c (at most 154 mm across).
  EXPECT_EQ(plate_fits, (std::set<std::string>{"box_a/compartment_2", "box_b/compartment_1"}));
  EXPECT_TRUE(FitsCompartmentAnyYaw(Cat().Get("blue_plate"), false,
                                    *Cat().Get("box_b").FindCompartment("compartment_1"), 0.0059));
  EXPECT_FALSE(FitsCompartmentAnyYaw(Cat().Get("blue_plate"), false,
                                     *Cat().Get("box_b").FindCompartment("compartment_1"), 0.0061));
}

TEST(PackStack, AppleInCupNotCupInApple) {
  const AssetDef& apple = Cat().Get("red_apple");
  const AssetDef& cup = Cat().Get("blue_cup");
  EXPECT_TRUE(StacksInto(apple, cup));
  EXPECT_FALSE(StacksInto(cup, apple));
  EXPECT_TRUE(StacksInto(Cat().Get("yellow_cup"), Cat().Get("black_can")));
  EXPECT_FALSE(StacksInto(Cat().Get("black_can"), Cat().Get("blue_bowl")));     // too tall
  EXPECT_FALSE(StacksInto(Cat().Get("green_cuboid"), Cat().Get("blue_bowl")));  // cuboid
  EXPECT_TRUE(StacksInto(apple, Cat().Get("blue_bowl")));

  // One 80 mm compartment: room for the cup (72 mm) or the apple (60 mm), not both.
  AssetCatalogue cat = Cat();
  cat.Add(TestBox("one_box", {Comp("compartment_1", 80, 80)}));
  PackabilityResult r =
      CheckPackable(Scene("one_box", {OnTable("red_apple"), OnTable("blue_cup", -0.3)}), cat);
  EXPECT_TRUE(r.packable) << r.why;
  EXPECT_EQ(r.groups_outside, 2);
  EXPECT_EQ(r.why, "blue_cup -> one_box/compartment_1; red_apple -> in blue_cup");
  // The cup already in the compartment takes the apple; the apple in it cannot take the cup.
  r = CheckPackable(
      Scene("one_box", {In("blue_cup", "one_box/compartment_1"), OnTable("red_apple")}), cat);
  EXPECT_TRUE(r.packable) << r.why;
  r = CheckPackable(
      Scene("one_box", {In("red_apple", "one_box/compartment_1"), OnTable("blue_cup")}), cat);
  EXPECT_FALSE(r.packable);
  EXPECT_NE(r.why.find("blue_cup"), std::string::npos) << r.why;
  // A compartment for the apple only: the cup has nowhere to go.
  cat.Add(TestBox("small_box", {Comp("compartment_1", 66, 66)}));
  r = CheckPackable(Scene("small_box", {OnTable("red_apple"), OnTable("blue_cup", -0.3)}), cat);
  EXPECT_FALSE(r.packable);
  // A cup holding something is no free container; the apple carried by the cup goes along.
  r = CheckPackable(Scene("one_box", {OnTable("blue_cup"), In("red_apple", "blue_cup")}), cat);
  EXPECT_TRUE(r.packable) << r.why;
  EXPECT_EQ(r.groups_outside, 1);
}

TEST(PackScene, AlreadyPackedIsPackableWithNothingOutside) {
  const SceneSpec s = LoadScene(Scenes() + "already_packed.json", Cat());
  const PackabilityResult r = CheckPackable(s, Cat());
  EXPECT_TRUE(r.packable);
  EXPECT_EQ(r.groups_outside, 0);
  EXPECT_EQ(GroupsOutside(s, Cat()), 0);
  RandomSceneOptions o;
  o.p_in_box = 1;
  o.p_stacked = 0;
  o.max_objects = 3;
  int all_in = 0;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    const SceneSpec rs = RandomScene(seed, Cat(), o);
    if (GroupsOutside(rs, Cat()) != 0) continue;
    ++all_in;
    EXPECT_TRUE(CheckPackable(rs, Cat()).packable) << seed;
  }
  EXPECT_GT(all_in, 50);
}

TEST(PackScene, MoreBigObjectsThanCompartments) {
  AssetCatalogue cat;
  std::vector<ObjectSpec> objects;
  for (int k = 0; k < 5; ++k) {
    cat.Add(Disk("disk_" + std::to_string(k), 60));
    objects.push_back(OnTable("disk_" + std::to_string(k)));
  }
  cat.Add(TestBox("four_box", {Comp("compartment_1", 130, 130), Comp("compartment_2", 130, 130),
                               Comp("compartment_3", 130, 130), Comp("compartment_4", 130, 130)}));
  PackabilityResult r = CheckPackable(Scene("four_box", objects), cat);
  EXPECT_FALSE(r.packable);
  EXPECT_EQ(r.groups_outside, 5);
  EXPECT_NE(r.why.find("disk_4"), std::string::npos) << r.why;
  objects.pop_back();
  r = CheckPackable(Scene("four_box", objects), cat);
  EXPECT_TRUE(r.packable) << r.why;
  // Two small ones share a compartment along its length: 2 × (60 + 2) <= 130.
  cat.Add(Disk("small_a", 30));
  cat.Add(Disk("small_b", 30));
  objects.push_back(OnTable("small_a"));
  objects.push_back(OnTable("small_b"));
  r = CheckPackable(Scene("four_box", objects), cat);
  EXPECT_FALSE(r.packable) << r.why;  // four compartments full of 120 mm disks
  objects.erase(objects.begin());
  r = CheckPackable(Scene("four_box", objects), cat);
  EXPECT_TRUE(r.packable) << r.why;
  EXPECT_NE(r.why.find("(shared by 2)"), std::string::npos) << r.why;

  // Real assets: the plate fits no compartment of box_c, one of box_a and of box_b.
  EXPECT_FALSE(CheckPackable(Scene("box_c", {OnTable("blue_plate")}), Cat()).packable);
  EXPECT_TRUE(CheckPackable(Scene("box_a", {OnTable("blue_plate")}), Cat()).packable);
  EXPECT_TRUE(CheckPackable(Scene("box_b", {OnTable("blue_plate")}), Cat()).packable);
  EXPECT_FALSE(
      CheckPackable(LoadScene(Scenes() + "plate_does_not_fit.json", Cat()), Cat()).packable);
  // box_b: the plate takes compartment_1, then the bowl and the can need two of the other
  // four, which are all taken already.
  r = CheckPackable(
      Scene("box_b",
            {In("red_apple", "box_b/compartment_2"), In("blue_cup", "box_b/compartment_3"),
             In("yellow_cup", "box_b/compartment_4"), In("green_cuboid", "box_b/compartment_5"),
             OnTable("blue_plate"), OnTable("blue_bowl", -0.3), OnTable("black_can", 0.3, -0.2)}),
      Cat());
  EXPECT_FALSE(r.packable) << r.why;
}

TEST(PackScene, BundledScenes) {
  // The bundled scenes' expectations under the independent check (printed, and the ones the
  // planner solves must be packable).
  for (const char* name :
       {"already_packed", "box_b_rotated", "box_c_rotated", "design_example", "five_objects",
        "flip_needed", "four_objects", "one_object", "plate_does_not_fit", "rotation_needed",
        "seven_objects", "six_objects", "stack_apple_in_cup", "stack_cup_in_can", "three_objects",
        "two_objects"}) {
    const SceneSpec s = LoadScene(Scenes() + name + ".json", Cat());
    const PackabilityResult r = CheckPackable(s, Cat());
    const std::string expect = s.expect.plan_status.value_or("-");
    std::printf("%-20s %-16s packable=%d outside=%d  %s\n", name, expect.c_str(), r.packable,
                r.groups_outside, r.why.c_str());
    if (expect == "solved" || expect == "already_packed") {
      EXPECT_TRUE(r.packable) << name;
    }
  }
}

TEST(PaperScene, HistogramFollowsTableIII) {
  constexpr int kScenes = 240;
  int hist[8] = {};
  long draws = 0;
  int exact = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (uint64_t seed = 0; seed < kScenes; ++seed) {
    PaperSceneInfo info;
    const SceneSpec s = PaperScene(seed, Cat(), &info);
    ASSERT_TRUE(info.packable) << seed;
    const PackabilityResult r = CheckPackable(s, Cat());
    ASSERT_TRUE(r.packable) << seed;
    ASSERT_EQ(r.groups_outside, info.groups_outside);
    ASSERT_EQ(GroupsOutside(s, Cat()), info.groups_outside);
    ASSERT_GE(info.groups_outside, 0);
    ASSERT_LE(info.groups_outside, 7);
    ++hist[info.groups_outside];
    draws += info.draws;
    exact += info.exact;
    EXPECT_NO_THROW(ParseScene(SceneToJson(s).dump(), "paper.json", Cat())) << seed;
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("L     paper  got\n");
  for (int l = 0; l < 8; ++l)
    std::printf("%d  %7.1f  %4d\n", l, kPaperPlanLengthCounts[l], hist[l]);
  std::printf("exact %d/%d, %.1f draws per scene, %.2f ms per scene\n", exact, kScenes,
              static_cast<double>(draws) / kScenes, ms / kScenes);
  for (int l = 0; l < 8; ++l) {
    EXPECT_GE(hist[l], 0.75 * kPaperPlanLengthCounts[l]) << "L = " << l;
    EXPECT_LE(hist[l], 1.25 * kPaperPlanLengthCounts[l]) << "L = " << l;
  }
}

TEST(PaperScene, SameSeedSameScene) {
  std::set<std::string> dumps;
  for (uint64_t seed : {0ull, 1ull, 17ull, 239ull, 123456789ull}) {
    const std::string a = SceneToJson(PaperScene(seed, Cat())).dump();
    EXPECT_EQ(a, SceneToJson(PaperScene(seed, Cat())).dump()) << seed;
    dumps.insert(a);
    const std::string b = SceneToJson(RandomPackableScene(seed, Cat())).dump();
    EXPECT_EQ(b, SceneToJson(RandomPackableScene(seed, Cat())).dump()) << seed;
    EXPECT_TRUE(CheckPackable(RandomPackableScene(seed, Cat()), Cat()).packable) << seed;
    EXPECT_EQ(PaperTargetLength(seed), PaperTargetLength(seed));
  }
  EXPECT_EQ(dumps.size(), 5u);
}

TEST(PaperScene, RandomPackableSceneIsARandomSceneDraw) {
  int first_draw = 0;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const SceneSpec s = RandomPackableScene(seed, Cat());
    EXPECT_TRUE(CheckPackable(s, Cat()).packable) << seed;
    const uint64_t first = Rng::Derive(Rng::Derive(seed, kBenchStreamSalt), 0);
    if (SceneToJson(s).dump() == SceneToJson(RandomScene(first, Cat())).dump()) {
      ++first_draw;
    }
  }
  EXPECT_GT(first_draw, 10);  // most random scenes are packable at the first draw
}

}  // namespace
}  // namespace simip::sim
