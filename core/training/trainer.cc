// The training loop (libtorch). See trainer.h for the run directory layout.
#include "core/training/trainer.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/bounded_queue.h"
#include "core/common/file_io.h"
#include "core/common/plot.h"
#include "core/common/progress.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/common/stopwatch.h"
#include "core/model/metrics.h"
#include "core/model/model_file.h"
#include "core/training/collision_net.h"
#include "core/training/cpu_allocator.h"
#include "core/training/net_torch.h"
#include "core/training/pair_inputs.h"

namespace scn {
namespace {

namespace fs = std::filesystem;
using internal::BatchTensors;
using Json = nlohmann::json;
using Clock = SteadyClock;
using torch::Tensor;

// ---- background prefetching -------------------------------------------------

struct Batch {
  BatchTensors tensors;  // CPU
  double prepare_s = 0;
  int64_t queries = 0;
  uint64_t first_seed = 0;  // seed of the batch's first pair (provenance)
};

// Builds batches on one background thread into a BoundedQueue of `depth`
// (plus the one being handed over); the first failure is queued, ends the
// thread, and every later Next() returns it.
class Prefetcher {
 public:
  Prefetcher(std::unique_ptr<PairSource> source, const ModelConfig& config, int batch_pairs,
             int depth)
      : source_(std::move(source)),
        config_(config),
        batch_pairs_(batch_pairs),
        queue_(static_cast<size_t>(std::max(1, depth))),
        thread_([this] { Run(); }) {}

  ~Prefetcher() {
    queue_.Close();  // wakes the builder; a batch in progress is dropped
    thread_.join();
  }

  absl::StatusOr<std::unique_ptr<Batch>> Next() {
    std::optional<absl::StatusOr<std::unique_ptr<Batch>>> b = queue_.Pop();
    if (!b.has_value()) return status_;  // closed after the failure below
    if (!b->ok()) status_ = b->status();
    return *std::move(b);
  }

 private:
  void Run() {
    for (;;) {
      absl::StatusOr<std::unique_ptr<Batch>> batch = Build();
      const bool failed = !batch.ok();
      if (!queue_.Push(std::move(batch)) || failed) break;
    }
    queue_.Close();
  }

  absl::StatusOr<std::unique_ptr<Batch>> Build() {
    const auto t0 = Clock::now();
    std::vector<PreparedPair> pairs;
    pairs.reserve(batch_pairs_);
    uint64_t first_seed = 0;
    for (int i = 0; i < batch_pairs_; ++i) {
      SCN_ASSIGN_OR_RETURN(PairSample sample, NextWrapping(*source_));
      if (i == 0) first_seed = sample.seed;
      SCN_ASSIGN_OR_RETURN(PreparedPair p, PreparePair(config_, sample));
      pairs.push_back(std::move(p));
    }
    std::vector<const PreparedPair*> ptrs;
    for (const auto& p : pairs) ptrs.push_back(&p);
    auto batch = std::make_unique<Batch>();
    try {
      batch->tensors = internal::Collate(config_, ptrs);
    } catch (const std::exception& e) {
      return absl::InternalError(absl::StrCat("collating a batch failed: ", e.what()));
    }
    batch->queries = batch->tensors.query_offsets.back();
    batch->first_seed = first_seed;
    batch->prepare_s = SecondsBetween(t0, Clock::now());
    return batch;
  }

