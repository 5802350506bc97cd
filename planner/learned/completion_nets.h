#pragma once
// The de-occlusion networks (PCNet-M, PCNet-C, SN-PatchGAN) and their input planes. Includes
// torch: include only from planner/learned/*.cc.

#include <torch/torch.h>

#include <opencv2/core.hpp>

#include "planner/learned/completion.h"
#include "planner/learned/nets.h"

namespace simip::planner::learned {

/// PCNet-M input: the modal mask, the occluders' mask, the RGB with the occluders erased.
constexpr int kCompMaskIn = 5;
/// PCNet-C input: the RGB with the hole erased, the visible object mask, and the crop inpainted
/// from the visible object (InpaintFromVisible), over which PCNet-C predicts a residual.
constexpr int kCompContentIn = 7;

/// Partial convolution (Liu et al. 2018) with a multi-channel validity mask: the convolution
/// sees only valid inputs, renormalised by the valid fraction of its window, and the output is
/// valid wherever any input in the window was. Optional BatchNorm and (leaky) ReLU.
struct PartialConvImpl : torch::nn::Module {
  PartialConvImpl(int in, int out, int kernel, int stride, bool bn_relu = true, double leaky = 0.0);
  /// x, mask: [B,in,H,W] → output and its mask [B,out,H',W'] (all output channels alike).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                  const torch::Tensor& mask);
  int in, out, kernel, stride;
  double leaky;
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
};
TORCH_MODULE(PartialConv);

/// PCNet-C: the paper's 6-level partial-convolution U-Net (stride-2 encoder, nearest-upsampling
/// decoder with skips; the last layer without BatchNorm and ReLU), at widths w·(1,2,4,8,8,8)
/// instead of 64…512. Predicts a BGR residual over the input's inpainted planes (its last
/// layer starts at zero: an untrained PCNet-C is the inpainting).
struct PcnetCImpl : torch::nn::Module {
  explicit PcnetCImpl(int width = 16);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);
  int width;
  std::vector<PartialConv> enc, dec;
};
TORCH_MODULE(PcnetC);

/// A convolution whose weight is divided by its largest singular value, estimated by one power
/// iteration per training forward (Miyato et al. 2018); `u` is a buffer.
struct SnConvImpl : torch::nn::Module {
  SnConvImpl(int in, int out, int kernel, int stride);
  torch::Tensor forward(const torch::Tensor& x);
  int stride, padding;
  torch::Tensor weight, bias, u;
};
TORCH_MODULE(SnConv);

/// SN-PatchGAN discriminator: four stride-2 spectrally normalised convolutions (w·1,2,4,8,
/// leaky ReLU) and one to a map of patch scores; input BGR + hole mask.
struct PatchGanImpl : torch::nn::Module {
  explicit PatchGanImpl(int width = 16);
  torch::Tensor forward(const torch::Tensor& x);
  std::vector<SnConv> layers;
};
TORCH_MODULE(PatchGan);

/// PCNet-M is the segmenter's U-Net (the paper's choice) on kCompMaskIn planes; its object
/// head is the amodal mask logit.
inline SegmenterNet MakePcnetM(int width) { return SegmenterNet(width, kCompMaskIn); }

/// A CV_8UC1 mask as a [1,H,W] plane (1 where set) and CV_8UC3 BGR as [3,H,W] in [0, 1].
torch::Tensor Plane(const cv::Mat& mask);
torch::Tensor Bgr(const cv::Mat& bgr);

/// PCNet-M input planes [5,S,S] of crop-sized CV_8UC3 BGR and CV_8UC1 masks (non-zero = set):
/// the modal mask, the occluders' mask, BGR with the occluders erased.
torch::Tensor MaskInput(const cv::Mat& bgr, const cv::Mat& modal, const cv::Mat& occluder);
/// PCNet-C input planes [7,S,S] and validity mask [7,S,S]: BGR with the hole erased and the
/// visible object mask, valid everywhere but the hole; then `inpainted` (BGR), valid
/// everywhere.
std::pair<torch::Tensor, torch::Tensor> ContentInput(const cv::Mat& bgr, const cv::Mat& visible,
                                                     const cv::Mat& hole, const cv::Mat& inpainted);
/// `bgr` with every pixel outside `visible` filled from the visible object's pixels (OpenCV's
/// Navier-Stokes inpainting, radius 3): what PCNet-C refines.
cv::Mat InpaintFromVisible(const cv::Mat& bgr, const cv::Mat& visible);

}  // namespace simip::planner::learned
