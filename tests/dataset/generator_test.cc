#include "sim/dataset/generator.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/errors.h"
#include "core/io.h"
#include "core/sha256.h"
#include "sim/dataset/coco.h"

namespace simip::sim {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const std::string d = fs::temp_directory_path().string() + "/simip_dataset_test_" +
                        std::to_string(::getpid()) + "_" + name;
  fs::remove_all(d);
  return d;
}

GenerateOptions Small(const std::string& out, int captures = 8) {
  GenerateOptions o;
  o.out = out;
  o.quiet = true;
  o.spec.captures = captures;
  o.spec.seed = 11;
  o.spec.episode_length = 3;
  o.spec.scale = 0.25;
  o.spec.splits = {{"train", 1.0}};  // a few episodes cannot fill train/val/test
  return o;
}

/// Every regular file under `dir`, relative path → bytes.
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[fs::relative(e.path(), dir).generic_string()] =
        std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  return out;
}

void ExpectSameTree(const std::string& a, const std::string& b) {
  const auto ta = Tree(a), tb = Tree(b);
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [path, bytes] : ta) {
    const auto it = tb.find(path);
    ASSERT_NE(it, tb.end()) << path;
    EXPECT_TRUE(it->second == bytes) << path << " differs";
  }
}

Json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return Json::parse(in);
}

