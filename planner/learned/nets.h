#pragma once
// Network definitions and weight-file helpers shared by inference (nets.cc) and training
// (train.cc). Includes torch: include only from planner/learned/*.cc.

#include <torch/torch.h>

#include <opencv2/core.hpp>
#include <random>
#include <string>

#include "core/view.h"

namespace simip::planner::learned {

constexpr int kDetW = 256, kDetH = 192, kDetStride = 4;
constexpr int kDetOutW = kDetW / kDetStride, kDetOutH = kDetH / kDetStride;
/// The built-in classes (ObjectClass 1…7): the class list of weights that record none.
constexpr int kDetClasses = 7;
/// The detector's output channels for C classes: heatmap C, size 2C, offset 2C, pose C.
struct DetHeads {
  int classes = kDetClasses;
  int hm() const { return 0; }
  int wh() const { return classes; }
  int off() const { return 3 * classes; }
  int pose() const { return 5 * classes; }
  int out() const { return 6 * classes; }
};
constexpr int kSegSize = 96;
/// The box segmenter's crop: the box is ≈460 px wide at 1024×768 and its walls ≈10 px, which
/// a 96 px crop shrinks to 2 px; at 192 they keep 4.
constexpr int kBoxSegSize = 192;
/// A segmenter's input planes for C classes: RGB and a one-hot class plane each.
constexpr int SegInputs(int classes) { return 3 + classes; }
constexpr int kSegIn = SegInputs(kDetClasses);
constexpr int kSegOut = 5;  // object, grasp, place-on, obstruct, hole

/// IPM correction input: four warped side views and their blend, BGR each.
constexpr int kIpmIn = 15;

enum class NetKind : int64_t {
  kDetector = 1,
  kSegmenter = 2,
  kBoxSegmenter = 3,
  kIpmCorrection = 4,
  kCompletionMask = 5,
  kCompletionContent = 6,
  /// Segmenters that also read each crop pixel's image position (kSegCoords planes).
  kSegmenterXY = 7,
  kBoxSegmenterXY = 8
};
/// Image-position planes of a segmenter with coordinates (CoordConv): x and y of each crop
/// pixel, −1…1 from the image's left/top edge to its right/bottom edge.
constexpr int kSegCoords = 2;
constexpr int64_t kWeightsMagic = 0x5131D1;
constexpr int64_t kWeightsVersion = 1;

struct ConvBnReluImpl : torch::nn::Module {
  ConvBnReluImpl(int in, int out, int stride = 1);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
};
TORCH_MODULE(ConvBnRelu);

/// Encoder 16-32-64-128 (strides 2…16), decoder with skips back to stride 4, then heads.
struct DetectorNetImpl : torch::nn::Module {
  explicit DetectorNetImpl(int width = 16, int classes = kDetClasses);
  torch::Tensor forward(const torch::Tensor& x);  // [B,3,192,256] → [B,6C,48,64]
  int width;
  DetHeads heads;
  torch::nn::Sequential e1{nullptr}, e2{nullptr}, e3{nullptr}, e4{nullptr};
  ConvBnRelu u3{nullptr}, u2{nullptr};
  torch::nn::Sequential hm_head{nullptr}, reg_head{nullptr};
};
TORCH_MODULE(DetectorNet);

/// U-Net, encoder w-2w-4w-8w-8w, decoder with skips, heads object (1) and affordance (4).
/// PCNet-M (completion_nets.h) is the same network on other input planes (the paper's choice).
struct SegmenterNetImpl : torch::nn::Module {
  explicit SegmenterNetImpl(int width = 16, int in_channels = kSegIn);
  torch::Tensor forward(const torch::Tensor& x);  // [B,10,S,S] → [B,5,S,S], S % 16 == 0
  int width;
  torch::nn::Sequential e1{nullptr}, e2{nullptr}, e3{nullptr}, e4{nullptr}, b{nullptr};
  torch::nn::Sequential d4{nullptr}, d3{nullptr}, d2{nullptr}, d1{nullptr};
  torch::nn::Conv2d object_head{nullptr}, affordance_head{nullptr};
};
TORCH_MODULE(SegmenterNet);

/// U-Net w-2w-4w-8w-8w (four poolings, so sides % 16 == 0) from the IPM planes to a BGR
/// residual over the blend; two convolutions per level (the receptive field must span the
/// smear of a tall object, ≈ 60 px at 512×384).
struct IpmNetImpl : torch::nn::Module {
  explicit IpmNetImpl(int width = 16);
  torch::Tensor forward(const torch::Tensor& x);  // [B,15,H,W] → [B,3,H,W]
  int width;
  torch::nn::Sequential e1{nullptr}, e2{nullptr}, e3{nullptr}, e4{nullptr}, b{nullptr};
  torch::nn::Sequential d4{nullptr}, d3{nullptr}, d2{nullptr}, d1{nullptr};
  torch::nn::Conv2d head{nullptr};
};
TORCH_MODULE(IpmNet);

/// Training checkpoints (`<out>.ckpt`): the configuration tensor, epochs done, model and
/// optimiser, written atomically. LoadCheckpoint returns the epochs done and throws InputError
/// for an unreadable checkpoint or one of another configuration. `optim2`: a second optimiser
/// (a GAN's discriminator), saved and restored with the first when given.
void SaveCheckpoint(const std::string& path, const torch::Tensor& config, int epochs_done,
                    torch::nn::Module& net, torch::optim::Optimizer& optim,
                    torch::optim::Optimizer* optim2 = nullptr);
int LoadCheckpoint(const std::string& path, const torch::Tensor& config, torch::nn::Module& net,
                   torch::optim::Optimizer& optim, torch::optim::Optimizer* optim2 = nullptr);

/// An epoch's set-up shared by the trainers: the step-decayed learning rate (×0.1 for the last
/// quarter of the epochs, at least the last one when there are several) set on `optim` and
/// returned, and the order of `n` samples shuffled by `rng`.
double SetEpochLr(torch::optim::Adam& optim, double base_lr, int epoch, int epochs);

/// A rate given with `--lr` as an integer for a checkpoint's configuration (nano-units), so
/// that resuming with another rate is refused.
int64_t LrKey(double lr);
std::vector<size_t> ShuffledOrder(size_t n, std::mt19937_64& rng);

/// Writes `module` with a header (magic, version, kind, width) to `path` atomically, and the
/// square input side it was trained at when `crop` > 0 (ReadWeightsCrop).
void SaveWeights(torch::nn::Module& module, NetKind kind, int width, const std::string& path,
                 int crop = 0, const std::vector<std::string>& classes = {});
/// The class list a detector's or segmenter's weights were trained with (their output and
/// input class planes, in order); the seven built-in classes for files that record none.
/// Throws InputError as ReadWeightsWidth for a bad file or list.
std::vector<std::string> ReadWeightsClasses(const std::string& path, NetKind kind);
/// "can", "cup", … "box": the built-in classes in id order.
std::vector<std::string> BuiltInClassNames();
/// Reads the header of a weights file; throws InputError for a missing, empty, truncated or
/// foreign file or another kind.
int ReadWeightsWidth(const std::string& path, NetKind kind);
/// The square input side a weights file was trained at, `fallback` when it records none (files
/// from before it did); throws InputError as ReadWeightsWidth for a bad file or side.
int ReadWeightsCrop(const std::string& path, NetKind kind, int fallback);
/// The kind a weights file holds; throws InputError as ReadWeightsWidth for a bad file.
NetKind ReadWeightsKind(const std::string& path);
/// Loads parameters and buffers into `module`, checking every name and shape.
void LoadWeights(torch::nn::Module& module, NetKind kind, const std::string& path);
/// Initial weights for fine-tuning (`--init`): loads `path` into `net` of `kind`, `width` and
/// `in_channels`; a segmenter file without image coordinates also initialises one with them
/// (kSegmenterXY, kBoxSegmenterXY): the first convolution's extra input channels start at zero,
/// so the widened network computes what the file's did. InputError for another kind or width.
void InitWeights(torch::nn::Module& net, NetKind kind, int width, int in_channels,
                 const std::string& path);

/// Inference in channels-last memory: the network's 4-D parameters are re-laid out once, and
/// inputs given to it in ChannelsLast() are convolved by oneDNN. Debian's libtorch (no MKL)
/// convolves contiguous NCHW tensors with its slow im2col path: a 32-channel 3×3 convolution
/// of 12 crops of 96×96 takes 39 ms that way and 4.8 ms channels-last on this machine's two
/// cores. Results agree to float rounding, not bit for bit.
void ToChannelsLast(torch::nn::Module& net);
torch::Tensor ChannelsLast(const torch::Tensor& x);

/// Detector input: BGR image resized to 256×192, CHW float in [-0.5, 0.5].
torch::Tensor DetectorInput(const cv::Mat& bgr);
/// Segmenter RGB crop: `crop` of the BGR image (zero outside), resized to size×size.
cv::Mat CropResize(const cv::Mat& img, cv::Rect crop, int interpolation, int size = kSegSize);
/// Segmenter input planes of one square crop: [3 + classes,S,S] float, the class plane
/// `class_index` (0…classes−1) set; none for −1 (a class the segmenter does not know).
torch::Tensor SegmenterInput(const cv::Mat& crop_bgr, int class_index, int classes = kDetClasses);
/// The kSegCoords planes [2,S,S] of `crop` in an image of `image` size (kSegmenterXY).
torch::Tensor CoordPlanes(cv::Rect crop, cv::Size image, int size);

/// Test-time augmentation over flips of an [N,C,H,W] batch, each flip a list of dims (3: left–
/// right, 2: up–down). WithFlips: the batch followed by each flip of it, [(1+F)·N,C,H,W], for
/// one forward; MeanOverFlips: the mean of that forward's outputs, each flipped back, [N,…].
inline const std::vector<std::vector<int64_t>> kAllFlips = {{3}, {2}, {2, 3}};
torch::Tensor WithFlips(const torch::Tensor& batch, const std::vector<std::vector<int64_t>>& flips);
torch::Tensor MeanOverFlips(const torch::Tensor& out,
                            const std::vector<std::vector<int64_t>>& flips);

}  // namespace simip::planner::learned
