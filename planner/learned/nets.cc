#include "planner/learned/nets.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "planner/learned/detector.h"

namespace simip::planner::learned {

namespace F = torch::nn::functional;

ConvBnReluImpl::ConvBnReluImpl(int in, int out, int stride) {
  conv = register_module(
      "conv", torch::nn::Conv2d(
                  torch::nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
  bn = register_module("bn", torch::nn::BatchNorm2d(out));
}

torch::Tensor ConvBnReluImpl::forward(const torch::Tensor& x) {
  return torch::relu(bn->forward(conv->forward(x)));
}

namespace {

torch::nn::Sequential Stage(int in, int out, int stride) {
  return torch::nn::Sequential(ConvBnRelu(in, out, stride), ConvBnRelu(out, out, 1));
}

torch::Tensor Up2(const torch::Tensor& x) {
  return F::interpolate(x, F::InterpolateFuncOptions()
                               .scale_factor(std::vector<double>{2.0, 2.0})
                               .mode(torch::kNearest));
}

}  // namespace

DetectorNetImpl::DetectorNetImpl(int w, int classes) : width(w), heads{classes} {
  e1 = register_module("e1", Stage(3, w, 2));          // /2
  e2 = register_module("e2", Stage(w, 2 * w, 2));      // /4
  e3 = register_module("e3", Stage(2 * w, 4 * w, 2));  // /8
  e4 = register_module("e4", Stage(4 * w, 8 * w, 2));  // /16
  u3 = register_module("u3", ConvBnRelu(12 * w, 4 * w));
  u2 = register_module("u2", ConvBnRelu(6 * w, 4 * w));
  hm_head = register_module(
      "hm_head",
      torch::nn::Sequential(torch::nn::Conv2d(torch::nn::Conv2dOptions(4 * w, 4 * w, 3).padding(1)),
                            torch::nn::ReLU(),
                            torch::nn::Conv2d(torch::nn::Conv2dOptions(4 * w, classes, 1))));
  reg_head = register_module(
      "reg_head",
      torch::nn::Sequential(
          torch::nn::Conv2d(torch::nn::Conv2dOptions(4 * w, 4 * w, 3).padding(1)),
          torch::nn::ReLU(),
          torch::nn::Conv2d(torch::nn::Conv2dOptions(4 * w, heads.out() - classes, 1))));
  // Focal-loss prior: start with P(object) ≈ 0.1 everywhere.
  torch::NoGradGuard g;
  hm_head[2]->as<torch::nn::Conv2d>()->bias.fill_(-2.19f);
}

torch::Tensor DetectorNetImpl::forward(const torch::Tensor& x) {
  const auto a = e1->forward(x);
  const auto b = e2->forward(a);
  const auto c = e3->forward(b);
  const auto d = e4->forward(c);
  auto y = u3->forward(torch::cat({Up2(d), c}, 1));
  y = u2->forward(torch::cat({Up2(y), b}, 1));
  return torch::cat({hm_head->forward(y), reg_head->forward(y)}, 1);
}

SegmenterNetImpl::SegmenterNetImpl(int w, int in_channels) : width(w) {
  // One convolution at full crop resolution each way: the widest tensors cost the most.
  e1 = register_module("e1", torch::nn::Sequential(ConvBnRelu(in_channels, w, 1)));
  e2 = register_module("e2", Stage(w, 2 * w, 1));
  e3 = register_module("e3", Stage(2 * w, 4 * w, 1));
  e4 = register_module("e4", Stage(4 * w, 8 * w, 1));
  b = register_module("b", Stage(8 * w, 8 * w, 1));
  d4 = register_module("d4", Stage(16 * w, 4 * w, 1));
  d3 = register_module("d3", Stage(8 * w, 2 * w, 1));
  d2 = register_module("d2", Stage(4 * w, w, 1));
  d1 = register_module("d1", torch::nn::Sequential(ConvBnRelu(2 * w, w, 1)));
  object_head =
      register_module("object_head", torch::nn::Conv2d(torch::nn::Conv2dOptions(w, 1, 1)));
  affordance_head =
      register_module("affordance_head", torch::nn::Conv2d(torch::nn::Conv2dOptions(w, 4, 1)));
}

torch::Tensor SegmenterNetImpl::forward(const torch::Tensor& x) {
  const auto s1 = e1->forward(x);                              // 128
  const auto s2 = e2->forward(torch::max_pool2d(s1, {2, 2}));  // 64
  const auto s3 = e3->forward(torch::max_pool2d(s2, {2, 2}));  // 32
  const auto s4 = e4->forward(torch::max_pool2d(s3, {2, 2}));  // 16
  auto y = b->forward(torch::max_pool2d(s4, {2, 2}));          // 8
  y = d4->forward(torch::cat({Up2(y), s4}, 1));
  y = d3->forward(torch::cat({Up2(y), s3}, 1));
  y = d2->forward(torch::cat({Up2(y), s2}, 1));
  y = d1->forward(torch::cat({Up2(y), s1}, 1));
  return torch::cat({object_head->forward(y), affordance_head->forward(y)}, 1);
}

IpmNetImpl::IpmNetImpl(int w) : width(w) {
  e1 = register_module("e1", Stage(kIpmIn, w, 1));
  e2 = register_module("e2", Stage(w, 2 * w, 1));
  e3 = register_module("e3", Stage(2 * w, 4 * w, 1));
  e4 = register_module("e4", Stage(4 * w, 8 * w, 1));
  b = register_module("b", Stage(8 * w, 8 * w, 1));
  d4 = register_module("d4", Stage(16 * w, 4 * w, 1));
  d3 = register_module("d3", Stage(8 * w, 2 * w, 1));
  d2 = register_module("d2", Stage(4 * w, w, 1));
  d1 = register_module("d1", Stage(2 * w, w, 1));
  head = register_module("head", torch::nn::Conv2d(torch::nn::Conv2dOptions(w, 3, 1)));
  // Start from the blend itself: a zero residual.
  torch::NoGradGuard g;
  head->weight.zero_();
  head->bias.zero_();
}

torch::Tensor IpmNetImpl::forward(const torch::Tensor& x) {
  const auto s1 = e1->forward(x);
  const auto s2 = e2->forward(torch::max_pool2d(s1, {2, 2}));
  const auto s3 = e3->forward(torch::max_pool2d(s2, {2, 2}));
  const auto s4 = e4->forward(torch::max_pool2d(s3, {2, 2}));
  auto y = b->forward(torch::max_pool2d(s4, {2, 2}));
  y = d4->forward(torch::cat({Up2(y), s4}, 1));
  y = d3->forward(torch::cat({Up2(y), s3}, 1));
  y = d2->forward(torch::cat({Up2(y), s2}, 1));
  y = d1->forward(torch::cat({Up2(y), s1}, 1));
  return head->forward(y);
}

int64_t LrKey(double lr) { return static_cast<int64_t>(std::llround(lr * 1e9)); }

double SetEpochLr(torch::optim::Adam& optim, double base_lr, int epoch, int epochs) {
  const int decay_from = epochs > 1 ? epochs - std::max(1, epochs / 4) : epochs;
  const double lr = epoch >= decay_from ? base_lr * 0.1 : base_lr;
  for (auto& g : optim.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
  return lr;
}

std::vector<size_t> ShuffledOrder(size_t n, std::mt19937_64& rng) {
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

void SaveCheckpoint(const std::string& path, const torch::Tensor& config, int epochs_done,
                    torch::nn::Module& net, torch::optim::Optimizer& optim,
                    torch::optim::Optimizer* optim2) {
  torch::serialize::OutputArchive ar, m, op, op2;
  ar.write("config", config);
  ar.write("epoch", torch::tensor(static_cast<int64_t>(epochs_done)));
  net.save(m);
  ar.write("model", m);
  optim.save(op);
  ar.write("optim", op);
  if (optim2) {
    optim2->save(op2);
    ar.write("optim2", op2);
  }
  ar.save_to(path + ".tmp");
  std::filesystem::rename(path + ".tmp", path);
}

int LoadCheckpoint(const std::string& path, const torch::Tensor& config, torch::nn::Module& net,
                   torch::optim::Optimizer& optim, torch::optim::Optimizer* optim2) {
  torch::serialize::InputArchive ar;
  torch::Tensor cfg, done;
  try {
    ar.load_from(path);
    ar.read("config", cfg);
    ar.read("epoch", done);
  } catch (const c10::Error&) {
    throw InputError(path, 0, "", "unreadable checkpoint (delete it to start over)");
  }
  if (!cfg.equal(config)) {
    throw InputError(path, 0, "",
                     "checkpoint of another configuration (network, epochs, seed, threads, "
                     "batch, view, rate or loss weights); delete it to start over");
  }
  try {
    torch::serialize::InputArchive m, op;
    ar.read("model", m);
    net.load(m);
    ar.read("optim", op);
    optim.load(op);
    if (optim2) {
      torch::serialize::InputArchive op2;
      ar.read("optim2", op2);
      optim2->load(op2);
    }
  } catch (const c10::Error&) {
    throw InputError(path, 0, "", "unreadable checkpoint (delete it to start over)");
  }
  return static_cast<int>(done.item<int64_t>());
}

std::vector<std::string> BuiltInClassNames() {
  std::vector<std::string> names;
  for (int c = 1; c <= kDetClasses; ++c) names.push_back(ClassName(static_cast<ObjectClass>(c)));
  return names;
}

void SaveWeights(torch::nn::Module& module, NetKind kind, int width, const std::string& path,
                 int crop, const std::vector<std::string>& classes) {
  torch::serialize::OutputArchive ar;
  ar.write("meta", torch::tensor({kWeightsMagic, kWeightsVersion, static_cast<int64_t>(kind),
                                  static_cast<int64_t>(width)},
                                 torch::kInt64));
  torch::serialize::OutputArchive m;
  module.save(m);
  ar.write("model", m);
  if (crop > 0) ar.write("crop", torch::tensor({static_cast<int64_t>(crop)}, torch::kInt64));
  if (!classes.empty()) {
    // The names, one per line, as bytes.
    std::string text;
    for (const auto& c : classes) text += c + "\n";
    std::vector<uint8_t> bytes(text.begin(), text.end());
    ar.write("classes", torch::tensor(bytes, torch::kUInt8));
  }
  const std::string tmp = path + ".tmp";
  ar.save_to(tmp);
  std::filesystem::rename(tmp, path);
}

namespace {

const char* KindName(int64_t k) {
  switch (static_cast<NetKind>(k)) {
    case NetKind::kDetector:
      return "a detector";
    case NetKind::kSegmenter:
      return "a segmenter";
    case NetKind::kBoxSegmenter:
      return "a box segmenter";
    case NetKind::kIpmCorrection:
      return "an IPM correction";
    case NetKind::kCompletionMask:
      return "a mask completion (PCNet-M)";
    case NetKind::kCompletionContent:
      return "a content completion (PCNet-C)";
    case NetKind::kSegmenterXY:
      return "a segmenter with image coordinates";
    case NetKind::kBoxSegmenterXY:
      return "a box segmenter with image coordinates";
  }
  return "something else";
}

torch::serialize::InputArchive OpenArchive(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, 0, "", "weights file missing");
  if (std::filesystem::file_size(path, ec) == 0)
    throw InputError(path, 0, "", "weights file empty");
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path);
  } catch (const c10::Error& e) {
    throw InputError(path, 0, "", "not a readable weights file (truncated or corrupt)");
  } catch (const std::exception& e) {
    throw InputError(path, 0, "", std::string("not a readable weights file: ") + e.what());
  }
  return ar;
}

torch::Tensor ReadMeta(torch::serialize::InputArchive& ar, const std::string& path) {
  torch::Tensor meta;
  try {
    ar.read("meta", meta);
  } catch (const c10::Error&) {
    throw InputError(path, 0, "", "not a simip weights file (no header)");
  }
  if (meta.dim() != 1 || meta.numel() != 4 || meta.scalar_type() != torch::kInt64 ||
      meta[0].item<int64_t>() != kWeightsMagic) {
    throw InputError(path, 0, "", "not a simip weights file (bad header)");
  }
  if (meta[1].item<int64_t>() != kWeightsVersion) {
    throw InputError(path, 0, "",
                     "weights format version " + std::to_string(meta[1].item<int64_t>()) +
                         ", expected " + std::to_string(kWeightsVersion));
  }
  return meta;
}

int64_t CheckMeta(torch::serialize::InputArchive& ar, const std::string& path, NetKind kind) {
  const torch::Tensor meta = ReadMeta(ar, path);
  const int64_t k = meta[2].item<int64_t>();
  if (k != static_cast<int64_t>(kind)) {
    throw InputError(path, 0, "",
                     std::string("mismatched weights: expected ") +
                         KindName(static_cast<int64_t>(kind)) + ", the file holds " + KindName(k));
  }
  const int64_t w = meta[3].item<int64_t>();
  if (w < 4 || w > 128) throw InputError(path, 0, "", "bad network width in header");
  return w;
}

}  // namespace

int ReadWeightsWidth(const std::string& path, NetKind kind) {
  auto ar = OpenArchive(path);
  return static_cast<int>(CheckMeta(ar, path, kind));
}

int ReadWeightsCrop(const std::string& path, NetKind kind, int fallback) {
  auto ar = OpenArchive(path);
  CheckMeta(ar, path, kind);
  torch::Tensor crop;
  if (!ar.try_read("crop", crop)) return fallback;
  if (crop.numel() != 1 || crop.scalar_type() != torch::kInt64)
    throw InputError(path, 0, "", "bad crop size in header");
  const int64_t c = crop.item<int64_t>();
  if (c < 64 || c > 256 || c % 64 != 0)
    throw InputError(path, 0, "", "bad crop size " + std::to_string(c) + " in header");
  return static_cast<int>(c);
}

std::vector<std::string> ReadWeightsClasses(const std::string& path, NetKind kind) {
  auto ar = OpenArchive(path);
  CheckMeta(ar, path, kind);
  torch::Tensor t;
  if (!ar.try_read("classes", t)) return BuiltInClassNames();
  if (t.dim() != 1 || t.scalar_type() != torch::kUInt8 || t.numel() == 0 || t.numel() > 8192)
    throw InputError(path, 0, "", "bad class list in header");
  const auto c = t.contiguous();
  const std::string text(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()),
                         static_cast<size_t>(c.numel()));
  std::vector<std::string> names;
  size_t at = 0;
  while (at < text.size()) {
    const size_t nl = text.find('\n', at);
    if (nl == std::string::npos) throw InputError(path, 0, "", "bad class list in header");
    names.push_back(text.substr(at, nl - at));
    at = nl + 1;
  }
  for (const auto& n : names) {
    try {
      RegisterClass(n);
    } catch (const InputError& e) {
      throw InputError(path, 0, "", "bad class list in header: " + e.problems().front().what);
    }
  }
  return names;
}

NetKind ReadWeightsKind(const std::string& path) {
  auto ar = OpenArchive(path);
  return static_cast<NetKind>(ReadMeta(ar, path)[2].item<int64_t>());
}

void LoadWeights(torch::nn::Module& module, NetKind kind, const std::string& path) {
  auto ar = OpenArchive(path);
  CheckMeta(ar, path, kind);
  std::map<std::string, std::vector<int64_t>> shapes;
  for (const auto& p : module.named_parameters()) shapes[p.key()] = p.value().sizes().vec();
  for (const auto& p : module.named_buffers()) shapes[p.key()] = p.value().sizes().vec();
  try {
    torch::serialize::InputArchive m;
    ar.read("model", m);
    module.load(m);
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    if (what.size() > 160) what = what.substr(0, 160) + "…";
    throw InputError(path, 0, "", "mismatched weights: " + what);
  }
  for (const auto& p : module.named_parameters()) {
    if (p.value().sizes().vec() != shapes[p.key()]) {
      throw InputError(path, 0, "", "mismatched weights: shape of '" + p.key() + "'");
    }
  }
  for (const auto& p : module.named_buffers()) {
    if (p.value().sizes().vec() != shapes[p.key()]) {
      throw InputError(path, 0, "", "mismatched weights: shape of '" + p.key() + "'");
    }
  }
}

void InitWeights(torch::nn::Module& net, NetKind kind, int width, int in_channels,
                 const std::string& path) {
  NetKind file_kind = ReadWeightsKind(path);
  const bool widen = (kind == NetKind::kSegmenterXY && file_kind == NetKind::kSegmenter) ||
                     (kind == NetKind::kBoxSegmenterXY && file_kind == NetKind::kBoxSegmenter);
  if (!widen) file_kind = kind;
  if (ReadWeightsWidth(path, file_kind) != width)
    throw InputError(path, 0, "", "initial weights of another width");
  if (!widen) {
    LoadWeights(net, kind, path);
    return;
  }
  SegmenterNet old(width, in_channels - kSegCoords);
  LoadWeights(*old, file_kind, path);
  torch::NoGradGuard g;
  auto from = old->named_parameters();
  for (auto& p : net.named_parameters()) {
    const torch::Tensor& src = from[p.key()];
    if (src.sizes() == p.value().sizes()) {
      p.value().copy_(src);
    } else {
      p.value().zero_();
      p.value().slice(1, 0, src.size(1)).copy_(src);
    }
  }
  auto bufs = old->named_buffers();
  for (auto& b : net.named_buffers()) b.value().copy_(bufs[b.key()]);
}

torch::Tensor DetectorInput(const cv::Mat& bgr) {
  cv::Mat small;
  cv::resize(bgr, small, cv::Size(kDetW, kDetH), 0, 0, cv::INTER_AREA);
  auto t = torch::from_blob(small.data, {kDetH, kDetW, 3}, torch::kUInt8).clone();
  return t.permute({2, 0, 1}).to(torch::kFloat32).div_(255.0).sub_(0.5);
}

cv::Mat CropResize(const cv::Mat& img, cv::Rect crop, int interpolation, int size) {
  cv::Mat canvas = cv::Mat::zeros(crop.size(), img.type());
  const cv::Rect inter = crop & cv::Rect(0, 0, img.cols, img.rows);
  if (inter.area() > 0) img(inter).copyTo(canvas(inter - crop.tl()));
  cv::Mat out;
  cv::resize(canvas, out, cv::Size(size, size), 0, 0, interpolation);
  return out;
}

torch::Tensor SegmenterInput(const cv::Mat& crop_bgr, int class_index, int classes) {
  CV_Assert(crop_bgr.type() == CV_8UC3 && crop_bgr.rows == crop_bgr.cols &&
            crop_bgr.isContinuous());
  const int64_t S = crop_bgr.rows;
  auto rgb = torch::from_blob(crop_bgr.data, {S, S, 3}, torch::kUInt8)
                 .permute({2, 0, 1})
                 .to(torch::kFloat32)
                 .div_(255.0)
                 .sub_(0.5);
  auto planes = torch::zeros({classes, S, S});
  if (class_index >= 0 && class_index < classes) planes[class_index].fill_(1.0f);
  return torch::cat({rgb, planes}, 0);
}

torch::Tensor CoordPlanes(cv::Rect crop, cv::Size image, int size) {
  // Pixel centres in double, as one tensor expression (this runs per crop in Segment()).
  const auto k = torch::arange(size, torch::kDouble) + 0.5;
  const auto xs =
      (2.0 * (crop.x + k * (static_cast<double>(crop.width) / size)) / image.width - 1.0)
          .to(torch::kFloat);
  const auto ys =
      (2.0 * (crop.y + k * (static_cast<double>(crop.height) / size)) / image.height - 1.0)
          .to(torch::kFloat);
  return torch::stack(
      {xs.view({1, size}).expand({size, size}), ys.view({size, 1}).expand({size, size})});
}

torch::Tensor WithFlips(const torch::Tensor& batch,
                        const std::vector<std::vector<int64_t>>& flips) {
  std::vector<torch::Tensor> views = {batch};
  for (const auto& dims : flips) views.push_back(batch.flip(dims));
  return torch::cat(views);
}

torch::Tensor MeanOverFlips(const torch::Tensor& out,
                            const std::vector<std::vector<int64_t>>& flips) {
  const int64_t n = out.size(0) / static_cast<int64_t>(flips.size() + 1);
  torch::Tensor sum = out.slice(0, 0, n);
  for (size_t k = 0; k < flips.size(); ++k) {
    const int64_t from = static_cast<int64_t>(k + 1) * n;
    sum = sum + out.slice(0, from, from + n).flip(flips[k]);
  }
  return sum / static_cast<double>(flips.size() + 1);
}

// ---------------------------------------------------------------------------------------------

void ToChannelsLast(torch::nn::Module& net) {
  torch::NoGradGuard g;
  for (auto& p : net.parameters()) {
    if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
  }
}

torch::Tensor ChannelsLast(const torch::Tensor& x) {
  return x.contiguous(at::MemoryFormat::ChannelsLast);
}

void SetTorchThreads(int threads) { at::set_num_threads(std::max(1, threads)); }

cv::Rect CropAround(const cv::Rect2f& b) {
  const float mx = 0.15f * b.width + 4, my = 0.15f * b.height + 4;
  const int x0 = static_cast<int>(std::floor(b.x - mx)),
            y0 = static_cast<int>(std::floor(b.y - my));
  const int x1 = static_cast<int>(std::ceil(b.x + b.width + mx));
  const int y1 = static_cast<int>(std::ceil(b.y + b.height + my));
  return cv::Rect(x0, y0, std::max(8, x1 - x0), std::max(8, y1 - y0));
}

namespace {

// The classes of a weights file's class list, as this process numbers them.
std::vector<ObjectClass> ClassesOf(const std::string& path, NetKind kind) {
  std::vector<ObjectClass> out;
  for (const auto& n : ReadWeightsClasses(path, kind)) out.push_back(RegisterClass(n));
  return out;
}

}  // namespace

struct Detector::Impl {
  DetectorNet net{nullptr};
  std::vector<ObjectClass> classes;
};

Detector::Detector(const std::string& path) : impl_(std::make_unique<Impl>()) {
  const int w = ReadWeightsWidth(path, NetKind::kDetector);
  impl_->classes = ClassesOf(path, NetKind::kDetector);
  impl_->net = DetectorNet(w, static_cast<int>(impl_->classes.size()));
  LoadWeights(*impl_->net, NetKind::kDetector, path);
  impl_->net->eval();
  ToChannelsLast(*impl_->net);
}

Detector::~Detector() = default;

const std::vector<ObjectClass>& Detector::classes() const { return impl_->classes; }

std::vector<Detection> Detector::Detect(const cv::Mat& bgr, float min_score, int max_dets) const {
  CV_Assert(bgr.type() == CV_8UC3);
  torch::NoGradGuard ng;
  const auto out =
      impl_->net->forward(ChannelsLast(DetectorInput(bgr).unsqueeze(0)))[0].contiguous();
  const DetHeads& hd = impl_->net->heads;
  const auto heat = torch::sigmoid(out.slice(0, hd.hm(), hd.hm() + hd.classes));
  const auto peak = torch::max_pool2d(heat.unsqueeze(0), {3, 3}, {1, 1}, {1, 1})[0];
  const auto kept = heat * (heat == peak).to(torch::kFloat32);
  const auto flat = kept.reshape({-1});
  const int k = std::min<int64_t>(max_dets, flat.numel());
  const auto top = flat.topk(k);
  const auto scores = std::get<0>(top).contiguous();
  const auto idx = std::get<1>(top).contiguous();
  const auto reg = out.contiguous();
  const float* s = scores.data_ptr<float>();
  const int64_t* ix = idx.data_ptr<int64_t>();
  const float* r = reg.data_ptr<float>();
  const int plane = kDetOutH * kDetOutW;
  const float sx = static_cast<float>(bgr.cols) / kDetW, sy = static_cast<float>(bgr.rows) / kDetH;
  std::vector<Detection> dets;
  for (int i = 0; i < k; ++i) {
    if (s[i] < min_score) break;
    const int c = static_cast<int>(ix[i] / plane);
    const int cell = static_cast<int>(ix[i] % plane);
    const int y = cell / kDetOutW, x = cell % kDetOutW;
    auto at = [&](int ch) { return r[ch * plane + cell]; };
    const float cx = (x + at(hd.off() + 2 * c)) * kDetStride * sx;
    const float cy = (y + at(hd.off() + 2 * c + 1)) * kDetStride * sy;
    const float w = std::max(1.0f, at(hd.wh() + 2 * c) * kDetStride * sx);
    const float h = std::max(1.0f, at(hd.wh() + 2 * c + 1) * kDetStride * sy);
    Detection d;
    d.cls = impl_->classes[static_cast<size_t>(c)];
    d.bbox = cv::Rect2f(cx - w / 2, cy - h / 2, w, h);
    d.score = s[i];
    d.vertical_prob = 1.0f / (1.0f + std::exp(-at(hd.pose() + c)));
    dets.push_back(d);
  }
  return dets;
}

struct Segmenter::Impl {
  SegmenterNet net{nullptr};
  std::vector<ObjectClass> classes;
  int size = kSegSize;
  bool box = false;     // the box segmenter (192x192 crops)
  bool coords = false;  // reads the crop's image position too
};

Segmenter::Segmenter(const std::string& path, bool box) : impl_(std::make_unique<Impl>()) {
  const NetKind xy = box ? NetKind::kBoxSegmenterXY : NetKind::kSegmenterXY;
  impl_->coords = ReadWeightsKind(path) == xy;
  const NetKind kind = impl_->coords ? xy : (box ? NetKind::kBoxSegmenter : NetKind::kSegmenter);
  const int w = ReadWeightsWidth(path, kind);
  impl_->classes = ClassesOf(path, kind);
  impl_->net = SegmenterNet(
      w, SegInputs(static_cast<int>(impl_->classes.size())) + (impl_->coords ? kSegCoords : 0));
  impl_->size = box ? kBoxSegSize : kSegSize;
  impl_->box = box;
  LoadWeights(*impl_->net, kind, path);
  impl_->net->eval();
  ToChannelsLast(*impl_->net);
}

Segmenter::~Segmenter() = default;

std::vector<CropMasks> Segmenter::Segment(const cv::Mat& bgr,
                                          const std::vector<Detection>& dets) const {
  CV_Assert(bgr.type() == CV_8UC3);
  std::vector<CropMasks> out(dets.size());
  if (dets.empty()) return out;
  torch::NoGradGuard ng;
  std::vector<torch::Tensor> inputs;
  for (size_t i = 0; i < dets.size(); ++i) {
    out[i].crop = CropAround(dets[i].bbox);
    // The detection's class plane; none for a class the segmenter was not trained with.
    const auto& cl = impl_->classes;
    const auto it = std::find(cl.begin(), cl.end(), dets[i].cls);
    const int index = it == cl.end() ? -1 : static_cast<int>(it - cl.begin());
    inputs.push_back(SegmenterInput(CropResize(bgr, out[i].crop, cv::INTER_AREA, impl_->size),
                                    index, static_cast<int>(cl.size())));
    if (impl_->coords) {
      inputs.back() =
          torch::cat({inputs.back(), CoordPlanes(out[i].crop, bgr.size(), impl_->size)}, 0);
    }
  }
  // Test-time augmentation: the mean logits of the crops and their flips (training drew the
  // same flips): horizontal, vertical and double for objects, horizontal for the box (its crops
  // are 4x larger). Affordance mIoU on the clean held-out split 0.926 -> 0.932.
  const std::vector<std::vector<int64_t>> flips =
      impl_->box ? std::vector<std::vector<int64_t>>{{3}} : kAllFlips;
  // At most kSegmentChunk detections per forward pass: a frame of a look the detector never saw
  // can have a hundred boxes above eval's threshold, and one batch of them all (400 crops with
  // the flips) took gigabytes and a new set of oneDNN kernels for every count.
  std::vector<torch::Tensor> chunks;
  for (size_t from = 0; from < inputs.size(); from += kSegmentChunk) {
    const size_t to = std::min(inputs.size(), from + kSegmentChunk);
    const std::vector<torch::Tensor> part(inputs.begin() + static_cast<std::ptrdiff_t>(from),
                                          inputs.begin() + static_cast<std::ptrdiff_t>(to));
    chunks.push_back(MeanOverFlips(
        impl_->net->forward(ChannelsLast(WithFlips(torch::stack(part), flips))), flips));
  }
  const torch::Tensor logits = (chunks.size() == 1 ? chunks[0] : torch::cat(chunks)).contiguous();
  for (size_t i = 0; i < dets.size(); ++i) {
    for (int ch = 0; ch < kSegOut; ++ch) {
      cv::Mat small(impl_->size, impl_->size, CV_32FC1,
                    logits[static_cast<int64_t>(i)][ch].data_ptr<float>());
      cv::Mat big;
      cv::resize(small, big, out[i].crop.size(), 0, 0, cv::INTER_LINEAR);
      // Logits are resized, then squashed: sharper edges than resizing probabilities.
      cv::exp(-big, big);
      big = 1.0 / (1.0 + big);
      if (ch == 0) {
        out[i].object = big;
      } else {
        out[i].aff.push_back(big);
      }
    }
  }
  return out;
}

}  // namespace simip::planner::learned
