// `simip train completion-mask | completion-content`: PCNet's self-supervised training on
// `simip generate` output.

#include <ATen/Parallel.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/errors.h"
#include "planner/learned/completion.h"
#include "planner/learned/completion_nets.h"
#include "planner/learned/dataset.h"

namespace simip::planner::learned {
namespace {

using Clock = std::chrono::steady_clock;

struct ObjectCrop {
  cv::Mat bgr;                    // side² CV_8UC3
  cv::Mat modal;                  // side² CV_8UC1 (255)
  std::vector<cv::Point> pixels;  // of `modal`
  double scale = 1;               // crop px per image px
};

std::mt19937_64 SampleRng(uint64_t seed, int epoch, uint32_t salt) {
  std::seed_seq s{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                  static_cast<uint32_t>(epoch), salt};
  return std::mt19937_64(s);
}

// Every object's crop (the box is background, never completed) and every object's mask at
// image scale (the erasers).
void LoadCrops(const std::vector<DatasetImage>& images, int side, std::vector<ObjectCrop>* crops,
               std::vector<cv::Mat>* erasers) {
  for (const auto& im : images) {
    const cv::Mat bgr = ReadImage(im.rgb, CV_8UC3);
    const cv::Mat inst = ReadImage(im.instance, CV_16UC1);
    for (const auto& ob : im.objects) {
      if (ob.cls == ObjectClass::kBox || ob.bbox.area() < 100) continue;
      const cv::Mat modal = inst == ob.object_id;
      const cv::Rect tight = cv::boundingRect(modal);
      if (tight.area() == 0) continue;
      const cv::Rect crop = CompletionCrop(tight);
      ObjectCrop c;
      c.bgr = CropResize(bgr, crop, cv::INTER_AREA, side);
      c.modal = CropResize(modal, crop, cv::INTER_AREA, side) >= 128;
      cv::findNonZero(c.modal, c.pixels);
      if (c.pixels.size() < 20) continue;
      c.scale = static_cast<double>(side) / crop.width;
      crops->push_back(std::move(c));
      erasers->push_back(modal(tight).clone());
    }
  }
}

// Another object's mask at this crop's scale, centred near a random pixel of the object.
cv::Mat PlaceEraser(const ObjectCrop& c, const cv::Mat& eraser, std::mt19937_64& rng) {
  const int w = std::max(1, static_cast<int>(std::lround(eraser.cols * c.scale)));
  const int h = std::max(1, static_cast<int>(std::lround(eraser.rows * c.scale)));
  cv::Mat e;
  cv::resize(eraser, e, {w, h}, 0, 0, cv::INTER_NEAREST);
  std::uniform_int_distribution<size_t> pick(0, c.pixels.size() - 1);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  const cv::Point p = c.pixels[pick(rng)];
  const int x0 = p.x - w / 2 + static_cast<int>(std::lround(jitter(rng) * w));
  const int y0 = p.y - h / 2 + static_cast<int>(std::lround(jitter(rng) * h));
  const int side = c.modal.rows;
  cv::Mat out = cv::Mat::zeros(side, side, CV_8UC1);
  const cv::Rect placed(x0, y0, w, h);
  const cv::Rect inter = placed & cv::Rect(0, 0, side, side);
  if (inter.area() > 0) e(inter - placed.tl()).copyTo(out(inter));
  return out;
}

// An eraser over the object that hides 5…60 % of it (a few tries), else the last one.
cv::Mat Occluding(const ObjectCrop& c, const std::vector<cv::Mat>& erasers, std::mt19937_64& rng) {
  std::uniform_int_distribution<size_t> pick(0, erasers.size() - 1);
  cv::Mat e;
  const double area = static_cast<double>(c.pixels.size());
  for (int t = 0; t < 8; ++t) {
    e = PlaceEraser(c, erasers[pick(rng)], rng);
    const double f = cv::countNonZero(e & c.modal) / area;
    if (f >= 0.05 && f <= 0.6) break;
  }
  return e;
}

void Flip(cv::Mat& m, int code) {
  if (code != 2) cv::flip(m, m, code);
}

struct GanImpl : torch::nn::Module {
  GanImpl(int gw, int dw)
      : g(register_module("g", PcnetC(gw))), d(register_module("d", PatchGan(dw))) {}
  PcnetC g;
  PatchGan d;
};
TORCH_MODULE(Gan);

}  // namespace

TrainResult TrainCompletion(const TrainOptions& o) {
  const auto t0 = Clock::now();
  const bool mask = o.kind == "completion-mask";
  if (!mask && o.kind != "completion-content")
    throw InputError("train", 0, "", "unknown network '" + o.kind + "'");
  if (o.data_dirs.empty()) throw InputError("--data", 0, "", "at least one dataset is required");
  if (o.out.empty()) throw InputError("--out", 0, "", "a weights file is required");
  if (o.epochs < 1) throw InputError("--epochs", 0, "", "must be ≥ 1");
  at::set_num_threads(std::max(1, o.threads));
  cv::setNumThreads(1);
  torch::manual_seed(o.seed);
  const NetKind kind = mask ? NetKind::kCompletionMask : NetKind::kCompletionContent;
  const int width = mask ? 12 : 16;
  SegmenterNet mnet{nullptr};
  Gan gan{nullptr};
  std::shared_ptr<torch::nn::Module> net;
  if (mask) {
    mnet = MakePcnetM(width);
    net = mnet.ptr();
  } else {
    gan = Gan(width, 16);
    net = gan.ptr();
  }
  const double base_lr = o.lr > 0 ? o.lr : mask ? 1e-3 : 5e-4;
  torch::optim::Adam optim(mask ? mnet->parameters() : gan->g->parameters(),
                           torch::optim::AdamOptions(base_lr).betas({0.5, 0.999}));
  std::unique_ptr<torch::optim::Adam> optim_d;
  if (!mask) {
    optim_d = std::make_unique<torch::optim::Adam>(
        gan->d->parameters(), torch::optim::AdamOptions(2e-4).betas({0.5, 0.999}));
  }
  const std::string ckpt = o.out + ".ckpt";
  std::vector<int64_t> cfg = {static_cast<int64_t>(kind), static_cast<int64_t>(o.epochs),
                              static_cast<int64_t>(o.seed), static_cast<int64_t>(o.threads),
                              static_cast<int64_t>(o.batch)};
  if (o.lr > 0 || o.hole_l2 > 0 || o.crop > 0) {  // older checkpoints: default rate, no L2
    cfg.push_back(LrKey(o.lr));
    cfg.push_back(LrKey(o.hole_l2));
  }
  const int side = o.crop > 0 ? o.crop : kCompSize;
  if (o.crop > 0) cfg.push_back(o.crop);
  const auto config = torch::tensor(cfg, torch::kInt64);
  TrainResult result;
  result.epochs = o.epochs;
  if (std::filesystem::exists(ckpt)) {
    result.start_epoch = LoadCheckpoint(ckpt, config, *net, optim, optim_d.get());
    if (o.log)
      o.log("resuming from " + ckpt + " after epoch " + std::to_string(result.start_epoch));
  } else if (!o.init.empty()) {  // fine-tuning: the network's weights; the critic starts afresh
    if (ReadWeightsWidth(o.init, kind) != width)
      throw InputError(o.init, 0, "", "initial weights of another width");
    if (mask) {
      LoadWeights(*mnet, kind, o.init);
    } else {
      LoadWeights(*gan->g, kind, o.init);
    }
    if (o.log) o.log("starting from " + o.init);
  }
  std::vector<DatasetImage> images;
  for (const auto& d : o.data_dirs) {
    auto v = LoadDataset(d, o.split);
    images.insert(images.end(), v.begin(), v.end());
  }
  std::vector<ObjectCrop> crops;
  std::vector<cv::Mat> erasers;
  LoadCrops(images, side, &crops, &erasers);
  const size_t n = crops.size();
  result.samples = static_cast<int64_t>(n);
  const int B = std::max(1, o.batch);
  const int64_t per_epoch = static_cast<int64_t>(n / static_cast<size_t>(B));
  if (per_epoch == 0) throw InputError("--data", 0, "", "fewer object crops than one batch");
  if (o.log) {
    o.log(std::to_string(images.size()) + " images, " + std::to_string(n) +
          " object crops loaded in " +
          std::to_string(std::chrono::duration<double>(Clock::now() - t0).count()) + " s");
  }
  const int64_t total = per_epoch * o.epochs;
  double running = 0;
  for (int epoch = result.start_epoch; epoch < o.epochs; ++epoch) {
    net->train();
    const double lr = SetEpochLr(optim, base_lr, epoch, o.epochs);
    std::mt19937_64 rng = SampleRng(o.seed, epoch, mask ? 0xc0u : 0xc1u);
    const std::vector<size_t> order = ShuffledOrder(n, rng);
    double epoch_loss = 0;
    for (int64_t bnum = 0; bnum < per_epoch; ++bnum) {
      std::vector<torch::Tensor> xs, ms, ys, holes;
      for (int64_t b = 0; b < B; ++b) {
        const ObjectCrop& c = crops[order[static_cast<size_t>(bnum * B + b)]];
        cv::Mat bgr = c.bgr.clone(), modal = c.modal.clone();
        cv::Mat eraser = Occluding(c, erasers, rng);
        const bool under = mask && (rng() % 4 == 0);
        const int code = static_cast<int>(rng() % 4) - 1;  // -1, 0, 1: flips; 2: none
        Flip(bgr, code);
        Flip(modal, code);
        Flip(eraser, code);
        if (mask) {
          const cv::Mat visible = under ? modal : modal & ~eraser;
          const cv::Mat occluder = under ? eraser & ~modal : eraser;
          xs.push_back(MaskInput(bgr, visible, occluder));
          ys.push_back(Plane(modal));
        } else {
          const cv::Mat hole = modal & eraser, visible = modal & ~eraser;
          auto [x, m] = ContentInput(bgr, visible, hole, InpaintFromVisible(bgr, visible));
          xs.push_back(x);
          ms.push_back(m);
          ys.push_back(Bgr(bgr));
          holes.push_back(Plane(hole));
        }
      }
      const auto x = torch::stack(xs), y = torch::stack(ys);
      torch::Tensor loss;
      if (mask) {
        loss = torch::binary_cross_entropy_with_logits(mnet->forward(x).slice(1, 0, 1), y);
        optim.zero_grad();
        loss.backward();
        optim.step();
      } else {
        const auto m = torch::stack(ms), hole = torch::stack(holes);
        const auto obj = x.slice(1, 3, 4);  // visible object (0 in the hole)
        const auto out = gan->g->forward(x, m);
        const auto comp = out * hole + y * (1 - hole);
        // Discriminator: hinge loss on the true crop against the completed one.
        const auto d_real = gan->d->forward(torch::cat({y, hole}, 1));
        const auto d_fake = gan->d->forward(torch::cat({comp.detach(), hole}, 1));
        const auto loss_d = torch::relu(1 - d_real).mean() + torch::relu(1 + d_fake).mean();
        optim_d->zero_grad();
        loss_d.backward();
        optim_d->step();
        // Generator: L1 on the hole (×6) and on the visible object, and fooling the critic.
        const auto err = (out - y).abs();
        const auto l_hole = (err * hole).sum() / (3 * hole.sum() + 1);
        const auto l_vis = (err * obj).sum() / (3 * obj.sum() + 1);
        const auto adv = -gan->d->forward(torch::cat({comp, hole}, 1)).mean();
        loss = 6 * l_hole + l_vis + 0.01 * adv;
        if (o.hole_l2 > 0) {  // each crop's mean squared error on its hole, as the evaluation
          const auto sq = ((out - y).square() * hole).sum({1, 2, 3});
          loss = loss + o.hole_l2 * (sq / (3 * hole.sum({1, 2, 3}) + 1)).mean();
        }
        optim.zero_grad();
        loss.backward();
        optim.step();
      }
      const double l = loss.item<double>();
      epoch_loss += l;
      running = (epoch == result.start_epoch && bnum == 0) ? l : 0.98 * running + 0.02 * l;
      if (o.progress) o.progress(epoch * per_epoch + bnum + 1, total, running);
    }
    SaveCheckpoint(ckpt, config, epoch + 1, *net, optim, optim_d.get());
    result.final_loss = epoch_loss / per_epoch;
    if (o.log) {
      char line[160];
      std::snprintf(line, sizeof line, "epoch %d/%d: mean loss %.4f, lr %.1e, checkpoint %s",
                    epoch + 1, o.epochs, result.final_loss, lr, ckpt.c_str());
      o.log(line);
    }
  }
  net->eval();
  if (mask) {
    SaveWeights(*mnet, kind, width, o.out);
  } else {
    SaveWeights(*gan->g, kind, width, o.out, side);
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

}  // namespace simip::planner::learned
