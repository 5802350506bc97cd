#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace simip::planner::learned {

struct TrainOptions {
  std::string kind;  ///< "detector", "segmenter", "box-segmenter" or "ipm"
  std::vector<std::string> data_dirs;
  std::string split = "train";
  std::string out;  ///< weights file; the checkpoint is `out + ".ckpt"`
  /// Start from these weights instead of a random initialisation (fine-tuning); ignored when
  /// resuming from a checkpoint.
  std::string init;
  /// What the detector and segmenters are trained on: the top render (`top`), the IPM top
  /// view (`ipm`) or that view corrected (`ipm-corrected`, with the correction weights
  /// `ipm_weights`); the labels are the top view's either way (ViewImage).
  std::string view = "top";
  std::string ipm_weights;
  /// Segmenters: also read each crop pixel's image position (kSegmenterXY; `--image-coords`).
  bool coords = false;
  int epochs = 10;
  /// Adam's rate for the network (× 0.1 for the last quarter of the epochs); 0: the
  /// network's own (1e-3; 5e-4 for PCNet-C). The completion critic keeps 2e-4.
  double lr = 0;
  /// completion-content: weight of each crop's mean squared error on its hole, added to the
  /// L1 terms (0: none).
  double hole_l2 = 0;
  /// ipm: the L1 loss weighs 1 + this on the pixels the plain IPM gets wrong (any channel off
  /// the top view by > 0.1: smears and the tops' true places); 0: plain L1.
  double wrong_weight = 0;
  /// completion-content: the side of the square crop PCNet-C reads (64, 128, 192 or 256;
  /// kCompSize when 0), kept in the weights (ReadWeightsCrop); initial weights of another side
  /// are fine-tuned to this one.
  int crop = 0;
  uint64_t seed = 0;
  int threads = 1;
  int batch = 16;
  /// Called after every batch: batches done (including earlier runs), total, running loss.
  std::function<void(int64_t done, int64_t total, double loss)> progress;
  /// Called with a line of text (data loaded, epoch done, resumed, …).
  std::function<void(const std::string&)> log;
};

struct TrainResult {
  int start_epoch = 0;  ///< > 0 when resumed from a checkpoint
  int epochs = 0;
  int64_t samples = 0;  ///< training samples per epoch (images or crops)
  double seconds = 0;   ///< this process's time (load + train)
  double final_loss = 0;
  std::vector<std::string> classes;  ///< the class list written into the weights
};

/// Trains a network, checkpointing every epoch to `out.ckpt` (atomically) and resuming from it
/// when the same command runs again; writes `out` when done. Deterministic for a seed and a
/// thread count. Throws InputError for bad data or a checkpoint of another configuration.
TrainResult Train(const TrainOptions& options);

}  // namespace simip::planner::learned
