// The observation wall, checked by the compiler: the planner's entry points take an
// Observation (images, the camera model, declared label channels, names) and nothing that can
// carry a pose, a container or "inside the box".
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <type_traits>

#include "core/labels.h"
#include "planner/observation.h"
#include "planner/perception.h"
#include "planner/search.h"

namespace simip::planner {
namespace {

using PlanViewFn = decltype(&PlanView);
static_assert(std::is_invocable_v<PlanViewFn, const Observation&, const Perception&,
                                  const PoseDictionary*, const PlannerOptions&>);
// The old entry point, a view plus the renderer's labels, does not exist.
static_assert(!std::is_invocable_v<PlanViewFn, const View&, const SceneLabels*, const Perception&,
                                   const PoseDictionary*, const PlannerOptions&>);
static_assert(std::is_same_v<decltype(&Perception::Parse),
                             ParsedScene (Perception::*)(const Observation&) const>);
// Labels never turn into an observation, nor an observation into labels.
static_assert(!std::is_constructible_v<Observation, SceneLabels>);
static_assert(!std::is_convertible_v<SceneLabels, Observation>);
static_assert(!std::is_constructible_v<Identity, SceneLabels>);
// What an observation can hold besides images: names only.
static_assert(std::is_same_v<decltype(Identity::objects), std::map<int, std::string>>);
static_assert(std::is_same_v<decltype(Identity::compartments), std::map<int, std::string>>);
static_assert(std::is_same_v<decltype(Identity::box), std::string>);
static_assert(std::is_same_v<decltype(Observation::view), View>);

View FullView() {
  View v;
  v.rgb = cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  v.depth = cv::Mat(4, 4, CV_32FC1, cv::Scalar(1));
  v.instance = cv::Mat(4, 4, CV_16UC1, cv::Scalar(2));
  v.class_id = cv::Mat(4, 4, CV_8UC1, cv::Scalar(2));
  v.affordance = cv::Mat(4, 4, CV_8UC1, cv::Scalar(1));
  v.part = cv::Mat(4, 4, CV_8UC1, cv::Scalar(0));
  v.amodal[2] = cv::Mat(4, 4, CV_8UC1, cv::Scalar(255));
  return v;
}

TEST(Wall, ObserveCopiesOnlyTheDeclaredChannels) {
  Identity id;
  id.objects[2] = "yellow_cup";
  const Observation rgb_only = Observe(FullView(), 0, id);
  EXPECT_FALSE(rgb_only.view.rgb.empty());
  EXPECT_TRUE(rgb_only.view.depth.empty());
  EXPECT_TRUE(rgb_only.view.instance.empty());
  EXPECT_TRUE(rgb_only.view.class_id.empty());
  EXPECT_TRUE(rgb_only.view.affordance.empty());
  EXPECT_TRUE(rgb_only.view.part.empty());
  EXPECT_TRUE(rgb_only.view.amodal.empty());
  EXPECT_TRUE(rgb_only.identity.objects.empty());  // names are a channel too
  const Observation depth = Observe(FullView(), kChannelDepth, id);
  EXPECT_FALSE(depth.view.depth.empty());
  EXPECT_TRUE(depth.view.instance.empty());
  const Observation oracle = Observe(FullView(), kOracleChannels, id);
  EXPECT_FALSE(oracle.view.instance.empty());
  EXPECT_EQ(oracle.view.amodal.size(), 1u);
  EXPECT_EQ(oracle.identity.objects.at(2), "yellow_cup");
  EXPECT_TRUE(oracle.has(kChannelAmodal));
  EXPECT_FALSE(depth.has(kChannelAmodal));
}

TEST(Wall, TheOracleDeclaresItsChannels) {
  EXPECT_EQ(OraclePerception().channels(), kOracleChannels);
}

}  // namespace
}  // namespace simip::planner
