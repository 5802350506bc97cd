#include "sim/physics/executor.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <type_traits>

#include "sim/physics/judge.h"
#include "sim/physics/world_gripper.h"
#include "test_util.h"

namespace simip::sim {
namespace {

// The executor's wall, checked by the compiler: it drives a Gripper and cannot be handed a
// World.
static_assert(std::is_invocable_v<decltype(&ExecuteAction), Gripper&, const GripperCommand&,
                                  const ExecutorOptions&>);
static_assert(!std::is_invocable_v<decltype(&ExecuteAction), World&, const GripperCommand&,
                                   const ExecutorOptions&>);
static_assert(std::is_abstract_v<Gripper>);
static_assert(!std::is_constructible_v<Gripper&, World&>);

const char* kScene = R"({
  "format": "simip-scene/1",
  "box": {"asset": "box_a", "x": -0.22, "y": 0.05, "yaw_deg": 0},
  "objects": [
    {"name": "yellow_cup", "asset": "yellow_cup", "x": 0.15, "y": -0.12, "yaw_deg": 0},
    {"name": "red_apple",  "asset": "red_apple",  "in": "yellow_cup"},
    {"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.25, "y": 0.15, "yaw_deg": 30}
  ]
})";

// Room on the table: a bowl and a cuboid lying along x.
const char* kOpenScene = R"({
  "format": "simip-scene/1",
  "box": {"asset": "box_a", "x": -0.22, "y": 0.05, "yaw_deg": 0},
  "objects": [
    {"name": "blue_bowl", "asset": "blue_bowl", "x": 0.25, "y": -0.20, "yaw_deg": 0},
    {"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.25, "y": 0.15, "yaw_deg": 0}
  ]
})";

// A standing cup on the cuboid's way to the front of the table.
const char* kSweepScene = R"({
  "format": "simip-scene/1",
  "box": {"asset": "box_a", "x": -0.22, "y": 0.05, "yaw_deg": 0},
  "objects": [
    {"name": "blue_cuboid", "asset": "blue_cuboid", "x": 0.25, "y": 0.15, "yaw_deg": 0},
    {"name": "yellow_cup", "asset": "yellow_cup", "x": 0.25, "y": 0.0, "yaw_deg": 0}
  ]
})";

double Deg(double rad) { return rad * 180.0 / std::numbers::pi; }

class ExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override { Load(kScene); }
  void Load(const char* text) {
    scene_ = ParseScene(text, "scene.json", cat_);
    world_ = std::make_unique<World>(scene_, cat_);
    world_->Settle();
  }
  /// World point of the floor centre of `compartment` of box_a (at -0.22, 0.05, yaw 0).
  Eigen::Vector3d CompartmentFloor(const std::string& compartment) {
    const AssetDef& box = cat_.Get("box_a");
    const Compartment* c = box.FindCompartment(compartment);
    const Eigen::Vector2d mid = (c->min_m + c->max_m) / 2;
    return Eigen::Vector3d(mid.x() - 0.22, mid.y() + 0.05, box.bottom);
  }
  BodyState State(const std::string& name) { return Find(world_->State(), name); }
  /// A point on top of `name`, `dx` along its x axis (the test may read poses; the executor may
  /// not).
  Eigen::Vector3d Top(const std::string& name, double dx = 0) {
    const BodyState b = State(name);
    const AssetDef& a = cat_.Get(b.asset);
    return b.X_WO * Eigen::Vector3d(dx, 0, 0) + Eigen::Vector3d(0, 0, a.RestingHeight(b.vertical));
  }
  /// Where a planner that knew `name`'s true bounds would send the contact point.
  Eigen::Vector3d Target(const std::string& name, const Eigen::Vector3d& contact,
                         const GripperCommand& c, const Eigen::Vector3d& place) {
    const BodyState b = State(name);
    const Eigen::AlignedBox3d box = cat_.Get(b.asset).LocalBounds();
    std::vector<Eigen::Vector3d> corners;
    for (int i = 0; i < 8; ++i)
      corners.push_back(b.X_WO * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
    return ContactTarget(corners, contact, WristRotation(c.rotate_deg, c.flip, c.flip_axis_W),
                         place);
  }
  GripperCommand Cmd(const Eigen::Vector3d& grasp, const Eigen::Vector3d& target, double rot = 0) {
    GripperCommand c;
    c.grasp_W = grasp;
    c.place_gripper_W = target;
    c.rotate_deg = rot;
    return c;
  }
  ExecutionResult Execute(const GripperCommand& c, const ExecutorOptions& o = {}) {
    WorldGripper g(*world_);
    const ExecutionResult r = ExecuteAction(g, c, o);
    held_ = g.held_body();
    carried_ = g.carried();
    return r;
  }
  Eigen::Vector3d AxisOf(const std::string& name) { return State(name).X_WO.translation(); }
  double TiltDeg(const std::string& name) {
    const Eigen::Vector3d up = State(name).X_WO.linear() * Eigen::Vector3d::UnitZ();
    return Deg(std::acos(std::clamp(up.z(), -1.0, 1.0)));
  }

  const AssetCatalogue& cat_ = AssetCatalogue::Default();
  SceneSpec scene_;
  std::unique_ptr<World> world_;
  int held_ = -1;
  std::vector<int> carried_;
};

