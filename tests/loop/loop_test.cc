// Planner and closed loop on real renders: the conformance threshold of issue 3 over rendered
// random scenes, and imagination vs physics fidelity.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/rng.h"
#include "loop/bench.h"
#include "loop/closed_loop.h"
#include "loop/metrics.h"
#include "loop/perception_audit.h"
#include "planner/model_depth.h"
#include "planner/perception.h"
#include "planner/pose_dictionary.h"
#include "planner/search.h"
#include "sim/dataset/generator.h"
#include "sim/physics/world.h"
#include "sim/physics/world_gripper.h"
#include "sim/render/capture.h"
#include "sim/spec/distractors.h"
#include "sim/spec/packability.h"

namespace simip::loop {
namespace {

const sim::AssetCatalogue& Cat() { return sim::AssetCatalogue::Default(); }

/// A robot's step that puts the object it touches under `grasp` (its footprint centre believed
/// at `object_W`) with that centre onto `place`, unturned (DerivedContactTarget).
sim::GripperCommand PutAt(const sim::World& world, const Eigen::Vector3d& grasp,
                          const Eigen::Vector3d& object_W, const Eigen::Vector3d& place) {
  const sim::RayHit h = world.RayDown(grasp.x(), grasp.y());
  sim::GripperCommand cmd;
  cmd.grasp_W = h.p_W;
  cmd.place_gripper_W = DerivedContactTarget(place, 0, h.p_W, object_W);
  return cmd;
}

const planner::PoseDictionary& Dict() {
  static const planner::PoseDictionary d =
      planner::PoseDictionary::Load(std::string(SIMIP_SOURCE_DIR) + "/models/posedict");
  return d;
}

sim::Renderer& SharedRenderer() {
  static sim::Renderer r(Cat());
  return r;
}

/// The oracle's parse of a capture's top view, as the closed loop makes it.
planner::ParsedScene OracleParse(const sim::Capture& cap) {
  planner::PerceptionOptions po;
  po.dictionary = &Dict();
  return planner::OraclePerception(po).Parse(
      planner::Observe(cap.views[0], planner::kOracleChannels, IdentityFromLabels(cap.labels)));
}

// Over 50 rendered bench scenes (packable by the independent geometric check, not by the
// planner's own model), dfs reaches an imagined "nothing outside" in 34 (seeded, so the figure
// is the same on every run); the floor guards against regressions. Under the old filter, which
// copied the planner's action model, it was 45 or more: the gap is what the planner cannot do
// (see results.md's failure classes).
TEST(PlannerOnRenders, DfsPacksMostIndependentlyPackableScenesInImagination) {
  int packed = 0, scenes = 0;
  for (int i = 0; i < 50; ++i) {
    const sim::SceneSpec scene = BenchScene(1, i, Cat());
    ASSERT_TRUE(sim::CheckPackable(scene, Cat()).packable);
    sim::World world(scene, Cat());
    world.Settle();
    const sim::Capture cap =
        sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
    planner::PerceptionOptions po;
    po.dictionary = &Dict();
    planner::PlannerOptions opt;
    opt.method = planner::SearchMethod::kDfs;
    opt.seed = 1000 + i;
    const planner::Plan plan = planner::PlanView(
        planner::Observe(cap.views[0], planner::kOracleChannels, IdentityFromLabels(cap.labels)),
        planner::OraclePerception(po), &Dict(), opt);
    ++scenes;
    if (planner::ImaginedOutsideCount(plan) == 0 && planner::FirstInvalidStep(plan, opt) < 0) {
      ++packed;
    }
  }
  EXPECT_GE(packed, 32) << packed << " of " << scenes;
}

RunResult RunDesignExample(const std::string& method) {
  const sim::SceneSpec scene =
      sim::LoadScene(std::string(SIMIP_SOURCE_DIR) + "/scenes/design_example.json", Cat());
  LoopOptions lo;
  lo.method = *MethodFromName(method);
  lo.timing = false;
  lo.keep_images = false;
  return RunClosedLoop(scene, Cat(), &Dict(), SharedRenderer(), lo);
}

// What the planner imagined is what physics did: each moved object's imagined mask overlaps its
// render after execution with IoU ≥ 0.75 (0.85 on average; a cup carrying an apple is the
// hardest case), centroids within 5 mm. The 240-scene bench median is the headline figure.
TEST(ClosedLoop, ImaginationMatchesPhysicsOnTheDesignExample) {
  const RunResult run = RunDesignExample("simip");
  EXPECT_TRUE(run.imagined_success);
  EXPECT_TRUE(run.executed_success) << run.failure_class;
  ASSERT_FALSE(run.steps.empty());
  double sum = 0;
  for (const StepRecord& s : run.steps) sum += s.mask_iou;
  EXPECT_GE(sum / run.steps.size(), 0.85);
  for (const StepRecord& s : run.steps) {
    EXPECT_TRUE(s.executed_ok) << s.planned.object << ": " << s.failure;
    EXPECT_GE(s.mask_iou, 0.75) << s.planned.object;
    EXPECT_LT(s.centroid_err_mm, 5.0) << s.planned.object;
    EXPECT_GT(s.psnr_db, 25.0) << s.planned.object;
  }
  EXPECT_TRUE(run.outside_after.empty());
}

TEST(ClosedLoop, SameInputsSameRunJson) {
  EXPECT_EQ(RunToJson(RunDesignExample("simip")).dump(),
            RunToJson(RunDesignExample("simip")).dump());
}

TEST(ClosedLoop, ReplanningMethodReplansAfterEveryStep) {
  // Re-plans on the real render after every executed step; the planner alone decides it is
  // done (its own parse says already packed), so the last re-plan makes no step.
  const RunResult run = RunDesignExample("simip-replan");
  ASSERT_FALSE(run.steps.empty());
  EXPECT_EQ(run.replans, static_cast<int>(run.steps.size()));
  EXPECT_TRUE(run.imagined_success);
}

TEST(ClosedLoop, RandomBaselineTakesAsManyStepsAsObjectsOutside) {
  const RunResult run = RunDesignExample("random");
  EXPECT_EQ(run.steps.size(), run.outside_before.size() - 1);  // the apple rides in the cup
}

}  // namespace
}  // namespace simip::loop

