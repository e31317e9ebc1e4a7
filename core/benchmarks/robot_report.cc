// The robot benchmark's markdown, JSON and PR-curve plot.
#include <cmath>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/benchmarks/robot_benchmark.h"
#include "core/common/plot.h"
#include "core/model/metrics.h"

namespace scn::benchmarks {
namespace {

std::string FormatUs(double us) {
  return us >= 1000 ? absl::StrFormat("%.2f ms", us / 1000) : absl::StrFormat("%.2f us", us);
}

std::string Percent(double x) { return absl::StrFormat("%.1f%%", 100 * x); }

std::string Ap(double ap) { return std::isnan(ap) ? "n/a" : absl::StrFormat("%.3f", ap); }

double Fraction(int64_t a, int64_t b) { return b > 0 ? static_cast<double>(a) / b : 0.0; }

double YawDeg(const Pose& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0)) * 180.0 / M_PI;
}

std::string BasePose(const Pose& X_MB) {
  const Vec3 t = X_MB.translation();
  return absl::StrFormat("(%.3f, %.3f, %.3f) m, yaw %.1f deg", t.x(), t.y(), t.z(), YawDeg(X_MB));
}

std::string ThresholdText(const RobotMethodResult& m) {
  return absl::StrFormat("%.2f (%s)", m.threshold,
                         m.threshold_is_default ? "checker default" : "robot-link threshold");
}

nlohmann::json MetricsJson(const RobotMetrics& m) {
  auto num = [](double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x); };
  return {{"count", m.count},         {"positives", m.positives},
          {"tp", m.tp},               {"fp", m.fp},
          {"tn", m.tn},               {"fn", m.fn},
          {"accuracy", m.accuracy},   {"precision", m.precision},
          {"recall", m.recall},       {"average_precision", num(m.average_precision)},
          {"false_free_rate", m.false_free_rate}};
}

// A method's PR curve (thinned to ~2,000 points, all a PNG can show), or its
// one operating point for 0 / 1 answers.
PlotSeries PrSeries(const std::string& name, bool probabilistic, const std::vector<float>& scores,
                    const std::vector<uint8_t>& labels, const RobotMetrics& at_threshold) {
  PlotSeries s;
  if (!probabilistic) {
    s.name = absl::StrFormat("%s (P %.3f, R %.3f)", name, at_threshold.precision,
                             at_threshold.recall);
    s.x.push_back(at_threshold.recall);
    s.y.push_back(at_threshold.precision);
    s.markers = true;
    return s;
  }
  s.name = absl::StrFormat("%s (AP %s)", name, Ap(at_threshold.average_precision));
  const std::vector<PrPoint> pr =
      PrecisionRecallCurve(scores.data(), labels.data(), static_cast<int64_t>(labels.size()));
  const size_t step = std::max<size_t>(1, pr.size() / 2000);
  for (size_t i = 0; i < pr.size(); i += step) {
    s.x.push_back(pr[i].recall);
    s.y.push_back(pr[i].precision);
  }
  if (!pr.empty()) {
    s.x.push_back(pr.back().recall);
    s.y.push_back(pr.back().precision);
  }
  return s;
}

}  // namespace

