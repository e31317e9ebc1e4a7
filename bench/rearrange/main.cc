// scn_bench_rearrange: the rearrangement benchmark (the paper's Table III
// protocol) over the real processes. It starts one scn_server serving every
// checker under test and one scn_sim_driver on loopback, and for every
// method (checker x MPPI variant) and seeded scene resets the workcell and
// runs scn_planner as a process against both, so that every figure
// includes the service boundary. Ground truth (grasps, placements,
// collisions, drops) comes from the driver's metrics, which the planner
// never sees; times from the planner's report. Writes markdown, JSON and a
// PNG bar chart; also serves as the whole system's demo (README).
// --protocol given-grasps (SIMULATION ONLY) runs the paper's simulation
// protocol instead: the planner gets the simulator's masks and grasps on the
// true meshes (planner/given_grasps.h), its checker still judging them.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "bench/rearrange/paired.h"
#include "bench/rearrange/rearrange_results.h"
#include "client/sim_control_client.h"
#include "core/common/child_process.h"
#include "core/common/contact_sheet.h"
#include "core/common/file_io.h"
#include "core/common/progress.h"
#include "core/benchmarks/query_labels.h"
#include "core/planning/gripper.h"
#include "core/sim/workcell.h"
#include "scn_shipped_model.h"

namespace {

// --paired A.json ... --against B.json ...: no episodes run.
int RunPaired(const std::vector<std::string>& paired_paths,
              const std::vector<std::string>& against_paths, bool across_methods) {
  if (paired_paths.empty() || against_paths.empty()) {
    std::fprintf(stderr, "--paired and --against go together\n");
    return 2;
  }
  std::vector<scn::planner::RearrangeRun> runs, reference;
  for (auto [paths, out] :
       {std::pair{&paired_paths, &runs}, std::pair{&against_paths, &reference}}) {
    for (const std::string& p : *paths) {
      auto r = scn::planner::ReadRearrangeJson(p);
      if (!r.ok()) {
        std::fprintf(stderr, "%s\n", std::string(r.status().message()).c_str());
        return 2;
      }
      out->push_back(*std::move(r));
    }
  }
  scn::planner::PairedOptions options;
  options.across_methods = across_methods;
  auto rows = scn::planner::PairEpisodes(runs, reference, options);
  if (!rows.ok()) {
    std::fprintf(stderr, "%s\n", std::string(rows.status().message()).c_str());
    return 2;
  }
  std::printf("%s", scn::planner::PairedMarkdown(*rows).c_str());
  return 0;
}

namespace fs = std::filesystem;
using scn::ChildProcess;
using scn::planner::EpisodeResult;

// The project's binaries sit beside this one in the build tree (and in the
// image): build/bench/rearrange/scn_bench_rearrange -> build/server/scn_server.
std::string Sibling(const std::string& rel) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return (self.parent_path() / "../.." / rel).lexically_normal().string();
}

// The simulator's ground-truth picture (for people; the planner never sees it).
void SavePicture(scn::client::SimControlClient& control, const std::string& path) {
  auto png = control.SimRenderPicture(800, 600);
  if (png.ok()) std::ofstream(path, std::ios::binary) << *png;
}

// One sheet of an episode: the table before, what perception made of it,
// the first grasp candidates with the reach rollouts, the chosen grasp, the
// first placement rollouts, and the table after.
void WriteSheet(const std::string& dir) {
  const std::vector<std::pair<std::string, std::string>> wanted = {
      {"start.png", "the scene"},           {"perception_000.png", "perceived"},
      {"_reach.png", "grasps + rollouts"}, {"_grasp.png", "chosen grasp"},
      {"_place.png", "placement rollouts"}, {"final.png", "the table after"}};
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path().filename());
  std::sort(files.begin(), files.end());
  std::vector<scn::RgbImage> images;
  std::vector<std::string> captions;
  for (const auto& [suffix, caption] : wanted) {
    for (const std::string& f : files) {
      if (f.size() < suffix.size() || f.compare(f.size() - suffix.size(), suffix.size(), suffix))
        continue;
      auto im = scn::ReadPng(dir + "/" + f);
      if (!im.ok()) break;
      images.push_back(*std::move(im));
      captions.push_back(caption);
      break;
    }
  }
  if (!images.empty()) (void)scn::WritePng(dir + "/sheet.png", scn::ContactSheet(images, captions, 3, 400));
}