  std::unique_ptr<PairSource> source_;
  const ModelConfig config_;
  const int batch_pairs_;
  BoundedQueue<absl::StatusOr<std::unique_ptr<Batch>>> queue_;
  absl::Status status_ = absl::CancelledError("prefetching stopped");  // Next()'s thread only
  std::thread thread_;  // last: starts after the members above exist
};

// ---- loss and optimiser -------------------------------------------------------

// Per pair: mean of the top `frac` losses averaged with the mean of a random
// `frac` subset; then the mean over pairs that have queries. The random
// subset depends only on (seed, step, pair), so a resumed run draws the same.
Tensor MinedLoss(const Tensor& logits, const BatchTensors& batch, double frac, uint64_t seed,
                 int64_t step) {
  const Tensor per_query =
      torch::binary_cross_entropy_with_logits(logits, batch.labels, {}, {}, at::Reduction::None);
  std::vector<Tensor> losses;
  for (int64_t i = 0; i < batch.batch_size; ++i) {
    const int64_t off = batch.query_offsets[i];
    const int64_t n = batch.query_offsets[i + 1] - off;
    if (n == 0) continue;
    const int64_t k = std::clamp<int64_t>(std::llround(frac * n), 1, n);
    const Tensor l = per_query.narrow(0, off, n);
    const Tensor hard = std::get<0>(l.topk(k)).mean();
    Rng rng(Rng::Mix(seed, static_cast<uint64_t>(step) * 65537 + i));
    std::vector<int64_t> idx(n);
    for (int64_t j = 0; j < n; ++j) idx[j] = j;
    for (int64_t j = 0; j < k; ++j) std::swap(idx[j], idx[rng.UniformInt(j, n - 1)]);
    idx.resize(k);
    const Tensor pick = torch::tensor(idx, torch::kInt64).to(logits.device());
    const Tensor rnd = l.index_select(0, pick).mean();
    losses.push_back(0.5 * (hard + rnd));
  }
  if (losses.empty()) return Tensor();
  return torch::stack(losses).mean();
}

struct Sgd {
  std::vector<std::pair<std::string, Tensor>> params;
  std::vector<Tensor> momentum;
  double lr = 1e-3, beta = 0.9;