TEST_F(ExecutorTest, CupCarriesTheAppleIntoACompartment) {
  // Grasped at the rim: the ray hits the cup's wall, not the apple inside it.
  const Eigen::Vector3d g = Top("yellow_cup", cat_.Get("yellow_cup").radius - 0.0015);
  GripperCommand c = Cmd(g, Eigen::Vector3d::Zero());
  c.place_gripper_W = Target("yellow_cup", g, c, CompartmentFloor("compartment_5"));
  const ExecutionResult r = Execute(c);
  EXPECT_TRUE(r.grasped);
  EXPECT_EQ(held_, world_->FindBody("yellow_cup"));
  EXPECT_EQ(carried_, std::vector<int>{world_->FindBody("red_apple")});
  EXPECT_TRUE(r.released);
  EXPECT_FALSE(r.lost_grip);
  const auto s = world_->State();
  EXPECT_EQ(Find(s, "yellow_cup").container, "box_a/compartment_5");
  EXPECT_EQ(Find(s, "red_apple").container, "yellow_cup");
  EXPECT_TRUE(Find(s, "red_apple").inside_box);
  EXPECT_NEAR(Find(s, "blue_cuboid").X_WO.translation().x(), 0.25, 0.002);
}

TEST_F(ExecutorTest, GraspAtTheCupsCentreTakesTheAppleInIt) {
  const Eigen::Vector3d top = Top("yellow_cup");
  const RayHit hit = world_->RayDown(top.x(), top.y());
  GripperCommand c = Cmd(top, Eigen::Vector3d::Zero());
  c.place_gripper_W = Target("red_apple", hit.p_W, c, CompartmentFloor("compartment_1"));
  ASSERT_TRUE(Execute(c).grasped);
  EXPECT_EQ(held_, world_->FindBody("red_apple"));
  const auto s = world_->State();
  EXPECT_EQ(Find(s, "red_apple").container, "box_a/compartment_1");
  EXPECT_EQ(Find(s, "yellow_cup").container, "");
}