std::string RobotBenchmarkMarkdown(const RobotBenchmarkResult& r) {
  std::string md = absl::StrFormat(
      "%d scenes, %d configurations (%s colliding), base X_MB %s, link model %s; ground "
      "truth: FCL of the link meshes and the held object against the table and the true "
      "object meshes.\n\n",
      r.scenes, r.configs, Percent(Fraction(r.colliding_configs, r.configs)),
      BasePose(r.options.sampler.X_MB), r.link_model);
  md += absl::StrFormat(
      "%d links scored (inside every checker's volume; %s colliding). %d links lie outside the "
      "volume, %d of them colliding (centroid below the volume %d, above it %d, beside it %d); "
      "%d colliding configurations (%s of them) have no colliding link inside the volume: a "
      "checker calls them colliding only through a false alarm on another link.\n\n",
      r.links, Percent(Fraction(r.colliding_links, r.links)), r.links_out_of_volume,
      r.colliding_links_out_of_volume, r.colliding_below_volume, r.colliding_above_volume,
      r.colliding_beside_volume, r.unseen_colliding_configs,
      Percent(Fraction(r.unseen_colliding_configs, r.colliding_configs)));

  md += "Configuration level (a configuration collides when any link or the held object does):\n\n";
  md += "| method | threshold | accuracy | precision | recall | AP | colliding called free | "
        "time / config | time / link | encode / scene |\n";
  md += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const RobotMethodResult& m : r.methods)
    md += absl::StrFormat("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.1f ms |\n", m.name,
                          ThresholdText(m), Percent(m.configs.accuracy),
                          Percent(m.configs.precision), Percent(m.configs.recall),
                          Ap(m.configs.average_precision), Percent(m.configs.false_free_rate),
                          FormatUs(m.us_per_config), FormatUs(m.us_per_link),
                          m.encode_ms_per_scene);

  md += "\nLink level (links and held objects inside every checker's volume):\n\n";
  md += "| method | accuracy | precision | recall | AP | colliding called free |\n";
  md += "| --- | --- | --- | --- | --- | --- |\n";
  for (const RobotMethodResult& m : r.methods)
    md += absl::StrFormat("| %s | %s | %s | %s | %s | %s |\n", m.name, Percent(m.links.accuracy),
                          Percent(m.links.precision), Percent(m.links.recall),
                          Ap(m.links.average_precision), Percent(m.links.false_free_rate));

  md += "\nConfiguration level by subset (accuracy / colliding called free):\n\n| method |";
  for (int s = 0; s < kNumRobotSubsets; ++s)
    md += absl::StrFormat(" %s (%d, %s colliding) |", RobotSubsetName(s), r.subset_configs[s],
                          Percent(Fraction(r.subset_colliding[s], r.subset_configs[s])));
  md += "\n| --- |";
  for (int s = 0; s < kNumRobotSubsets; ++s) md += " --- |";
  md += "\n";
  for (const RobotMethodResult& m : r.methods) {
    md += absl::StrCat("| ", m.name, " |");
    for (int s = 0; s < kNumRobotSubsets; ++s)
      md += absl::StrFormat(" %s / %s |", Percent(m.subsets[s].accuracy),
                            Percent(m.subsets[s].false_free_rate));
    md += "\n";
  }

  // Every other sweep point (0.10, 0.20, ..., 0.90) keeps the table narrow.
  md += "\nConfiguration level against threshold (accuracy / colliding called free):\n\n";
  md += "| method |";
  for (int t = 1; t < 10; ++t) md += absl::StrFormat(" %.1f |", 0.1 * t);
  md += " best accuracy |\n| --- |";
  for (int t = 1; t < 10; ++t) md += " --- |";
  md += " --- |\n";
  for (const RobotMethodResult& m : r.methods) {
    if (m.sweep.empty()) continue;
    md += absl::StrCat("| ", m.name, " |");
    size_t best = 0;
    for (size_t i = 0; i < m.sweep.size(); ++i) {
      if (m.sweep[i].accuracy > m.sweep[best].accuracy) best = i;
      if (i % 2 == 1)
        md += absl::StrFormat(" %s / %s |", Percent(m.sweep[i].accuracy),
                              Percent(m.sweep[i].false_free_rate));
    }
    md += absl::StrFormat(" %s at %.2f |\n", Percent(m.sweep[best].accuracy),
                          m.sweep_thresholds[best]);
  }
  return md;
}

