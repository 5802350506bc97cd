#include "sim/dataset/coco.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/view.h"

namespace simip::sim {
namespace {

/// Calls `run(value, start, length)` for every maximal run of equal non-zero values of a
/// single-channel integer image read in column-major order.
template <typename T, typename F>
void ForEachRun(const cv::Mat& image, F&& run) {
  cv::Mat t;
  cv::transpose(image, t);  // rows of t are columns of image
  if (!t.isContinuous()) t = t.clone();
  const T* p = t.ptr<T>(0);
  const uint64_t n = t.total();
  uint64_t i = 0;
  while (i < n) {
    const T v = p[i];
    uint64_t j = i + 1;
    while (j < n && p[j] == v) ++j;
    if (v != 0) run(static_cast<uint32_t>(v), i, j - i);
    i = j;
  }
}

}  // namespace

int64_t Rle::Area() const {
  int64_t a = 0;
  for (size_t i = 1; i < counts.size(); i += 2) a += counts[i];
  return a;
}

std::array<int, 4> Rle::Bbox() const {
  if (height <= 0 || Area() == 0) return {0, 0, 0, 0};
  const uint64_t h = static_cast<uint64_t>(height);
  uint64_t pos = 0;
  int64_t xs = width, ys = height, xe = -1, ye = -1;
  for (size_t i = 0; i < counts.size(); ++i) {
    const uint64_t len = counts[i];
    if (i % 2 == 1 && len > 0) {
      const uint64_t a = pos, b = pos + len - 1;
      const int64_t x0 = static_cast<int64_t>(a / h), x1 = static_cast<int64_t>(b / h);
      int64_t y0 = static_cast<int64_t>(a % h), y1 = static_cast<int64_t>(b % h);
      if (x1 > x0) {
        y0 = 0;
        y1 = height - 1;
      }
      xs = std::min(xs, x0);
      xe = std::max(xe, x1);
      ys = std::min(ys, y0);
      ye = std::max(ye, y1);
    }
    pos += len;
  }
  return {static_cast<int>(xs), static_cast<int>(ys), static_cast<int>(xe - xs + 1),
          static_cast<int>(ye - ys + 1)};
}

std::string Rle::ToString() const {
  // pycocotools maskApi.c rleToString.
  std::string s;
  for (size_t i = 0; i < counts.size(); ++i) {
    int64_t x = counts[i];
    if (i > 2) x -= static_cast<int64_t>(counts[i - 2]);
    bool more = true;
    while (more) {
      int64_t c = x & 0x1f;
      x >>= 5;
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

Rle Rle::FromString(const std::string& str, int h, int w) {
  // pycocotools maskApi.c rleFrString.
  Rle r;
  r.height = h;
  r.width = w;
  size_t p = 0;
  while (p < str.size()) {
    int64_t x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= str.size()) throw std::invalid_argument("truncated RLE string");
      const int64_t c = static_cast<int64_t>(str[p]) - 48;
      if (c < 0 || c > 63) throw std::invalid_argument("bad character in RLE string");
      x |= (c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      ++k;
      if (!more && (c & 0x10)) x |= static_cast<int64_t>(~0ULL << (5 * k));
    }
    if (r.counts.size() > 2) x += r.counts[r.counts.size() - 2];
    if (x < 0 || x > UINT32_MAX) throw std::invalid_argument("RLE run out of range");
    r.counts.push_back(static_cast<uint32_t>(x));
  }
  return r;
}

Json Rle::ToJson() const {
  Json j;
  j["size"] = {height, width};
  j["counts"] = ToString();
  return j;
}

cv::Mat Rle::Decode() const {
  cv::Mat t(width, height, CV_8UC1, cv::Scalar(0));  // column-major = rows of the transpose
  uint8_t* p = t.ptr<uint8_t>(0);
  const uint64_t n = t.total();
  uint64_t pos = 0;
  for (size_t i = 0; i < counts.size(); ++i) {
    if (pos + counts[i] > n) throw std::invalid_argument("RLE longer than the image");
    if (i % 2 == 1) std::fill(p + pos, p + pos + counts[i], uint8_t{1});
    pos += counts[i];
  }
  cv::Mat m;
  cv::transpose(t, m);
  return m;
}

Rle Rle::FromMask(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8UC1);
  // Only the columns and rows of the mask's bounding box hold runs: the box is transposed and
  // scanned column by column (an object's mask is a small part of the image). Runs are
  // positions in the whole image, column-major; runs that meet across a column's end, or of
  // different non-zero values, merge in the builder.
  RleBuilder b;
  const cv::Rect box = cv::boundingRect(mask);
  if (box.area() > 0) {
    cv::Mat t;
    cv::transpose(mask(box), t);
    const uint64_t h = static_cast<uint64_t>(mask.rows);
    for (int c = 0; c < t.rows; ++c) {
      const uint8_t* p = t.ptr<uint8_t>(c);
      const uint64_t base = static_cast<uint64_t>(box.x + c) * h + static_cast<uint64_t>(box.y);
      const int n = t.cols;
      for (int i = 0; i < n;) {
        int j = i + 1;
        while (j < n && (p[j] != 0) == (p[i] != 0)) ++j;
        if (p[i] != 0) b.Add(base + static_cast<uint64_t>(i), static_cast<uint64_t>(j - i));
        i = j;
      }
    }
  }
  return b.Finish(mask.rows, mask.cols);
}

void RleBuilder::Add(uint64_t start, uint64_t length) {
  if (!counts_.empty() && start == end_) {
    counts_.back() += static_cast<uint32_t>(length);
  } else {
    counts_.push_back(static_cast<uint32_t>(start - end_));
    counts_.push_back(static_cast<uint32_t>(length));
  }
  end_ = start + length;
}

Rle RleBuilder::Finish(int height, int width) const {
  Rle r;
  r.height = height;
  r.width = width;
  r.counts = counts_;
  const uint64_t total = static_cast<uint64_t>(height) * static_cast<uint64_t>(width);
  if (total > end_) r.counts.push_back(static_cast<uint32_t>(total - end_));
  return r;
}

std::map<uint32_t, Rle> RlesByValue(const cv::Mat& labels) {
  std::map<uint32_t, RleBuilder> builders;
  auto add = [&](uint32_t v, uint64_t start, uint64_t len) { builders[v].Add(start, len); };
  if (labels.type() == CV_16UC1) {
    ForEachRun<uint16_t>(labels, add);
  } else if (labels.type() == CV_32SC1) {
    ForEachRun<int32_t>(labels, add);
  } else {
    CV_Assert(labels.type() == CV_8UC1);
    ForEachRun<uint8_t>(labels, add);
  }
  std::map<uint32_t, Rle> out;
  for (const auto& [v, b] : builders) out.emplace(v, b.Finish(labels.rows, labels.cols));
  return out;
}

std::map<std::pair<int, int>, Rle> AffordanceRles(const cv::Mat& instance,
                                                  const cv::Mat& affordance) {
  CV_Assert(instance.type() == CV_16UC1 && affordance.type() == CV_8UC1);
  cv::Mat inst32, aff32, code;
  instance.convertTo(inst32, CV_32SC1);
  affordance.convertTo(aff32, CV_32SC1);
  // code = id << 4 | bits; zero where there is no object or no affordance.
  code = inst32 * 16 + (aff32 & 15);
  code.setTo(0, (instance == 0) | ((affordance & 15) == 0));
  std::map<std::pair<int, int>, RleBuilder> builders;
  ForEachRun<int32_t>(code, [&](uint32_t v, uint64_t start, uint64_t len) {
    const int id = static_cast<int>(v >> 4);
    for (int bit = 1; bit <= 8; bit <<= 1) {
      if (v & static_cast<uint32_t>(bit)) builders[{id, bit}].Add(start, len);
    }
  });
  std::map<std::pair<int, int>, Rle> out;
  for (const auto& [k, b] : builders) out.emplace(k, b.Finish(instance.rows, instance.cols));
  return out;
}

Json CocoCategories(const std::vector<std::string>& classes) {
  Json cats = Json::array();
  const int n = classes.empty() ? kNumClasses - 1 : static_cast<int>(classes.size());
  for (int c = 1; c <= n; ++c) {
    Json j;
    j["id"] = c;
    j["name"] = classes.empty() ? ClassName(static_cast<ObjectClass>(c)) : classes[c - 1];
    j["supercategory"] = c == static_cast<int>(ObjectClass::kBox) ? "container" : "object";
    cats.push_back(j);
  }
  return cats;
}

}  // namespace simip::sim
