// simip's PNG encoder (core/png_writer.h) against OpenCV's decoder.
#include "core/png_writer.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/image_codecs.h"
#include "core/rng.h"

namespace simip {
namespace {

/// An image of `type` with both kinds of content the encoder chooses a level by: a noisy left
/// half (a textured render) and runs of one value on the right (a label image).
cv::Mat TestImage(int type, uint64_t seed) {
  cv::Mat m(37, 53, type);
  Rng rng(seed);
  const int channels = m.channels();
  const bool wide = m.depth() == CV_16U;
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      for (int c = 0; c < channels; ++c) {
        const int v = x < m.cols / 2 ? static_cast<int>(rng.Below(wide ? 65536 : 256))
                                     : (y / 5 * 7 + c * 3) * (wide ? 257 : 1);
        if (wide) {
          m.ptr<uint16_t>(y)[x * channels + c] = static_cast<uint16_t>(v);
        } else {
          m.ptr<uint8_t>(y)[x * channels + c] = static_cast<uint8_t>(v);
        }
      }
    }
  }
  return m;
}

bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

TEST(PngWriter, OpenCvDecodesTheSamePixelsForEverySupportedType) {
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4}) {
    const cv::Mat m = TestImage(type, 7 + type);
    std::vector<uchar> bytes;
    ASSERT_TRUE(EncodePngFast(m, bytes)) << type;
    const cv::Mat back = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    EXPECT_TRUE(SamePixels(m, back)) << "type " << type;
  }
}

TEST(PngWriter, ARegionOfALargerImageIsWrittenAsItsOwnPixels) {
  const cv::Mat big = TestImage(CV_8UC3, 3);
  const cv::Mat roi = big(cv::Rect(5, 4, 20, 11));
  ASSERT_FALSE(roi.isContinuous());
  std::vector<uchar> bytes;
  ASSERT_TRUE(EncodePngFast(roi, bytes));
  EXPECT_TRUE(SamePixels(roi.clone(), cv::imdecode(bytes, cv::IMREAD_UNCHANGED)));
}

TEST(PngWriter, LabelImagesAndRendersDecodeAlikeThroughEncodeImage) {
  // EncodeImage's fast path (no parameters) is this encoder; with a level it is OpenCV's.
  const cv::Mat m = TestImage(CV_16UC1, 11);
  std::vector<uchar> fast, direct, opencv;
  ASSERT_TRUE(EncodeImage(".png", m, fast));
  ASSERT_TRUE(EncodePngFast(m, direct));
  EXPECT_EQ(fast, direct);
  ASSERT_TRUE(EncodeImage(".png", m, opencv, PngParams(6)));
  EXPECT_NE(fast, opencv);
  EXPECT_TRUE(SamePixels(cv::imdecode(fast, cv::IMREAD_UNCHANGED),
                         cv::imdecode(opencv, cv::IMREAD_UNCHANGED)));
}

TEST(PngWriter, OtherTypesAreRefusedAndLeaveTheBufferAlone) {
  std::vector<uchar> bytes = {1, 2, 3};
  EXPECT_FALSE(EncodePngFast(cv::Mat(), bytes));
  EXPECT_FALSE(EncodePngFast(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5)), bytes));
  EXPECT_FALSE(EncodePngFast(cv::Mat(4, 4, CV_8UC2, cv::Scalar(1, 2)), bytes));
  EXPECT_EQ(bytes, (std::vector<uchar>{1, 2, 3}));
}

TEST(PngWriter, TheSameImageGivesTheSameBytes) {
  const cv::Mat m = TestImage(CV_8UC3, 5);
  std::vector<uchar> a, b;
  ASSERT_TRUE(EncodePngFast(m, a));
  ASSERT_TRUE(EncodePngFast(m.clone(), b));
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace simip
