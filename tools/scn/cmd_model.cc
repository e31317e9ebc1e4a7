// Model subcommands: train, eval, model-info.
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/file_io.h"
#include "core/common/key_value.h"
#include "core/common/openmp_env.h"
#include "core/common/random.h"
#include "core/model/model_config.h"
#include "core/model/model_file.h"
#include "core/training/calibrate.h"
#include "core/training/collision_net.h"
#include "core/training/evaluate.h"
#include "core/training/trainer.h"
#include "core/world/dataset.h"
#include "core/world/interleaved_pairs.h"
#include "core/world/pair_generator.h"
#include "core/world/synthetic.h"
#include "tools/scn/commands.h"
#include "tools/scn/world_flags.h"

namespace scn::tools {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

// The one place that opens a dataset directory (or shard file) for training
// and evaluation.
absl::StatusOr<std::unique_ptr<PairSource>> OpenPairs(const std::string& path,
                                                      int64_t max_pairs = -1) {
  return OpenDataset(path, max_pairs);
}

std::string DatasetManifest(const std::string& path) {
  auto info = ScanDataset(path);
  return info.ok() ? info->manifest_json : std::string();
}

// ---- train ------------------------------------------------------------------
struct TrainArgs {
  TrainOptions options;
  std::string config = "compact";
  std::string data;
  bool stream = false;
  uint64_t stream_seed = 1;
  int stream_threads = 1;
  WorldFlags world;
  std::string val;
  int profile_steps = 0;
  // Recorded planner questions (scn queries-to-shards) interleaved with
  // --data or --stream at this share of the pairs.
  std::string queries;
  double queries_share = 0.3;
};

int RunTrain(TrainArgs& a) {
  auto config = ModelConfigPreset(a.config);
  if (!config.ok()) return Fail(config.status());
  a.options.config = *config;

  if (a.profile_steps > 0) {
    // Timing of a training step on one pair repeated batch-pairs times.
    PairSample sample;
    if (!a.data.empty()) {
      auto source = OpenPairs(a.data, 1);
      if (!source.ok()) return Fail(source.status());
      auto p = (*source)->Next();
      if (!p.ok()) return Fail(p.status());
      sample = *std::move(p);
    } else {
      SyntheticPairOptions so;
      so.scene_points = config->scene_points;
      so.object_points = config->object_points;
      sample = MakeSyntheticPair(a.options.seed, so);
    }
    auto prof = ProfileTrainStep(*config, sample, a.options.batch_pairs, a.profile_steps,
                                 a.options.threads, a.options.device);
    if (!prof.ok()) return Fail(prof.status());
    nlohmann::json j{{"config", a.config},
                     {"parameters", prof->parameters},
                     {"batch_pairs", a.options.batch_pairs},
                     {"threads", a.options.threads},
                     {"device", a.options.device},
                     {"scene_points", sample.scene_cloud_M.rows()},
                     {"queries", sample.poses.rows()},
                     {"ms_per_pair_forward", prof->ms_per_pair_forward},
                     {"ms_per_pair_backward", prof->ms_per_pair_backward},
                     {"ms_per_pair_total", prof->ms_per_pair_total},
                     {"ms_prepare_per_pair", prof->ms_prepare_per_pair}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }

  if (a.data.empty() == !a.stream) {
    return Fail(absl::InvalidArgumentError("give exactly one of --data DIR and --stream"));
  }
  TrainSourceFactory factory;
  if (!a.data.empty()) {
    a.options.data_description = a.data;
    a.options.data_info_json = DatasetManifest(a.data);
    const std::string dir = a.data;
    factory = [dir](int64_t first_pair) -> absl::StatusOr<std::unique_ptr<PairSource>> {
      auto source = OpenPairs(dir);
      if (!source.ok()) return source.status();
      absl::Status st = SkipPairs(**source, first_pair);
      if (!st.ok()) return st;
      return std::move(*source);
    };
  } else {
    auto generator = MakeGenerator(a.world, a.stream_seed);
    if (!generator.ok()) return Fail(generator.status());
    a.options.data_description = absl::StrCat("stream seed ", a.stream_seed);
    a.options.data_info_json = nlohmann::json{
        {"stream_seed", a.stream_seed},
        {"world", nlohmann::json::parse(WorldFlagsJson(
                      a.world))}}.dump();
    std::shared_ptr<const PairGenerator> gen = *generator;
    const int threads = a.stream_threads;
    factory = [gen, threads](int64_t first_pair) -> absl::StatusOr<std::unique_ptr<PairSource>> {
      return std::unique_ptr<PairSource>(
          new StreamingPairSource(gen, threads, static_cast<uint64_t>(first_pair)));
    };
  }
  if (!a.queries.empty()) {
    // Each pair index draws its source, so a resumed run reopens both at
    // the counts the replayed draws give.
    const std::string queries = a.queries;
    const double share = a.queries_share;
    const uint64_t seed = Rng::Mix(a.options.seed, 0x71756572ULL);
    a.options.data_description =
        absl::StrCat(a.options.data_description, " + ", queries, " at ", share);
    nlohmann::json info = nlohmann::json::object();
    if (!a.options.data_info_json.empty()) {
      info["data"] = nlohmann::json::parse(a.options.data_info_json, nullptr, false);
    }
    auto queries_info = ScanDataset(queries);
    if (!queries_info.ok()) return Fail(queries_info.status());
    info["queries"] = {{"dir", queries},
                       {"share", share},
                       {"shards", queries_info->shards.size()}};
    a.options.data_info_json = info.dump();
    TrainSourceFactory base = std::move(factory);
    factory = [base, queries, share,
               seed](int64_t first_pair) -> absl::StatusOr<std::unique_ptr<PairSource>> {
      // The base factory is asked for pair 0 and skipped by Create, which
      // knows how many of the first pairs were its.
      auto first = base(0);
      if (!first.ok()) return first.status();
      auto second = OpenPairs(queries);
      if (!second.ok()) return second.status();
      auto mixed = InterleavedPairSource::Create(*std::move(first), *std::move(second), share,
                                                 seed, first_pair);
      if (!mixed.ok()) return mixed.status();
      return std::unique_ptr<PairSource>(*std::move(mixed));
    };
  }
  std::unique_ptr<PairSource> val;
  if (!a.val.empty()) {
    auto v = OpenPairs(a.val, a.options.val_pairs);
    if (!v.ok()) return Fail(v.status());
    val = *std::move(v);
  }
  auto result = Train(a.options, factory, val.get());
  if (!result.ok()) return Fail(result.status());
  if (!result->history.empty()) {
    const auto& r = result->history.back();
    std::printf("epoch %d: train loss %.4f, val accuracy %.4f, AP %.4f; best epoch %d -> %s\n",
                r.epoch, r.train_loss, r.val_accuracy, r.val_ap, result->best_epoch,
                result->best_model_path.c_str());
  } else {
    std::printf("stopped before the end of an epoch; checkpoint in %s\n",
                a.options.out_dir.c_str());
  }
  return kExitOk;
}

// ---- eval -------------------------------------------------------------------
// How a model is run over a dataset (eval and calibrate).
struct EvalRun {
  int64_t max_pairs = -1;
  std::string device = "cpu";
  int threads = 2;
  bool quiet = false;
};

void AddEvalRunFlags(CLI::App* cmd, EvalRun* r) {
  cmd->add_option("--max-pairs", r->max_pairs, "use at most this many pairs");
  cmd->add_option("--device", r->device, "cpu, cuda or cuda:N")->capture_default_str();
  cmd->add_option("--threads", r->threads, "intra-op threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_flag("--quiet", r->quiet, "no progress bar");
}

absl::StatusOr<EvalReport> RunModelOnData(const LoadedModel& loaded, const std::string& data,
                                          const EvalRun& r, double threshold) {
  auto model = CollisionNet::FromLoaded(loaded, r.device);
  if (!model.ok()) return model.status();
  auto source = OpenPairs(data, r.max_pairs);
  if (!source.ok()) return source.status();
  SetModelThreads(r.threads);
  EvalOptions eo;
  eo.threshold = threshold;
  eo.max_pairs = r.max_pairs;
  eo.progress = !r.quiet;
  return EvaluateModel(**model, **source, eo);
}

struct EvalArgs {
  std::string model;
  std::string data;
  std::string predictions;
  std::string json;
  std::string pr_png;
  double threshold = -1;
  EvalRun run;
};

int RunEval(const EvalArgs& a) {
  auto loaded = LoadModel(a.model);
  if (!loaded.ok()) return Fail(loaded.status());
  auto report = RunModelOnData(*loaded, a.data, a.run, a.threshold);
  if (!report.ok()) return Fail(report.status());
  report->model = a.model;
  const std::string json = EvalReportJson(*report);
  if (!a.json.empty()) {
    if (auto st = WriteFile(a.json, json + "\n"); !st.ok()) return Fail(st);
  }
  if (!a.predictions.empty()) {
    auto st = WritePredictionsCsv(a.predictions, *report);
    if (!st.ok()) return Fail(st);
  }
  if (!a.pr_png.empty()) {
    auto st = WritePrCurvePng(a.pr_png, *report);
    if (!st.ok()) return Fail(st);
  }
  const auto& m = report->metrics;
  std::printf(
      "%lld pairs, %lld queries (%lld out of volume): accuracy %.4f  AP %.4f  precision %.4f  "
      "recall %.4f  F1 %.4f at threshold %.2f; %.1f us/query\n",
      static_cast<long long>(report->pairs), static_cast<long long>(report->queries),
      static_cast<long long>(report->out_of_volume), m.accuracy, m.average_precision, m.precision,
      m.recall, m.f1, report->threshold, report->us_per_query);
  return kExitOk;
}

// ---- calibrate --------------------------------------------------------------
struct CalibrateArgs {
  std::string model;
  std::string data;
  std::string out;
  std::string png;
  std::string json;
  std::string storage;  // empty: as the input
  EvalRun run;
};

int RunCalibrate(const CalibrateArgs& a) {
  auto loaded = LoadModel(a.model);
  if (!loaded.ok()) return Fail(loaded.status());
  auto report = RunModelOnData(*loaded, a.data, a.run, -1);
  if (!report.ok()) return Fail(report.status());
  auto c = CalibrateThreshold(*report);
  if (!c.ok()) return Fail(c.status());
  nlohmann::json j{{"data", a.data},
                   {"pairs", report->pairs},
                   {"queries_in_volume", c->at_threshold.count},
                   {"threshold", c->threshold},
                   {"accuracy", c->at_threshold.accuracy},
                   {"precision", c->at_threshold.precision},
                   {"recall", c->at_threshold.recall},
                   {"average_precision", c->at_threshold.average_precision},
                   {"previous_threshold", report->threshold},
                   {"previous_accuracy", c->at_previous.accuracy},
                   {"grid", "0.01 .. 0.99 step 0.01; best accuracy, middle of ties"}};
  nlohmann::json curve = nlohmann::json::array();
  for (const auto& m : c->curve) curve.push_back({m.threshold, m.accuracy});
  ModelFile file = loaded->file;
  if (!a.storage.empty()) {
    auto storage = TensorStorageFromName(a.storage);
    if (!storage.ok()) return Fail(storage.status());
    file.storage = *storage;
  }
  if (auto st = SetModelThreshold(&file, c->threshold, j.dump()); !st.ok()) return Fail(st);
  if (auto st = WriteModelFile(a.out, file); !st.ok()) return Fail(st);
  if (!a.png.empty()) {
    auto st = WriteThresholdCurvePng(a.png, *c, "Accuracy against threshold (validation)");
    if (!st.ok()) return Fail(st);
  }
  j["out"] = a.out;
  j["accuracy_by_threshold"] = curve;
  if (!a.json.empty()) {
    if (auto st = WriteFile(a.json, j.dump(2) + "\n"); !st.ok()) return Fail(st);
  }
  std::printf(
      "%lld pairs, %lld in-volume queries: threshold %.2f gives accuracy %.4f (was %.4f at "
      "%.2f); wrote %s\n",
      static_cast<long long>(report->pairs), static_cast<long long>(c->at_threshold.count),
      c->threshold, c->at_threshold.accuracy, c->at_previous.accuracy, report->threshold,
      a.out.c_str());
  return kExitOk;
}

// ---- store-model ------------------------------------------------------------
struct StoreModelArgs {
  std::string in, out, storage = "float16";
  // <= 0 keeps the file's; otherwise it replaces the default threshold,
  // recorded as set by hand so the card can tell it from a calibrated one.
  double threshold = 0;
  // <= 0 keeps the file's; otherwise the planner's operating point, with
  // `planner_note` (where it was read) recorded beside it.
  double planner_threshold = 0;
  std::string planner_note;
  // QUESTION=T: the planner's per-question operating points.
  std::vector<std::string> question_thresholds;
  // Non-empty: metadata paths under this folder become relative to it.
  std::string paths_relative_to;
};

int RunStoreModel(const StoreModelArgs& a) {
  auto model = LoadModel(a.in);
  if (!model.ok()) return Fail(model.status());
  auto storage = TensorStorageFromName(a.storage);
  if (!storage.ok()) return Fail(storage.status());
  model->file.storage = *storage;
  if (a.threshold > 0) {
    nlohmann::json j{{"set_by_hand", true},
                     {"threshold", a.threshold},
                     {"previous_threshold", model->config.default_threshold}};
    const auto meta = nlohmann::json::parse(model->file.metadata_json, nullptr, false);
    if (meta.is_object() && meta.contains("calibration")) {
      j["previous_calibration"] = meta["calibration"];
    }
    if (auto st = SetModelThreshold(&model->file, a.threshold, j.dump()); !st.ok()) return Fail(st);
  }
  if (a.planner_threshold > 0) {
    nlohmann::json j{{"threshold", a.planner_threshold}, {"note", a.planner_note}};
    if (auto st = SetModelPlannerThreshold(&model->file, a.planner_threshold, j.dump()); !st.ok())
      return Fail(st);
  }
  if (!a.question_thresholds.empty()) {
    std::map<std::string, double> thresholds;
    for (const std::string& kv : a.question_thresholds) {
      const auto key_value = SplitKeyValue(kv);
      double t = 0;
      if (!key_value || !absl::SimpleAtod(key_value->second, &t))
        return Fail(absl::InvalidArgumentError(
            absl::StrCat("--planner-question-threshold '", kv, "': expected QUESTION=T")));
      thresholds[key_value->first] = t;
    }
    nlohmann::json j{{"thresholds", thresholds}, {"note", a.planner_note}};
    if (auto st = SetModelPlannerQuestionThresholds(&model->file, thresholds, j.dump()); !st.ok())
      return Fail(st);
  }
  if (!a.paths_relative_to.empty()) {
    int n = 0;
    if (auto st = RelativizeModelPaths(&model->file, a.paths_relative_to, &n); !st.ok())
      return Fail(st);
    std::printf("%d metadata paths made relative to %s\n", n, a.paths_relative_to.c_str());
  }
  // The result must load as a model (config and tensors), not only parse.
  if (auto check = LoadModelFromFile(model->file, a.out); !check.ok()) return Fail(check.status());
  if (auto st = WriteModelFile(a.out, model->file); !st.ok()) return Fail(st);
  std::error_code ec;
  std::printf("wrote %s (%s, %lld bytes)\n", a.out.c_str(), a.storage.c_str(),
              static_cast<long long>(std::filesystem::file_size(a.out, ec)));
  return kExitOk;
}

// ---- model-info -------------------------------------------------------------
int RunModelInfo(const std::string& path, bool tensors) {
  auto model = LoadModel(path);
  if (!model.ok()) return Fail(model.status());
  auto meta = nlohmann::json::parse(model->file.metadata_json);
  meta["parameters"] = NumParameters(model->config);
  meta["storage"] = model->file.storage == TensorStorage::kFloat16 ? "float16" : "float32";
  if (tensors) {
    nlohmann::json t = nlohmann::json::array();
    for (const auto& x : model->file.tensors) t.push_back({{"name", x.name}, {"shape", x.shape}});
    meta["tensors"] = t;
  }
  std::printf("%s\n", meta.dump(2).c_str());
  return kExitOk;
}

}  // namespace

void RegisterModelCommands(CLI::App& app) {
  {
    auto a = std::make_shared<TrainArgs>();
    auto& o = a->options;
    CLI::App* cmd = app.add_subcommand("train", "train SceneCollisionNet");
    cmd->add_option("--data", a->data, "training dataset directory (scn generate)");
    cmd->add_flag("--stream", a->stream, "train on freshly generated pairs (world flags apply)");
    cmd->add_option("--stream-seed", a->stream_seed, "generator seed for --stream");
    cmd->add_option("--stream-threads", a->stream_threads, "generator threads for --stream")
        ->check(CLI::Range(1, 256));
    cmd->add_option("--queries", a->queries,
                    "recorded planner questions (scn queries-to-shards) mixed into the pairs");
    cmd->add_option("--queries-share", a->queries_share,
                    "with --queries: share of pairs drawn from them")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--val", a->val, "validation dataset directory (evaluated every epoch)");
    cmd->add_option("--val-pairs", o.val_pairs, "validation pairs kept in memory")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--out", o.out_dir, "run directory (checkpoints, logs, models)");
    cmd->add_option("--config", a->config,
                    absl::StrCat("model config: ", absl::StrJoin(ModelConfigPresetNames(), ", ")))
        ->capture_default_str();
    cmd->add_option("--epochs", o.epochs, "epochs")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_option("--pairs-per-epoch", o.pairs_per_epoch, "pairs per epoch")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_option("--batch-pairs", o.batch_pairs, "pairs per SGD step")
        ->check(CLI::Range(1, 4096))
        ->capture_default_str();
    cmd->add_option("--threads", o.threads, "intra-op threads")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    cmd->add_flag("--resume", o.resume, "continue from the run directory's checkpoint");
    cmd->add_option("--init-from", o.init_from,
                    "warm start: initial weights from this model file (same architecture); "
                    "ignored with --resume");
    cmd->add_option("--device", o.device, "cpu, cuda or cuda:N")->capture_default_str();
    cmd->add_option("--seed", o.seed, "initialisation and sampling seed")->capture_default_str();
    cmd->add_option("--lr", o.learning_rate, "SGD learning rate")->capture_default_str();
    cmd->add_option("--momentum", o.momentum, "SGD momentum")->capture_default_str();
    cmd->add_option("--hard-fraction", o.hard_fraction,
                    "share of hardest and of random queries in each pair's loss")
        ->capture_default_str();
    cmd->add_option("--checkpoint-minutes", o.checkpoint_minutes,
                    "checkpoint at least this often (and at every epoch end)")
        ->capture_default_str();
    cmd->add_option("--threshold", o.threshold,
                    "decision threshold for metrics (default: model's)");
    cmd->add_option("--max-steps", o.max_steps, "stop after this many steps in total");
    cmd->add_option("--max-minutes", o.max_minutes,
                    "stop at the first epoch end after this many minutes (resume continues)");
    cmd->add_option("--profile", a->profile_steps,
                    "only time N training steps on one pair (from --data, else synthetic) and "
                    "print JSON");
    cmd->add_flag_function(
        "--no-progress", [a](int64_t) { a->options.progress = false; }, "no progress bar");
    AddWorldFlags(cmd, &a->world);
    cmd->callback([a]() {
      EnsurePassiveOpenMpWait();
      if (a->profile_steps <= 0 && a->options.out_dir.empty()) {
        std::fprintf(stderr, "error: --out is required\n");
        std::exit(kExitUsage);
      }
      std::exit(RunTrain(*a));
    });
  }
  {
    auto a = std::make_shared<EvalArgs>();
    CLI::App* cmd = app.add_subcommand("eval", "evaluate a model file on a dataset");
    cmd->add_option("--model", a->model, "model file (.scnmodel)")->required();
    cmd->add_option("--data", a->data, "dataset directory or shard")->required();
    cmd->add_option("--predictions", a->predictions, "write per-query predictions CSV");
    cmd->add_option("--json", a->json, "write the metrics JSON");
    cmd->add_option("--pr-png", a->pr_png, "write the precision-recall curve PNG");
    cmd->add_option("--threshold", a->threshold, "decision threshold (default: model's)");
    AddEvalRunFlags(cmd, &a->run);
    cmd->callback([a]() {
      EnsurePassiveOpenMpWait();
      std::exit(RunEval(*a));
    });
  }
  {
    auto a = std::make_shared<CalibrateArgs>();
    CLI::App* cmd = app.add_subcommand(
        "calibrate",
        "pick the accuracy-maximising threshold on a validation set and store it in a model file");
    cmd->add_option("--model", a->model, "model file (.scnmodel)")->required();
    cmd->add_option("--data", a->data, "validation dataset (never the test set)")->required();
    cmd->add_option("--out", a->out, "calibrated model file to write")->required();
    cmd->add_option("--png", a->png, "write accuracy against threshold as PNG");
    cmd->add_option("--json", a->json, "write the calibration JSON");
    cmd->add_option("--storage", a->storage, "float32 or float16 (default: as the input)")
        ->check(CLI::IsMember({"float32", "float16"}));
    AddEvalRunFlags(cmd, &a->run);
    cmd->callback([a]() {
      EnsurePassiveOpenMpWait();
      std::exit(RunCalibrate(*a));
    });
  }
  {
    auto a = std::make_shared<StoreModelArgs>();
    CLI::App* cmd = app.add_subcommand(
        "store-model", "rewrite a model file with float16 (or float32) weight storage");
    cmd->add_option("--model", a->in, "model file to read")->required();
    cmd->add_option("--out", a->out, "model file to write")->required();
    cmd->add_option("--storage", a->storage, "float16 or float32")
        ->check(CLI::IsMember({"float32", "float16"}))
        ->capture_default_str();
    cmd->add_option("--threshold", a->threshold,
                    "replace the default threshold (an operating point set by hand; 0: keep)")
        ->check(CLI::Range(0.0, 1.0));
    cmd->add_option("--planner-threshold", a->planner_threshold,
                    "the planner's operating point, read off a threshold sweep of the episodes "
                    "(scn_planner uses it for every check unless --threshold; 0: keep)")
        ->check(CLI::Range(0.0, 0.999));
    cmd->add_option("--planner-question-threshold", a->question_thresholds,
                    "QUESTION=T (repeat): the planner's operating point for one kind of check "
                    "(gripper_pose, configuration, mppi; 0 removes it), chosen on recorded "
                    "questions and episodes; a planner flag still overrides it")
        ->delimiter(',');
    cmd->add_option("--planner-note", a->planner_note,
                    "where the planner thresholds were read (stored beside them)");
    cmd->add_option("--paths-relative-to", a->paths_relative_to,
                    "absolute folder: metadata paths under it (training data, warm start, "
                    "calibration set) are stored relative to it, so a published file names no "
                    "local folder");
    cmd->callback([a]() { std::exit(RunStoreModel(*a)); });
  }
  {
    auto path = std::make_shared<std::string>();
    auto tensors = std::make_shared<bool>(false);
    CLI::App* cmd = app.add_subcommand("model-info", "print a model file's metadata JSON");
    cmd->add_option("--model", *path, "model file")->required();
    cmd->add_flag("--tensors", *tensors, "also list tensor names and shapes");
    cmd->callback([path, tensors]() { std::exit(RunModelInfo(*path, *tensors)); });
  }
}

}  // namespace scn::tools