// What the gripper finds under a point is the true shape: a ray 1.5 mm or more beside the
// cuboid's edges or corners hits the table, 1.5 mm or more inside hits the cuboid.
TEST_F(ExecutorTest, RayDownHitsTheTrueShapeAtEdgesAndCorners) {
  const BodyState b = State("blue_cuboid");
  const Eigen::Vector3d half = Eigen::Vector3d(0.160, 0.050, 0.040) / 2;
  WorldGripper gripper(*world_);
  int checked = 0;
  for (double t = -1.0; t <= 1.0; t += 0.125) {
    for (double d : {-0.004, -0.0015, 0.0015, 0.004}) {
      const Eigen::Vector3d pts[] = {
          {t * half.x(), half.y() + d, 0},
          {half.x() + d, t * half.y(), 0},
          {(half.x() + d / std::sqrt(2.0)) * (t < 0 ? -1 : 1), half.y() + d / std::sqrt(2.0), 0}};
      for (const Eigen::Vector3d& p_O : pts) {
        const Eigen::Vector3d p = b.X_WO * p_O;
        const auto touch = gripper.CastDown(p.x(), p.y());
        ASSERT_TRUE(touch);
        EXPECT_EQ(touch->graspable, d < 0) << "t " << t << " d " << d << " at " << p.transpose();
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 17 * 4 * 3);
}

TEST_F(ExecutorTest, TheTableAndTheBoxAreNeverGrasped) {
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.3, -0.3, 0.0), CompartmentFloor("compartment_1"),
        Eigen::Vector3d(-0.22 + 0.196, 0.05, 0.07)}) {  // the box's +x wall top
    const int before = world_->steps_taken();
    const ExecutionResult r = Execute(Cmd(p, CompartmentFloor("compartment_2")));
    EXPECT_FALSE(r.grasped) << p.transpose();
    EXPECT_EQ(held_, -1);
    EXPECT_EQ(world_->steps_taken(), before);  // the world is untouched
  }
}

// The issue's case: a bowl held by its rim, 68 mm off its axis. A plan that sends the rim to
// where the bowl's centre should go puts the centre 68 mm beside it.
TEST_F(ExecutorTest, RimGraspedBowlLandsWhereTheGripperPutsItsRim) {
  Load(kOpenScene);
  const Eigen::Vector3d want(0.02, -0.25, 0.0);
  const Eigen::Vector3d rim = Top("blue_bowl", 0.068);
  const Eigen::Vector3d offset = rim - AxisOf("blue_bowl");
  // Aware of its offset: the rim goes to want + offset, the axis to want.
  ASSERT_TRUE(Execute(Cmd(rim, want + offset)).grasped);
  EXPECT_NEAR((AxisOf("blue_bowl") - want).head<2>().norm(), 0.0, 0.004);
  EXPECT_LT(TiltDeg("blue_bowl"), 2.0);

  Load(kOpenScene);
  // Forgetting it: the rim goes where the centre should.
  ASSERT_TRUE(Execute(Cmd(rim, Eigen::Vector3d(want.x(), want.y(), rim.z()))).grasped);
  const double missed = (AxisOf("blue_bowl") - want).head<2>().norm();
  EXPECT_NEAR(missed, 0.068, 0.004);
  EXPECT_NEAR((AxisOf("blue_bowl") + offset - want).head<2>().norm(), 0.0, 0.004);
}

TEST_F(ExecutorTest, CuboidTurnedAboutAnOffCentreGraspEndsWhereTheRigidTurnSays) {
  Load(kOpenScene);
  const BodyState start = State("blue_cuboid");
  const Eigen::Vector3d g = Top("blue_cuboid", 0.05);  // 50 mm off centre along its length
  const Eigen::Vector3d g_to(0.08, 0.03, g.z());
  const ExecutionResult r = Execute(Cmd(g, g_to, 90));
  ASSERT_TRUE(r.grasped);
  EXPECT_FALSE(r.lost_grip);
  // The rigid motion: turn 90° about the contact point, then carry the contact to g_to.
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d c0 = start.X_WO.translation();
  const Eigen::Vector3d expect = g_to + R * (c0 - g);
  const BodyState end = State("blue_cuboid");
  EXPECT_NEAR((end.X_WO.translation() - expect).head<2>().norm(), 0.0, 0.003)
      << end.X_WO.translation().transpose() << " vs " << expect.transpose();
  const Eigen::Vector3d x = end.X_WO.linear() * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x0 = start.X_WO.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(Deg(std::atan2(x.y(), x.x()) - std::atan2(x0.y(), x0.x())), 90.0, 2.0);
  EXPECT_LT(TiltDeg("blue_cuboid"), 2.0);
}