namespace simip::loop {
namespace {

// box_a at the table's centre and the green cuboid (120 mm, long side along x) beside it.
sim::SceneSpec CuboidBesideBoxA() {
  return sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": 0, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "green_cuboid", "asset": "green_cuboid", "x": 0.35, "y": -0.25,
                 "yaw_deg": 0}]})",
                         "s.json", Cat());
}

/// The oracle's parse of the world's top view as it is now.
planner::ParsedScene OracleParseOf(const sim::World& world, const CameraRig& rig) {
  return OracleParse(sim::CaptureState(world.State(), Cat(), SharedRenderer(), rig, false));
}

/// The top camera's pixel of a world point.
cv::Point TopPixel(const CameraRig& rig, const Eigen::Vector3d& p_W) {
  const auto px = rig.top.Project(p_W);
  return px ? cv::Point(static_cast<int>(std::lround(px->x())),
                        static_cast<int>(std::lround(px->y())))
            : cv::Point(-1, -1);
}

// Box walls and dividers are where nothing may be put (the paper's Table I, obstruct): a
// placement across a divider or onto a rim is rejected in imagination, and the same placement
// executed in physics fails the strict judge.
TEST(Obstruct, AcrossADividerOrOntoARimIsRejectedAndFailsTheJudge) {
  const sim::SceneSpec scene = CuboidBesideBoxA();
  const CameraRig rig = CameraRig::Default();
  const sim::AssetDef& box = Cat().Get("box_a");
  const sim::Compartment* c1 = box.FindCompartment("compartment_1");
  // 20 mm left of the divider between compartments 1 and 2: the 120 mm cuboid, long side along
  // x, reaches 40 mm over it. And the middle of the +x outer wall's top.
  const Eigen::Vector3d across(c1->max_m.x() - 0.020, (c1->min_m.y() + c1->max_m.y()) / 2,
                               box.bottom);
  const Eigen::Vector3d rim(box.size.x() / 2 - box.wall / 2, 0.0, box.size.z());
  for (const Eigen::Vector3d& p : {across, rim}) {
    sim::World world(scene, Cat());
    world.Settle();
    const planner::ParsedScene parsed = OracleParseOf(world, rig);
    ASSERT_EQ(parsed.layers.size(), 1u);
    planner::Imagination im(parsed, &Dict(), {}, 0);
    const planner::Action a{parsed.layers[0].id, 0, false, TopPixel(rig, p)};
    const planner::ActionCheck check = im.Check(a, true);
    EXPECT_FALSE(check.valid()) << planner::VerdictName(check.verdict) << " " << check.conflict_px;
    // The robot does it anyway.
    const std::vector<sim::BodyState> states = world.State();
    const sim::BodyState& cub = *sim::FindBody(states, "green_cuboid");
    const Eigen::Vector3d c = cub.X_WO.translation();
    sim::WorldGripper gripper(world);
    const sim::ExecutionResult r =
        sim::ExecuteAction(gripper, PutAt(world, c, Eigen::Vector3d(c.x(), c.y(), 0.0), p));
    ASSERT_TRUE(r.grasped);
    const sim::SceneVerdict v = sim::JudgeScene(world.State(), Cat());
    ASSERT_EQ(v.objects.size(), 1u);
    EXPECT_FALSE(v.objects[0].packed) << v.objects[0].kind << " " << v.objects[0].why;
    EXPECT_NE(v.objects[0].kind, "compartment");
  }
}