// The pixels of every image and the bytes of every label file of a small dataset (all five
// cameras, the IPM pairs, the amodal masks) against hashes recorded with the code before the PNG
// encoder was made faster: the files' bytes changed with the encoder, what they hold did not.
// manifest.json (file hashes) and generate.json (the arguments) are left out, and the JSON files
// are compared without the hashes and sizes of the image files they list.
// Regenerate with SIMIP_UPDATE_GOLDEN=1 after an intended change.
TEST(Generate, ImagesHoldThePixelsRecordedBeforeTheFastEncoder) {
  const std::string out = TempDir("pixels");
  GenerateOptions o = Small(out, 4);
  o.spec.all_cameras = true;
  GenerateDataset(o);
  Json now = Json::object();
  for (const auto& [path, bytes] : Tree(out)) {
    if (path == "manifest.json" || path == "generate.json") continue;
    if (path.size() > 4 && path.substr(path.size() - 4) == ".png") {
      const cv::Mat m = cv::imread(out + "/" + path, cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(m.empty()) << path;
      now[path] = std::to_string(m.cols) + "x" + std::to_string(m.rows) + " type " +
                  std::to_string(m.type()) + " " +
                  Sha256Hex(std::string_view(reinterpret_cast<const char*>(m.data),
                                             m.total() * m.elemSize()));
    } else {  // without the listed files' hashes and sizes, which follow the encoder
      Json j = Json::parse(bytes);
      std::function<void(Json&)> strip = [&](Json& x) {
        if (x.is_object()) {
          if (x.contains("path") && x.contains("sha256")) {
            x.erase("sha256");
            x.erase("bytes");
          }
          for (auto& [k, v] : x.items()) strip(v);
        } else if (x.is_array()) {
          for (auto& v : x) strip(v);
        }
      };
      strip(j);
      now[path] = Sha256Hex(j.dump());
    }
  }
  const std::string golden =
      std::string(SIMIP_SOURCE_DIR) + "/tests/data/golden/generate_pixels.json";
  if (std::getenv("SIMIP_UPDATE_GOLDEN")) {
    WriteJsonAtomic(golden, now);
    GTEST_SKIP() << "golden file written";
  }
  const Json want = ReadJson(golden);
  EXPECT_EQ(now.size(), want.size());
  for (const auto& [path, hash] : want.items()) {
    ASSERT_TRUE(now.contains(path)) << path << " is missing";
    EXPECT_EQ(now[path], hash) << path << " holds other pixels or bytes";
  }
  fs::remove_all(out);
}

TEST(Generate, CocoFileAgreesWithTheLabelImages) {
  const std::string out = TempDir("coco");
  GenerateOptions o = Small(out, 4);
  o.spec.all_cameras = true;
  o.spec.episode_length = 2;
  GenerateDataset(o);
  const Json coco = ReadJson(out + "/annotations.json");
  ASSERT_EQ(coco["images"].size(), 4u * 5u);
  ASSERT_EQ(coco["categories"].size(), 7u);
  std::set<int64_t> image_ids, ann_ids;
  std::map<int64_t, Json> images;
  for (const auto& im : coco["images"]) {
    EXPECT_TRUE(image_ids.insert(im["id"].get<int64_t>()).second);
    images[im["id"].get<int64_t>()] = im;
    EXPECT_TRUE(fs::exists(out + "/" + im["file_name"].get<std::string>()));
  }
  int annotations = 0, occluded = 0;
  std::map<int64_t, cv::Mat> instance_cache, affordance_cache;
  for (const auto& a : coco["annotations"]) {
    ++annotations;
    EXPECT_TRUE(ann_ids.insert(a["id"].get<int64_t>()).second);
    EXPECT_EQ(a["iscrowd"], 0);
    const int64_t image_id = a["image_id"].get<int64_t>();
    ASSERT_TRUE(images.count(image_id));
    const Json& im = images[image_id];
    const int h = im["height"], w = im["width"];
    if (!instance_cache.count(image_id)) {
      instance_cache[image_id] =
          cv::imread(out + "/" + im["instance_file"].get<std::string>(), cv::IMREAD_UNCHANGED);
      affordance_cache[image_id] =
          cv::imread(out + "/" + im["affordance_file"].get<std::string>(), cv::IMREAD_UNCHANGED);
    }
    const cv::Mat& inst = instance_cache[image_id];
    ASSERT_EQ(inst.type(), CV_16UC1);
    const int object_id = a["object_id"];
    const cv::Mat want = inst == object_id;

    const Json& seg = a["segmentation"];
    ASSERT_EQ(seg["size"], Json::array({h, w}));
    const Rle rle = Rle::FromString(seg["counts"].get<std::string>(), h, w);
    const cv::Mat got = rle.Decode() != 0;
    EXPECT_EQ(cv::countNonZero(got != want), 0) << "annotation " << a["id"];
    EXPECT_EQ(a["area"].get<int64_t>(), cv::countNonZero(want));
    const cv::Rect bb = cv::boundingRect(want);
    EXPECT_EQ(a["bbox"], Json::array({bb.x, bb.y, bb.width, bb.height}));

    const Rle amodal = Rle::FromString(a["amodal_segmentation"]["counts"].get<std::string>(), h, w);
    const cv::Mat am = amodal.Decode() != 0;
    EXPECT_EQ(cv::countNonZero(got & ~am), 0) << "amodal must contain visible, " << a["id"];
    EXPECT_EQ(a["amodal_area"].get<int64_t>(), cv::countNonZero(am));
    const auto ab = amodal.Bbox();
    EXPECT_EQ(a["amodal_bbox"], Json::array({ab[0], ab[1], ab[2], ab[3]}));
    occluded += a["visible_ratio"].get<double>() < 0.999;

    const char* names[] = {"grasp", "place_on", "obstruct", "hole"};
    for (int k = 0; k < 4; ++k) {
      const cv::Mat bits = want & ((affordance_cache[image_id] & (1 << k)) != 0);
      if (!a["affordance"].contains(names[k])) {
        EXPECT_EQ(cv::countNonZero(bits), 0) << names[k];
        continue;
      }
      const Rle ar = Rle::FromString(a["affordance"][names[k]]["counts"].get<std::string>(), h, w);
      EXPECT_EQ(cv::countNonZero((ar.Decode() != 0) != (bits != 0)), 0) << names[k];
    }
    EXPECT_TRUE(a["lying"] == "horizontal" || a["lying"] == "vertical");
    EXPECT_EQ(a["X_WO"].size(), 4u);
    EXPECT_FALSE(a["name"].get<std::string>().empty());
  }
  EXPECT_GT(annotations, 20);
  EXPECT_GT(occluded, 0);  // side views and the box walls occlude something
}

// With all cameras every top view has its IPM pair: the top view made from the four side views
// (ipm_rgb_file) and their coverage (ipm_views_file), listed in the manifest; on the bare table
// the IPM colour is the top view's.
TEST(Generate, AllCamerasWriteIpmPairs) {
  const std::string out = TempDir("ipm");
  GenerateOptions o = Small(out, 2);
  o.spec.all_cameras = true;
  o.spec.episode_length = 2;
  GenerateDataset(o);
  const Json coco = ReadJson(out + "/annotations.json");
  int pairs = 0;
  for (const auto& im : coco["images"]) {
    if (im["camera"] != "top") {
      EXPECT_FALSE(im.contains("ipm_rgb_file"));
      continue;
    }
    ASSERT_TRUE(im.contains("ipm_rgb_file"));
    ++pairs;
    const cv::Mat ipm = cv::imread(out + "/" + im["ipm_rgb_file"].get<std::string>());
    const cv::Mat top = cv::imread(out + "/" + im["file_name"].get<std::string>());
    const cv::Mat views =
        cv::imread(out + "/" + im["ipm_views_file"].get<std::string>(), cv::IMREAD_UNCHANGED);
    const cv::Mat inst =
        cv::imread(out + "/" + im["instance_file"].get<std::string>(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ipm.size(), top.size());
    ASSERT_EQ(views.type(), CV_8UC1);
    cv::Mat table = (inst == 0) & (views >= 2);
    cv::erode(table, table, cv::Mat(), cv::Point(-1, -1), 12);
    ASSERT_GT(cv::countNonZero(table), 1000);
    cv::Mat diff;
    cv::absdiff(ipm, top, diff);
    const cv::Scalar m = cv::mean(diff, table);
    EXPECT_LT(m[0] + m[1] + m[2], 9.0) << im["file_name"];
    // The four warped side views: each alone is the table's colour where it sees the table,
    // black where it does not; together they cover what `views` counts.
    ASSERT_EQ(im["ipm_side_files"].size(), 4u);
    cv::Mat seen_sum = cv::Mat::zeros(top.size(), CV_8UC1);
    for (const auto& f : im["ipm_side_files"]) {
      const cv::Mat side = cv::imread(out + "/" + f.get<std::string>());
      ASSERT_EQ(side.size(), top.size());
      cv::Mat gray, seen;
      cv::cvtColor(side, gray, cv::COLOR_BGR2GRAY);
      seen = gray > 0;
      seen_sum += seen / 255;
      // Objects smear over some table pixels of one view; most must be the table's colour.
      cv::Mat both = table & seen, close;
      cv::absdiff(side, top, diff);
      cv::cvtColor(diff, close, cv::COLOR_BGR2GRAY);
      close = (close < 10) & both;
      ASSERT_GT(cv::countNonZero(both), 1000) << f;
      EXPECT_GT(cv::countNonZero(close), 0.9 * cv::countNonZero(both)) << f;
    }
    cv::Mat count_diff;
    cv::absdiff(seen_sum, views, count_diff);
    EXPECT_LT(cv::countNonZero(count_diff), top.total() / 100) << im["file_name"];
  }
  EXPECT_EQ(pairs, 2);
  const std::string manifest = ReadFile(out + "/manifest.json");
  EXPECT_NE(manifest.find("_ipm_rgb.png"), std::string::npos);
}

TEST(Generate, ShardedAndMultiProcessEqualSingle) {
  const std::string single = TempDir("single");
  GenerateDataset(Small(single));
  std::vector<std::string> shards;
  for (int k = 0; k < 3; ++k) {
    GenerateOptions o = Small(TempDir("shard" + std::to_string(k)));
    o.shard_index = k;
    o.num_shards = 3;
    const GenerateResult r = GenerateDataset(o);
    EXPECT_FALSE(r.merged);
    EXPECT_FALSE(fs::exists(o.out + "/annotations.json"));
    shards.push_back(o.out);
  }
  const std::string merged = TempDir("merged");
  MergeDataset(shards, merged);
  ExpectSameTree(single, merged);

  // Shards writing into one folder, merged in place.
  const std::string shared = TempDir("shared");
  for (int k = 0; k < 2; ++k) {
    GenerateOptions o = Small(shared);
    o.shard_index = k;
    o.num_shards = 2;
    GenerateDataset(o);
  }
  MergeDataset({shared}, shared);
  ExpectSameTree(single, shared);
  // --jobs 2 (worker processes) is checked by generate_cli_test.sh: Mesa's threads do not
  // survive a fork, and this process has rendered already.
}

TEST(Generate, ResumesAfterAKill) {
  const std::string full = TempDir("full");
  GenerateDataset(Small(full));
  const std::string killed = TempDir("killed");
  fs::copy(full, killed, fs::copy_options::recursive);
  // What a kill leaves: a capture's images without its fragment, a lost fragment in the
  // middle of an episode, a temporary file, no annotations.json / manifest.json yet.
  fs::remove(killed + "/fragments/000004.json");
  fs::remove(killed + "/fragments/000007.json");
  for (const auto& e :
       fs::directory_iterator(killed + "/images/" + EpisodeSplit(Small(full).spec, 2))) {
    if (e.path().filename().string().rfind("000007_", 0) == 0) fs::remove(e.path());
  }
  fs::remove(killed + "/annotations.json");
  fs::remove(killed + "/manifest.json");
  std::ofstream(killed + "/fragments/000007.json.tmp.99999") << "{\"partial";
  const GenerateResult r = GenerateDataset(Small(killed));
  EXPECT_EQ(r.done_now, 2);
  EXPECT_EQ(r.skipped, 6);
  ExpectSameTree(full, killed);
}

TEST(Generate, VerifyCatchesAFlippedByteAndAMissingFile) {
  const std::string out = TempDir("verify");
  GenerateDataset(Small(out, 3));
  EXPECT_TRUE(VerifyDataset(out).ok());
  const Json m = ReadJson(out + "/manifest.json");
  EXPECT_EQ(m["counts"]["captures"], 3);
  std::string victim;
  for (const auto& f : m["files"]) {
    if (f["path"].get<std::string>().find("_rgb.png") != std::string::npos) {
      victim = f["path"];
      break;
    }
  }
  ASSERT_FALSE(victim.empty());
  {
    std::fstream f(out + "/" + victim, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    char c = 0;
    f.seekg(100);
    f.get(c);
    f.seekp(100);
    f.put(static_cast<char>(c ^ 0x01));
  }
  VerifyReport r = VerifyDataset(out);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.corrupt, std::vector<std::string>{victim});
  fs::remove(out + "/fragments/000001.json");
  r = VerifyDataset(out);
  EXPECT_EQ(r.missing, std::vector<std::string>{"fragments/000001.json"});
  EXPECT_THROW(VerifyDataset(TempDir("nothing")), InputError);
}

TEST(Generate, SplitsAreByEpisodeAndFoldsBalanced) {
  DatasetSpec s;
  s.seed = 5;
  std::map<std::string, int> count;
  for (int e = 0; e < 1000; ++e) ++count[EpisodeSplit(s, e)];
  EXPECT_NEAR(count["train"], 800, 60);
  EXPECT_NEAR(count["val"], 100, 40);
  EXPECT_NEAR(count["test"], 100, 40);
  s.folds = 5;
  count.clear();
  for (int e = 0; e < 100; ++e) ++count[EpisodeSplit(s, e)];
  ASSERT_EQ(count.size(), 5u);
  for (const auto& [k, n] : count) EXPECT_EQ(n, 20) << k;

  const std::string out = TempDir("folds");
  GenerateOptions o = Small(out, 10);  // 5 episodes: one per fold
  o.spec.folds = 5;
  o.spec.episode_length = 2;
  GenerateDataset(o);
  const auto ann =
      ReadJson(out + "/annotations.json");  // a range-for over a temporary's member dangles
  for (const auto& im : ann["images"]) {
    EXPECT_EQ(im["split"], EpisodeSplit(o.spec, im["episode"]));
    EXPECT_EQ(im["file_name"].get<std::string>().rfind(
                  "images/" + im["split"].get<std::string>() + "/", 0),
              0u);
  }
}

TEST(Generate, RandomizationIsRecordedAndChangesPixels) {
  const std::string plain = TempDir("plain"), rnd = TempDir("rnd");
  GenerateDataset(Small(plain, 1));
  GenerateOptions o = Small(rnd, 1);
  o.spec.randomize = Randomize::Parse("lighting,table,camera,noise");
  GenerateDataset(o);
  const Json im = ReadJson(rnd + "/annotations.json")["images"][0];
  EXPECT_EQ(im["randomization"]["applied"], Json::array({"lighting", "table", "camera", "noise"}));
  EXPECT_GT(im["randomization"]["rgb_noise_sigma"].get<double>(), 0.0);
  const cv::Mat a = cv::imread(plain + "/images/" + EpisodeSplit(o.spec, 0) + "/000000_rgb.png");
  const cv::Mat b = cv::imread(rnd + "/images/" + EpisodeSplit(o.spec, 0) + "/000000_rgb.png");
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0.0);
}

TEST(Generate, RefusesAnotherSpecInTheSameFolder) {
  const std::string out = TempDir("other");
  GenerateDataset(Small(out, 2));
  GenerateOptions o = Small(out, 2);
  o.spec.seed = 12;
  EXPECT_THROW(GenerateDataset(o), InputError);
  EXPECT_THROW(MergeDataset({TempDir("absent")}, TempDir("m")), InputError);
  // A shard is missing: merge names the captures.
  GenerateOptions half = Small(TempDir("half"));
  half.num_shards = 2;
  GenerateDataset(half);
  try {
    MergeDataset({half.out}, TempDir("m2"));
    FAIL() << "merge of half the shards succeeded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("captures missing"), std::string::npos) << e.what();
  }
}

TEST(Generate, OneCocoFilePerSplitWithDenseIds) {
  const std::string out = TempDir("persplit");
  GenerateOptions o = Small(out, 8);
  o.spec.episode_length = 1;
  o.spec.splits = {{"train", 0.5}, {"test", 0.5}};
  GenerateDataset(o);
  const Json all = ReadJson(out + "/annotations.json");
  // Dense: image ids 1…n, annotation ids 1…m, every annotation on an image of the file.
  std::set<int64_t> ids;
  for (const auto& im : all["images"]) ids.insert(im["id"].get<int64_t>());
  ASSERT_EQ(ids.size(), all["images"].size());
  EXPECT_EQ(*ids.begin(), 1);
  EXPECT_EQ(*ids.rbegin(), static_cast<int64_t>(ids.size()));
  int64_t k = 0;
  for (const auto& a : all["annotations"]) {
    EXPECT_EQ(a["id"].get<int64_t>(), ++k);
    EXPECT_TRUE(ids.count(a["image_id"].get<int64_t>()));
  }
  // The split files partition the combined one.
  size_t images = 0, anns = 0;
  for (const char* split : {"train", "test"}) {
    const Json j = ReadJson(out + "/annotations/" + std::string(split) + ".json");
    ASSERT_FALSE(j["images"].empty()) << split;
    std::set<int64_t> mine;
    for (const auto& im : j["images"]) {
      EXPECT_EQ(im["split"], split);
      mine.insert(im["id"].get<int64_t>());
    }
    for (const auto& a : j["annotations"]) EXPECT_TRUE(mine.count(a["image_id"].get<int64_t>()));
    images += j["images"].size();
    anns += j["annotations"].size();
    EXPECT_EQ(j["categories"], all["categories"]);
  }
  EXPECT_EQ(images, all["images"].size());
  EXPECT_EQ(anns, all["annotations"].size());
}

TEST(Generate, MoreScenesWithTheSameOptionsExtendADataset) {
  const std::string grown = TempDir("grown"), fresh = TempDir("fresh");
  GenerateDataset(Small(grown, 4));
  GenerateDataset(Small(grown, 7));  // episode 1 was partial (3 + 1): it is completed
  GenerateDataset(Small(fresh, 7));
  ExpectSameTree(grown, fresh);
  // Shrinking, or another option, is refused and says what differs.
  try {
    GenerateDataset(Small(grown, 5));
    FAIL() << "shrinking was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grow, not shrink"), std::string::npos) << e.what();
  }
  GenerateOptions other = Small(grown, 7);
  other.spec.scale = 0.5;
  try {
    GenerateDataset(other);
    FAIL() << "another scale was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scale 0.25 (now 0.5)"), std::string::npos) << e.what();
  }
}

