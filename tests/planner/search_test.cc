#include "planner/search.h"

#include <gtest/gtest.h>

#include "planner/plan_output.h"
#include "test_util.h"

namespace simip::planner {
namespace {

using namespace testing;

Json WithoutTiming(const Plan& p) {
  Json j = PlanToJson(p, true);
  j.erase("timing_ms");
  return j;
}

Plan PlanFor(const SynthScene& sc, const PlannerOptions& opt, const PoseDictionary* dict,
             int width = 1024) {
  SynthScene scaled = sc;
  scaled.width = width;
  scaled.height = width * 3 / 4;
  SceneLabels labels;
  const View v = RenderSynthetic(scaled, &labels);
  PerceptionOptions po = FlatPerception();
  po.dictionary = dict;
  return PlanView(Obs(v, &labels), OraclePerception(po), dict, opt);
}

Plan PlanFor(const SynthScene& sc, SearchMethod m, uint64_t seed, const PoseDictionary* dict,
             int width = 1024) {
  PlannerOptions opt;
  opt.method = m;
  opt.seed = seed;
  return PlanFor(sc, opt, dict, width);
}

// One conformance suite, run against every method.
class Conformance : public ::testing::TestWithParam<SearchMethod> {
 protected:
  static void SetUpTestSuite() { dict_ = new PoseDictionary(TestDictionary()); }
  static void TearDownTestSuite() {
    delete dict_;
    dict_ = nullptr;
  }
  static PoseDictionary* dict_;
};
PoseDictionary* Conformance::dict_ = nullptr;

TEST_P(Conformance, AlreadyPackedSceneGivesAnEmptyPlan) {
  const Plan p = PlanFor(PackedScene(), GetParam(), 1, dict_);
  EXPECT_EQ(p.status, PlanStatus::kAlreadyPacked);
  EXPECT_TRUE(p.steps.empty());
  EXPECT_TRUE(p.objects_outside.empty());
  EXPECT_EQ(ImaginedOutsideCount(p), 0);
  EXPECT_EQ(PlanToJson(p)["status"], "already_packed");
}

TEST_P(Conformance, SolvedPlansAreValidInTheirOwnImagination) {
  int solved = 0;
  for (uint64_t seed = 0; seed < 4; ++seed) {
    for (const SynthScene& sc : {EasyScene(), HardScene()}) {
      const Plan p = PlanFor(sc, GetParam(), seed, dict_);
      EXPECT_NE(p.status, PlanStatus::kTimeout);
      EXPECT_EQ(p.steps.size() + 1, p.scenes.size());
      if (p.status != PlanStatus::kSolved) {
        // The baseline may place everything, but invalidly.
        if (GetParam() != SearchMethod::kRandom) {
          EXPECT_FALSE(p.remaining.empty());
        }
        continue;
      }
      ++solved;
      EXPECT_EQ(ImaginedOutsideCount(p), 0);
      EXPECT_TRUE(p.imagined_success());
      PlannerOptions opt;
      EXPECT_EQ(FirstInvalidStep(p, opt), -1) << SearchMethodName(GetParam()) << " seed " << seed;
      for (const PlanStep& s : p.steps) {
        EXPECT_TRUE(s.valid);
        EXPECT_LT(s.conflict_px, 30);
        EXPECT_FALSE(s.target.empty());
      }
    }
  }
  if (GetParam() != SearchMethod::kRandom) {
    EXPECT_GT(solved, 0);
  }
}

TEST_P(Conformance, SameSeedSamePlan) {
  for (uint64_t seed : {3u, 11u}) {
    const Plan a = PlanFor(HardScene(), GetParam(), seed, dict_);
    const Plan b = PlanFor(HardScene(), GetParam(), seed, dict_);
    EXPECT_EQ(WithoutTiming(a).dump(), WithoutTiming(b).dump());
  }
}

TEST_P(Conformance, WorksAtHalfResolution) {
  const PoseDictionary half = TestDictionary(512);
  const Plan p = PlanFor(EasyScene(), GetParam(), 2, &half, 512);
  EXPECT_EQ(p.threshold_px, 8);
  EXPECT_EQ(p.objects_outside.size(), 3u);
  if (GetParam() != SearchMethod::kRandom) {
    EXPECT_EQ(p.status, PlanStatus::kSolved);
    EXPECT_EQ(FirstInvalidStep(p, PlannerOptions{}), -1);
  } else {
    EXPECT_EQ(p.steps.size(), 3u);
  }
}

INSTANTIATE_TEST_SUITE_P(AllMethods, Conformance,
                         ::testing::Values(SearchMethod::kGreedy, SearchMethod::kDfs,
                                           SearchMethod::kBestFirst, SearchMethod::kRandom),
                         [](const auto& param_info) {
                           std::string n = SearchMethodName(param_info.param);
                           std::erase(n, '-');
                           return n;
                         });

TEST(Search, DfsSolvesTheEasySceneForEverySeed) {
  const PoseDictionary dict = TestDictionary();
  for (uint64_t seed = 0; seed < 6; ++seed) {
    const Plan p = PlanFor(EasyScene(), SearchMethod::kDfs, seed, &dict);
    EXPECT_EQ(p.status, PlanStatus::kSolved) << "seed " << seed;
    EXPECT_EQ(p.steps.size(), 3u);
  }
}

TEST(Search, DfsFirstDescentIsTheGreedyPlan) {
  const PoseDictionary dict = TestDictionary();
  for (uint64_t seed = 0; seed < 6; ++seed) {
    const Plan g = PlanFor(EasyScene(), SearchMethod::kGreedy, seed, &dict);
    const Plan d = PlanFor(EasyScene(), SearchMethod::kDfs, seed, &dict);
    ASSERT_EQ(g.status, PlanStatus::kSolved) << "seed " << seed;
    ASSERT_EQ(d.steps.size(), g.steps.size()) << "seed " << seed;
    for (size_t k = 0; k < g.steps.size(); ++k) {
      EXPECT_EQ(d.steps[k].object, g.steps[k].object);
      EXPECT_EQ(d.steps[k].place_px, g.steps[k].place_px);
      EXPECT_EQ(d.steps[k].rotate_deg, g.steps[k].rotate_deg);
      EXPECT_EQ(d.steps[k].flip, g.steps[k].flip);
    }
  }
}

// One small compartment: the cup must go in before the apple (which then goes into the cup).
SynthScene CupBeforeAppleScene() {
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(90, 130, 100, 100)};
  sc.objects = {Apple({620, 180}), Cup({780, 180})};
  return sc;
}

TEST(Search, DfsBacktracksWhereGreedyGetsStuck) {
  // Greedy stops when it puts the apple in first; dfs backtracks.
  const SynthScene sc = CupBeforeAppleScene();
  int greedy_stuck = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const Plan g = PlanFor(sc, SearchMethod::kGreedy, seed, nullptr);
    greedy_stuck += g.status != PlanStatus::kSolved;
    const Plan d = PlanFor(sc, SearchMethod::kDfs, seed, nullptr);
    ASSERT_EQ(d.status, PlanStatus::kSolved) << seed;
    EXPECT_EQ(d.steps.size(), 2u);
    EXPECT_EQ(FirstInvalidStep(d, PlannerOptions{}), -1);
  }
  EXPECT_GT(greedy_stuck, 0);
}