  void Init() {
    momentum.clear();
    for (auto& [name, p] : params) momentum.push_back(torch::zeros_like(p));
  }
  void ZeroGrad() {
    for (auto& [name, p] : params) {
      if (p.grad().defined()) p.mutable_grad().zero_();
    }
  }
  // buf = beta * buf + grad; p -= lr * buf (libtorch's SGD, no dampening).
  void Step() {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < params.size(); ++i) {
      Tensor& p = params[i].second;
      if (!p.grad().defined()) continue;
      momentum[i].mul_(beta).add_(p.grad());
      p.add_(momentum[i], -lr);
    }
  }
  std::vector<std::pair<std::string, Tensor>> Buffers() const {
    std::vector<std::pair<std::string, Tensor>> out;
    for (size_t i = 0; i < params.size(); ++i) out.emplace_back(params[i].first, momentum[i]);
    return out;
  }
};

float Logit(double p) {
  p = std::clamp(p, 1e-7, 1 - 1e-7);
  return static_cast<float>(std::log(p / (1 - p)));
}

// ---- validation ----------------------------------------------------------------

struct ValResult {
  double loss = 0;
  BinaryMetrics metrics;
};

ValResult Validate(internal::SceneCollisionNet& net, const ModelConfig& config,
                   const std::vector<PreparedPair>& pairs, int batch_pairs,
                   const torch::Device& device, double threshold) {
  ValResult r;
  std::vector<float> probs;
  std::vector<uint8_t> labels;
  double loss_sum = 0;
  torch::NoGradGuard no_grad;
  net->eval();
  for (size_t i = 0; i < pairs.size(); i += batch_pairs) {
    std::vector<const PreparedPair*> ptrs;
    for (size_t j = i; j < std::min(pairs.size(), i + batch_pairs); ++j) ptrs.push_back(&pairs[j]);
    const BatchTensors batch = internal::Collate(config, ptrs).To(device);
    if (batch.query_offsets.back() == 0) continue;
    const Tensor logits = net->forward(batch);
    loss_sum +=
        torch::binary_cross_entropy_with_logits(logits, batch.labels, {}, {}, at::Reduction::Sum)
            .item<double>();
    const Tensor p = torch::sigmoid(logits).to(torch::kCPU).contiguous();
    const Tensor l = batch.labels.to(torch::kCPU).contiguous();
    const float* pp = p.data_ptr<float>();
    const float* lp = l.data_ptr<float>();
    for (int64_t k = 0; k < p.numel(); ++k) {
      probs.push_back(pp[k]);
      labels.push_back(lp[k] > 0.5f);
    }
  }
  net->train();
  r.loss = probs.empty() ? 0 : loss_sum / probs.size();
  r.metrics = ComputeBinaryMetrics(probs.data(), labels.data(), static_cast<int64_t>(probs.size()),
                                   threshold);
  return r;
}

// ---- run state, checkpoints, logs ----------------------------------------------

struct RunState {
  int epoch = 0;  // epoch in progress, 0-based
  int64_t step_in_epoch = 0;
  int64_t global_step = 0;
  int64_t queries_seen = 0;
  double elapsed_s = 0;  // before this process
  double best_metric = -INFINITY;
  int best_epoch = 0;
  // Accumulators of the epoch in progress.
  double loss_sum = 0;
  int64_t loss_steps = 0;
  int64_t correct = 0, counted = 0;
  double compute_s = 0, wait_s = 0;
  int64_t pairs_timed = 0;
  std::vector<EpochRecord> history;
  uint64_t first_pair_seed = 0;
};

Json RecordToJson(const EpochRecord& r) {
  return Json{{"epoch", r.epoch},
              {"step", r.step},
              {"train_loss", r.train_loss},
              {"train_accuracy", r.train_accuracy},
              {"val_loss", r.val_loss},
              {"val_accuracy", r.val_accuracy},
              {"val_ap", std::isfinite(r.val_ap) ? Json(r.val_ap) : Json()},
              {"val_precision", r.val_precision},
              {"val_recall", r.val_recall},
              {"elapsed_s", r.elapsed_s},
              {"ms_per_pair", r.ms_per_pair},
              {"data_wait_fraction", r.data_wait_fraction}};
}

EpochRecord RecordFromJson(const Json& j) {
  EpochRecord r;
  r.epoch = j.at("epoch").get<int>();
  r.step = j.at("step").get<int64_t>();
  r.train_loss = j.at("train_loss").get<double>();
  r.train_accuracy = j.at("train_accuracy").get<double>();
  r.val_loss = j.at("val_loss").get<double>();
  r.val_accuracy = j.at("val_accuracy").get<double>();
  r.val_ap = j.at("val_ap").is_null() ? NAN : j.at("val_ap").get<double>();
  r.val_precision = j.at("val_precision").get<double>();
  r.val_recall = j.at("val_recall").get<double>();
  r.elapsed_s = j.at("elapsed_s").get<double>();
  r.ms_per_pair = j.at("ms_per_pair").get<double>();
  r.data_wait_fraction = j.at("data_wait_fraction").get<double>();
  return r;
}

Json OptionsJson(const TrainOptions& o) {
  return Json{{"seed", o.seed},
              {"batch_pairs", o.batch_pairs},
              {"pairs_per_epoch", o.pairs_per_epoch},
              {"learning_rate", o.learning_rate},
              {"momentum", o.momentum},
              {"hard_fraction", o.hard_fraction}};
}

std::string HardwareString() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown CPU";
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

absl::Status WriteCsv(const std::string& path, const std::vector<EpochRecord>& history) {
  std::string s =
      "epoch,step,train_loss,train_accuracy,val_loss,val_accuracy,val_ap,val_precision,"
      "val_recall,elapsed_s,ms_per_pair,data_wait_fraction\n";
  for (const auto& r : history) {
    s += absl::StrFormat("%d,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.1f,%.2f,%.4f\n", r.epoch,
                         r.step, r.train_loss, r.train_accuracy, r.val_loss, r.val_accuracy,
                         r.val_ap, r.val_precision, r.val_recall, r.elapsed_s, r.ms_per_pair,
                         r.data_wait_fraction);
  }
  return WriteFileAtomic(path, s);
}

absl::Status WriteCurves(const std::string& path, const std::vector<EpochRecord>& history,
                         bool have_val) {
  auto named = [](const char* name) {
    PlotSeries s;
    s.name = name;
    return s;
  };
  PlotSeries train_loss = named("train loss (mined)"), val_loss = named("val loss (mean BCE)");
  PlotSeries val_ap = named("val AP"), val_acc = named("val accuracy");
  PlotSeries train_acc = named("train accuracy");
  for (const auto& r : history) {
    train_loss.x.push_back(r.epoch);
    train_loss.y.push_back(r.train_loss);
    train_acc.x.push_back(r.epoch);
    train_acc.y.push_back(r.train_accuracy);
    if (have_val) {
      val_loss.x.push_back(r.epoch);
      val_loss.y.push_back(r.val_loss);
      val_ap.x.push_back(r.epoch);
      val_ap.y.push_back(r.val_ap);
      val_acc.x.push_back(r.epoch);
      val_acc.y.push_back(r.val_accuracy);
    }
  }
  RgbImage image(900, 760);
  PlotOptions top;
  top.width = 900;
  top.height = 380;
  top.title = "SceneCollisionNet training";
  top.y_label = "loss";
  top.x_label = "epoch";
  top.y_min = 0;
  std::vector<PlotSeries> losses{train_loss};
  if (have_val) losses.push_back(val_loss);
  DrawLinePlot(losses, top, &image, 0, 0);
  PlotOptions bottom = top;
  bottom.title = "";
  bottom.y_label = have_val ? "AP / accuracy" : "accuracy";
  bottom.y_min = std::numeric_limits<double>::quiet_NaN();
  bottom.legend_position = LegendPosition::kBottomRight;
  std::vector<PlotSeries> scores;
  if (have_val) scores = {val_ap, val_acc};
  scores.push_back(train_acc);
  DrawLinePlot(scores, bottom, &image, 0, 380);
  return WritePng(path, image);
}

class Trainer {
 public:
  Trainer(const TrainOptions& o, PairSource* val) : o_(o), val_source_(val) {}

