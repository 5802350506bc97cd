#include "planner/learned/ipm_correction.h"

#include <ATen/Parallel.h>

#include <chrono>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "core/errors.h"
#include "planner/learned/dataset.h"
#include "planner/learned/detector.h"
#include "planner/learned/nets.h"

namespace simip::planner::learned {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kCropW = 256, kCropH = 192;

/// [4·3 + 3, H, W] uint8 planes: the warped views, then the blend, BGR each.
torch::Tensor Planes(const std::vector<cv::Mat>& warped, const cv::Mat& blend) {
  std::vector<cv::Mat> chans;
  for (const cv::Mat& w : warped) {
    std::vector<cv::Mat> c;
    cv::split(w, c);
    chans.insert(chans.end(), c.begin(), c.end());
  }
  std::vector<cv::Mat> c;
  cv::split(blend, c);
  chans.insert(chans.end(), c.begin(), c.end());
  auto t = torch::empty({kIpmIn, blend.rows, blend.cols}, torch::kUInt8);
  for (int k = 0; k < kIpmIn; ++k) {
    std::memcpy(t[k].data_ptr<uint8_t>(), chans[static_cast<size_t>(k)].clone().data,
                blend.total());
  }
  return t;
}

cv::Mat ToSize(const cv::Mat& m, cv::Size s) {
  if (m.size() == s) return m;
  cv::Mat out;
  cv::resize(m, out, s, 0, 0, cv::INTER_AREA);
  return out;
}

torch::Tensor Forward(IpmNet& net, const torch::Tensor& x_u8) {
  const auto x = x_u8.to(torch::kFloat32).div_(255.0);
  const auto blend = x.slice(1, kIpmIn - 3, kIpmIn);
  return blend + net->forward(x.sub(0.5));
}

/// The batch [N,15,H,W] followed by its three mirror images (kAllFlips' order), each with its
/// side views' planes in the mirrored cameras' places (MirroredSideCamera).
torch::Tensor WithMirroredRigs(const torch::Tensor& x) {
  const torch::Tensor flipped = WithFlips(x, kAllFlips);
  const int64_t n = x.size(0);
  std::vector<torch::Tensor> parts = {flipped.slice(0, 0, n)};
  for (int f = 0; f < 3; ++f) {
    std::vector<int64_t> order;  // plane k of the mirrored input is plane order[k] of the flip
    for (int cam = 0; cam < 4; ++cam) {
      for (int k = 0; k < 3; ++k) order.push_back(3 * MirroredSideCamera(f, cam) + k);
    }
    for (int k = kIpmIn - 3; k < kIpmIn; ++k) order.push_back(k);
    parts.push_back(flipped.slice(0, (f + 1) * n, (f + 2) * n)
                        .index_select(1, torch::tensor(order, torch::kInt64)));
  }
  return torch::cat(parts);
}

std::mt19937_64 Rng(uint64_t seed, int epoch) {
  std::seed_seq s{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                  static_cast<uint32_t>(epoch), 0x1b3u};
  return std::mt19937_64(s);
}

}  // namespace

int MirroredSideCamera(int flip, int camera) {
  static constexpr int kSwaps[3][4] = {{1, 0, 3, 2}, {3, 2, 1, 0}, {2, 3, 0, 1}};
  if (flip < 0 || flip > 2 || camera < 0 || camera > 3)
    throw std::out_of_range("MirroredSideCamera: flip 0..2, camera 0..3");
  return kSwaps[flip][camera];
}

struct IpmCorrector::Impl {
  IpmNet net{nullptr};
};

IpmCorrector::IpmCorrector(const std::string& path, int threads) : impl_(std::make_unique<Impl>()) {
  SetTorchThreads(threads);
  const int w = ReadWeightsWidth(path, NetKind::kIpmCorrection);
  impl_->net = IpmNet(w);
  LoadWeights(*impl_->net, NetKind::kIpmCorrection, path);
  impl_->net->eval();
}

IpmCorrector::~IpmCorrector() = default;