std::string RobotBenchmarkJson(const RobotBenchmarkResult& r) {
  const RobotBenchmarkOptions& o = r.options;
  const Vec3 t = o.sampler.X_MB.translation();
  nlohmann::json j;
  j["options"] = {{"scenes", o.scenes},
                  {"ik_configs_per_scene", o.ik_configs},
                  {"random_configs_per_scene", o.random_configs},
                  {"held_fraction", o.held_fraction},
                  {"seed", o.seed},
                  {"base_xyz", {t.x(), t.y(), t.z()}},
                  {"base_yaw_deg", YawDeg(o.sampler.X_MB)},
                  {"joint_noise", o.sampler.joint_noise},
                  {"max_tilt_deg", o.sampler.max_tilt_deg},
                  {"points_per_link", o.points_per_link},
                  {"held_object_points", o.held_object_points},
                  {"scene_points", o.render.scene_points},
                  {"depth_noise", o.render.depth_noise},
                  {"link_model", r.link_model}};
  j["scenes"] = r.scenes;
  j["configs"] = r.configs;
  j["colliding_configs"] = r.colliding_configs;
  for (int s = 0; s < kNumRobotSubsets; ++s)
    j["subsets"][RobotSubsetName(s)] = {{"configs", r.subset_configs[s]},
                                        {"colliding", r.subset_colliding[s]}};
  j["links"] = r.links;
  j["colliding_links"] = r.colliding_links;
  j["links_out_of_volume"] = r.links_out_of_volume;
  j["colliding_links_out_of_volume"] = r.colliding_links_out_of_volume;
  j["colliding_links_out_of_volume_by_region"] = {{"below", r.colliding_below_volume},
                                                   {"above", r.colliding_above_volume},
                                                   {"beside", r.colliding_beside_volume}};
  j["unseen_colliding_configs"] = r.unseen_colliding_configs;
  j["seconds_labelling"] = r.seconds_labelling;
  j["methods"] = nlohmann::json::array();
  for (const RobotMethodResult& m : r.methods) {
    nlohmann::json e{{"name", m.name},
                     {"checker", m.checker},
                     {"threshold", m.threshold},
                     {"threshold_is_default", m.threshold_is_default},
                     {"probabilistic", m.probabilistic},
                     {"configs", MetricsJson(m.configs)},
                     {"links", MetricsJson(m.links)},
                     {"encode_ms_per_scene", m.encode_ms_per_scene},
                     {"us_per_config", m.us_per_config},
                     {"us_per_link", m.us_per_link}};
    for (int s = 0; s < kNumRobotSubsets; ++s)
      e["subsets"][RobotSubsetName(s)] = MetricsJson(m.subsets[s]);
    e["threshold_sweep"] = nlohmann::json::array();
    for (size_t i = 0; i < m.sweep.size(); ++i) {
      nlohmann::json point = MetricsJson(m.sweep[i]);
      point["threshold"] = m.sweep_thresholds[i];
      e["threshold_sweep"].push_back(point);
    }
    j["methods"].push_back(e);
  }
  return j.dump(2) + "\n";
}

absl::Status WriteRobotBenchmarkPlot(const RobotBenchmarkResult& r, const std::string& path) {
  std::vector<PlotSeries> configs, links;
  for (const RobotMethodResult& m : r.methods) {
    configs.push_back(
        PrSeries(m.name, m.probabilistic, m.config_probabilities, r.config_labels, m.configs));
    links.push_back(PrSeries(m.name, m.probabilistic, m.link_probabilities, r.link_labels, m.links));
  }
  PlotOptions o;
  o.x_label = "recall";
  o.y_label = "precision";
  o.x_min = 0;
  o.x_max = 1;
  o.y_min = 0;
  o.y_max = 1.01;
  o.legend_position = LegendPosition::kBottomLeft;
  RgbImage image(2 * o.width, o.height);
  o.title = absl::StrFormat("Robot benchmark: %d configurations (%s colliding)", r.configs,
                            Percent(Fraction(r.colliding_configs, r.configs)));
  DrawLinePlot(configs, o, &image, 0, 0);
  o.title = absl::StrFormat("Links in volume: %d (%s colliding)", r.links,
                            Percent(Fraction(r.colliding_links, r.links)));
  DrawLinePlot(links, o, &image, o.width, 0);
  return WritePng(path, image);
}

}  // namespace scn::benchmarks