  absl::StatusOr<TrainResult> Run(const TrainSourceFactory& factory);

 private:
  absl::Status SaveCheckpoint();
  absl::Status LoadCheckpoint();
  absl::Status InitFrom(const std::string& model_path);
  absl::Status LoadValidation();
  absl::Status EndEpoch();
  std::string ProvenanceJson(const EpochRecord* last) const;
  std::string Path(const std::string& name) const { return (fs::path(o_.out_dir) / name).string(); }
  double ElapsedNow() const { return state_.elapsed_s + SecondsBetween(run_start_, Clock::now()); }

  const TrainOptions& o_;
  PairSource* val_source_;
  std::unique_ptr<CollisionNet> model_;
  torch::Device device_{torch::kCPU};
  Sgd sgd_;
  RunState state_;
  std::vector<PreparedPair> val_pairs_;
  double threshold_ = 0.45;
  int64_t steps_per_epoch_ = 1;
  Clock::time_point run_start_ = Clock::now();
  Clock::time_point last_checkpoint_ = Clock::now();
};

absl::Status Trainer::SaveCheckpoint() {
  ModelFile file;
  Json meta;
  meta["format"] = "scenecollisionnet-checkpoint";
  meta["config"] = Json::parse(ModelConfigToJson(o_.config));
  meta["options"] = OptionsJson(o_);
  Json st;
  st["epoch"] = state_.epoch;
  st["step_in_epoch"] = state_.step_in_epoch;
  st["global_step"] = state_.global_step;
  st["queries_seen"] = state_.queries_seen;
  st["elapsed_s"] = ElapsedNow();
  st["best_metric"] = std::isfinite(state_.best_metric) ? Json(state_.best_metric) : Json();
  st["best_epoch"] = state_.best_epoch;
  st["loss_sum"] = state_.loss_sum;
  st["loss_steps"] = state_.loss_steps;
  st["correct"] = state_.correct;
  st["counted"] = state_.counted;
  st["compute_s"] = state_.compute_s;
  st["wait_s"] = state_.wait_s;
  st["pairs_timed"] = state_.pairs_timed;
  st["first_pair_seed"] = state_.first_pair_seed;
  Json hist = Json::array();
  for (const auto& r : state_.history) hist.push_back(RecordToJson(r));
  st["history"] = hist;
  meta["state"] = st;
  meta["saved_at"] = UtcNow();
  file.metadata_json = meta.dump(1);
  internal::ExportParameters(sgd_.params, "model/", &file);
  internal::ExportParameters(sgd_.Buffers(), "momentum/", &file);
  last_checkpoint_ = Clock::now();
  return WriteModelFile(Path("checkpoint.scnckpt"), file);
}

absl::Status Trainer::LoadCheckpoint() {
  const std::string path = Path("checkpoint.scnckpt");
  SCN_ASSIGN_OR_RETURN(const ModelFile file, ReadModelFile(path));
  try {
    const Json meta = Json::parse(file.metadata_json);
    if (meta.value("format", "") != "scenecollisionnet-checkpoint") {
      return absl::InvalidArgumentError(absl::StrCat(path, " is not a training checkpoint"));
    }
    SCN_ASSIGN_OR_RETURN(const ModelConfig saved, ModelConfigFromJson(meta.at("config").dump()));
    if (ModelConfigToJson(saved) != ModelConfigToJson(o_.config)) {
      return absl::FailedPreconditionError(
          absl::StrCat(path, " was trained with a different model config ('", saved.name,
                       "'); resume with the same --config"));
    }
    const Json& opts = meta.at("options");
    const Json now = OptionsJson(o_);
    for (const char* key : {"seed", "batch_pairs", "pairs_per_epoch", "hard_fraction"}) {
      if (opts.at(key) != now.at(key)) {
        return absl::FailedPreconditionError(
            absl::StrCat(path, ": --resume needs the same ", key, " as the original run (",
                         opts.at(key).dump(), " there, ", now.at(key).dump(), " now)"));
      }
    }
    const Json& st = meta.at("state");
    state_.epoch = st.at("epoch").get<int>();
    state_.step_in_epoch = st.at("step_in_epoch").get<int64_t>();
    state_.global_step = st.at("global_step").get<int64_t>();
    state_.queries_seen = st.at("queries_seen").get<int64_t>();
    state_.elapsed_s = st.at("elapsed_s").get<double>();
    state_.best_metric =
        st.at("best_metric").is_null() ? -INFINITY : st.at("best_metric").get<double>();
    state_.best_epoch = st.at("best_epoch").get<int>();
    state_.loss_sum = st.at("loss_sum").get<double>();
    state_.loss_steps = st.at("loss_steps").get<int64_t>();
    state_.correct = st.at("correct").get<int64_t>();
    state_.counted = st.at("counted").get<int64_t>();
    state_.compute_s = st.at("compute_s").get<double>();
    state_.wait_s = st.at("wait_s").get<double>();
    state_.pairs_timed = st.at("pairs_timed").get<int64_t>();
    state_.first_pair_seed = st.at("first_pair_seed").get<uint64_t>();
    state_.history.clear();
    for (const auto& r : st.at("history")) state_.history.push_back(RecordFromJson(r));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": bad checkpoint metadata: ", e.what()));
  }
  SCN_RETURN_IF_ERROR(ValidateModelTensors(file, o_.config, "model/", true));
  SCN_RETURN_IF_ERROR(ValidateModelTensors(file, o_.config, "momentum/", true));
  SCN_RETURN_IF_ERROR(internal::ImportParameters(file, "model/", sgd_.params));
  SCN_RETURN_IF_ERROR(internal::ImportParameters(file, "momentum/", sgd_.Buffers()));
  spdlog::info("resumed {} at epoch {} step {} (global step {})", path, state_.epoch + 1,
               state_.step_in_epoch, state_.global_step);
  return absl::OkStatus();
}