cv::Mat IpmCorrector::Correct(const std::vector<cv::Mat>& warped, const cv::Mat& blend) const {
  if (warped.size() != 4) throw InputError("ipm", 0, "", "the correction needs four side views");
  for (const cv::Mat& w : warped) {
    if (w.type() != CV_8UC3 || w.size() != blend.size() || blend.type() != CV_8UC3)
      throw InputError("ipm", 0, "", "side views and blend must be BGR images of one size");
  }
  const cv::Size net_size(kIpmW, kIpmH);
  std::vector<cv::Mat> small;
  for (const cv::Mat& w : warped) small.push_back(ToSize(w, net_size));
  torch::NoGradGuard ng;
  const torch::Tensor x = Planes(small, ToSize(blend, net_size)).unsqueeze(0);
  // Averaged over the rig's four mirror images, one at a time: a batch of four at this size
  // makes activations beyond malloc's mmap threshold (core/runtime.cc), and page faults then
  // cost more than the network.
  const torch::Tensor xs = WithMirroredRigs(x);
  std::vector<torch::Tensor> ys;
  for (int64_t i = 0; i < xs.size(0); ++i) ys.push_back(Forward(impl_->net, xs.slice(0, i, i + 1)));
  const torch::Tensor y = MeanOverFlips(torch::cat(ys), kAllFlips)[0];
  const auto u8 =
      y.clamp(0, 1).mul(255.0).round().to(torch::kUInt8).permute({1, 2, 0}).contiguous();
  cv::Mat out(kIpmH, kIpmW, CV_8UC3);
  std::memcpy(out.data, u8.data_ptr<uint8_t>(), out.total() * 3);
  if (blend.size() != net_size) cv::resize(out, out, blend.size(), 0, 0, cv::INTER_LINEAR);
  return out;
}

cv::Mat ViewImage(const DatasetImage& im, const std::string& view, const IpmCorrector* corrector) {
  if (view == "top") return ReadImage(im.rgb, CV_8UC3);
  if (view != "ipm" && view != "ipm-corrected")
    throw InputError("--view", 0, "", "unknown view '" + view + "' (" + kDatasetViews + ")");
  if (im.ipm_sides.size() != 4 || im.ipm_rgb.empty()) {
    throw InputError(im.rgb, 0, "",
                     "no IPM views for --view " + view +
                         " (make the dataset with `simip generate --cameras all --scale 0.5`)");
  }
  const cv::Mat blend = ReadImage(im.ipm_rgb, CV_8UC3);
  if (view == "ipm") return blend;
  if (!corrector) throw InputError("--view", 0, "", "ipm-corrected needs the correction weights");
  std::vector<cv::Mat> warped;
  for (const auto& f : im.ipm_sides) {
    warped.push_back(ReadImage(f, CV_8UC3));
    if (warped.back().size() != blend.size())
      throw InputError(f, 0, "", "IPM side view of another size than the blend");
  }
  return corrector->Correct(warped, blend);
}