// The grasp point of an object with nothing in it is above the middle of its footprint, not on
// its rim: over 20 rendered bench scenes, a ray straight down through every such object's grasp
// point takes that object, within 6 mm of its true footprint centre (a cup's rim mid-line is
// 35-40 mm from it, its wall 3 mm thick). Objects holding something are taken elsewhere.
TEST(Grasp, EmptyObjectsAreTakenAboveTheirFootprintCentre) {
  int checked = 0, containers = 0;
  double worst_mm = 0;
  for (int i = 0; i < 20; ++i) {
    sim::World world(BenchScene(1, i, Cat(), "paper"), Cat());
    world.Settle();
    const std::vector<sim::BodyState> states = world.State();
    const sim::Capture cap =
        sim::CaptureState(states, Cat(), SharedRenderer(), CameraRig::Default(), false);
    const planner::ParsedScene parsed = OracleParse(cap);
    for (const planner::Layer& l : parsed.layers) {
      if (!l.model || !l.children.empty()) continue;
      const sim::BodyState* b = sim::FindBody(states, l.name);
      ASSERT_NE(b, nullptr) << l.name;
      const int body = static_cast<int>(b - states.data());
      // Partly hidden objects (under a plate's rim, behind a wall) see only part of their top.
      if (cv::countNonZero(cap.views[0].instance == b->id) <
          0.9 * cv::countNonZero(cap.views[0].amodal.at(b->id)))
        continue;
      const Eigen::Vector3d g = planner::GraspPoint(parsed, l);
      const Eigen::Vector3d axis = b->X_WO * world.asset(body).LocalBounds().center();
      const double mm = (g - axis).head<2>().norm() * 1000.0;
      worst_mm = std::max(worst_mm, mm);
      EXPECT_LT(mm, 6.0) << "scene " << i << " " << l.name;
      EXPECT_EQ(world.RayDown(g.x(), g.y()).body, body) << "scene " << i << " " << l.name;
      ++checked;
      containers += l.IsContainer();
    }
  }
  EXPECT_GE(checked, 40);
  EXPECT_GE(containers, 15);
  std::printf("%d objects (%d containers), worst %.1f mm from the footprint centre\n", checked,
              containers, worst_mm);
}

// Room (ValidityOptions::room_m, 8 mm): a lying cuboid 5 mm from a compartment's wall is valid
// (the 3 mm clearance is free) but has no room; in the compartment's middle it has. With
// room_m = 0 nothing is counted.
TEST(Obstruct, FiveMillimetresFromAWallIsValidWithoutRoom) {
  const sim::SceneSpec scene = CuboidBesideBoxA();
  const CameraRig rig = CameraRig::Default();
  const sim::AssetDef& box = Cat().Get("box_a");
  const sim::Compartment* c2 = box.FindCompartment("compartment_2");
  const double cy = (c2->min_m.y() + c2->max_m.y()) / 2;
  // The 120 mm cuboid, long side along x, its -x end 5 mm from the wall; and in the middle.
  const Eigen::Vector3d tight(c2->min_m.x() + 0.060 + 0.005, cy, box.bottom);
  const Eigen::Vector3d middle((c2->min_m.x() + c2->max_m.x()) / 2, cy, box.bottom);
  sim::World world(scene, Cat());
  world.Settle();
  const planner::ParsedScene parsed = OracleParseOf(world, rig);
  ASSERT_EQ(parsed.layers.size(), 1u);
  planner::Imagination im(parsed, &Dict(), {}, 0);
  const planner::Action at_wall{parsed.layers[0].id, 0, false, TopPixel(rig, tight)};
  const planner::ActionCheck c = im.Check(at_wall, true);
  ASSERT_TRUE(c.valid()) << planner::VerdictName(c.verdict) << " " << c.conflict_px;
  EXPECT_EQ(c.conflict_px, 0);
  EXPECT_GT(im.Room(at_wall, c), 0);
  const planner::Action in_middle{parsed.layers[0].id, 0, false, TopPixel(rig, middle)};
  const planner::ActionCheck m = im.Check(in_middle, true);
  ASSERT_TRUE(m.valid());
  EXPECT_EQ(im.Room(in_middle, m), 0);
  planner::ValidityOptions none;
  none.room_m = 0;
  planner::Imagination off(parsed, &Dict(), none, 0);
  EXPECT_EQ(off.Room(at_wall, off.Check(at_wall, true)), 0);
}

/// What the oracle perception is given of `scene` once settled: the top view and its labels.
planner::Observation SettledObservation(const sim::SceneSpec& scene) {
  sim::World world(scene, Cat());
  world.Settle();
  const sim::Capture cap =
      sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
  return planner::Observe(cap.views[0], planner::kOracleChannels, IdentityFromLabels(cap.labels));
}