absl::Status Trainer::InitFrom(const std::string& model_path) {
  SCN_ASSIGN_OR_RETURN(const LoadedModel init, LoadModel(model_path));
  // The architecture must match; the threshold and name may differ.
  absl::Status st = ValidateModelTensors(init.file, o_.config);
  if (!st.ok()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "--init-from ", model_path, " does not fit --config ", o_.config.name, ": ", st.message()));
  }
  SCN_RETURN_IF_ERROR(internal::ImportParameters(init.file, "", sgd_.params));
  spdlog::info("initialised the weights from {}", model_path);
  return absl::OkStatus();
}

absl::Status Trainer::LoadValidation() {
  if (val_source_ == nullptr) return absl::OkStatus();
  SCN_RETURN_IF_ERROR(val_source_->Rewind());
  while (static_cast<int64_t>(val_pairs_.size()) < o_.val_pairs) {
    auto pair = val_source_->Next();
    if (!pair.ok()) {
      if (IsEndOfData(pair.status())) break;
      return pair.status();
    }
    SCN_ASSIGN_OR_RETURN(PreparedPair p, PreparePair(o_.config, *pair));
    val_pairs_.push_back(std::move(p));
  }
  if (val_pairs_.empty())
    return absl::FailedPreconditionError("the validation data holds no pairs");
  return absl::OkStatus();
}

