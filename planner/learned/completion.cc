#include "planner/learned/completion.h"

#include <algorithm>
#include <array>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "planner/learned/completion_nets.h"
#include "planner/learned/detector.h"

namespace simip::planner::learned {
namespace {

// Image pixels an object must grow into another to be found under it.
constexpr double kMinGrowthPx = 20.0;

cv::Mat CropMask(const cv::Mat& mask, cv::Rect crop) {
  return CropResize(mask != 0, crop, cv::INTER_AREA, kCompSize) >= 128;
}

// A crop-sized probability map back in image coordinates: image-sized CV_32FC1, 0 outside.
cv::Mat Uncrop(const cv::Mat& prob, cv::Rect crop, cv::Size image) {
  cv::Mat out = cv::Mat::zeros(image, CV_32FC1);
  const cv::Rect inter = crop & cv::Rect(0, 0, image.width, image.height);
  if (inter.area() == 0) return out;
  cv::Mat big;
  cv::resize(prob, big, crop.size(), 0, 0, cv::INTER_LINEAR);
  big(inter - crop.tl()).copyTo(out(inter));
  return out;
}

cv::Mat ToMat(const torch::Tensor& t) {  // [H,W] float
  const auto c = t.contiguous();
  return cv::Mat(static_cast<int>(c.size(0)), static_cast<int>(c.size(1)), CV_32FC1,
                 const_cast<float*>(c.data_ptr<float>()))
      .clone();
}

struct Object {
  int id = 0;
  cv::Mat mask;  // image-sized, 255
  cv::Rect bbox, crop;
};

}  // namespace

cv::Rect CompletionCrop(const cv::Rect& box) {
  const int side = static_cast<int>(std::lround(1.5 * std::max(box.width, box.height))) + 8;
  const int cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  return {cx - side / 2, cy - side / 2, side, side};
}

struct LearnedCompleter::Impl {
  SegmenterNet mask_net{nullptr};
  PcnetC content_net{nullptr};
  int content_side = kCompSize;  // the crop side PCNet-C was trained at
  std::unique_ptr<Segmenter> segmenter;