// Too few scenes for the splits: the dataset is made, the empty splits stay empty (with their
// COCO files) and a warning says how many scenes fill every split.
TEST(Generate, AnEmptySplitIsAWarningThatSaysHowManyScenesFillEverySplit) {
  GenerateOptions o = Small(TempDir("empty"), 2);
  o.spec.splits = {{"train", 0.8}, {"val", 0.1}, {"test", 0.1}};
  const GenerateResult r = GenerateDataset(o);
  ASSERT_EQ(r.warnings.size(), 1u);
  const std::string& w = r.warnings[0];
  EXPECT_NE(w.find("no scene of 1 (seed 11)"), std::string::npos) << w;
  EXPECT_NE(w.find("every split has one from --scenes "), std::string::npos) << w;
  EXPECT_TRUE(r.merged);
  int empty = 0;
  for (const char* split : {"train", "val", "test"}) {
    const std::string f = o.out + "/annotations/" + split + ".json";
    ASSERT_TRUE(fs::exists(f)) << f;
    empty += Json::parse(ReadFile(f)).at("images").empty();
  }
  EXPECT_EQ(empty, 2);  // one scene: one split has it
  // The scene count it names does fill every split.
  const size_t at = w.find("from --scenes ") + 14;
  GenerateOptions enough = Small(TempDir("enough"), std::stoi(w.substr(at)) * 3);
  enough.spec.splits = o.spec.splits;
  EXPECT_TRUE(GenerateDataset(enough).warnings.empty());
}