std::string Trainer::ProvenanceJson(const EpochRecord* last) const {
  Json j;
  j["data"] = o_.data_description;
  try {
    j["data_info"] = o_.data_info_json.empty() ? Json() : Json::parse(o_.data_info_json);
  } catch (const std::exception&) {
    j["data_info"] = o_.data_info_json;
  }
  j["first_pair_seed"] = state_.first_pair_seed;
  if (!o_.init_from.empty()) j["init_from"] = o_.init_from;
  j["seed"] = o_.seed;
  j["pairs_seen"] = state_.global_step * o_.batch_pairs;
  j["queries_seen"] = state_.queries_seen;
  j["steps"] = state_.global_step;
  j["epochs"] = last != nullptr ? last->epoch : 0;
  j["optimizer"] = OptionsJson(o_);
  j["optimizer"]["type"] = "sgd";
  if (last != nullptr) j["metrics"] = RecordToJson(*last);
  j["metrics_threshold"] = threshold_;
  j["validation_pairs"] = val_pairs_.size();
  j["train_time_s"] = ElapsedNow();
  j["hardware"] = {{"cpu", HardwareString()},
                   {"threads", o_.threads},
                   {"device", device_.str()},
                   {"libtorch", TORCH_VERSION}};
  j["date"] = UtcNow();
  return j.dump();
}

absl::Status Trainer::EndEpoch() {
  EpochRecord r;
  r.epoch = state_.epoch + 1;
  r.step = state_.global_step;
  r.train_loss = state_.loss_steps > 0 ? state_.loss_sum / state_.loss_steps : 0;
  r.train_accuracy = state_.counted > 0 ? static_cast<double>(state_.correct) / state_.counted : 0;
  r.ms_per_pair = state_.pairs_timed > 0 ? 1e3 * state_.compute_s / state_.pairs_timed : 0;
  const double total = state_.compute_s + state_.wait_s;
  r.data_wait_fraction = total > 0 ? state_.wait_s / total : 0;
  double metric = -r.train_loss;
  if (!val_pairs_.empty()) {
    const ValResult v =
        Validate(model_->state().net, o_.config, val_pairs_, o_.batch_pairs, device_, threshold_);
    r.val_loss = v.loss;
    r.val_accuracy = v.metrics.accuracy;
    r.val_ap = v.metrics.average_precision;
    r.val_precision = v.metrics.precision;
    r.val_recall = v.metrics.recall;
    metric = std::isfinite(r.val_ap) ? r.val_ap : v.metrics.accuracy;
  }
  r.elapsed_s = ElapsedNow();
  state_.history.push_back(r);
  spdlog::info(
      "epoch {}: train loss {:.4f} acc {:.4f} | val loss {:.4f} acc {:.4f} AP {:.4f} P {:.4f} "
      "R {:.4f} | {:.1f} ms/pair, data wait {:.1f}%",
      r.epoch, r.train_loss, r.train_accuracy, r.val_loss, r.val_accuracy, r.val_ap,
      r.val_precision, r.val_recall, r.ms_per_pair, 100 * r.data_wait_fraction);
  const std::string provenance = ProvenanceJson(&r);
  if (metric > state_.best_metric) {
    state_.best_metric = metric;
    state_.best_epoch = r.epoch;
    SCN_RETURN_IF_ERROR(model_->Save(Path("best.scnmodel"), provenance));
  }
  SCN_RETURN_IF_ERROR(model_->Save(Path("last.scnmodel"), provenance));
  SCN_RETURN_IF_ERROR(WriteCsv(Path("log.csv"), state_.history));
  SCN_RETURN_IF_ERROR(WriteCurves(Path("curves.png"), state_.history, !val_pairs_.empty()));
  state_.epoch++;
  state_.step_in_epoch = 0;
  state_.loss_sum = 0;
  state_.loss_steps = 0;
  state_.correct = state_.counted = 0;
  state_.compute_s = state_.wait_s = 0;
  state_.pairs_timed = 0;
  return SaveCheckpoint();
}

