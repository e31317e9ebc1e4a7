// Training SceneCollisionNet: SGD with momentum, BCE on logits with hard
// negative mining per pair, background prefetching, checkpoints with exact
// resume, per-epoch validation, CSV log, curve plot and model export.
//
// Run directory (TrainOptions::out_dir):
//   checkpoint.scnckpt  model + momentum + counters (model file container)
//   best.scnmodel       best validation AP so far (model file format)
//   last.scnmodel       weights after the last completed epoch
//   log.csv             one row per epoch
//   curves.png          loss and AP / accuracy per epoch
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_config.h"
#include "core/world/pair.h"

namespace scn {

struct TrainOptions {
  std::string out_dir;
  ModelConfig config;
  int epochs = 10;
  int64_t pairs_per_epoch = 1000;
  int batch_pairs = 4;
  int threads = 2;             // at::set_num_threads
  bool resume = false;         // continue from out_dir/checkpoint.scnckpt
  // Warm start: a model file whose weights (same config architecture)
  // replace the fresh initialisation of a new run; momentum starts at zero.
  // Ignored on --resume (the checkpoint holds the weights).
  std::string init_from;
  std::string device = "cpu";  // "cpu", "cuda", "cuda:N"
  uint64_t seed = 0;           // init and hard-negative sampling
  double learning_rate = 1e-3;
  double momentum = 0.9;
  double hard_fraction = 0.1;  // top-loss share and random share per pair
  double checkpoint_minutes = 10;
  double threshold = -1;    // < 0: config.default_threshold
  int64_t val_pairs = 200;  // validation pairs kept in memory (cap)
  int prefetch_batches = 2;
  bool progress = true;
  int64_t max_steps = -1;   // stop after this many steps in total (tests)
  double max_minutes = -1;  // stop at the first epoch end after this long (this process)
  // Provenance recorded in exported models.
  std::string data_description;  // e.g. the data directory or stream flags
  std::string data_info_json;    // a JSON object (e.g. the dataset manifest)
};

// Opens the training data positioned at pair `first_pair` (pairs already
// consumed by earlier steps; 0 on a fresh run). Finite sources may simply
// be opened and skipped with SkipPairs() (core/world/pair.h).
using TrainSourceFactory =
    std::function<absl::StatusOr<std::unique_ptr<PairSource>>(int64_t first_pair)>;


struct EpochRecord {
  int epoch = 0;          // 1-based
  int64_t step = 0;       // global steps done
  double train_loss = 0;  // mean mined loss over the epoch's steps
  double train_accuracy = 0;
  double val_loss = 0, val_accuracy = 0, val_ap = 0, val_precision = 0, val_recall = 0;
  double elapsed_s = 0;           // training wall time so far (resume included)
  double ms_per_pair = 0;         // forward + backward + update
  double data_wait_fraction = 0;  // step time spent waiting for data
};

struct TrainResult {
  std::vector<EpochRecord> history;
  int best_epoch = 0;
  double best_metric = 0;  // validation AP (or -train loss without val)
  std::string best_model_path;
  std::string last_model_path;
};

// `val` may be null (then the best model is chosen by training loss).
absl::StatusOr<TrainResult> Train(const TrainOptions& options, const TrainSourceFactory& train,
                                  PairSource* val);

// Timing of a training step on `batch_pairs` copies of `sample`
// (forward, backward, update), averaged over `steps` after one warm-up.
struct StepProfile {
  double ms_per_pair_forward = 0;
  double ms_per_pair_backward = 0;  // backward + SGD update
  double ms_per_pair_total = 0;
  double ms_prepare_per_pair = 0;  // CPU input preparation (prefetch thread)
  int64_t parameters = 0;
};
absl::StatusOr<StepProfile> ProfileTrainStep(const ModelConfig& config, const PairSample& sample,
                                             int batch_pairs, int steps, int threads,
                                             const std::string& device = "cpu");

}  // namespace scn