// Re-running the same command repairs a dataset: a deleted label image and a damaged RGB image
// are made again, byte for byte, and nothing else is touched.
TEST(Generate, ReRunningRepairsADeletedOrDamagedFile) {
  const GenerateOptions o = Small(TempDir("repair"), 6);
  GenerateDataset(o);
  const auto before = Tree(o.out);
  std::string depth, rgb;
  for (const auto& [rel, bytes] : before) {
    if (depth.empty() && rel.find("000002_depth.png") != std::string::npos) depth = rel;
    if (rgb.empty() && rel.find("000004_rgb.png") != std::string::npos) rgb = rel;
  }
  ASSERT_FALSE(depth.empty());
  ASSERT_FALSE(rgb.empty());
  fs::remove(o.out + "/" + depth);
  {
    std::fstream f(o.out + "/" + rgb, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(60);
    f.put('\x5a');
  }
  EXPECT_FALSE(VerifyDataset(o.out).ok());
  const GenerateResult r = GenerateDataset(o);
  EXPECT_EQ(r.repaired, 2);
  EXPECT_EQ(r.done_now, 2);
  EXPECT_TRUE(VerifyDataset(o.out).ok());
  EXPECT_TRUE(Tree(o.out) == before);
  // An intact dataset is left as it is.
  EXPECT_EQ(GenerateDataset(o).repaired, 0);
}

// `--vis N`: colour previews of the first N captures' label images, listed in the manifest.
TEST(Generate, PreviewsOfTheFirstCapturesLabelImages) {
  GenerateOptions o = Small(TempDir("vis"), 4);
  o.spec.vis = 2;
  GenerateDataset(o);
  int previews = 0;
  for (const auto& [rel, bytes] : Tree(o.out)) {
    if (rel.find("_vis.png") == std::string::npos) continue;
    ++previews;
    EXPECT_TRUE(rel.find("000000_") != std::string::npos ||
                rel.find("000001_") != std::string::npos)
        << rel;
    if (rel.find("_instance_vis.png") != std::string::npos) {
      const cv::Mat im = cv::imread(o.out + "/" + rel, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(im.type(), CV_8UC3) << rel;
      cv::Mat gray;
      cv::cvtColor(im, gray, cv::COLOR_BGR2GRAY);
      EXPECT_GT(cv::countNonZero(gray > 40), 100) << rel << ": a preview one can see";
    }
  }
  EXPECT_EQ(previews, 2 * 4);  // depth, instance, class, affordance of two captures
  EXPECT_TRUE(VerifyDataset(o.out).ok());
}

}  // namespace
}  // namespace simip::sim