/// Greedy and dfs plans of a scene, seeds 1…20, with the placement preferences
/// (PlannerOptions::least_conflict) and without.
struct PreferencePlans {
  std::string label;
  planner::Plan with, without;
};
std::vector<PreferencePlans> PlansWithAndWithoutPreferences(const sim::SceneSpec& scene) {
  const planner::Observation obs = SettledObservation(scene);
  planner::PerceptionOptions po;
  po.dictionary = &Dict();
  std::vector<PreferencePlans> out;
  for (const planner::SearchMethod m :
       {planner::SearchMethod::kGreedy, planner::SearchMethod::kDfs}) {
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      planner::PlannerOptions opt;
      opt.method = m;
      opt.seed = seed;
      PreferencePlans p;
      p.label = std::string(planner::SearchMethodName(m)) + " seed " + std::to_string(seed);
      p.with = planner::PlanView(obs, planner::OraclePerception(po), &Dict(), opt);
      opt.least_conflict = false;
      p.without = planner::PlanView(obs, planner::OraclePerception(po), &Dict(), opt);
      out.push_back(std::move(p));
    }
  }
  return out;
}

// Stacking is the fallback: with free compartments, neither greedy nor dfs puts the apple into
// the cup (in the shuffled order of the paper's dfs it did for some seeds), and both pack.
TEST(Search, CompartmentsBeforeContainers) {
  const sim::SceneSpec scene = sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": 0, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "yellow_cup", "asset": "yellow_cup", "x": 0.35, "y": -0.25, "yaw_deg": 0},
                {"name": "red_apple", "asset": "red_apple", "x": -0.10, "y": 0.28, "yaw_deg": 0}]})",
                                               "s.json", Cat());
  int stacked_without = 0;
  for (const PreferencePlans& p : PlansWithAndWithoutPreferences(scene)) {
    ASSERT_EQ(p.with.steps.size(), 2u) << p.label;
    for (const planner::PlanStep& st : p.with.steps) {
      EXPECT_EQ(st.target_class, "compartment")
          << p.label << ": " << st.object << " into " << st.target;
    }
    for (const planner::PlanStep& st : p.without.steps)
      stacked_without += st.target_class != "compartment";
  }
  // Without the preference the shuffled order does stack somewhere (the test means something).
  EXPECT_GT(stacked_without, 0);
}

// Turning an object over is the last resort among placements with the same room: the lying
// 120 mm cuboid has room in box_a's large compartments as it lies, and stood up it also has
// room in the small ones. Greedy and dfs never flip it; in the shuffled order without the
// preference some seeds stand it up.
TEST(Search, NoFlipWhereLyingHasTheSameRoom) {
  const sim::SceneSpec scene = sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": 0, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "green_cuboid", "asset": "green_cuboid", "x": 0.35, "y": -0.25,
                 "yaw_deg": 0}]})",
                                               "s.json", Cat());
  int flipped_without = 0;
  for (const PreferencePlans& p : PlansWithAndWithoutPreferences(scene)) {
    ASSERT_EQ(p.with.steps.size(), 1u) << p.label;
    EXPECT_FALSE(p.with.steps[0].flip) << p.label << " into " << p.with.steps[0].target;
    for (const planner::PlanStep& st : p.without.steps) flipped_without += st.flip;
  }
  EXPECT_GT(flipped_without, 0);
}

// A place-on surface higher than the support under part of the footprint is uneven ground, not
// free floor: a cuboid stood up with one corner over a plate's edge would stand on two levels
// and tip. Imagination rejects it; the same placement clear of the plate is valid.
TEST(Obstruct, StandingPartlyOnAPlateIsAConflict) {
  const sim::AssetDef& box = Cat().Get("box_b");
  const sim::Compartment* c1 = box.FindCompartment("compartment_1");
  const double cy = (c1->min_m.y() + c1->max_m.y()) / 2;
  // The 160 mm plate against compartment 1's -x wall; 58 mm of floor left on its +x side.
  const double plate_x = c1->min_m.x() + 0.082;
  const sim::SceneSpec scene = sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_b", "x": 0, "y": 0, "yaw_deg": 0},
    "objects": [{"name": "blue_plate", "asset": "blue_plate", "x": -0.10, "y": 0.28, "yaw_deg": 0},
                {"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.15, "y": 0.30,
                 "yaw_deg": 0}]})",
                                               "s.json", Cat());
  const CameraRig rig = CameraRig::Default();
  sim::World world(scene, Cat());
  world.Settle();
  // The robot puts the plate there (scene files drop objects at a compartment's centre).
  sim::WorldGripper gripper(world);
  ASSERT_TRUE(sim::ExecuteAction(gripper, PutAt(world, Eigen::Vector3d(-0.10, 0.28, 0.01),
                                                Eigen::Vector3d(-0.10, 0.28, 0.0),
                                                Eigen::Vector3d(plate_x, cy, box.bottom)))
                  .grasped);
  const sim::Capture cap = sim::CaptureState(world.State(), Cat(), SharedRenderer(), rig, false);
  const planner::ParsedScene parsed = OracleParse(cap);
  const planner::Layer* cub = nullptr;
  for (const auto& l : parsed.layers) cub = l.name == "blue_cuboid" ? &l : cub;
  ASSERT_NE(cub, nullptr);
  planner::Imagination im(parsed, &Dict(), {}, 0);
  const auto check_at = [&](double x) {
    const auto px = rig.top.Project(Eigen::Vector3d(x, cy, box.bottom));
    EXPECT_TRUE(px);
    const planner::Action a{
        cub->id, 0, true,
        cv::Point(static_cast<int>(std::lround(px->x())), static_cast<int>(std::lround(px->y())))};
    return im.Check(a, true);
  };
  // Footprint centre 18 mm from the plate's edge: a 50 x 40 mm footprint reaches ≥ 2 mm onto it
  // whichever way it is turned.
  const planner::ActionCheck on_edge = check_at(plate_x + 0.080 + 0.018);
  EXPECT_FALSE(on_edge.valid()) << planner::VerdictName(on_edge.verdict);
  EXPECT_GE(on_edge.conflict_px, 30);
  // 30 mm further, the footprint is on the floor with room between plate and divider.
  const planner::ActionCheck clear = check_at(plate_x + 0.080 + 0.031);
  EXPECT_TRUE(clear.valid()) << planner::VerdictName(clear.verdict) << " " << clear.conflict_px;
}