  // PCNet-M on a batch of (bgr crop, modal, occluder) → P(object) per crop.
  std::vector<cv::Mat> Masks(const std::vector<torch::Tensor>& inputs) {
    std::vector<cv::Mat> out;
    if (inputs.empty()) return out;
    torch::NoGradGuard g;
    const auto p = torch::sigmoid(mask_net->forward(torch::stack(inputs)).slice(1, 0, 1));
    for (int64_t i = 0; i < p.size(0); ++i) out.push_back(ToMat(p[i][0]));
    return out;
  }
};

LearnedCompleter::LearnedCompleter(const std::string& dir) : impl_(std::make_unique<Impl>()) {
  const std::string mask_path = dir + "/completion_mask.pt";
  const std::string content_path = dir + "/completion_content.pt";
  impl_->mask_net = MakePcnetM(ReadWeightsWidth(mask_path, NetKind::kCompletionMask));
  LoadWeights(*impl_->mask_net, NetKind::kCompletionMask, mask_path);
  impl_->mask_net->eval();
  impl_->content_net = PcnetC(ReadWeightsWidth(content_path, NetKind::kCompletionContent));
  impl_->content_side = ReadWeightsCrop(content_path, NetKind::kCompletionContent, kCompSize);
  LoadWeights(*impl_->content_net, NetKind::kCompletionContent, content_path);
  impl_->content_net->eval();
  impl_->segmenter = std::make_unique<Segmenter>(dir + "/segmenter.pt");
}

LearnedCompleter::~LearnedCompleter() = default;

cv::Mat LearnedCompleter::CompleteMask(const cv::Mat& bgr, const cv::Mat& modal,
                                       const cv::Mat& occluder) const {
  const cv::Rect box = cv::boundingRect(modal);
  cv::Mat out = modal != 0;
  if (box.area() == 0) return out;
  const cv::Rect crop = CompletionCrop(box);
  const auto p = impl_->Masks({MaskInput(CropResize(bgr, crop, cv::INTER_AREA, kCompSize),
                                         CropMask(modal, crop), CropMask(occluder, crop))});
  out |= (Uncrop(p[0], crop, bgr.size()) > 0.5f) & (occluder != 0);
  return out;
}

std::map<int, cv::Mat> LearnedCompleter::Amodal(const cv::Mat& bgr, const cv::Mat& instance,
                                                int skip) const {
  CV_Assert(instance.type() == CV_16UC1 && instance.size() == bgr.size());
  std::map<int, cv::Rect> boxes;
  {
    std::map<int, std::array<int, 5>> ext;  // x0, y0, x1, y1, count
    for (int y = 0; y < instance.rows; ++y) {
      const uint16_t* p = instance.ptr<uint16_t>(y);
      for (int x = 0; x < instance.cols; ++x) {
        if (!p[x] || p[x] == skip) continue;
        auto [it, fresh] = ext.try_emplace(p[x], std::array<int, 5>{x, y, x, y, 0});
        auto& e = it->second;
        e[0] = std::min(e[0], x);
        e[1] = std::min(e[1], y);
        e[2] = std::max(e[2], x);
        e[3] = std::max(e[3], y);
        ++e[4];
      }
    }
    for (const auto& [id, e] : ext) {
      if (e[4] >= 30) boxes[id] = cv::Rect(e[0], e[1], e[2] - e[0] + 1, e[3] - e[1] + 1);
    }
  }
  std::vector<Object> objs;
  for (const auto& [id, b] : boxes) {
    Object o;
    o.id = id;
    o.mask = instance == id;
    o.bbox = b;
    o.crop = CompletionCrop(b);
    objs.push_back(std::move(o));
  }
  const cv::Rect full(0, 0, bgr.cols, bgr.rows);
  // Touching pairs, each completed both ways in one batch.
  std::vector<std::pair<size_t, size_t>> pairs;  // (target, occluder)
  std::vector<torch::Tensor> inputs;
  std::map<size_t, cv::Mat> crop_bgr;
  auto bgr_of = [&](size_t i) -> const cv::Mat& {
    auto it = crop_bgr.find(i);
    if (it == crop_bgr.end())
      it = crop_bgr.emplace(i, CropResize(bgr, objs[i].crop, cv::INTER_AREA, kCompSize)).first;
    return it->second;
  };
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7});
  for (size_t i = 0; i < objs.size(); ++i) {
    for (size_t j = i + 1; j < objs.size(); ++j) {
      const cv::Rect grown(objs[i].bbox.x - 4, objs[i].bbox.y - 4, objs[i].bbox.width + 8,
                           objs[i].bbox.height + 8);
      const cv::Rect r = grown & objs[j].bbox & full;
      if (r.area() == 0) continue;
      const cv::Rect rr = cv::Rect(r.x - 4, r.y - 4, r.width + 8, r.height + 8) & full;
      cv::Mat d;
      cv::dilate(objs[i].mask(rr), d, kernel);
      if (cv::countNonZero(d & objs[j].mask(rr)) == 0) continue;
      for (const auto& [t, o] : {std::pair{i, j}, std::pair{j, i}}) {
        pairs.emplace_back(t, o);
        inputs.push_back(MaskInput(bgr_of(t), CropMask(objs[t].mask, objs[t].crop),
                                   CropMask(objs[o].mask, objs[t].crop)));
      }
    }
  }
  const std::vector<cv::Mat> probs = impl_->Masks(inputs);
  std::vector<double> growth(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto [t, o] = pairs[k];
    const cv::Mat occ = CropMask(objs[o].mask, objs[t].crop);
    const double scale = static_cast<double>(objs[t].crop.width) / kCompSize;
    growth[k] = cv::countNonZero((probs[k] > 0.5f) & occ) * scale * scale;
  }
  std::vector<cv::Mat> occluders(objs.size());
  for (size_t k = 0; k + 1 < pairs.size(); k += 2) {
    const size_t a = pairs[k].first, b = pairs[k].second;
    const double a_grows = growth[k], b_grows = growth[k + 1];
    if (std::max(a_grows, b_grows) < kMinGrowthPx) continue;
    const size_t under = a_grows > b_grows ? a : b, over = a_grows > b_grows ? b : a;
    if (occluders[under].empty()) occluders[under] = cv::Mat::zeros(bgr.size(), CV_8UC1);
    occluders[under] |= objs[over].mask;
  }
  std::vector<size_t> todo;
  inputs.clear();
  for (size_t i = 0; i < objs.size(); ++i) {
    if (occluders[i].empty()) continue;
    todo.push_back(i);
    inputs.push_back(MaskInput(bgr_of(i), CropMask(objs[i].mask, objs[i].crop),
                               CropMask(occluders[i], objs[i].crop)));
  }
  const std::vector<cv::Mat> final_probs = impl_->Masks(inputs);
  std::map<int, cv::Mat> out;
  for (size_t k = 0; k < todo.size(); ++k) {
    const Object& o = objs[todo[k]];
    const cv::Mat grown =
        (Uncrop(final_probs[k], o.crop, bgr.size()) > 0.5f) & occluders[todo[k]] & ~o.mask;
    if (cv::countNonZero(grown) == 0) continue;
    out[o.id] = o.mask | grown;
  }
  return out;
}