TEST_F(ExecutorTest, RollAndTurnStandTheCuboidUpInANarrowCompartment) {
  const Eigen::Vector3d g = Top("blue_cuboid");
  GripperCommand c = Cmd(g, Eigen::Vector3d::Zero(), 60);
  c.flip = true;
  c.flip_axis_W = State("blue_cuboid").X_WO.linear() * Eigen::Vector3d::UnitY();
  c.flip_axis_W.z() = 0;
  c.place_gripper_W = Target("blue_cuboid", g, c, CompartmentFloor("compartment_6"));
  const ExecutionResult r = Execute(c);
  EXPECT_TRUE(r.released);
  EXPECT_FALSE(r.lost_grip);
  const auto s = world_->State();
  EXPECT_TRUE(Find(s, "blue_cuboid").vertical);
  EXPECT_EQ(Find(s, "blue_cuboid").container, "box_a/compartment_6");
}

TEST_F(ExecutorTest, NoSnappingToCompartmentCentres) {
  // The cuboid put 12 mm off the compartment's centre stays 12 mm off: nothing corrects a plan's
  // imprecision.
  Eigen::Vector3d place = CompartmentFloor("compartment_2");
  place.x() += 0.012;
  const Eigen::Vector3d g = Top("blue_cuboid");
  GripperCommand c = Cmd(g, Eigen::Vector3d::Zero());
  c.place_gripper_W = Target("blue_cuboid", g, c, place);
  const int body = world_->FindBody("blue_cuboid");
  ASSERT_TRUE(Execute(c).grasped);
  const Eigen::Vector3d centre =
      world_->Pose(body) * cat_.Get("blue_cuboid").LocalBounds().center();
  EXPECT_NEAR(centre.x(), place.x(), 0.004);
  EXPECT_NEAR(centre.y(), place.y(), 0.004);
  EXPECT_GT(std::abs(centre.x() - CompartmentFloor("compartment_2").x()), 0.008);
}

// Physics steps all the way: carried low, the cuboid sweeps the cup out of its way.
TEST_F(ExecutorTest, ALowCarrySweepsThroughAStandingObject) {
  Load(kSweepScene);
  const Eigen::Vector3d cup0 = AxisOf("yellow_cup");
  const Eigen::Vector3d g = Top("blue_cuboid");
  ExecutorOptions low;
  low.carry_height_m = 0.06;  // the cuboid's bottom 2 cm above the table, the cup is 95 mm tall
  ASSERT_TRUE(Execute(Cmd(g, Eigen::Vector3d(0.25, -0.22, g.z())), low).grasped);
  EXPECT_GT((AxisOf("yellow_cup") - cup0).norm(), 0.015);

  Load(kSweepScene);
  ASSERT_TRUE(Execute(Cmd(g, Eigen::Vector3d(0.25, -0.22, g.z()))).grasped);  // carried high
  EXPECT_LT((AxisOf("yellow_cup") - cup0).norm(), 0.002);
}

// A bowl lowered with its axis 15 mm beside a divider's middle comes to rest on the divider,
// tilted into the compartment: what physics says, not what the plan wanted.
TEST_F(ExecutorTest, BowlLoweredOntoADividerEndsOnItTilted) {
  Load(kOpenScene);
  const AssetDef& box = cat_.Get("box_a");
  // The divider between compartments 1 and 2 (box frame x -76 … -70 mm), world x = -0.293.
  const Compartment* c1 = box.FindCompartment("compartment_1");
  const double divider_x = -0.22 + c1->max_m.x() + 0.003;
  const Eigen::Vector3d want(divider_x + 0.015, 0.05 + (c1->min_m.y() + c1->max_m.y()) / 2,
                             box.bottom);
  const Eigen::Vector3d g = Top("blue_bowl", 0.068);
  GripperCommand c = Cmd(g, Eigen::Vector3d::Zero());
  c.place_gripper_W = Target("blue_bowl", g, c, want);
  const ExecutionResult r = Execute(c);
  ASSERT_TRUE(r.grasped);
  EXPECT_FALSE(r.lost_grip);
  EXPECT_TRUE(r.touched_down)
      << r.released << " " << r.steps << " tilt " << TiltDeg("blue_bowl") << " "
      << AxisOf("blue_bowl").transpose();  // it met the divider's top before the release height
  EXPECT_GT(TiltDeg("blue_bowl"), 10.0);
  const SceneVerdict v = JudgeScene(world_->State(), cat_);
  const ObjectVerdict* bowl = v.Find(world_->FindBody("blue_bowl"));
  ASSERT_TRUE(bowl);
  EXPECT_FALSE(bowl->packed);
}