// The perception audit (Table V, the `perception` failure class): the oracle's parse agrees
// with the labels; a parse missing an object, with a wrong class, or a ghost, is caught.
TEST(PerceptionAudit, OracleParseAgreesAndTamperedParsesAreCaught) {
  const sim::SceneSpec scene =
      sim::LoadScene(std::string(SIMIP_SOURCE_DIR) + "/scenes/three_objects.json", Cat());
  sim::World world(scene, Cat());
  world.Settle();
  const sim::Capture cap =
      sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
  const planner::ParsedScene parsed = OracleParse(cap);
  const PerceptionAudit ok = AuditPerception(parsed, cap.views[0], cap.labels);
  EXPECT_FALSE(ok.differs()) << AuditToJson(ok).dump();
  EXPECT_GT(ok.instance_miou, 0.97);
  EXPECT_GT(ok.affordance_miou, 0.9);
  EXPECT_GT(ok.detection_map, 0.9);
  ASSERT_GE(parsed.layers.size(), 2u);

  planner::ParsedScene missing = parsed;
  const std::string gone = missing.layers.back().name;
  missing.layers.pop_back();
  missing.root_order.erase(
      std::remove(missing.root_order.begin(), missing.root_order.end(), parsed.layers.back().id),
      missing.root_order.end());
  for (auto& l : missing.layers) {
    l.children.erase(std::remove(l.children.begin(), l.children.end(), parsed.layers.back().id),
                     l.children.end());
  }
  missing.Recompose();
  const PerceptionAudit m = AuditPerception(missing, cap.views[0], cap.labels);
  EXPECT_EQ(m.missed, std::vector<std::string>{gone});
  EXPECT_LT(m.instance_miou, ok.instance_miou);
  EXPECT_LT(m.detection_map, ok.detection_map);

  planner::ParsedScene relabelled = parsed;
  relabelled.layers.front().cls =
      relabelled.layers.front().cls == ObjectClass::kCan ? ObjectClass::kCup : ObjectClass::kCan;
  const PerceptionAudit c = AuditPerception(relabelled, cap.views[0], cap.labels);
  EXPECT_EQ(c.wrong_class.size(), 1u);
  EXPECT_TRUE(c.differs());
}

// A learned mask is rarely exact at the edge. One pixel short of a bowl's rim, the rim's depth
// (5 cm up) used to be spread under the bowl as its support; one pixel over, the table seen
// past the rim became part of its 3-D footprint (11% larger in area). With the learned
// perception's margin the layer keeps the exact mask's support and footprint.
TEST(Perception, UncertainMaskEdgesKeepSupportAndFootprint) {
  const sim::SceneSpec scene = sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_c", "x": 0.264, "y": -0.09, "yaw_deg": 85},
    "objects": [{"name": "blue_bowl", "asset": "blue_bowl", "x": -0.03, "y": -0.14, "yaw_deg": 0},
                {"name": "yellow_cup", "asset": "yellow_cup", "x": -0.04, "y": 0.07,
                 "yaw_deg": 0}]})",
                                               "s.json", Cat());
  sim::World world(scene, Cat());
  world.Settle();
  const sim::Capture cap =
      sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
  const View& view = cap.views[0];
  planner::LabelMaps maps;
  maps.instance = view.instance;
  maps.class_id = view.class_id;
  maps.affordance = view.affordance;
  maps.part = view.part;
  maps.depth = view.depth;
  planner::PerceptionOptions po;
  po.dictionary = &Dict();
  const auto bowl_of = [](const planner::ParsedScene& s) {
    const planner::Layer* bowl = nullptr;
    for (const auto& l : s.layers) bowl = l.cls == ObjectClass::kBowl ? &l : bowl;
    return bowl;
  };
  const planner::ParsedScene exact = planner::BuildParsedScene(view.rgb, view.camera, maps, po);
  const planner::Layer* truth = bowl_of(exact);
  ASSERT_TRUE(truth && truth->model);
  const double true_area = cv::contourArea(truth->model->footprint_O);
  EXPECT_NEAR(truth->origin_W.z(), 0.0, 0.002);
  po.mask_margin_px = 3;
  const uint16_t id = static_cast<uint16_t>(truth->id);
  const cv::Mat bowl = view.instance == id;
  for (const int grow : {-1, 1}) {
    // The bowl's mask one pixel short of its edge (those pixels go to nobody) or one pixel
    // over (onto the table).
    cv::Mat changed;
    if (grow < 0) {
      cv::erode(bowl, changed, cv::Mat());
    } else {
      cv::dilate(bowl, changed, cv::Mat());
      changed &= view.instance == 0;
      changed |= bowl;
    }
    planner::LabelMaps m = maps;
    m.instance = view.instance.clone();
    m.instance.setTo(0, bowl & ~changed);
    m.instance.setTo(id, changed);
    m.class_id = view.class_id.clone();
    m.class_id.setTo(0, bowl & ~changed);
    m.class_id.setTo(static_cast<int>(ObjectClass::kBowl), changed);
    const planner::ParsedScene parsed = planner::BuildParsedScene(view.rgb, view.camera, m, po);
    const planner::Layer* b = bowl_of(parsed);
    ASSERT_TRUE(b && b->model) << grow;
    EXPECT_NEAR(b->origin_W.z(), 0.0, 0.002) << grow;
    EXPECT_NEAR(b->model->height, truth->model->height, 0.003) << grow;
    EXPECT_NEAR(cv::contourArea(b->model->footprint_O) / true_area, 1.0, 0.035) << grow;
  }
}

