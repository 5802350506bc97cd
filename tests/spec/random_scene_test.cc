#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "core/errors.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {
namespace {

const AssetCatalogue& Cat() { return AssetCatalogue::Default(); }

constexpr int kSeeds = 500;

TEST(RandomScene, SameSeedSameScene) {
  for (uint64_t seed : {0ull, 1ull, 42ull, 123456789ull}) {
    EXPECT_EQ(SceneToJson(RandomScene(seed, Cat())).dump(),
              SceneToJson(RandomScene(seed, Cat())).dump());
  }
}

TEST(RandomScene, DifferentSeedsDiffer) {
  std::set<std::string> dumps;
  for (uint64_t seed = 0; seed < 50; ++seed)
    dumps.insert(SceneToJson(RandomScene(seed, Cat())).dump());
  EXPECT_EQ(dumps.size(), 50u);
}

TEST(RandomScene, AlwaysValidOverManySeeds) {
  for (uint64_t seed = 0; seed < kSeeds; ++seed) {
    const SceneSpec s = RandomScene(seed, Cat());
    const std::string text = SceneToJson(s).dump(2);
    SceneSpec parsed;
    ASSERT_NO_THROW(parsed = ParseScene(text, "random.json", Cat())) << "seed " << seed << "\n"
                                                                     << text;
    ASSERT_EQ(SceneToJson(parsed), SceneToJson(s)) << "seed " << seed;
  }
}

TEST(RandomScene, CoversTheDistribution) {
  std::map<std::string, int> boxes;
  int in_box = 0, stacked = 0, on_table = 0, vertical = 0, objects = 0, packable = 0;
  std::set<size_t> counts;
  for (uint64_t seed = 0; seed < kSeeds; ++seed) {
    const SceneSpec s = RandomScene(seed, Cat());
    ++boxes[s.box.asset];
    counts.insert(s.objects.size());
    if (EstimatePackable(s, Cat())) ++packable;
    for (const auto& o : s.objects) {
      ++objects;
      if (o.placed_xy) {
        ++on_table;
      } else if (o.in.find('/') != std::string::npos) {
        ++in_box;
      } else {
        ++stacked;
      }
      if (o.vertical) ++vertical;
    }
    // Box yaw is a multiple of 90° ± 10°.
    const double r = std::fmod(std::fmod(s.box.yaw_deg, 90.0) + 90.0, 90.0);
    EXPECT_TRUE(r <= 10.0 + 1e-9 || r >= 80.0 - 1e-9) << s.box.yaw_deg;
  }
  EXPECT_EQ(boxes.size(), 3u);
  for (const auto& [name, n] : boxes) EXPECT_GT(n, kSeeds / 6) << name;
  EXPECT_GE(counts.size(), 6u);  // 1 … 8 objects
  // Default options: ~25 % in the box, ~7 % stacked (10 % of the rest, when a container is
  // free), the rest on the table.
  EXPECT_GT(in_box, objects / 8);
  EXPECT_LT(in_box, objects / 2);
  EXPECT_GT(stacked, objects / 100);
  EXPECT_GT(on_table, objects / 2);
  EXPECT_GT(vertical, 10);
  // Most random scenes can be packed, some cannot (the plate, crowded boxes).
  EXPECT_GT(packable, kSeeds / 3);
  EXPECT_LT(packable, kSeeds);
}

TEST(RandomScene, Options) {
  RandomSceneOptions o;
  o.box_asset = "box_c";
  o.min_objects = 8;
  o.max_objects = 8;
  o.p_in_box = 0;
  o.p_stacked = 0;
  o.p_vertical = 1;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const SceneSpec s = RandomScene(seed, Cat(), o);
    EXPECT_EQ(s.box.asset, "box_c");
    EXPECT_GE(s.objects.size(), 7u);  // a crowded table may drop one
    for (const auto& obj : s.objects) {
      if (Cat().Get(obj.asset).has_vertical) {
        EXPECT_TRUE(obj.vertical);
      }
    }
    EXPECT_NO_THROW(ParseScene(SceneToJson(s).dump(), "r.json", Cat()));
  }
  o.min_objects = 0;
  o.max_objects = 0;
  EXPECT_TRUE(RandomScene(1, Cat(), o).objects.empty());
  o.box_asset = "yellow_cup";
  EXPECT_THROW(RandomScene(1, Cat(), o), InputError);
}

TEST(RandomScene, EverythingInTheBoxIsAlreadyPacked) {
  RandomSceneOptions o;
  o.p_in_box = 1;
  o.p_stacked = 0;
  o.max_objects = 3;
  int all_in = 0;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    const SceneSpec s = RandomScene(seed, Cat(), o);
    bool in = true;
    for (const auto& obj : s.objects) in = in && !obj.placed_xy;
    if (in) {
      ++all_in;
      EXPECT_TRUE(EstimatePackable(s, Cat()));
    }
  }
  EXPECT_GT(all_in, 50);
}

}  // namespace
}  // namespace simip::sim