int LearnedCompleter::content_crop() const { return impl_->content_side; }

cv::Mat LearnedCompleter::CompleteContent(const cv::Mat& bgr, const cv::Mat& visible,
                                          const cv::Mat& hole) const {
  cv::Mat out = bgr.clone();
  const cv::Rect box = cv::boundingRect((visible != 0) | (hole != 0));
  if (box.area() == 0 || cv::countNonZero(hole) == 0) return out;
  const cv::Rect crop = CompletionCrop(box);
  const cv::Rect inter = crop & cv::Rect(0, 0, bgr.cols, bgr.rows);
  // The inpainting at the image's resolution; PCNet-C's residual at its crop side, scaled up
  // onto it.
  const int S = impl_->content_side;
  cv::Mat bgr_c = cv::Mat::zeros(crop.size(), CV_8UC3),
          vis_c = cv::Mat::zeros(crop.size(), CV_8UC1);
  bgr(inter).copyTo(bgr_c(inter - crop.tl()));
  visible(inter).copyTo(vis_c(inter - crop.tl()));
  const cv::Mat inpainted = InpaintFromVisible(bgr_c, vis_c);
  const cv::Rect whole(0, 0, crop.width, crop.height);
  const cv::Mat hole_s = CropResize(hole != 0, crop, cv::INTER_AREA, S) > 0;
  const cv::Mat visible_s = CropResize(visible != 0, crop, cv::INTER_AREA, S) >= 128;
  const cv::Mat inpainted_s = CropResize(inpainted, whole, cv::INTER_AREA, S);
  auto [x, m] =
      ContentInput(CropResize(bgr, crop, cv::INTER_AREA, S), visible_s, hole_s, inpainted_s);
  // Averaged over the crop and its left–right flip: one batch of two (at 128 px the four flips
  // of the segmenters cost twice as much and scored no better on the held-out occlusions).
  torch::Tensor residual;
  {
    torch::NoGradGuard g;
    const std::vector<std::vector<int64_t>> flips = {{3}};
    const torch::Tensor y = impl_->content_net->forward(WithFlips(x.unsqueeze(0), flips),
                                                        WithFlips(m.unsqueeze(0), flips));
    residual = (MeanOverFlips(y, flips)[0] - x.slice(0, 4, 7)).permute({1, 2, 0}).contiguous();
  }
  const cv::Mat small(S, S, CV_32FC3, residual.data_ptr<float>());
  cv::Mat up, filled;
  cv::resize(small, up, crop.size(), 0, 0, cv::INTER_LINEAR);
  inpainted.convertTo(filled, CV_32FC3, 1.0 / 255.0);
  filled += up;
  filled.convertTo(filled, CV_8UC3, 255.0);  // saturating
  filled(inter - crop.tl()).copyTo(out(inter), hole(inter) != 0);
  return out;
}

void LearnedCompleter::Fill(const cv::Mat& bgr, cv::Rect box, ObjectClass cls,
                            const cv::Mat& visible, const cv::Mat& hidden, Appearance& a) const {
  const cv::Rect full(0, 0, bgr.cols, bgr.rows);
  CV_Assert((box & full) == box);
  cv::Mat vis_full = cv::Mat::zeros(bgr.size(), CV_8UC1), hole_full = vis_full.clone();
  visible.copyTo(vis_full(box));
  hidden.copyTo(hole_full(box));
  const cv::Mat completed = CompleteContent(bgr, vis_full, hole_full);
  completed(box).copyTo(a.rgb, hidden);
  // The segmenter again, on the image with the whole object in front (the paper's Fig. 3 red
  // arrows): affordances of the hidden pixels.
  cv::Mat composite = bgr.clone();
  a.rgb.copyTo(composite(box), a.mask);
  Detection d;
  d.cls = cls;
  d.bbox = cv::Rect2f(box);
  d.score = 1;
  const std::vector<CropMasks> seg = impl_->segmenter->Segment(composite, {d});
  if (seg.empty()) return;
  const CropMasks& c = seg.front();
  for (int y = 0; y < box.height; ++y) {
    for (int x = 0; x < box.width; ++x) {
      if (!hidden.at<uchar>(y, x)) continue;
      const cv::Point p = cv::Point(box.x + x, box.y + y) - c.crop.tl();
      if (p.x < 0 || p.y < 0 || p.x >= c.crop.width || p.y >= c.crop.height) continue;
      uchar bits = 0;
      for (int k = 0; k < 4; ++k) {
        if (c.aff[static_cast<size_t>(k)].at<float>(p) > 0.5f) bits |= 1 << k;
      }
      a.affordance.at<uchar>(y, x) = bits;
    }
  }
}

}  // namespace simip::planner::learned