// Depth for RGB-only label maps from the pose dictionary's models: on a render, with the
// renderer's masks, the synthesized heights against the true depth's — the table exactly, the
// box floor to 2 mm, its walls (tops and faces), every object's top (95th percentile of its
// pixels' heights: what grasps and stacking read) within 6 mm, its pixels' median error within
// 10 mm and 90th percentile within 15 mm. Before round objects were cast against their
// profile, the cup's inner wall seen here but not where its entry was captured stood at the
// rim: median 12 mm and 90th percentile 82 mm off on the cup, 94 mm on the can; now 0.8 and
// 4.2 mm on the cup, 6.9 and 10.4 mm on the can.
TEST(Perception, DepthFromModelsMatchesRenderedHeights) {
  const sim::SceneSpec scene = sim::ParseScene(R"({"format": "simip-scene/1",
    "box": {"asset": "box_a", "x": -0.25, "y": 0.0, "yaw_deg": 0},
    "objects": [{"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.3, "y": -0.2,
                 "yaw_deg": 30, "lying": "vertical"},
                {"name": "yellow_cup", "asset": "yellow_cup", "x": 0.32, "y": 0.18, "yaw_deg": 0},
                {"name": "blue_bowl", "asset": "blue_bowl", "x": 0.08, "y": 0.2, "yaw_deg": 0},
                {"name": "red_apple", "asset": "red_apple", "x": 0.1, "y": -0.15, "yaw_deg": 0},
                {"name": "black_can", "asset": "black_can", "in": "box_a/compartment_1"}]})",
                                               "s.json", Cat());
  sim::World world(scene, Cat());
  world.Settle();
  const sim::Capture cap =
      sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
  const View& view = cap.views[0];
  planner::LabelMaps maps;
  maps.instance = view.instance;
  maps.class_id = view.class_id;
  maps.affordance = view.affordance;
  maps.identity = IdentityFromLabels(cap.labels);
  for (const auto& o : cap.labels.objects) maps.vertical[o.id] = o.vertical;
  std::map<int, Eigen::Vector2d> axes;
  const cv::Mat depth = planner::DepthFromModels(maps, view.camera, Dict(), &axes);
  ASSERT_EQ(depth.size(), view.depth.size());
  // The fits on two and three threads: the same depth and origins to the bit.
  for (int threads : {2, 3}) {
    std::map<int, Eigen::Vector2d> axes_n;
    const cv::Mat depth_n = planner::DepthFromModels(maps, view.camera, Dict(), &axes_n, threads);
    EXPECT_EQ(cv::norm(depth, depth_n, cv::NORM_INF), 0.0) << threads << " threads";
    ASSERT_EQ(axes_n.size(), axes.size());
    for (const auto& [id, a] : axes) EXPECT_EQ(axes_n.at(id), a) << id;
  }
  // Where the models were fitted (the layers' models are built about it): every object has an
  // origin, within 3 mm of the centre of its top surface as the true depth shows it (the
  // models' convention; 0.3–1.2 mm when this was written. Not the body frame: a standing
  // cuboid's is 20 mm from its top's centre).
  for (const auto& o : cap.labels.objects) {
    if (o.cls == ObjectClass::kBox) continue;
    ASSERT_TRUE(axes.count(o.id)) << o.name;
    std::vector<Eigen::Vector3d> pts;
    double top = -1;
    for (int y = 0; y < view.depth.rows; ++y) {
      for (int x = 0; x < view.depth.cols; ++x) {
        if (view.instance.at<uint16_t>(y, x) != o.id) continue;
        pts.push_back(view.camera.Unproject(x, y, view.depth.at<float>(y, x)));
        top = std::max(top, pts.back().z());
      }
    }
    Eigen::Vector2d c(0, 0);
    int n = 0;
    for (const auto& p : pts) {
      if (p.z() < top - 0.002) continue;
      c += p.head<2>();
      ++n;
    }
    ASSERT_GT(n, 0) << o.name;
    c /= n;
    EXPECT_LT((axes[o.id] - c).norm(), 0.003) << o.name;
  }
  const auto z_at = [&](const cv::Mat& d, int x, int y) {
    return view.camera.Unproject(x, y, d.at<float>(y, x)).z();
  };
  std::map<int, std::vector<double>> err, synth_h, true_h;
  std::vector<double> wall_err;
  double table_max = 0, floor_max = 0;
  for (int y = 0; y < depth.rows; y += 2) {
    for (int x = 0; x < depth.cols; x += 2) {
      const double e = std::abs(z_at(depth, x, y) - z_at(view.depth, x, y));
      const int id = view.instance.at<uint16_t>(y, x);
      const bool box = view.class_id.at<uchar>(y, x) == static_cast<int>(ObjectClass::kBox);
      if (id == 0) {
        table_max = std::max(table_max, e);
      } else if (box) {
        if (view.part.at<uchar>(y, x)) {
          floor_max = std::max(floor_max, e);
        } else {
          wall_err.push_back(e);
        }
      } else {
        err[id].push_back(e);
        synth_h[id].push_back(z_at(depth, x, y));
        true_h[id].push_back(z_at(view.depth, x, y));
      }
    }
  }
  EXPECT_LT(table_max, 0.001);
  EXPECT_LT(floor_max, 0.002);
  // The walls: their tops and the faces seen in perspective. With every wall pixel at the
  // wall tops the median was 7.3 mm off and the 90th percentile 53 mm (a face stood over the
  // compartment beside it); followed down to the seen floor and table, 0.1 and 2.9 mm.
  ASSERT_FALSE(wall_err.empty());
  EXPECT_LT(Quantile(wall_err, 0.5), 0.002);
  EXPECT_LT(Quantile(wall_err, 0.9), 0.006);
  ASSERT_EQ(err.size(), 5u);
  for (auto& [id, e] : err) {
    std::sort(e.begin(), e.end());
    EXPECT_LT(e[e.size() / 2], 0.010) << "object " << id;
    EXPECT_LT(e[e.size() * 9 / 10], 0.015) << "object " << id;
    EXPECT_NEAR(Quantile(synth_h[id], 0.95), Quantile(true_h[id], 0.95), 0.006) << "object " << id;
  }
}

}  // namespace
}  // namespace simip::loop

