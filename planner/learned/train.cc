#include "planner/learned/train.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/errors.h"
#include "planner/learned/completion.h"
#include "planner/learned/dataset.h"
#include "planner/learned/detector.h"
#include "planner/learned/ipm_correction.h"
#include "planner/learned/nets.h"

namespace simip::planner::learned {
namespace {

using Clock = std::chrono::steady_clock;

struct DetSample {
  torch::Tensor image;  // [3,192,256] uint8
  struct Obj {
    int cls;             // index in the class list
    float cx, cy, w, h;  // output-grid units
    bool vertical;
  };
  std::vector<Obj> objs;
};

struct SegSample {
  cv::Mat rgb;     // S×S CV_8UC3
  cv::Mat target;  // S×S CV_8UC1: bit 0 object, bits 1…4 grasp, place-on, obstruct, hole
  int cls;         // index in the class list
  cv::Rect crop;   // in the image
  cv::Size image;
};

std::mt19937_64 EpochRng(uint64_t seed, int epoch) {
  std::seed_seq s{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32),
                  static_cast<uint32_t>(epoch), 0x5eedu};
  return std::mt19937_64(s);
}

std::vector<DatasetImage> LoadAll(const TrainOptions& o) {
  std::vector<DatasetImage> all;
  for (const auto& d : o.data_dirs) {
    auto v = LoadDataset(d, o.split);
    all.insert(all.end(), v.begin(), v.end());
  }
  return all;
}

/// The picture each dataset image is trained on (TrainOptions::view), one at a time.
class InputImages {
 public:
  explicit InputImages(const TrainOptions& o) : view_(o.view) {
    if (view_ == "ipm-corrected") {
      if (o.ipm_weights.empty())
        throw InputError("--view", 0, "", "ipm-corrected needs the IPM correction's weights");
      corrector_ = std::make_unique<IpmCorrector>(o.ipm_weights, std::max(1, o.threads));
    } else if (view_ != "top" && view_ != "ipm") {
      throw InputError("--view", 0, "", "unknown view '" + view_ + "' (" + kDatasetViews + ")");
    }
  }
  cv::Mat operator()(const DatasetImage& im) const {
    cv::Mat bgr = ViewImage(im, view_, corrector_.get());
    if (bgr.cols != im.camera.width || bgr.rows != im.camera.height) {
      throw InputError(im.rgb, 0, "",
                       "the " + view_ + " view is not the size of the top view's labels");
    }
    return bgr;
  }

