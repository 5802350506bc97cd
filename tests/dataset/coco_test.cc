#include "sim/dataset/coco.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "core/sha256.h"

namespace simip::sim {
namespace {

// The 3×3 plus
//   0 1 0
//   1 1 1
//   0 1 0
// read column by column is 0 1 0 | 1 1 1 | 0 1 0, runs 1,1,1,3,1,1,1. pycocotools codes run
// i > 2 as the difference to run i − 2 in 5-bit groups + 48: 1,1,1 → "111", 3−1 = 2 → "2",
// 1−1 = 0 → "0", 1−3 = −2 → 30 + 48 = 'N', 1−1 = 0 → "0".
TEST(Rle, HandCheckedPlus) {
  cv::Mat m = (cv::Mat_<uint8_t>(3, 3) << 0, 1, 0, 1, 1, 1, 0, 1, 0);
  const Rle r = Rle::FromMask(m);
  EXPECT_EQ(r.counts, (std::vector<uint32_t>{1, 1, 1, 3, 1, 1, 1}));
  EXPECT_EQ(r.ToString(), "11120N0");
  EXPECT_EQ(r.Area(), 5);
  EXPECT_EQ(r.Bbox(), (std::array<int, 4>{0, 0, 3, 3}));
  const Rle back = Rle::FromString("11120N0", 3, 3);
  EXPECT_EQ(back.counts, r.counts);
  EXPECT_EQ(cv::countNonZero(back.Decode() != m), 0);
}

// A 2×4 mask whose only set pixel is (row 1, col 2): column-major index 5, runs 5,1,2.
TEST(Rle, HandCheckedSinglePixel) {
  cv::Mat m = cv::Mat::zeros(2, 4, CV_8UC1);
  m.at<uint8_t>(1, 2) = 255;
  const Rle r = Rle::FromMask(m);
  EXPECT_EQ(r.counts, (std::vector<uint32_t>{5, 1, 2}));
  EXPECT_EQ(r.ToString(), "512");
  EXPECT_EQ(r.Bbox(), (std::array<int, 4>{2, 1, 1, 1}));
}

TEST(Rle, EmptyAndFullMasks) {
  const Rle empty = Rle::FromMask(cv::Mat::zeros(4, 5, CV_8UC1));
  EXPECT_EQ(empty.counts, (std::vector<uint32_t>{20}));
  EXPECT_EQ(empty.Area(), 0);
  EXPECT_EQ(empty.Bbox(), (std::array<int, 4>{0, 0, 0, 0}));
  const Rle full = Rle::FromMask(cv::Mat(4, 5, CV_8UC1, cv::Scalar(1)));
  EXPECT_EQ(full.counts, (std::vector<uint32_t>{0, 20}));
  // 20 = 0b10100 has the sign bit (0x10) of its first 5-bit group set, so a second group
  // follows: 20 | 0x20 → 'd', then 0 → '0'.
  EXPECT_EQ(full.ToString(), "0d0");
}

TEST(Rle, RandomMasksRoundTrip) {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int h = 1 + static_cast<int>(rng.Below(80)), w = 1 + static_cast<int>(rng.Below(80));
    cv::Mat m = cv::Mat::zeros(h, w, CV_8UC1);
    const int blobs = static_cast<int>(rng.Below(6));
    for (int b = 0; b < blobs; ++b) {
      const cv::Point c(static_cast<int>(rng.Below(w)), static_cast<int>(rng.Below(h)));
      cv::circle(m, c, 1 + static_cast<int>(rng.Below(30)), cv::Scalar(255), -1);
    }
    for (int i = 0; i < 10; ++i) m.at<uint8_t>(rng.Below(h), rng.Below(w)) ^= 255;
    const Rle r = Rle::FromMask(m);
    const Rle back = Rle::FromString(r.ToString(), h, w);
    ASSERT_EQ(back.counts, r.counts) << "trial " << trial;
    ASSERT_EQ(cv::countNonZero((back.Decode() != 0) != (m != 0)), 0) << "trial " << trial;
    ASSERT_EQ(r.Area(), cv::countNonZero(m));
    if (r.Area() > 0) {
      const cv::Rect bb = cv::boundingRect(m);
      ASSERT_EQ(r.Bbox(), (std::array<int, 4>{bb.x, bb.y, bb.width, bb.height}));
    }
  }
}

TEST(Rle, ByValueMatchesPerValueMasks) {
  Rng rng(3);
  cv::Mat labels(40, 50, CV_16UC1, cv::Scalar(0));
  for (int i = 0; i < 12; ++i) {
    cv::rectangle(
        labels,
        cv::Rect(static_cast<int>(rng.Below(45)), static_cast<int>(rng.Below(35)),
                 1 + static_cast<int>(rng.Below(20)), 1 + static_cast<int>(rng.Below(20))),
        cv::Scalar(static_cast<double>(1 + rng.Below(5))), -1);
  }
  const auto rles = RlesByValue(labels);
  for (uint16_t v = 1; v <= 5; ++v) {
    cv::Mat mask = labels == v;
    const auto it = rles.find(v);
    if (cv::countNonZero(mask) == 0) {
      EXPECT_EQ(it, rles.end());
      continue;
    }
    ASSERT_NE(it, rles.end());
    EXPECT_EQ(it->second.counts, Rle::FromMask(mask).counts) << "value " << v;
  }
}

TEST(Rle, AffordanceRlesMatchBits) {
  Rng rng(5);
  cv::Mat inst(30, 30, CV_16UC1, cv::Scalar(0)), aff(30, 30, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 30; ++x) {
      inst.at<uint16_t>(y, x) = static_cast<uint16_t>(rng.Below(3));
      aff.at<uint8_t>(y, x) = static_cast<uint8_t>(rng.Below(16));
    }
  }
  const auto rles = AffordanceRles(inst, aff);
  for (int id = 1; id <= 2; ++id) {
    for (int bit = 1; bit <= 8; bit <<= 1) {
      cv::Mat want = (inst == id) & ((aff & bit) != 0);
      const auto it = rles.find({id, bit});
      ASSERT_NE(it, rles.end());
      EXPECT_EQ(it->second.counts, Rle::FromMask(want).counts) << id << " " << bit;
    }
  }
}