namespace simip::loop {
namespace {

std::string SceneKey(sim::SceneSpec s) {
  s.file.clear();
  return sim::SceneToJson(s).dump();
}

// A cup seen on one side of the camera and imagined on the other: its inside (the floor it
// showed) is seen only through its rim there, the wall nearest the camera hides the rest. The
// imagined hole pixels must be hole pixels of the cup rendered at that place (7% are not, at
// the rim's edge); without the rim's clip the floor's points spilled over the near wall (a
// double exposure) and 40% were not.
TEST(Imagination, AContainersInsideIsSeenOnlyThroughItsRim) {
  auto scene_with_cup_at = [](double x, double y) {
    return sim::ParseScene(R"({"format": "simip-scene/1",
      "box": {"asset": "box_a", "x": -0.25, "y": 0.0, "yaw_deg": 0},
      "objects": [{"name": "yellow_cup", "asset": "yellow_cup", "x": )" +
                               std::to_string(x) + R"(, "y": )" + std::to_string(y) +
                               R"(, "yaw_deg": 0}]})",
                           "s.json", Cat());
  };
  const Eigen::Vector2d from(0.33, 0.12), to(-0.05, -0.28);
  auto capture = [&](const Eigen::Vector2d& at) {
    sim::World world(scene_with_cup_at(at.x(), at.y()), Cat());
    world.Settle();
    return sim::CaptureState(world.State(), Cat(), SharedRenderer(), CameraRig::Default(), false);
  };
  const sim::Capture start = capture(from), truth = capture(to);
  const planner::ParsedScene parsed = OracleParse(start);
  const planner::Layer* cup = nullptr;
  for (const auto& l : parsed.layers) {
    if (l.cls == ObjectClass::kCup) cup = &l;
  }
  ASSERT_NE(cup, nullptr);
  ASSERT_NE(cup->model, nullptr);
  cv::Rect box;
  const Eigen::Vector3d origin =
      cup->origin_W + Eigen::Vector3d(to.x() - from.x(), to.y() - from.y(), 0.0);
  const planner::Appearance a = cup->model->Render(origin, cup->yaw_rad, &box);
  const cv::Mat& true_aff = truth.views[0].affordance;
  int hole = 0, outside_opening = 0;
  for (int y = 0; y < a.mask.rows; ++y) {
    for (int x = 0; x < a.mask.cols; ++x) {
      if (!a.mask.at<uchar>(y, x) || !(a.affordance.at<uchar>(y, x) & kHole)) continue;
      const cv::Point p(box.x + x, box.y + y);
      if (!cv::Rect(0, 0, true_aff.cols, true_aff.rows).contains(p)) continue;
      ++hole;
      if (!(true_aff.at<uchar>(p) & kHole)) ++outside_opening;
    }
  }
  ASSERT_GT(hole, 500);
  EXPECT_LT(outside_opening, hole / 10) << outside_opening << " of " << hole;
}

// Distractors are the scene's but not the task's: labelled with class `distractor` (instance,
// class, amodal), left where they are by the planner, not judged; the design example with
// three of them between and beside its objects is packed as without them.
TEST(Distractors, LabelledLeftAloneAndNotJudged) {
  sim::AssetCatalogue cat = Cat();
  const std::vector<std::string> pool = sim::DistractorPool(cat);
  sim::SceneSpec scene =
      sim::LoadScene(std::string(SIMIP_SOURCE_DIR) + "/scenes/design_example.json", cat);
  const size_t task_objects = scene.objects.size();
  Rng rng(5);
  sim::AddDistractors(scene, cat, pool, 3, rng);
  ASSERT_EQ(scene.objects.size(), task_objects + 3);
  sim::Renderer renderer(cat);
  {
    sim::World world(scene, cat);
    world.Settle();
    const sim::Capture cap =
        sim::CaptureState(world.State(), cat, renderer, CameraRig::Default(), false);
    int labelled = 0;
    for (const ObjectLabel& o : cap.labels.objects) {
      if (!IsDistractor(o.cls)) continue;
      ++labelled;
      EXPECT_EQ(std::string(ClassName(o.cls)), "distractor");
      EXPECT_GT(cv::countNonZero(cap.views[0].instance == o.id), 50) << o.name;
      EXPECT_GT(cv::countNonZero(cap.views[0].class_id == static_cast<int>(o.cls)), 50);
      EXPECT_TRUE(cap.views[0].amodal.count(o.id)) << o.name;
    }
    EXPECT_EQ(labelled, 3);
    // The judge sees the task's objects only.
    const sim::SceneVerdict v = sim::JudgeScene(world.State(), cat, {}, {});
    EXPECT_EQ(v.objects.size(), task_objects);
  }
  LoopOptions lo;
  lo.method = *MethodFromName("simip");
  lo.timing = false;
  lo.keep_images = false;
  const RunResult run = RunClosedLoop(scene, cat, &Dict(), renderer, lo);
  EXPECT_TRUE(run.executed_success) << run.failure_class;
  for (const StepRecord& s : run.steps) {
    EXPECT_EQ(s.planned.object.rfind("distractor", 0), std::string::npos) << s.planned.object;
  }
  for (const std::string& name : run.outside_before) {
    EXPECT_EQ(name.rfind("distractor", 0), std::string::npos) << name;
  }
}

// The bench never runs on a training scene: no bench scene of the random or paper set equals a
// scene `generate` draws, over the seeds the shipped networks were trained on (11, 12) and
// others. Without the salt the random set's scene g of seed 11 was often episode g of
// `generate --seed 11` (its second draw is the generator's formula).
TEST(BenchScenes, NoBenchSceneIsAGeneratedScene) {
  std::set<std::string> generated;
  for (const uint64_t seed : {0ull, 1ull, 2ull, 11ull, 12ull}) {
    for (int e = 0; e < 30; ++e) generated.insert(SceneKey(sim::EpisodeScene(seed, e, Cat())));
  }
  int unsalted_hits = 0;
  for (const uint64_t seed : {0ull, 1ull, 2ull, 11ull, 12ull}) {
    for (int g = 0; g < 30; ++g) {
      for (const char* set : {"random", "paper"}) {
        EXPECT_EQ(generated.count(SceneKey(BenchScene(seed, g, Cat(), set))), 0u)
            << set << ":" << seed << ":" << g;
      }
      // The unsalted stream's first packable draw, as the random set drew it before.
      for (int a = 0; a < sim::kPackableSceneDraws; ++a) {
        const sim::SceneSpec s = sim::RandomScene(
            simip::Rng::Derive(simip::Rng::Derive(seed, static_cast<uint64_t>(g)), a), Cat());
        if (!sim::CheckPackable(s, Cat()).packable) continue;
        unsalted_hits += generated.count(SceneKey(s)) > 0;
        break;
      }
    }
  }
  EXPECT_GT(unsalted_hits, 0);  // the test sees the collision it guards against
}

}  // namespace
}  // namespace simip::loop