 private:
  std::string view_;
  std::unique_ptr<IpmCorrector> corrector_;
};

// The networks' class list and each class's place in it.
struct ClassList {
  std::vector<ObjectClass> classes;
  int Index(ObjectClass c) const {
    const auto it = std::find(classes.begin(), classes.end(), c);
    return it == classes.end() ? -1 : static_cast<int>(it - classes.begin());
  }
  int size() const { return static_cast<int>(classes.size()); }
  std::vector<std::string> Names() const {
    std::vector<std::string> n;
    for (ObjectClass c : classes) n.push_back(ClassName(c));
    return n;
  }
};

// The class list to train: that of the initial weights, or the seven built-in classes followed
// by the dataset's own (by id). An object of a class the list lacks is an error, never dropped
// or given another class.
ClassList TrainClasses(const std::vector<DatasetImage>& images, const TrainOptions& o) {
  ClassList list;
  if (!o.init.empty()) {
    for (const auto& n : ReadWeightsClasses(o.init, ReadWeightsKind(o.init))) {
      list.classes.push_back(RegisterClass(n));
    }
  } else {
    for (int c = 1; c <= kDetClasses; ++c) list.classes.push_back(static_cast<ObjectClass>(c));
    std::vector<ObjectClass> own;
    for (const auto& im : images) {
      for (const auto& ob : im.objects) {
        if (!IsBuiltInClass(ob.cls) && ob.cls != ObjectClass::kNone &&
            std::find(own.begin(), own.end(), ob.cls) == own.end()) {
          own.push_back(ob.cls);
        }
      }
    }
    std::sort(own.begin(), own.end());
    list.classes.insert(list.classes.end(), own.begin(), own.end());
  }
  for (const auto& im : images) {
    for (const auto& ob : im.objects) {
      if (list.Index(ob.cls) < 0) {
        throw InputError("--data", 0, "",
                         "the dataset has objects of class \"" + std::string(ClassName(ob.cls)) +
                             "\", which the initial weights (--init " + o.init +
                             ") do not know; train without --init to learn it");
      }
    }
  }
  return list;
}

std::vector<DetSample> LoadDetSamples(const std::vector<DatasetImage>& images,
                                      const InputImages& input, const ClassList& classes) {
  std::vector<DetSample> out;
  out.reserve(images.size());
  for (const auto& im : images) {
    const cv::Mat bgr = input(im);
    DetSample s;
    s.image = ((DetectorInput(bgr) + 0.5) * 255.0).round().to(torch::kUInt8);
    const float sx = static_cast<float>(kDetW) / bgr.cols / kDetStride;
    const float sy = static_cast<float>(kDetH) / bgr.rows / kDetStride;
    for (const auto& ob : im.objects) {
      const int c = classes.Index(ob.cls);
      if (c < 0) continue;  // (TrainClasses refused these)
      s.objs.push_back({c, (ob.bbox.x + ob.bbox.width / 2.0f) * sx,
                        (ob.bbox.y + ob.bbox.height / 2.0f) * sy, ob.bbox.width * sx,
                        ob.bbox.height * sy, ob.vertical});
    }
    out.push_back(std::move(s));
  }
  return out;
}

cv::Mat BinaryCrop(const cv::Mat& mask255, cv::Rect crop, int size) {
  return CropResize(mask255, crop, cv::INTER_AREA, size) >= 128;
}

// Crops of every object (the object segmenter) or of the box only (`box`, at kBoxSegSize).
std::vector<SegSample> LoadSegSamples(const std::vector<DatasetImage>& images,
                                      const InputImages& input, uint64_t seed, bool box,
                                      const ClassList& classes) {
  const int size = box ? kBoxSegSize : kSegSize;
  std::vector<SegSample> out;
  for (size_t n = 0; n < images.size(); ++n) {
    const auto& im = images[n];
    const cv::Mat bgr = input(im);
    const cv::Mat inst = ReadImage(im.instance, CV_16UC1);
    const cv::Mat aff = ReadImage(im.affordance, CV_8UC1);
    std::mt19937_64 rng = EpochRng(seed ^ 0xc0ffee, static_cast<int>(n));
    std::uniform_real_distribution<float> shift(-0.06f, 0.06f), scale(0.92f, 1.08f);
    for (const auto& ob : im.objects) {
      if (ob.bbox.area() < 16 || (box && ob.cls != ObjectClass::kBox)) continue;
      const float w = ob.bbox.width * scale(rng), h = ob.bbox.height * scale(rng);
      const float cx = ob.bbox.x + ob.bbox.width / 2.0f + shift(rng) * ob.bbox.width;
      const float cy = ob.bbox.y + ob.bbox.height / 2.0f + shift(rng) * ob.bbox.height;
      const cv::Rect crop = CropAround(cv::Rect2f(cx - w / 2, cy - h / 2, w, h));
      SegSample s;
      s.cls = classes.Index(ob.cls);
      s.crop = crop;
      s.image = bgr.size();
      s.rgb = CropResize(bgr, crop, cv::INTER_AREA, size);
      const cv::Rect r = crop & cv::Rect(0, 0, inst.cols, inst.rows);
      cv::Mat obj = cv::Mat::zeros(inst.size(), CV_8UC1);
      obj(r).setTo(255, inst(r) == ob.object_id);
      s.target = cv::Mat::zeros(size, size, CV_8UC1);
      s.target.setTo(1, BinaryCrop(obj, crop, size));
      for (int bit = 0; bit < 4; ++bit) {
        cv::Mat m = cv::Mat::zeros(inst.size(), CV_8UC1);
        cv::Mat has = (aff(r) & (1 << bit)) != 0;
        m(r).setTo(255, has & obj(r));
        cv::Mat t = BinaryCrop(m, crop, size);
        cv::bitwise_or(s.target, cv::Scalar(2 << bit), s.target, t);
      }
      out.push_back(std::move(s));
    }
  }
  return out;
}

void DrawGaussian(float* hm, float cx, float cy, float sx, float sy) {
  const int x0 = std::max(0, static_cast<int>(std::floor(cx - 3 * sx)));
  const int x1 = std::min(kDetOutW - 1, static_cast<int>(std::ceil(cx + 3 * sx)));
  const int y0 = std::max(0, static_cast<int>(std::floor(cy - 3 * sy)));
  const int y1 = std::min(kDetOutH - 1, static_cast<int>(std::ceil(cy + 3 * sy)));
  const int ix = std::clamp(static_cast<int>(cx), 0, kDetOutW - 1);
  const int iy = std::clamp(static_cast<int>(cy), 0, kDetOutH - 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const float dx = (x - ix) / sx, dy = (y - iy) / sy;
      const float v = std::exp(-0.5f * (dx * dx + dy * dy));
      float& p = hm[y * kDetOutW + x];
      p = std::max(p, v);
    }
  }
  hm[iy * kDetOutW + ix] = 1.0f;
}

}  // namespace