TrainResult TrainIpmCorrection(const TrainOptions& o) {
  const auto t0 = Clock::now();
  if (o.data_dirs.empty()) throw InputError("--data", 0, "", "at least one dataset is required");
  if (o.out.empty()) throw InputError("--out", 0, "", "a weights file is required");
  if (o.epochs < 1) throw InputError("--epochs", 0, "", "must be ≥ 1");
  SetTorchThreads(o.threads);
  cv::setNumThreads(1);
  torch::manual_seed(o.seed);
  constexpr int width = 16;
  IpmNet net(width);
  const double base_lr = o.lr > 0 ? o.lr : 1e-3;
  torch::optim::Adam optim(net->parameters(), torch::optim::AdamOptions(base_lr));
  const std::string ckpt = o.out + ".ckpt";
  std::vector<int64_t> cfg = {static_cast<int64_t>(NetKind::kIpmCorrection),
                              static_cast<int64_t>(o.epochs), static_cast<int64_t>(o.seed),
                              static_cast<int64_t>(o.threads), static_cast<int64_t>(o.batch)};
  if (o.lr > 0 || o.wrong_weight > 0) {  // older checkpoints: the default rate, plain L1
    cfg.push_back(LrKey(o.lr));
    cfg.push_back(LrKey(o.wrong_weight));
  }
  const auto config = torch::tensor(cfg, torch::kInt64);
  TrainResult result;
  result.epochs = o.epochs;
  if (std::filesystem::exists(ckpt)) {
    result.start_epoch = LoadCheckpoint(ckpt, config, *net, optim);
    if (o.log)
      o.log("resuming from " + ckpt + " after epoch " + std::to_string(result.start_epoch));
  } else if (!o.init.empty()) {
    if (ReadWeightsWidth(o.init, NetKind::kIpmCorrection) != width)
      throw InputError(o.init, 0, "", "initial weights of another width");
    LoadWeights(*net, NetKind::kIpmCorrection, o.init);
    if (o.log) o.log("starting from " + o.init);
  }
  // Pairs in memory: 15 input planes and the BGR target per image, uint8.
  std::vector<torch::Tensor> xs, ys;
  for (const auto& d : o.data_dirs) {
    for (const auto& im : LoadDataset(d, o.split)) {
      if (im.ipm_sides.size() != 4 || im.ipm_rgb.empty()) {
        throw InputError(d + "/annotations.json", 0, "",
                         "no IPM pairs (make the dataset with `simip generate --cameras all "
                         "--scale 0.5`)");
      }
      std::vector<cv::Mat> warped;
      for (const auto& f : im.ipm_sides) warped.push_back(ReadImage(f, CV_8UC3));
      const cv::Mat blend = ReadImage(im.ipm_rgb, CV_8UC3);
      const cv::Mat top = ReadImage(im.rgb, CV_8UC3);
      if (top.size() != cv::Size(kIpmW, kIpmH) || blend.size() != top.size()) {
        throw InputError(im.rgb, 0, "",
                         "IPM pairs must be 512x384 (simip generate --scale 0.5), got " +
                             std::to_string(top.cols) + "x" + std::to_string(top.rows));
      }
      for (const auto& w : warped) {
        if (w.size() != top.size()) throw InputError(im.rgb, 0, "", "IPM side view size");
      }
      xs.push_back(Planes(warped, blend));
      ys.push_back(Planes({top, top, top, top}, top).slice(0, kIpmIn - 3, kIpmIn).clone());
    }
  }
  const size_t n = xs.size();
  result.samples = static_cast<int64_t>(n);
  const int B = std::max(1, o.batch);
  const int64_t per_epoch = static_cast<int64_t>(n / static_cast<size_t>(B));
  if (per_epoch == 0) throw InputError("--data", 0, "", "fewer pairs than one batch");
  if (o.log) {
    o.log(std::to_string(n) + " IPM pairs loaded in " +
          std::to_string(std::chrono::duration<double>(Clock::now() - t0).count()) + " s");
  }
  const int64_t total = per_epoch * o.epochs;
  double running = 0;
  for (int epoch = result.start_epoch; epoch < o.epochs; ++epoch) {
    net->train();
    const double lr = SetEpochLr(optim, base_lr, epoch, o.epochs);
    std::mt19937_64 rng = Rng(o.seed, epoch);
    const std::vector<size_t> order = ShuffledOrder(n, rng);
    std::uniform_int_distribution<int> ox(0, kIpmW - kCropW), oy(0, kIpmH - kCropH);
    double epoch_loss = 0;
    for (int64_t bnum = 0; bnum < per_epoch; ++bnum) {
      std::vector<torch::Tensor> bx, by;
      for (int b = 0; b < B; ++b) {
        const size_t i = order[static_cast<size_t>(bnum * B + b)];
        const int x0 = ox(rng), y0 = oy(rng);
        bx.push_back(xs[i].slice(1, y0, y0 + kCropH).slice(2, x0, x0 + kCropW));
        by.push_back(ys[i].slice(1, y0, y0 + kCropH).slice(2, x0, x0 + kCropW));
      }
      const auto xb = torch::stack(bx);
      const auto pred = Forward(net, xb);
      const auto target = torch::stack(by).to(torch::kFloat32).div_(255.0);
      torch::Tensor loss;
      if (o.wrong_weight > 0) {  // 1 + W where the plain IPM is off by > 0.1 in any channel
        const auto blend = xb.slice(1, kIpmIn - 3, kIpmIn).to(torch::kFloat32).div_(255.0);
        const auto wrong = (blend - target).abs().amax(1, true).gt(0.1);
        const auto w = 1 + o.wrong_weight * wrong.to(torch::kFloat32);
        loss = ((pred - target).abs() * w).sum() / (3 * w.sum());
      } else {
        loss = torch::l1_loss(pred, target);
      }
      optim.zero_grad();
      loss.backward();
      optim.step();
      const double l = loss.item<double>();
      epoch_loss += l;
      running = (epoch == result.start_epoch && bnum == 0) ? l : 0.98 * running + 0.02 * l;
      if (o.progress) o.progress(epoch * per_epoch + bnum + 1, total, running);
    }
    SaveCheckpoint(ckpt, config, epoch + 1, *net, optim);
    result.final_loss = epoch_loss / static_cast<double>(per_epoch);
    if (o.log) {
      char line[160];
      std::snprintf(line, sizeof line,
                    "epoch %d/%d: mean (weighted) L1 %.4f, lr %.1e, checkpoint %s", epoch + 1,
                    o.epochs, result.final_loss, lr, ckpt.c_str());
      o.log(line);
    }
  }
  net->eval();
  SaveWeights(*net, NetKind::kIpmCorrection, width, o.out);
  result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

}  // namespace simip::planner::learned
