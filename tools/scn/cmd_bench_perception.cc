// bench-perception: time per 640 x 480 frame of the perception pipeline
// (core/perception/perceive.h) on seeded rendered workcell frames, with the
// median of every stage; optionally the labelled picture of the first frame.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/common/file_io.h"
#include "core/common/progress.h"
#include "core/perception/label_image.h"
#include "core/perception/perceive.h"
#include "core/perception/tabletop_frame.h"
#include "tools/scn/commands.h"

namespace scn::tools {
namespace {

struct BenchPerceptionArgs {
  int frames = 5;
  int repeats = 5;
  uint64_t seed = 1;
  int objects = 5;
  bool noise = false;
  bool mesh_links = false;
  std::string links_dir = "../shared/assets/franka_panda";
  std::string png, json;
  perception::PerceptionOptions options;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

int Run(const BenchPerceptionArgs& a) {
  absl::StatusOr<std::shared_ptr<ObjectSource>> source = ObjectSource::Create({});
  if (!source.ok()) return Fail(source.status());
  absl::StatusOr<panda::LinkCollisionModel> links = panda::LinkCollisionModel::BuiltIn();
  if (a.mesh_links) links = panda::LinkCollisionModel::LoadMeshDirectory(a.links_dir);
  if (!links.ok()) return Fail(links.status());

  perception::PerceptionOptions options = a.options;
  if (a.noise) {  // about 3 sigma of the default noise at 1.7 m
    options.table.distance_threshold_m = std::max(options.table.distance_threshold_m, 0.02);
    options.clusters.min_points = std::max(options.clusters.min_points, 150);
  }
  const char* names[] = {"depth->cloud", "robot removal", "workspace crop", "table RANSAC",
                         "clustering",   "target+normals", "total"};
  std::vector<std::vector<double>> ms(7);
  std::vector<std::vector<double>> cpu(7);
  int frames_matched = 0;  // one cluster per object (the frame's ground-truth count)
  double points = 0, robot = 0, table = 0, objects = 0, clusters = 0, target = 0;
  ProgressBar bar(int64_t(a.frames) * a.repeats, "perception");
  for (int f = 0; f < a.frames; ++f) {
    perception::TabletopFrameOptions fo;
    fo.seed = a.seed + uint64_t(f);
    fo.num_objects = a.objects;
    if (a.noise) fo.noise = DepthNoiseOptions();
    absl::StatusOr<perception::TabletopFrame> frame =
        perception::RenderTabletopFrame(**source, *links, fo);
    if (!frame.ok()) return Fail(frame.status());
    for (int r = 0; r < a.repeats; ++r) {
      absl::StatusOr<perception::PerceptionResult> res =
          perception::Perceive(frame->frame, *links, options);
      if (!res.ok()) return Fail(res.status());
      for (auto [t, out] : {std::pair{&res->times, &ms}, std::pair{&res->cpu_times, &cpu}}) {
        const double row[] = {t->cloud_ms,   t->robot_ms,  t->crop_ms, t->table_ms,
                              t->cluster_ms, t->target_ms, t->total_ms};
        for (int s = 0; s < 7; ++s) (*out)[s].push_back(row[s]);
      }
      if (r == 0) {
        points += double(res->num_points) / a.frames;
        robot += double(res->num_robot_points) / a.frames;
        table += double(res->num_table_points) / a.frames;
        objects += double(res->num_object_points) / a.frames;
        clusters += double(res->clusters.size()) / a.frames;
        target += double(res->target.object_cloud_B.rows()) / a.frames;
        frames_matched += res->clusters.size() == frame->objects.size() ? 1 : 0;
      }
      if (f == 0 && r == 0 && !a.png.empty()) {
        absl::StatusOr<RgbImage> image = perception::DrawPixelLabels(
            res->pixel_label, fo.intrinsics.width, fo.intrinsics.height);
        if (!image.ok()) return Fail(image.status());
        if (absl::Status st = WritePng(a.png, *image); !st.ok()) return Fail(st);
      }
      bar.Advance();
    }
  }
  bar.Finish();

  std::printf("perception per 640 x 480 frame: %d frames x %d repeats, %s, %s links\n", a.frames,
              a.repeats, a.noise ? "depth noise" : "noise-free", a.mesh_links ? "mesh" : "built-in");
  std::printf("mean per frame: %.0f points, %.0f robot points removed, %.0f table points, "
              "%.0f object points, %.1f clusters, %.0f target points\n",
              points, robot, table, objects, clusters, target);
  std::printf("frames with one cluster per object: %d of %d\n", frames_matched, a.frames);
  // Wall clock, and the CPU time of the thread that runs every stage (the
  // cost apart from waiting for a core on a loaded machine).
  std::printf("%-16s %14s %14s\n", "stage", "median wall ms", "median CPU ms");
  nlohmann::json stages = nlohmann::json::object(), stages_cpu = nlohmann::json::object();
  for (int s = 0; s < 7; ++s) {
    const double m = Median(ms[s]), c = Median(cpu[s]);
    std::printf("%-16s %14.2f %14.2f\n", names[s], m, c);
    stages[names[s]] = m;
    stages_cpu[names[s]] = c;
  }
  if (!a.json.empty()) {
    nlohmann::json j = {{"frames", a.frames},         {"repeats", a.repeats},
                        {"noise", a.noise},           {"mesh_links", a.mesh_links},
                        {"median_ms", stages},        {"mean_points", points},
                        {"mean_robot_points", robot}, {"mean_clusters", clusters},
                        {"frames_matched", frames_matched}, {"median_cpu_ms", stages_cpu}};
    if (auto st = WriteFile(a.json, j.dump(2) + "\n"); !st.ok()) return Fail(st);
  }
  return kExitOk;
}

}  // namespace

void RegisterBenchPerceptionCommand(CLI::App& app) {
  auto a = std::make_shared<BenchPerceptionArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench-perception",
      "perception time per 640 x 480 frame (median per stage) on rendered workcell frames");
  cmd->add_option("--frames", a->frames, "distinct seeded frames")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--repeats", a->repeats, "runs per frame")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the first frame")->capture_default_str();
  cmd->add_option("--num-objects,--objects", a->objects,
                  "objects per frame (1-12; --objects: the old spelling, a folder in every "
                  "other tool)")
      ->capture_default_str();
  cmd->add_flag("--noise", a->noise, "add the project's default depth noise");
  cmd->add_flag("--mesh-links", a->mesh_links, "render and remove the link meshes of --links-dir");
  cmd->add_option("--links-dir", a->links_dir, "franka_description-style collision meshes")
      ->capture_default_str();
  perception::PerceptionOptions& o = a->options;
  cmd->add_option("--robot-margin", o.robot.margin_m, "robot removal margin, m")
      ->capture_default_str();
  cmd->add_option("--table-threshold", o.table.distance_threshold_m,
                  "RANSAC inlier band, m (at least 0.02 with --noise)")
      ->capture_default_str();
  cmd->add_option("--table-fit-points", o.table.max_fit_points,
                  "points RANSAC fits the table on (0: all)")
      ->capture_default_str();
  cmd->add_option("--cluster-tolerance", o.clusters.tolerance_m, "cluster neighbour distance, m")
      ->capture_default_str();
  cmd->add_option("--min-cluster", o.clusters.min_points,
                  "smallest cluster, points (at least 150 with --noise)")
      ->capture_default_str();
  cmd->add_option("--png", a->png, "write the first frame's labelled pixels as PNG");
  cmd->add_option("--json", a->json, "write the medians as JSON");
  cmd->callback([a]() { std::exit(Run(*a)); });
}

}  // namespace scn::tools