// Reads the planner's report into `r` (outcome, times, policy calls,
// losses) and the commands it issued into `commands`.
void ReadReport(const std::string& path, EpisodeResult* r,
                std::vector<scn::planner::IssuedCommand>* commands) {
  const absl::StatusOr<std::string> text = scn::ReadFile(path);
  if (!text.ok()) {
    r->outcome = "no report";
    return;
  }
  const absl::StatusOr<scn::planner::EpisodeReport> report =
      scn::planner::ParseEpisodeReportJson(*text);
  if (!report.ok()) {
    r->outcome = absl::StrCat("bad report: ", report.status().message());
    return;
  }
  scn::planner::AddPlannerReport(*report, r);
  *commands = scn::planner::IssuedCommands(*report);
}

absl::Status WriteResults(const scn::planner::RearrangeRun& run, const std::string& markdown_path,
                          const std::string& json_path, const std::string& png_path,
                          const std::string& sweep_png_path,
                          const std::vector<scn::planner::RearrangeRun>& compared) {
  std::ofstream md(markdown_path);
  md << scn::planner::RearrangeMarkdown(run);
  if (!md) return absl::InternalError("cannot write " + markdown_path);
  if (auto st = scn::planner::WriteRearrangeJson(json_path, run); !st.ok()) return st;
  if (scn::planner::HasThresholdSweep(run)) {
    if (auto st = scn::planner::WriteThresholdSweepPng(sweep_png_path, run, compared); !st.ok())
      return st;
  }
  return scn::planner::WriteRearrangePng(png_path, run);
}