TEST(Rle, MalformedStringsThrow) {
  EXPECT_THROW(Rle::FromString("1\x7f", 3, 3), std::invalid_argument);
  EXPECT_THROW(Rle::FromString("1119", 3, 3).Decode(), std::invalid_argument);  // 13 px > 9
}

TEST(Sha256, KnownVectors) {
  Sha256 a;
  EXPECT_EQ(a.HexDigest(), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  Sha256 b;
  b.Update("ab");
  b.Update("c");
  EXPECT_EQ(b.HexDigest(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  Sha256 c;
  const std::string million(1000000, 'a');
  for (size_t i = 0; i < million.size(); i += 777)
    c.Update(std::string_view(million).substr(i, 777));
  EXPECT_EQ(c.HexDigest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

}  // namespace
}  // namespace simip::sim

namespace simip::sim {
namespace {

TEST(CocoCategories, BuiltInOrTheDatasetsOwnClasses) {
  const Json builtin = CocoCategories();
  ASSERT_EQ(builtin.size(), 7u);
  EXPECT_EQ(builtin.at(1).at("name"), "cup");
  EXPECT_EQ(builtin.at(6).at("supercategory"), "container");
  const Json own = CocoCategories({"can", "cup", "plate", "bowl", "apple", "cuboid", "box", "mug"});
  ASSERT_EQ(own.size(), 8u);
  EXPECT_EQ(own.at(7).at("id"), 8);
  EXPECT_EQ(own.at(7).at("name"), "mug");
  EXPECT_EQ(own.at(7).at("supercategory"), "object");
}

}  // namespace
}  // namespace simip::sim