absl::StatusOr<TrainResult> Trainer::Run(const TrainSourceFactory& factory) {
  if (o_.out_dir.empty()) return absl::InvalidArgumentError("--out is required");
  if (o_.batch_pairs < 1 || o_.pairs_per_epoch < 1 || o_.epochs < 1 || o_.threads < 1) {
    return absl::InvalidArgumentError(
        "epochs, pairs per epoch, batch pairs and threads must be >= 1");
  }
  if (!(o_.hard_fraction > 0 && o_.hard_fraction <= 1)) {
    return absl::InvalidArgumentError("hard fraction must lie in (0, 1]");
  }
  SCN_RETURN_IF_ERROR(ValidateModelConfig(o_.config));
  std::error_code ec;
  fs::create_directories(o_.out_dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat("cannot create ", o_.out_dir));
  const bool have_checkpoint = fs::exists(Path("checkpoint.scnckpt"));
  if (!o_.resume && have_checkpoint) {
    return absl::FailedPreconditionError(absl::StrCat(
        o_.out_dir, " already holds a checkpoint; pass --resume or choose another --out"));
  }
  if (o_.resume && !have_checkpoint) {
    return absl::NotFoundError(absl::StrCat("--resume: no checkpoint in ", o_.out_dir));
  }
  at::set_num_threads(o_.threads);
  internal::InstallCachingCpuAllocator();
  threshold_ = o_.threshold >= 0 ? o_.threshold : o_.config.default_threshold;
  steps_per_epoch_ = std::max<int64_t>(1, o_.pairs_per_epoch / o_.batch_pairs);
  SCN_ASSIGN_OR_RETURN(model_, CollisionNet::Create(o_.config, o_.seed, o_.device));
  SCN_ASSIGN_OR_RETURN(device_, internal::ParseDevice(o_.device));
  model_->state().net->train();
  sgd_.params = internal::OrderedParameters(o_.config, model_->state().net);
  sgd_.lr = o_.learning_rate;
  sgd_.beta = o_.momentum;
  sgd_.Init();
  if (o_.resume) {
    SCN_RETURN_IF_ERROR(LoadCheckpoint());
  } else if (!o_.init_from.empty()) {
    SCN_RETURN_IF_ERROR(InitFrom(o_.init_from));
  }
  SCN_RETURN_IF_ERROR(LoadValidation());
  spdlog::info("training {} ({} parameters) on {} with {} threads: {} epochs x {} steps x {} pairs",
               o_.config.name, model_->num_parameters(), device_.str(), o_.threads, o_.epochs,
               steps_per_epoch_, o_.batch_pairs);

  TrainResult result;
  if (state_.epoch >= o_.epochs) {
    spdlog::info("checkpoint already at epoch {}; nothing to do", state_.epoch);
  } else {
    SCN_ASSIGN_OR_RETURN(auto source, factory(state_.global_step * o_.batch_pairs));
    Prefetcher prefetch(std::move(source), o_.config, o_.batch_pairs, o_.prefetch_batches);
    bool stop = false;
    while (!stop && state_.epoch < o_.epochs) {
      ProgressBar bar(steps_per_epoch_, absl::StrFormat("epoch %d/%d", state_.epoch + 1, o_.epochs),
                      o_.progress);
      bar.Advance(state_.step_in_epoch);
      while (state_.step_in_epoch < steps_per_epoch_) {
        if (o_.max_steps >= 0 && state_.global_step >= o_.max_steps) {
          stop = true;
          break;
        }
        const auto t0 = Clock::now();
        SCN_ASSIGN_OR_RETURN(auto batch, prefetch.Next());
        const auto t1 = Clock::now();
        if (state_.global_step == 0) state_.first_pair_seed = batch->first_seed;
        double loss_value = 0;
        try {
          const BatchTensors b = batch->tensors.To(device_);
          const Tensor logits = model_->state().net->forward(b);
          const Tensor loss = MinedLoss(logits, b, o_.hard_fraction, o_.seed, state_.global_step);
          if (loss.defined()) {
            loss.backward();
            sgd_.Step();
            sgd_.ZeroGrad();
            loss_value = loss.item<double>();
            const Tensor pred = logits.detach() > Logit(threshold_);
            state_.correct += pred.eq(b.labels > 0.5f).sum().item<int64_t>();
            state_.counted += logits.size(0);
            state_.loss_sum += loss_value;
            state_.loss_steps++;
          }
        } catch (const std::exception& e) {
          return absl::InternalError(absl::StrCat("training step failed: ", e.what()));
        }
        const auto t2 = Clock::now();
        state_.wait_s += SecondsBetween(t0, t1);
        state_.compute_s += SecondsBetween(t1, t2);
        state_.pairs_timed += o_.batch_pairs;
        state_.queries_seen += batch->queries;
        state_.global_step++;
        state_.step_in_epoch++;
        bar.SetSuffix(absl::StrFormat("loss %.4f | %.0f ms/pair | wait %.0f%%", loss_value,
                                      1e3 * state_.compute_s / state_.pairs_timed,
                                      100 * state_.wait_s / (state_.wait_s + state_.compute_s)));
        bar.Advance();
        if (SecondsBetween(last_checkpoint_, Clock::now()) >= 60.0 * o_.checkpoint_minutes) {
          SCN_RETURN_IF_ERROR(SaveCheckpoint());
        }
      }
      bar.Finish();
      if (!stop) {
        SCN_RETURN_IF_ERROR(EndEpoch());
        if (o_.max_minutes > 0 &&
            SecondsBetween(run_start_, Clock::now()) >= 60.0 * o_.max_minutes &&
            state_.epoch < o_.epochs) {
          spdlog::info("time budget of {} minutes used; stopping after epoch {}", o_.max_minutes,
                       state_.epoch);
          break;
        }
      }
    }
    if (stop) SCN_RETURN_IF_ERROR(SaveCheckpoint());
  }
  result.history = state_.history;
  result.best_epoch = state_.best_epoch;
  result.best_metric = state_.best_metric;
  result.best_model_path = Path("best.scnmodel");
  result.last_model_path = Path("last.scnmodel");
  return result;
}

}  // namespace