// dfs restarts: with a cutoff of one expanded scene per unit, runs are cut and started again
// with other random choices; the plan still packs both objects, within the budget of expanded
// scenes, and the same seed gives the same plan. Without restarts there is one run.
TEST(Search, DfsRestartsARunAtItsCutoffWithinTheBudget) {
  const SynthScene sc = CupBeforeAppleScene();
  int restarted = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    PlannerOptions o;
    o.method = SearchMethod::kDfs;
    o.seed = seed;
    o.restart_unit = 1;
    o.max_nodes = 40;
    const Plan p = PlanFor(sc, o, nullptr);
    ASSERT_EQ(p.status, PlanStatus::kSolved) << seed;
    EXPECT_EQ(p.steps.size(), 2u);
    EXPECT_LE(p.nodes, o.max_nodes);
    restarted += p.restarts > 0;
    const Plan again = PlanFor(sc, o, nullptr);
    EXPECT_EQ(again.nodes, p.nodes);
    EXPECT_EQ(again.restarts, p.restarts);
    o.restart_unit = 0;
    EXPECT_EQ(PlanFor(sc, o, nullptr).restarts, 0);
  }
  EXPECT_GT(restarted, 0);
}

TEST(Search, DfsPacksTheRestWhenOneObjectFitsNowhere) {
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(90, 130, 100, 100)};
  SynthObject ball = Apple({620, 400});
  ball.name = "big_ball";
  ball.radius = 90;
  sc.objects = {ball, Apple({780, 180})};
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const Plan p = PlanFor(sc, SearchMethod::kDfs, seed, nullptr);
    EXPECT_EQ(p.status, PlanStatus::kNoValidAction);
    ASSERT_EQ(p.steps.size(), 1u);
    EXPECT_EQ(p.steps[0].object, "red_apple");
    EXPECT_EQ(p.remaining, std::vector<std::string>{"big_ball"});
  }
}

TEST(Search, BestFirstSolvesTheHardSceneNeedingRotation) {
  const PoseDictionary dict = TestDictionary();
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const Plan p = PlanFor(HardScene(), SearchMethod::kBestFirst, seed, &dict);
    ASSERT_EQ(p.status, PlanStatus::kSolved) << "seed " << seed;
    EXPECT_EQ(p.steps.size(), 5u);
  }
}

TEST(Search, NoValidActionNamesWhatRemains) {
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(90, 130, 40, 40)};  // too small for anything but nothing else
  sc.objects = {Cup({780, 180})};
  for (SearchMethod m : {SearchMethod::kGreedy, SearchMethod::kDfs, SearchMethod::kBestFirst}) {
    const Plan p = PlanFor(sc, m, 0, nullptr);
    EXPECT_EQ(p.status, PlanStatus::kNoValidAction);
    EXPECT_TRUE(p.steps.empty());
    EXPECT_EQ(p.remaining, std::vector<std::string>{"yellow_cup"});
    EXPECT_NE(PlanToText(p).find("yellow_cup"), std::string::npos);
  }
}

