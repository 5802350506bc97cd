#include "planner/learned/completion_nets.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

namespace simip::planner::learned {

namespace F = torch::nn::functional;

namespace {

// "<prefix><k + 1>" (appending: GCC 12 warns falsely on `"e" + std::to_string(k)`).
std::string LayerName(const char* prefix, int k) {
  std::string name = prefix;
  name += std::to_string(k + 1);
  return name;
}

}  // namespace

PartialConvImpl::PartialConvImpl(int in_, int out_, int kernel_, int stride_, bool bn_relu,
                                 double leaky_)
    : in(in_), out(out_), kernel(kernel_), stride(stride_), leaky(leaky_) {
  conv = register_module(
      "conv", torch::nn::Conv2d(
                  torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding(kernel / 2)));
  if (bn_relu) bn = register_module("bn", torch::nn::BatchNorm2d(out));
}

std::pair<torch::Tensor, torch::Tensor> PartialConvImpl::forward(const torch::Tensor& x,
                                                                 const torch::Tensor& mask) {
  torch::Tensor valid_sum;
  {
    torch::NoGradGuard g;
    const auto ones = torch::ones({1, in, kernel, kernel}, x.options());
    valid_sum = F::conv2d(mask, ones, F::Conv2dFuncOptions().stride(stride).padding(kernel / 2));
  }
  const auto new_mask = (valid_sum > 0).to(x.scalar_type());
  const auto ratio = (static_cast<double>(in) * kernel * kernel) / (valid_sum + 1e-8) * new_mask;
  const auto b = conv->bias.view({1, -1, 1, 1});
  auto y = ((conv->forward(x * mask) - b) * ratio + b) * new_mask;
  if (bn) {
    y = bn->forward(y);
    y = leaky > 0 ? F::leaky_relu(y, F::LeakyReLUFuncOptions().negative_slope(leaky))
                  : torch::relu(y);
  }
  return {y, new_mask.expand({-1, out, -1, -1})};
}

PcnetCImpl::PcnetCImpl(int w) : width(w) {
  const int e[6] = {w, 2 * w, 4 * w, 8 * w, 8 * w, 8 * w};
  int prev = kCompContentIn;
  for (int k = 0; k < 6; ++k) {
    enc.push_back(register_module(LayerName("e", k), PartialConv(prev, e[k], k == 0 ? 5 : 3, 2)));
    prev = e[k];
  }
  const int outs[6] = {8 * w, 4 * w, 2 * w, w, w, 3};
  for (int k = 0; k < 6; ++k) {
    const int skip = k < 5 ? e[4 - k] : kCompContentIn;
    const bool last = k == 5;
    dec.push_back(
        register_module(LayerName("d", k), PartialConv(prev + skip, outs[k], 3, 1, !last, 0.2)));
    prev = outs[k];
  }
  torch::NoGradGuard g;  // the residual starts at zero
  dec.back()->conv->weight.zero_();
  dec.back()->conv->bias.zero_();
}

torch::Tensor PcnetCImpl::forward(const torch::Tensor& x, const torch::Tensor& mask) {
  std::vector<torch::Tensor> xs{x}, ms{mask};
  for (auto& layer : enc) {
    auto [y, m] = layer->forward(xs.back(), ms.back());
    xs.push_back(y);
    ms.push_back(m);
  }
  torch::Tensor y = xs.back(), m = ms.back();
  const auto up =
      F::InterpolateFuncOptions().scale_factor(std::vector<double>{2, 2}).mode(torch::kNearest);
  for (size_t k = 0; k < dec.size(); ++k) {
    const size_t skip = xs.size() - 2 - k;  // e5 … e1, then the input
    y = torch::cat({F::interpolate(y, up), xs[skip]}, 1);
    m = torch::cat({F::interpolate(m, up), ms[skip]}, 1);
    std::tie(y, m) = dec[k]->forward(y, m);
  }
  return x.slice(1, 4, 7) + y;
}

SnConvImpl::SnConvImpl(int in, int out, int kernel, int stride_)
    : stride(stride_), padding(kernel / 2) {
  weight = register_parameter("weight", torch::empty({out, in, kernel, kernel}));
  torch::nn::init::kaiming_uniform_(weight, std::sqrt(5.0));
  bias = register_parameter("bias", torch::zeros({out}));
  u = register_buffer("u", F::normalize(torch::randn({out}), F::NormalizeFuncOptions().dim(0)));
}

torch::Tensor SnConvImpl::forward(const torch::Tensor& x) {
  const auto w = weight.view({weight.size(0), -1});
  torch::Tensor v;
  {
    torch::NoGradGuard g;
    const auto dim0 = F::NormalizeFuncOptions().dim(0);
    v = F::normalize(torch::mv(w.t(), u), dim0);
    if (is_training()) {
      u.copy_(F::normalize(torch::mv(w, v), dim0));
      v = F::normalize(torch::mv(w.t(), u), dim0);
    }
  }
  // A copy: the next forward updates `u` in place while this graph still needs it.
  const auto sigma = torch::dot(u.clone(), torch::mv(w, v));
  return F::conv2d(x, weight / sigma,
                   F::Conv2dFuncOptions().bias(bias).stride(stride).padding(padding));
}

PatchGanImpl::PatchGanImpl(int w) {
  const int ch[5] = {4, w, 2 * w, 4 * w, 8 * w};  // BGR + hole
  for (int k = 0; k < 4; ++k)
    layers.push_back(register_module(LayerName("c", k), SnConv(ch[k], ch[k + 1], 5, 2)));
  layers.push_back(register_module("score", SnConv(8 * w, 1, 3, 1)));
}

torch::Tensor PatchGanImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = x;
  for (size_t k = 0; k < layers.size(); ++k) {
    y = layers[k]->forward(y);
    if (k + 1 < layers.size()) y = F::leaky_relu(y, F::LeakyReLUFuncOptions().negative_slope(0.2));
  }
  return y;
}

torch::Tensor Plane(const cv::Mat& mask) {
  cv::Mat f, set = mask != 0;
  set.convertTo(f, CV_32FC1, 1.0 / 255.0);
  return torch::from_blob(f.data, {1, f.rows, f.cols}, torch::kFloat32).clone();
}

torch::Tensor Bgr(const cv::Mat& bgr) {
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255.0);
  return torch::from_blob(f.data, {f.rows, f.cols, 3}, torch::kFloat32).permute({2, 0, 1}).clone();
}

torch::Tensor MaskInput(const cv::Mat& bgr, const cv::Mat& modal, const cv::Mat& occluder) {
  const auto occ = Plane(occluder);
  return torch::cat({Plane(modal), occ, Bgr(bgr) * (1 - occ)}, 0);
}

std::pair<torch::Tensor, torch::Tensor> ContentInput(const cv::Mat& bgr, const cv::Mat& visible,
                                                     const cv::Mat& hole,
                                                     const cv::Mat& inpainted) {
  const auto valid = 1 - Plane(hole);
  const auto x = torch::cat({Bgr(bgr) * valid, Plane(visible) * valid, Bgr(inpainted)}, 0);
  const auto m = torch::cat({valid.expand({4, -1, -1}), torch::ones({3, bgr.rows, bgr.cols})}, 0);
  return {x, m.contiguous()};
}

cv::Mat InpaintFromVisible(const cv::Mat& bgr, const cv::Mat& visible) {
  cv::Mat out;
  cv::inpaint(bgr, visible == 0, out, 3.0, cv::INPAINT_NS);
  return out;
}

}  // namespace simip::planner::learned