absl::StatusOr<TrainResult> Train(const TrainOptions& options, const TrainSourceFactory& train,
                                  PairSource* val) {
  Trainer trainer(options, val);
  return trainer.Run(train);
}

absl::StatusOr<StepProfile> ProfileTrainStep(const ModelConfig& config, const PairSample& sample,
                                             int batch_pairs, int steps, int threads,
                                             const std::string& device) {
  if (batch_pairs < 1 || steps < 1)
    return absl::InvalidArgumentError("batch and steps must be >= 1");
  at::set_num_threads(threads);
  SCN_ASSIGN_OR_RETURN(auto model, CollisionNet::Create(config, 1, device));
  SCN_ASSIGN_OR_RETURN(const torch::Device dev, internal::ParseDevice(device));
  StepProfile prof;
  prof.parameters = model->num_parameters();
  const auto t0 = Clock::now();
  SCN_ASSIGN_OR_RETURN(const PreparedPair prepared, PreparePair(config, sample));
  prof.ms_prepare_per_pair = 1e3 * SecondsBetween(t0, Clock::now());
  std::vector<const PreparedPair*> ptrs(batch_pairs, &prepared);
  const BatchTensors batch = internal::Collate(config, ptrs).To(dev);
  Sgd sgd;
  sgd.params = internal::OrderedParameters(config, model->state().net);
  sgd.Init();
  double fwd = 0, bwd = 0;
  try {
    for (int s = 0; s <= steps; ++s) {
      const auto a = Clock::now();
      const Tensor logits = model->state().net->forward(batch);
      const Tensor loss = MinedLoss(logits, batch, 0.1, 1, s);
      (void)loss.item<float>();  // synchronises a CUDA stream
      const auto b = Clock::now();
      loss.backward();
      sgd.Step();
      sgd.ZeroGrad();
      (void)sgd.params[0].second.sum().item<float>();
      const auto c = Clock::now();
      if (s > 0) {
        fwd += SecondsBetween(a, b);
        bwd += SecondsBetween(b, c);
      }
    }
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("profiling step failed: ", e.what()));
  }
  const double per = 1e3 / (static_cast<double>(steps) * batch_pairs);
  prof.ms_per_pair_forward = fwd * per;
  prof.ms_per_pair_backward = bwd * per;
  prof.ms_per_pair_total = (fwd + bwd) * per;
  return prof;
}

}  // namespace scn