TEST_F(ExecutorTest, NoiseIsSeededAndMovesTheGripper) {
  ExecutorOptions noisy;
  noisy.noise.pos_mm = 5;
  noisy.noise.seed = 7;
  const Eigen::Vector3d g = Top("blue_cuboid");
  GripperCommand c = Cmd(g, Eigen::Vector3d::Zero(), 15);
  c.place_gripper_W = Target("blue_cuboid", g, c, CompartmentFloor("compartment_2"));
  World a(scene_, cat_), b(scene_, cat_);
  a.Settle();
  b.Settle();
  WorldGripper ga(a), gb(b);
  const ExecutionResult ra = ExecuteAction(ga, c, noisy), rb = ExecuteAction(gb, c, noisy);
  EXPECT_EQ(ra.target_W, rb.target_W);
  EXPECT_GT((ra.target_W - c.place_gripper_W).head<2>().norm(), 1e-4);
  EXPECT_LT((ra.target_W - c.place_gripper_W).head<2>().norm(), 0.03);
}

TEST_F(ExecutorTest, SameCommandSameOutcomeBitForBit) {
  const Eigen::Vector3d g = Top("blue_cuboid");
  GripperCommand c = Cmd(g, Eigen::Vector3d::Zero(), 15);
  c.place_gripper_W = Target("blue_cuboid", g, c, CompartmentFloor("compartment_2"));
  Execute(c);
  World again(scene_, cat_);
  again.Settle();
  WorldGripper ga(again);
  ExecuteAction(ga, c);
  const auto a = world_->State(), b = again.State();
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(a[i].X_WO.data(), b[i].X_WO.data(), sizeof(double) * 16)) << a[i].name;
  }
}

// The wall in the sources: the executor includes the gripper's interface and core, and names
// nothing of the world's truth (identifiers outside comments).
TEST(ExecutorWall, ExecutorCodeCannotReachTheWorldsTruth) {
  const std::set<std::string> forbidden = {
      "World",  "WorldGripper", "AssetDef", "BodyState",  "AssetCatalogue", "SceneSpec",
      "RayHit", "FindBody",     "State",    "Pose",       "LocalBounds",    "X_WO",
      "asset",  "world",        "name",     "btRigidBody"};
  for (const char* file : {"sim/physics/executor.h", "sim/physics/executor.cc"}) {
    std::ifstream in(std::string(SIMIP_SOURCE_DIR) + "/" + file);
    ASSERT_TRUE(in) << file;
    int includes = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("#include", 0) == 0) {
        ++includes;
        const bool allowed =
            line.find("\"core/") != std::string::npos ||
            line.find("\"sim/physics/gripper.h\"") != std::string::npos ||
            line.find("\"sim/physics/executor.h\"") != std::string::npos ||
            (line.find('<') != std::string::npos && line.find("bt") == std::string::npos &&
             line.find("ullet") == std::string::npos);
        EXPECT_TRUE(allowed) << file << ": " << line;
        continue;
      }
      line = line.substr(0, line.find("//"));
      for (size_t i = 0; i < line.size();) {
        if (!std::isalpha(static_cast<unsigned char>(line[i])) && line[i] != '_') {
          ++i;
          continue;
        }
        size_t j = i;
        while (j < line.size() &&
               (std::isalnum(static_cast<unsigned char>(line[j])) || line[j] == '_'))
          ++j;
        const std::string word = line.substr(i, j - i);
        EXPECT_EQ(forbidden.count(word), 0u) << file << " names " << word << ": " << line;
        i = j;
      }
    }
    EXPECT_GT(includes, 0) << file;
  }
}

}  // namespace
}  // namespace simip::sim