// --record-queries: the truth of an episode. The driver serves the objects'
// poses but not their meshes, so the meshes come from the scene the
// driver's Reset generated, made again from the same SceneSpec
// (sim::Workcell::GenerateEpisodeScene, a pure function of it); its poses
// must be the driver's at the start, or labels would be about another
// scene. `end` (the ground truth after the episode) brings the world after
// each gripper command.
absl::StatusOr<scn::benchmarks::EpisodeTruth> EpisodeTruthOf(
    const scn::sim::SceneSpec& spec, const scn::client::SimGroundTruth& start_truth,
    const scn::client::SimGroundTruth& end) {
  absl::StatusOr<scn::Scene> scene = scn::sim::Workcell::GenerateEpisodeScene(spec);
  if (!scene.ok()) return scene.status();
  const size_t n = scene->objects.size();
  if (n != start_truth.objects.size()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the scene made again has ", n, " objects, the driver ", start_truth.objects.size()));
  }
  scn::benchmarks::EpisodeTruth truth;
  truth.table_W = start_truth.table;
  truth.X_WB = start_truth.X_WB;
  for (size_t i = 0; i < n; ++i) {
    const scn::Pose& X_WO = scene->objects[i].X_WO;
    const scn::client::SimObjectTruth& served = start_truth.objects[i];
    if (served.id != static_cast<int>(i) ||
        (X_WO.matrix() - served.X_WO.matrix()).cwiseAbs().maxCoeff() > 1e-5) {
      return absl::FailedPreconditionError(
          absl::StrCat("object ", i, " of the scene made again is not where the driver has it"));
    }
    truth.objects_W.push_back({scene->objects[i].collision, served.X_WO});
  }
  for (const scn::client::SimWorldSnapshot& w : end.history) {
    if (w.objects.size() != n) {
      return absl::FailedPreconditionError("a world snapshot lists another set of objects");
    }
    scn::benchmarks::EpisodeTruth::AfterCommand c;
    c.grasp = w.command == "gripper-grasp";
    for (const scn::client::SimObjectTruth& o : w.objects) {
      c.X_WO.push_back(o.X_WO);
      c.out.push_back(o.on_floor);
    }
    c.held = w.held_id;
    c.X_HO = w.X_HO;
    truth.history.push_back(std::move(c));
  }
  absl::StatusOr<scn::planning::Gripper> gripper = scn::planning::Gripper::Create();
  if (!gripper.ok()) return gripper.status();
  truth.gripper_H = gripper->collision();
  return truth;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scn_bench_rearrange: seeded rearrangement episodes over scn_server, "
               "scn_sim_driver and scn_planner (the paper's Table III benchmark; "
               "--protocol given-grasps for its simulation-only protocol)"};
  int scenes = 10, objects = 10;
  uint64_t seed = 1;
  std::string checkers = "learned,mc-fcl,mc-sdf-scene", variants = "default";
  std::string model = SCN_SHIPPED_MODEL_PATH, objects_dir, out_dir = "rearrange-out";
  std::string json_path, markdown_path, png_path;
  double episode_limit_s = 600, max_object_width = 0.075;
  bool noise = false, pictures = false;
  std::vector<std::string> planner_args, server_args;
  std::string record_dir;
  std::string mcap_dir;
  std::string server_bin = Sibling("server/scn_server"),
              driver_bin = Sibling("sim_driver/scn_sim_driver"),
              planner_bin = Sibling("planner/scn_planner");
  app.add_option("--scenes", scenes, "seeded scenes")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--objects-per-scene", objects, "objects per scene")
      ->capture_default_str()->check(CLI::Range(1, 30));
  app.add_option("--seed", seed, "scene s uses seed + s")->capture_default_str();
  app.add_option("--checkers", checkers, "checkers to compare (served by one scn_server)")
      ->capture_default_str();
  app.add_option("--variants", variants, "MPPI variants: default (the paper's sampler), weighted")
      ->capture_default_str();
  std::string methods_arg;
  app.add_option("--methods", methods_arg,
                 "explicit CHECKER/VARIANT list instead of --checkers x --variants "
                 "(e.g. learned/default,learned/weighted,mc-fcl/default)");
  std::string thresholds;
  app.add_option("--thresholds", thresholds,
                 "run every method at each of these thresholds (e.g. 0.4,0.45,0.5): the "
                 "planner's every check collides above it; a sweep also writes "
                 "OUT/threshold_sweep.png (default: each checker's own)");
  std::string from_json;
  app.add_option("--from-json", from_json,
                 "run nothing: write an earlier run's results (its rearrange.json) again into "
                 "--out, with --compare's sweeps beside its own");
  std::vector<std::string> compare_paths;
  app.add_option("--compare", compare_paths,
                 "an earlier run's rearrange.json (repeat): its sweep joins threshold_sweep.png's "
                 "panels (run it on the same --seed and --scenes)");
  std::vector<std::string> paired_paths, against_paths;
  app.add_option("--paired", paired_paths,
                 "run nothing: pair these runs' episodes (rearrange.json, repeat to pool scene "
                 "sets) with --against's, scene by scene, and print the differences in objects "
                 "placed and contacts with 90% intervals over resampled scenes");
  app.add_option("--against", against_paths,
                 "the reference runs for --paired (rearrange.json, repeat), on the same scenes");
  bool pair_across_methods = false;
  app.add_flag("--pair-across-methods", pair_across_methods,
               "with --paired: pair every method with every other method of --against (one "
               "checker against another; pass one run to both), not only with its own");
  app.add_option("--model", model, "model file for the learned checker")->capture_default_str();
  app.add_option("--objects", objects_dir, "directory of object meshes (default: procedural)");
  app.add_flag("--noise", noise, "noisy depth (the simulator's noise model)");
  app.add_option("--max-object-width", max_object_width,
                 "scenes draw objects narrower than this (m) some way (0: any)")
      ->capture_default_str();
  app.add_option("--episode-time-limit", episode_limit_s, "planner time limit per scene (s)")
      ->capture_default_str();
  app.add_option("--planner-arg", planner_args,
                 "extra scn_planner argument (repeat; e.g. --planner-arg=--rollouts=200)");
  app.add_option("--server-arg", server_args, "extra scn_server argument (repeat)");
  app.add_flag("--pictures", pictures,
               "pictures per episode: the planner's, the table before and after, sheet.png");
  app.add_option("--record-queries", record_dir,
                 "record every episode's collision questions into DIR/<method>/scene-<k> "
                 "(the planner's --record-queries) and label each against the driver's "
                 "ground truth of the world it was asked about (labels.scnq beside them)");
  app.add_option("--record", mcap_dir,
                 "record every episode as MCAP (the planner's --record) into "
                 "DIR/<method>/scene-<k>.mcap, for Foxglove or scn view");
  std::string protocol = "perception";
  app.add_option("--protocol", protocol,
                 "perception (the default: the planner perceives the objects and samples grasps "
                 "on their clouds) or given-grasps (SIMULATION ONLY, the paper's simulation "
                 "protocol: the simulated driver hands the planner each object's mask and "
                 "antipodal grasps on its true mesh; the checker still checks every grasp, "
                 "pre-grasp, reach and placement)")
      ->capture_default_str()
      ->check(CLI::IsMember({"perception", "given-grasps"}));
  app.add_option("--out", out_dir, "folder for logs, per-episode reports and the results")
      ->capture_default_str();
  app.add_option("--json", json_path, "results JSON (default OUT/rearrange.json)");
  app.add_option("--markdown", markdown_path, "results markdown (default OUT/rearrange.md)");
  app.add_option("--png", png_path, "bar chart PNG (default OUT/rearrange.png)");
  app.add_option("--server-bin", server_bin, "scn_server")->capture_default_str();
  app.add_option("--driver-bin", driver_bin, "scn_sim_driver")->capture_default_str();
  app.add_option("--planner-bin", planner_bin, "scn_planner")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (json_path.empty()) json_path = out_dir + "/rearrange.json";
  if (markdown_path.empty()) markdown_path = out_dir + "/rearrange.md";
  if (png_path.empty()) png_path = out_dir + "/rearrange.png";
  const std::string sweep_png_path = out_dir + "/threshold_sweep.png";
  if (!paired_paths.empty() || !against_paths.empty())
    return RunPaired(paired_paths, against_paths, pair_across_methods);

  std::vector<scn::planner::RearrangeMethod> methods;
  if (!methods_arg.empty()) {
    std::vector<std::string> served;
    const std::vector<std::string> method_list = absl::StrSplit(methods_arg, ',', absl::SkipEmpty());
    for (const std::string& m : method_list) {
      const std::vector<std::string> parts = absl::StrSplit(m, '/');
      if (parts.size() != 2 || parts[0].empty()) {
        std::fprintf(stderr, "--methods: '%s' is not CHECKER/VARIANT\n", m.c_str());
        return 2;
      }
      methods.push_back({parts[0], parts[1]});
      if (std::find(served.begin(), served.end(), parts[0]) == served.end())
        served.push_back(parts[0]);
    }
    checkers = absl::StrJoin(served, ",");
  } else {
    const std::vector<std::string> checker_list = absl::StrSplit(checkers, ',', absl::SkipEmpty());
    const std::vector<std::string> variant_list = absl::StrSplit(variants, ',', absl::SkipEmpty());
    for (const std::string& c : checker_list)
      for (const std::string& v : variant_list) methods.push_back({c, v});
  }
  for (const auto& m : methods) {
    if (m.variant != "default" && m.variant != "weighted") {
      std::fprintf(stderr, "unknown MPPI variant '%s' (default, weighted)\n", m.variant.c_str());
      return 2;
    }
  }
  if (methods.empty()) {
    std::fprintf(stderr, "no methods: give --checkers and --variants\n");
    return 2;
  }
  if (auto swept = scn::planner::WithThresholds(methods, thresholds); swept.ok()) {
    methods = *std::move(swept);
  } else {
    std::fprintf(stderr, "%s\n", std::string(swept.status().message()).c_str());
    return 2;
  }
  const bool learned = checkers.find("learned") != std::string::npos;
  std::vector<scn::planner::RearrangeRun> compared;
  for (const std::string& p : compare_paths) {
    auto r = scn::planner::ReadRearrangeJson(p);
    if (!r.ok()) {
      std::fprintf(stderr, "--compare: %s\n", std::string(r.status().message()).c_str());
      return 2;
    }
    compared.push_back(*std::move(r));
  }
  if (!from_json.empty()) {
    auto earlier = scn::planner::ReadRearrangeJson(from_json);
    if (!earlier.ok()) {
      std::fprintf(stderr, "--from-json: %s\n", std::string(earlier.status().message()).c_str());
      return 2;
    }
    fs::create_directories(out_dir);
    if (const absl::Status st =
            WriteResults(*earlier, markdown_path, json_path, png_path, sweep_png_path, compared);
        !st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
      return 1;
    }
    std::printf("%s\nwrote %s, %s, %s\n", scn::planner::RearrangeMarkdown(*earlier).c_str(),
                markdown_path.c_str(), json_path.c_str(), png_path.c_str());
    return 0;
  }
  if (learned && !fs::exists(model)) {
    std::fprintf(stderr, "--model %s: no such file (the learned checker needs it)\n",
                 model.c_str());
    return 2;
  }
  fs::create_directories(out_dir);

  // One service for every checker, one workcell for every episode.
  std::vector<std::string> server_cmd = {server_bin, "--listen", "127.0.0.1:0", "--metrics-listen",
                                         "", "--port-file", out_dir + "/server.port", "--checkers",
                                         checkers, "--no-log-requests"};
  if (learned) server_cmd.insert(server_cmd.end(), {"--model", model});
  server_cmd.insert(server_cmd.end(), server_args.begin(), server_args.end());
  auto server = ChildProcess::Start(server_cmd, out_dir + "/server.log", out_dir + "/server.port");
  if (!server.ok()) {
    std::fprintf(stderr, "scn_server: %s\n", server.status().ToString().c_str());
    return 1;
  }
  std::vector<std::string> driver_cmd = {driver_bin, "--listen", "127.0.0.1:0", "--port-file",
                                         out_dir + "/driver.port", "--real-time-factor", "0",
                                         "--seed", std::to_string(seed), "--num-objects",
                                         std::to_string(objects), "--max-object-width",
                                         std::to_string(max_object_width)};
  if (!objects_dir.empty()) driver_cmd.insert(driver_cmd.end(), {"--objects", objects_dir});
  auto driver = ChildProcess::Start(driver_cmd, out_dir + "/driver.log", out_dir + "/driver.port");
  if (!driver.ok()) {
    std::fprintf(stderr, "scn_sim_driver: %s\n", driver.status().ToString().c_str());
    return 1;
  }
  scn::client::SimControlClientOptions driver_options;
  driver_options.target = (*driver)->target();
  auto control = scn::client::SimControlClient::Connect(driver_options);
  if (!control.ok()) {
    std::fprintf(stderr, "driver: %s\n", control.status().ToString().c_str());
    return 1;
  }

  scn::planner::RearrangeRun run;
  run.scenes = 0;  // completed so far
  run.objects_per_scene = objects;
  run.seed = seed;
  run.protocol = protocol;
  run.model = learned ? model : "";
  run.planner_args = planner_args;
  scn::ProgressBar bar(static_cast<int64_t>(methods.size()) * scenes, "episodes");
  for (const auto& method : methods) run.methods.push_back({method, {}});
  // Scenes outside, methods inside: every method sees a scene under about
  // the same machine load, and the results written after each scene compare
  // all methods on the same scenes if the run is stopped early.
  for (int s = 0; s < scenes; ++s) {
    for (scn::planner::MethodSummary& summary : run.methods) {
      const scn::planner::RearrangeMethod& method = summary.method;
      EpisodeResult r;
      r.scene = s;
      scn::client::SimSceneRequest scene;
      scene.scene = objects_dir.empty() ? "procedural" : "user";
      scene.seed = seed + s;
      scene.num_objects = objects;
      scene.max_object_width = max_object_width;
      auto placed = (*control)->SimReset(scene);
      if (!placed.ok()) {
        std::fprintf(stderr, "\nReset scene %d: %s\n", s, placed.status().ToString().c_str());
        return 1;
      }
      r.objects = *placed;
      const std::string method_dir =
          absl::StrCat(method.checker, "-", method.variant,
                       method.threshold > 0 ? absl::StrCat("-t", method.threshold) : std::string());
      const std::string dir = absl::StrCat(out_dir, "/", method_dir, "/scene-", s);
      const std::string record =
          record_dir.empty() ? "" : absl::StrCat(record_dir, "/", method_dir, "/scene-", s);
      absl::StatusOr<scn::client::SimGroundTruth> start_truth =
          absl::FailedPreconditionError("not recorded");
      if (!record.empty()) start_truth = (*control)->SimGetGroundTruth();
      fs::create_directories(dir);
      std::vector<std::string> cmd = {planner_bin,        "--service",
                                      (*server)->target(), "--driver",
                                      (*driver)->target(), "--checker",
                                      method.checker,      "--targets",
                                      "0",                 "--seed",
                                      std::to_string(seed + s), "--time-limit",
                                      std::to_string(episode_limit_s), "--out",
                                      dir};
      // A loaded 2-core machine can take seconds for one 80,000-configuration
      // call of a slow checker: a generous deadline keeps the comparison about
      // the checkers (an explicit --planner-arg=--rpc-deadline-ms overrides).
      cmd.push_back("--rpc-deadline-ms=60000");
      if (method.variant == "weighted") cmd.push_back("--weighted");
      if (method.threshold > 0) cmd.push_back(absl::StrCat("--threshold=", method.threshold));
      if (noise) cmd.push_back("--sim-depth-noise");
      if (!pictures) cmd.push_back("--no-pictures");
      if (!record.empty()) cmd.push_back("--record-queries=" + record);
      if (protocol != "perception") cmd.push_back("--protocol=" + protocol);
      if (!mcap_dir.empty()) {
        fs::create_directories(absl::StrCat(mcap_dir, "/", method_dir));
        cmd.push_back(absl::StrCat("--record=", mcap_dir, "/", method_dir, "/scene-", s, ".mcap"));
      }
      cmd.insert(cmd.end(), planner_args.begin(), planner_args.end());
      if (pictures) SavePicture(**control, dir + "/start.png");
      auto planner = ChildProcess::Start(cmd, dir + "/planner.log");
      if (!planner.ok()) {
        std::fprintf(stderr, "\nscn_planner: %s\n", planner.status().ToString().c_str());
        return 1;
      }
      auto code = (*planner)->Wait(
          std::chrono::milliseconds(static_cast<int64_t>(1000 * (episode_limit_s + 60))));
      if (!code.ok()) {
        (*planner)->Terminate();
        r.planner_exit = -1;
      } else {
        r.planner_exit = *code;
      }
      std::vector<scn::planner::IssuedCommand> commands;
      ReadReport(dir + "/report.json", &r, &commands);
      if (pictures) {
        SavePicture(**control, dir + "/final.png");
        WriteSheet(dir);
      }
      auto metrics = (*control)->SimGetMetrics();
      if (!metrics.ok()) {
        std::fprintf(stderr, "\nmetrics: %s\n", metrics.status().ToString().c_str());
        return 1;
      }
      r.grasps_attempted = metrics->grasps_attempted;
      r.grasps_succeeded = metrics->grasps_succeeded;
      r.placements_attempted = metrics->placements_attempted;
      r.placements_succeeded = metrics->placements_succeeded;
      r.placements_in_zone = metrics->placements_in_zone;
      r.drops = metrics->drops;
      r.toppled = metrics->toppled;
      for (const auto& c : metrics->collisions) {
        ++r.collisions[c.type];
        const std::string purpose = scn::planner::PurposeAt(commands, c.time_s);
        r.collision_list.push_back(absl::StrFormat(
            "%s %s%s%s object %d depth %.1f mm at %.2f s during %s", c.type, c.link,
            c.other_link.empty() ? "" : "/", c.other_link, c.object_id, 1000 * c.depth_m,
            c.time_s, purpose));
        ++r.contacts_by_purpose[purpose];
        if (c.depth_m > 0.01) ++r.deep_contacts_by_purpose[purpose];
        r.max_depth_m[c.type] = std::max(r.max_depth_m[c.type], c.depth_m);
        if ((c.type == "ROBOT_OBJECT" || c.type == "ROBOT_TABLE") && c.depth_m > 0.01)
          ++r.robot_scene_deeper_than_1cm;
      }
      if (!record.empty()) {
        scn::sim::SceneSpec spec;
        spec.seed = scene.seed;
        spec.num_objects = scene.num_objects;
        spec.max_footprint_width = scene.max_object_width;
        spec.objects_dir = objects_dir;
        absl::StatusOr<scn::benchmarks::EpisodeLabelStats> labelled =
            absl::UnknownError("unset");
        absl::StatusOr<scn::client::SimGroundTruth> end_truth = (*control)->SimGetGroundTruth();
        if (!start_truth.ok()) {
          labelled = start_truth.status();
        } else if (!end_truth.ok()) {
          labelled = end_truth.status();
        } else if (auto truth = EpisodeTruthOf(spec, *start_truth, *end_truth); !truth.ok()) {
          labelled = truth.status();
        } else {
          labelled = scn::benchmarks::LabelEpisodeRecording(
              record, *truth, scn::panda::LinkCollisionModel::BuiltIn());
        }
        if (!labelled.ok()) {
          std::fprintf(stderr, "\n%s: no labels: %s\n", record.c_str(),
                       labelled.status().ToString().c_str());
        } else {
          std::ofstream(record + "/label_stats.json")
              << absl::StrFormat("{\"questions\": %d, \"skipped\": %d, \"late\": %d, "
                                 "\"items\": %d, \"collisions\": %d, \"worlds\": %d, "
                                 "\"history_mismatch\": %s}\n",
                                 labelled->questions, labelled->skipped, labelled->late,
                                 labelled->items, labelled->collisions, labelled->segments,
                                 labelled->history_mismatch ? "true" : "false");
        }
      }
      summary.episodes.push_back(r);
      bar.SetSuffix(absl::StrCat(method.Name(), " scene ", s, ": ", r.grasps_succeeded,
                                 " grasped, ", r.placements_succeeded, " placed of ", r.objects));
      bar.Advance();
    }
    run.scenes = s + 1;
    if (const absl::Status st =
            WriteResults(run, markdown_path, json_path, png_path, sweep_png_path, compared);
        !st.ok()) {
      std::fprintf(stderr, "\n%s\n", st.ToString().c_str());
      return 1;
    }
  }
  bar.Finish();
  std::printf("%s\nwrote %s, %s, %s\n", scn::planner::RearrangeMarkdown(run).c_str(),
              markdown_path.c_str(), json_path.c_str(), png_path.c_str());
  return 0;
}