TEST(Search, BestFirstKeepsTheDeepestPartialPlanWhenStuck) {
  // Two compartments, three big balls that each need one.
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(90, 130, 150, 150), cv::Rect(295, 130, 150, 150)};
  for (int i = 0; i < 3; ++i) {
    SynthObject ball = Apple({620.0 + 150 * i, 400});
    ball.name = "ball_" + std::to_string(i);
    ball.radius = 60;
    sc.objects.push_back(ball);
  }
  const PoseDictionary dict = TestDictionary();
  const Plan p = PlanFor(sc, SearchMethod::kBestFirst, 0, &dict);
  EXPECT_EQ(p.status, PlanStatus::kNoValidAction);
  EXPECT_EQ(p.steps.size(), 2u);
  EXPECT_EQ(p.remaining.size(), 1u);
  EXPECT_EQ(FirstInvalidStep(p, PlannerOptions{}), -1);
  EXPECT_EQ(ImaginedOutsideCount(p), 1);
}

TEST(Search, BudgetExhaustionIsTimeoutNotWallTime) {
  PlannerOptions opt;
  opt.max_checks = 3;
  SceneLabels labels;
  const View v = RenderSynthetic(HardScene(), &labels);
  const Plan p =
      RunPlanner(OraclePerception(FlatPerception()).Parse(Obs(v, &labels)), nullptr, opt);
  EXPECT_EQ(p.status, PlanStatus::kTimeout);
}

TEST(Search, RandomBaselineTakesAsManyStepsAsObjectsOutside) {
  for (uint64_t seed = 0; seed < 5; ++seed) {
    const Plan p = PlanFor(HardScene(), SearchMethod::kRandom, seed, nullptr);
    EXPECT_EQ(p.steps.size(), 5u);
    for (const PlanStep& s : p.steps) EXPECT_EQ(s.valid, s.verdict == "valid");
  }
}

TEST(Search, StackingIntoACupOutsideTheBoxIsAllowed) {
  // One small compartment: the cup must go in and the apple into the cup (in either order).
  // Greedy dfs may put the apple into the compartment first and get stuck; best-first
  // backtracks.
  SynthScene sc = DefaultBoxScene();
  sc.floors = {cv::Rect(90, 130, 100, 100)};
  sc.objects = {Apple({620, 180}), Cup({780, 180})};
  for (uint64_t seed = 0; seed < 4; ++seed) {
    const Plan p = PlanFor(sc, SearchMethod::kBestFirst, seed, nullptr);
    ASSERT_EQ(p.status, PlanStatus::kSolved) << seed;
    ASSERT_EQ(p.steps.size(), 2u);
    const ParsedScene& last = *p.scenes.back();
    const Layer* apple = nullptr;
    const Layer* cup = nullptr;
    for (const Layer& l : last.layers) (l.name == "red_apple" ? apple : cup) = &l;
    EXPECT_EQ(apple->parent, cup->id);
    EXPECT_TRUE(cup->inside_box);
    EXPECT_EQ(FirstInvalidStep(p, PlannerOptions{}), -1);
  }
}

}  // namespace
}  // namespace simip::planner

namespace simip::planner {
namespace {

// A stand-in for a learned perception: anything implementing Perception plugs in.
class FixedPerception : public Perception {
 public:
  explicit FixedPerception(ParsedScene s) : scene_(std::move(s)) {}
  ParsedScene Parse(const Observation&) const override { return scene_; }
  unsigned channels() const override { return 0; }
  std::string completion() const override { return "off"; }
  std::string name() const override { return "learned"; }

 private:
  ParsedScene scene_;
};

TEST(Perception, InterfaceTakesOtherImplementations) {
  SceneLabels labels;
  const View v = testing::RenderSynthetic(testing::EasyScene(), &labels);
  const FixedPerception p(OraclePerception(FlatPerception()).Parse(Obs(v, &labels)));
  const Plan plan = PlanView(Obs(v, nullptr), p, nullptr, PlannerOptions{});
  EXPECT_EQ(plan.perception, "learned");
  EXPECT_EQ(plan.status, PlanStatus::kSolved);
}

TEST(Perception, WithoutLabelsNamesComeFromClasses) {
  const View v = testing::RenderSynthetic(testing::EasyScene(), nullptr);
  const ParsedScene s = OraclePerception(FlatPerception()).Parse(Obs(v, nullptr));
  ASSERT_EQ(s.layers.size(), 3u);
  EXPECT_EQ(s.box_name, "box");
  int cups = 0;
  for (const Layer& l : s.layers) cups += l.name.rfind("cup_", 0) == 0;
  EXPECT_EQ(cups, 1);
  EXPECT_EQ(s.CompartmentName(2), "box/compartment_2");
}

}  // namespace
}  // namespace simip::planner