TrainResult Train(const TrainOptions& o) {
  const auto t0 = Clock::now();
  if (o.view != "top" && o.kind != "detector" && o.kind != "segmenter" &&
      o.kind != "box-segmenter") {
    throw InputError("--view", 0, "", "only the detector and the segmenters take --view");
  }
  if (o.hole_l2 > 0 && o.kind != "completion-content")
    throw InputError("--hole-l2", 0, "", "only completion-content has a hole to weigh");
  if (o.crop > 0 && o.kind != "completion-content")
    throw InputError("--crop", 0, "", "only completion-content reads crops of a chosen size");
  if (o.crop > 0 && (o.crop > 256 || o.crop % 64 != 0))  // PCNet-C's six stride-2 levels
    throw InputError("--crop", 0, "", "must be 64, 128, 192 or 256");
  if (o.wrong_weight > 0 && o.kind != "ipm")
    throw InputError("--wrong-weight", 0, "", "only the IPM correction weighs pixels so");
  if (o.kind == "ipm") return TrainIpmCorrection(o);
  if (o.kind == "completion-mask" || o.kind == "completion-content") return TrainCompletion(o);
  if (o.kind != "detector" && o.kind != "segmenter" && o.kind != "box-segmenter") {
    throw InputError("train", 0, "",
                     "unknown network '" + o.kind +
                         "' (detector, segmenter, box-segmenter, ipm, completion-mask, "
                         "completion-content)");
  }
  if (o.data_dirs.empty()) throw InputError("--data", 0, "", "at least one dataset is required");
  if (o.out.empty()) throw InputError("--out", 0, "", "a weights file is required");
  if (o.epochs < 1) throw InputError("--epochs", 0, "", "must be ≥ 1");
  const bool det = o.kind == "detector";
  const bool box = o.kind == "box-segmenter";
  if (det && o.coords)
    throw InputError("--image-coords", 0, "", "only the segmenters read image coordinates");
  const NetKind kind = det   ? NetKind::kDetector
                       : box ? (o.coords ? NetKind::kBoxSegmenterXY : NetKind::kBoxSegmenter)
                             : (o.coords ? NetKind::kSegmenterXY : NetKind::kSegmenter);
  at::set_num_threads(std::max(1, o.threads));
  cv::setNumThreads(1);
  const auto images = LoadAll(o);
  const ClassList classes = TrainClasses(images, o);
  const int in_channels = SegInputs(classes.size()) + (o.coords ? kSegCoords : 0);
  torch::manual_seed(o.seed);
  const int width = det ? 16 : 12;
  DetectorNet dnet{nullptr};
  SegmenterNet snet{nullptr};
  std::shared_ptr<torch::nn::Module> net;
  if (det) {
    dnet = DetectorNet(width, classes.size());
    net = dnet.ptr();
  } else {
    snet = SegmenterNet(width, in_channels);
    net = snet.ptr();
  }
  const double base_lr = o.lr > 0 ? o.lr : 1e-3;
  torch::optim::Adam optim(net->parameters(), torch::optim::AdamOptions(base_lr));
  const std::string ckpt = o.out + ".ckpt";
  std::vector<int64_t> cfg = {static_cast<int64_t>(kind), static_cast<int64_t>(o.epochs),
                              static_cast<int64_t>(o.seed), static_cast<int64_t>(o.threads),
                              static_cast<int64_t>(o.batch)};
  if (o.view != "top" || o.coords) cfg.push_back(o.view == "top" ? 0 : o.view == "ipm" ? 1 : 2);
  if (o.coords) cfg.push_back(1);  // older checkpoints: top view, no coordinates
  if (o.lr > 0) cfg.push_back(LrKey(o.lr));
  if (classes.size() != kDetClasses) {
    // A dataset's own classes: their names (FNV-1a), so a checkpoint of another list is refused.
    uint64_t h = 1469598103934665603ull;
    for (const auto& n : classes.Names()) {
      for (char ch : n + "\n") h = (h ^ static_cast<uint8_t>(ch)) * 1099511628211ull;
    }
    cfg.push_back(classes.size());
    cfg.push_back(static_cast<int64_t>(h >> 1));
  }
  const auto config = torch::tensor(cfg, torch::kInt64);
  const InputImages input(o);
  TrainResult result;
  result.epochs = o.epochs;
  if (std::filesystem::exists(ckpt)) {
    result.start_epoch = LoadCheckpoint(ckpt, config, *net, optim);
    if (o.log)
      o.log("resuming from " + ckpt + " after epoch " + std::to_string(result.start_epoch));
  } else if (!o.init.empty()) {
    InitWeights(*net, kind, width, in_channels, o.init);
    if (o.log) o.log("starting from " + o.init);
  }

  std::vector<DetSample> dsamples;
  std::vector<SegSample> ssamples;
  if (det) {
    dsamples = LoadDetSamples(images, input, classes);
  } else {
    ssamples = LoadSegSamples(images, input, o.seed, box, classes);
  }
  const size_t n = det ? dsamples.size() : ssamples.size();
  result.samples = static_cast<int64_t>(n);
  const int B = std::max(1, o.batch);
  const int64_t per_epoch = static_cast<int64_t>(n / static_cast<size_t>(B));
  if (per_epoch == 0) throw InputError("--data", 0, "", "fewer samples than one batch");
  if (o.log) {
    o.log(std::to_string(images.size()) + " images, " + std::to_string(n) +
          (det ? " detector samples" : " crops") + " loaded in " +
          std::to_string(std::chrono::duration<double>(Clock::now() - t0).count()) + " s");
  }
  const int64_t total = per_epoch * o.epochs;
  double running = 0;
  for (int epoch = result.start_epoch; epoch < o.epochs; ++epoch) {
    net->train();
    const double lr = SetEpochLr(optim, base_lr, epoch, o.epochs);
    std::mt19937_64 rng = EpochRng(o.seed, epoch);
    const std::vector<size_t> order = ShuffledOrder(n, rng);
    double epoch_loss = 0;
    for (int64_t bnum = 0; bnum < per_epoch; ++bnum) {
      std::vector<size_t> batch(order.begin() + bnum * B, order.begin() + (bnum + 1) * B);
      std::vector<int> flips(batch.size());
      for (auto& f : flips) f = static_cast<int>(rng() & 3u);
      torch::Tensor loss;
      if (det) {
        torch::Tensor x;
        const int64_t Bn = static_cast<int64_t>(batch.size());
        const DetHeads hd{classes.size()};
        auto gt = torch::zeros({Bn, hd.classes, kDetOutH, kDetOutW});
        std::vector<int64_t> bi, ci, yi, xi;
        std::vector<float> tw, th, tox, toy, tv;
        std::vector<torch::Tensor> ims;
        for (int64_t b = 0; b < Bn; ++b) {
          const DetSample& s = dsamples[batch[static_cast<size_t>(b)]];
          const int f = flips[static_cast<size_t>(b)];
          torch::Tensor im = s.image;
          if (f & 1) im = im.flip({2});
          if (f & 2) im = im.flip({1});
          ims.push_back(im);
          float* hm = gt[b].data_ptr<float>();
          for (const auto& ob : s.objs) {
            const float cx = (f & 1) ? kDetOutW - ob.cx : ob.cx;
            const float cy = (f & 2) ? kDetOutH - ob.cy : ob.cy;
            DrawGaussian(hm + ob.cls * kDetOutH * kDetOutW, cx, cy, std::max(0.6f, ob.w / 6),
                         std::max(0.6f, ob.h / 6));
            const int ix = std::clamp(static_cast<int>(cx), 0, kDetOutW - 1);
            const int iy = std::clamp(static_cast<int>(cy), 0, kDetOutH - 1);
            bi.push_back(b);
            ci.push_back(ob.cls);
            yi.push_back(iy);
            xi.push_back(ix);
            tw.push_back(ob.w);
            th.push_back(ob.h);
            tox.push_back(cx - ix);
            toy.push_back(cy - iy);
            tv.push_back(ob.vertical ? 1.0f : 0.0f);
          }
        }
        x = torch::stack(ims).to(torch::kFloat32).div_(255.0).sub_(0.5);
        const auto out = dnet->forward(x);
        const auto pred = torch::sigmoid(out.slice(1, 0, hd.classes)).clamp(1e-4, 1 - 1e-4);
        const auto pos = gt.eq(1.0f).to(torch::kFloat32);
        const auto neg = 1.0f - pos;
        const auto pos_loss = (torch::log(pred) * (1 - pred).pow(2) * pos).sum();
        const auto neg_loss = (torch::log(1 - pred) * pred.pow(2) * (1 - gt).pow(4) * neg).sum();
        const double npos = std::max<double>(1.0, static_cast<double>(bi.size()));
        loss = -(pos_loss + neg_loss) / npos;
        if (!bi.empty()) {
          const auto tb = torch::tensor(bi), tc = torch::tensor(ci), ty = torch::tensor(yi),
                     tx = torch::tensor(xi);
          auto g = [&](int64_t base, int mult, int off) {
            return out.index({tb, tc * mult + (base + off), ty, tx});
          };
          const auto wl = torch::l1_loss(g(hd.wh(), 2, 0), torch::tensor(tw)) +
                          torch::l1_loss(g(hd.wh(), 2, 1), torch::tensor(th));
          const auto ol = torch::l1_loss(g(hd.off(), 2, 0), torch::tensor(tox)) +
                          torch::l1_loss(g(hd.off(), 2, 1), torch::tensor(toy));
          const auto pl =
              torch::binary_cross_entropy_with_logits(g(hd.pose(), 1, 0), torch::tensor(tv));
          loss = loss + 0.1 * wl + ol + pl;
        }
      } else {
        std::vector<torch::Tensor> xs, ys;
        for (size_t b = 0; b < batch.size(); ++b) {
          const SegSample& s = ssamples[batch[b]];
          auto xin = SegmenterInput(s.rgb, s.cls, classes.size());
          if (o.coords) xin = torch::cat({xin, CoordPlanes(s.crop, s.image, s.rgb.rows)}, 0);
          auto t = torch::from_blob(s.target.data, {s.target.rows, s.target.cols}, torch::kUInt8)
                       .to(torch::kInt32);
          std::vector<torch::Tensor> planes;
          for (int bit = 0; bit < kSegOut; ++bit)
            planes.push_back(t.bitwise_and(1 << bit).ne(0).to(torch::kFloat32));
          auto y = torch::stack(planes);
          if (flips[b] & 1) {
            xin = xin.flip({2});
            y = y.flip({2});
          }
          if (flips[b] & 2) {
            xin = xin.flip({1});
            y = y.flip({1});
          }
          xs.push_back(xin);
          ys.push_back(y);
        }
        const auto out = snet->forward(torch::stack(xs));
        const auto y = torch::stack(ys);
        loss = torch::binary_cross_entropy_with_logits(out.slice(1, 0, 1), y.slice(1, 0, 1)) +
               torch::binary_cross_entropy_with_logits(out.slice(1, 1, kSegOut),
                                                       y.slice(1, 1, kSegOut));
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
    result.final_loss = epoch_loss / per_epoch;
    if (o.log) {
      char line[160];
      std::snprintf(line, sizeof line, "epoch %d/%d: mean loss %.4f, lr %.1e, checkpoint %s",
                    epoch + 1, o.epochs, result.final_loss, lr, ckpt.c_str());
      o.log(line);
    }
  }
  net->eval();
  SaveWeights(*net, kind, width, o.out, 0, classes.Names());
  result.classes = classes.Names();
  result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

}  // namespace simip::planner::learned
