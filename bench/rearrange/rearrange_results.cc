#include "bench/rearrange/rearrange_results.h"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/common/bar_chart.h"
#include "core/common/plot.h"
#include "nlohmann/json.hpp"

namespace scn::planner {
namespace {

constexpr const char* kCollisionTypes[] = {"ROBOT_OBJECT", "ROBOT_TABLE", "SELF", "HELD_OBJECT",
                                           "HELD_TABLE"};

int RobotSceneContacts(const MethodSummary& m) {
  int n = 0;
  for (const EpisodeResult& e : m.episodes) n += e.RobotSceneContacts();
  return n;
}

// The threshold sweeps: the checker/variant groups that ran at two
// thresholds or more, in first-seen order, each with its methods' indices
// sorted by threshold.
std::vector<std::vector<size_t>> Sweeps(const RearrangeRun& run) {
  std::vector<std::string> names;
  std::vector<std::vector<size_t>> groups;
  for (size_t i = 0; i < run.methods.size(); ++i) {
    const std::string g = run.methods[i].method.Group();
    const auto it = std::find(names.begin(), names.end(), g);
    if (it == names.end()) {
      names.push_back(g);
      groups.push_back({i});
    } else {
      groups[it - names.begin()].push_back(i);
    }
  }
  std::vector<std::vector<size_t>> sweeps;
  for (auto& g : groups) {
    if (g.size() < 2) continue;
    std::stable_sort(g.begin(), g.end(), [&](size_t a, size_t b) {
      return run.methods[a].method.threshold < run.methods[b].method.threshold;
    });
    sweeps.push_back(std::move(g));
  }
  return sweeps;
}

}  // namespace

int EpisodeResult::RobotSceneContacts() const {
  int n = 0;
  for (const char* type : {"ROBOT_OBJECT", "ROBOT_TABLE"}) {
    const auto it = collisions.find(type);
    if (it != collisions.end()) n += it->second;
  }
  return n;
}

std::string RearrangeMethod::Name() const {
  std::string name = checker + "/" + variant;
  if (threshold > 0) absl::StrAppend(&name, "@", threshold);
  return name;
}

absl::StatusOr<std::vector<RearrangeMethod>> WithThresholds(
    const std::vector<RearrangeMethod>& methods, const std::string& thresholds) {
  std::vector<double> values;
  for (absl::string_view t : absl::StrSplit(thresholds, ',', absl::SkipWhitespace())) {
    double v = 0;
    if (!absl::SimpleAtod(t, &v) || !(v > 0 && v < 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--thresholds: '", t, "' is not a probability in (0, 1)"));
    }
    if (std::find(values.begin(), values.end(), v) != values.end()) {
      return absl::InvalidArgumentError(absl::StrCat("--thresholds: ", t, " is given twice"));
    }
    values.push_back(v);
  }
  if (values.empty()) return methods;
  std::vector<RearrangeMethod> out;
  for (const RearrangeMethod& m : methods) {
    for (double v : values) {
      RearrangeMethod with = m;
      with.threshold = v;
      out.push_back(with);
    }
  }
  return out;
}

int MethodSummary::Sum(int EpisodeResult::*field) const {
  int s = 0;
  for (const auto& e : episodes) s += e.*field;
  return s;
}

double MethodSummary::Sum(double EpisodeResult::*field) const {
  double s = 0;
  for (const auto& e : episodes) s += e.*field;
  return s;
}

int MethodSummary::Collisions(const std::string& type) const {
  int s = 0;
  for (const auto& e : episodes) {
    const auto it = e.collisions.find(type);
    if (it != e.collisions.end()) s += it->second;
  }
  return s;
}

double MethodSummary::MaxDepth(const std::string& type) const {
  double m = 0;
  for (const auto& e : episodes) {
    const auto it = e.max_depth_m.find(type);
    if (it != e.max_depth_m.end()) m = std::max(m, it->second);
  }
  return m;
}

double MethodSummary::MedianMppiCall() const {
  std::vector<double> v;
  for (const auto& e : episodes)
    if (e.mppi_call_median_s > 0) v.push_back(e.mppi_call_median_s);
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void AddPlannerReport(const EpisodeReport& report, EpisodeResult* r) {
  r->outcome = report.outcome;
  r->wall_s = report.wall_s;
  r->perception_s = report.perception_s;
  r->policy_calls = static_cast<int>(report.policy_calls.size());
  for (const PolicyCallRecord& c : report.policy_calls) r->planning_s += c.seconds;
  r->checker_s = report.checker_seconds;
  r->mppi_call_median_s = report.MppiCalls().median;
  using planning::TransitionCause;
  r->no_grasp_found = report.CountTransitions(TransitionCause::kNoGraspFound);
  // A miss that used the last attempt, and ones retried: every grasp that
  // did not hold counts.
  r->grasp_missed = report.CountTransitions(TransitionCause::kGraspMissed);
  r->no_placement_found = report.CountTransitions(TransitionCause::kNoPlacementFound);
  // Toward a pre-grasp (the object left) or a placement (released there).
  r->no_progress = report.CountTransitions(TransitionCause::kNoProgress);
}

std::vector<IssuedCommand> IssuedCommands(const EpisodeReport& report) {
  std::vector<IssuedCommand> commands;
  for (const PolicyCallRecord& c : report.policy_calls)
    if (c.command != "none" && c.command != "done") commands.push_back({c.robot_time_s, c.purpose});
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.robot_time_s < b.robot_time_s; });
  return commands;
}

std::string PurposeAt(const std::vector<IssuedCommand>& commands, double t) {
  const auto after = std::upper_bound(
      commands.begin(), commands.end(), t,
      [](double time, const IssuedCommand& c) { return time < c.robot_time_s; });
  if (after == commands.begin()) return "before the first command";
  const std::string& p = std::prev(after)->purpose;
  return p.empty() ? "unnamed" : p;
}

std::map<std::string, int> MethodSummary::ContactsByPurpose(bool deep) const {
  std::map<std::string, int> sum;
  for (const auto& e : episodes)
    for (const auto& [purpose, n] : deep ? e.deep_contacts_by_purpose : e.contacts_by_purpose)
      sum[purpose] += n;
  return sum;
}

absl::Status WriteRearrangeJson(const std::string& path, const RearrangeRun& run) {
  nlohmann::json j;
  j["scenes"] = run.scenes;
  j["objects_per_scene"] = run.objects_per_scene;
  j["seed"] = run.seed;
  j["protocol"] = run.protocol;
  j["model"] = run.model;
  j["planner_args"] = run.planner_args;
  for (const MethodSummary& m : run.methods) {
    nlohmann::json jm;
    jm["checker"] = m.method.checker;
    jm["variant"] = m.method.variant;
    jm["threshold"] = m.method.threshold;  // 0: the checker's own
    for (const EpisodeResult& e : m.episodes) {
      jm["episodes"].push_back({
          {"scene", e.scene},
          {"objects", e.objects},
          {"planner_exit", e.planner_exit},
          {"outcome", e.outcome},
          {"grasps_attempted", e.grasps_attempted},
          {"grasps_succeeded", e.grasps_succeeded},
          {"placements_attempted", e.placements_attempted},
          {"placements_succeeded", e.placements_succeeded},
          {"placements_in_zone", e.placements_in_zone},
          {"drops", e.drops},
          {"toppled", e.toppled},
          {"collisions", e.collisions},
          {"max_depth_m", e.max_depth_m},
          {"robot_scene_deeper_than_1cm", e.robot_scene_deeper_than_1cm},
          {"collision_list", e.collision_list},
          {"contacts_by_purpose", e.contacts_by_purpose},
          {"deep_contacts_by_purpose", e.deep_contacts_by_purpose},
          {"wall_s", e.wall_s},
          {"planning_s", e.planning_s},
          {"checker_s", e.checker_s},
          {"perception_s", e.perception_s},
          {"policy_calls", e.policy_calls},
          {"mppi_call_median_s", e.mppi_call_median_s},
          {"lost", {{"no_grasp_found", e.no_grasp_found},
                    {"grasp_missed", e.grasp_missed},
                    {"no_placement_found", e.no_placement_found},
                    {"no_progress", e.no_progress}}},
      });
    }
    j["methods"].push_back(jm);
  }
  std::ofstream out(path);
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  out << j.dump(2) << "\n";
  return out ? absl::OkStatus() : absl::InternalError(absl::StrCat("cannot write ", path));
}

absl::StatusOr<RearrangeRun> ReadRearrangeJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  RearrangeRun run;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    run.scenes = j.at("scenes").get<int>();
    run.objects_per_scene = j.at("objects_per_scene").get<int>();
    run.seed = j.at("seed").get<uint64_t>();
    run.protocol = j.value("protocol", "perception");  // runs before the field were
    run.model = j.value("model", "");
    run.planner_args = j.value("planner_args", std::vector<std::string>{});
    for (const auto& jm : j.at("methods")) {
      MethodSummary m;
      m.method.checker = jm.at("checker").get<std::string>();
      m.method.variant = jm.at("variant").get<std::string>();
      m.method.threshold = jm.value("threshold", 0.0);  // runs before sweeps have none
      for (const auto& je : jm.value("episodes", nlohmann::json::array())) {
        EpisodeResult e;
        e.scene = je.at("scene").get<int>();
        e.objects = je.at("objects").get<int>();
        e.planner_exit = je.at("planner_exit").get<int>();
        e.outcome = je.at("outcome").get<std::string>();
        e.grasps_attempted = je.at("grasps_attempted").get<int>();
        e.grasps_succeeded = je.at("grasps_succeeded").get<int>();
        e.placements_attempted = je.at("placements_attempted").get<int>();
        e.placements_succeeded = je.at("placements_succeeded").get<int>();
        e.placements_in_zone = je.at("placements_in_zone").get<int>();
        e.drops = je.at("drops").get<int>();
        e.toppled = je.at("toppled").get<int>();
        e.collisions = je.at("collisions").get<std::map<std::string, int>>();
        e.max_depth_m = je.at("max_depth_m").get<std::map<std::string, double>>();
        e.robot_scene_deeper_than_1cm = je.at("robot_scene_deeper_than_1cm").get<int>();
        e.collision_list = je.at("collision_list").get<std::vector<std::string>>();
        e.contacts_by_purpose = je.at("contacts_by_purpose").get<std::map<std::string, int>>();
        e.deep_contacts_by_purpose =
            je.at("deep_contacts_by_purpose").get<std::map<std::string, int>>();
        e.wall_s = je.at("wall_s").get<double>();
        e.planning_s = je.at("planning_s").get<double>();
        if (je.contains("checker_s"))
          e.checker_s = je.at("checker_s").get<std::map<std::string, double>>();
        e.perception_s = je.at("perception_s").get<double>();
        e.policy_calls = je.at("policy_calls").get<int>();
        e.mppi_call_median_s = je.at("mppi_call_median_s").get<double>();
        const auto& lost = je.at("lost");
        e.no_grasp_found = lost.at("no_grasp_found").get<int>();
        e.grasp_missed = lost.at("grasp_missed").get<int>();
        e.no_placement_found = lost.at("no_placement_found").get<int>();
        e.no_progress = lost.at("no_progress").get<int>();
        m.episodes.push_back(std::move(e));
      }
      run.methods.push_back(std::move(m));
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": not a scn_bench_rearrange result (", e.what(), ")"));
  }
  return run;
}

std::string ModelLabel(const std::string& model_path) {
  if (model_path.empty()) return "";
  const std::filesystem::path p(model_path);
  if (p.filename() == "model.scnmodel" && p.has_parent_path() &&
      !p.parent_path().filename().empty()) {
    return p.parent_path().filename().string();
  }
  return p.stem().string();
}

// The protocol in titles: nothing for the default, a loud note otherwise.
static std::string ProtocolTitle(const RearrangeRun& run) {
  if (run.protocol == "perception") return "";
  return absl::StrCat(" (", run.protocol, " protocol, simulation only)");
}

std::string RearrangeMarkdown(const RearrangeRun& run) {
  std::string md = absl::StrFormat(
      "Rearrangement benchmark%s: %d scenes x %d objects (seed %d), each object tried up to "
      "twice; ground truth from the simulated workcell.\n\n",
      ProtocolTitle(run), run.scenes, run.objects_per_scene, run.seed);
  if (run.protocol == "given-grasps") {
    md += "SIMULATION-ONLY PROTOCOL: the simulator handed the planner each object's mask and "
          "antipodal grasps sampled on its true mesh (the paper's simulation protocol); the "
          "collision checker still judged every grasp, pre-grasp, reach and placement. Not "
          "comparable with the default perception protocol's rows.\n\n";
  }
  md +=
      "| method | objects | grasped | placed | robot-scene collisions (max depth) | held-object "
      "| self | table | > 1 cm | drops | total time | planning time | median MPPI call |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MethodSummary& m : run.methods) {
    const int robot_scene = m.Collisions("ROBOT_OBJECT");
    const double robot_depth = m.MaxDepth("ROBOT_OBJECT");
    md += absl::StrFormat(
        "| %s | %d | %d | %d | %d (%.1f mm) | %d | %d | %d | %d | %d | %.1f min | %.1f min | "
        "%.2f s |\n",
        m.method.Name(), m.Sum(&EpisodeResult::objects), m.Sum(&EpisodeResult::grasps_succeeded),
        m.Sum(&EpisodeResult::placements_succeeded), robot_scene, 1000 * robot_depth,
        m.Collisions("HELD_OBJECT"), m.Collisions("SELF"),
        m.Collisions("ROBOT_TABLE") + m.Collisions("HELD_TABLE"),
        m.Sum(&EpisodeResult::robot_scene_deeper_than_1cm), m.Sum(&EpisodeResult::drops),
        m.Sum(&EpisodeResult::wall_s) / 60, m.Sum(&EpisodeResult::planning_s) / 60,
        m.MedianMppiCall());
  }
  md +=
      "\nWhere objects were lost (per method: planner transitions): no grasp found / grasp "
      "missed (fingers closed on nothing or not antipodal) / no placement found / no progress.\n\n";
  for (const MethodSummary& m : run.methods) {
    md += absl::StrFormat(
        "- %s: %d / %d / %d / %d; grasps attempted %d, placements attempted %d, episodes %s\n",
        m.method.Name(), m.Sum(&EpisodeResult::no_grasp_found),
        m.Sum(&EpisodeResult::grasp_missed), m.Sum(&EpisodeResult::no_placement_found),
        m.Sum(&EpisodeResult::no_progress), m.Sum(&EpisodeResult::grasps_attempted),
        m.Sum(&EpisodeResult::placements_attempted), [&] {
          std::vector<std::string> o;
          for (const auto& e : m.episodes) o.push_back(e.outcome);
          return absl::StrJoin(o, ", ");
        }());
  }
  md +=
      "\nPlanning time and, of it, the wait on the collision checker by call (uploads with "
      "their encoding, pose, configuration and trajectory queries); the rest is the planner's "
      "own work (grasp sampling, IK, MPPI's sampling).\n\n";
  for (const MethodSummary& m : run.methods) {
    std::map<std::string, double> by_call;
    for (const auto& e : m.episodes)
      for (const auto& [call, s] : e.checker_s) by_call[call] += s;
    double checker = 0;
    std::vector<std::string> parts;
    for (const auto& [call, s] : by_call) {
      checker += s;
      if (s > 0) parts.push_back(absl::StrFormat("%s %.1f s", call, s));
    }
    md += absl::StrFormat("- %s: planning %.1f s, checker %.1f s (%s), planner %.1f s\n",
                          m.method.Name(), m.Sum(&EpisodeResult::planning_s), checker,
                          parts.empty() ? std::string("not reported") : absl::StrJoin(parts, ", "),
                          m.Sum(&EpisodeResult::planning_s) - checker);
  }
  md +=
      "\nContacts (every type) by the planner command running when each began: count (deeper "
      "than 1 cm). reach and place are MPPI; approach is the straight line from the pre-grasp "
      "to the grasp, close the fingers closing, lift and retreat straight TCP moves.\n\n";
  for (const MethodSummary& m : run.methods) {
    const std::map<std::string, int> all = m.ContactsByPurpose(false);
    const std::map<std::string, int> deep = m.ContactsByPurpose(true);
    std::vector<std::pair<std::string, int>> sorted(all.begin(), all.end());
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    std::vector<std::string> parts;
    for (const auto& [purpose, n] : sorted) {
      const auto it = deep.find(purpose);
      parts.push_back(
          absl::StrFormat("%s %d (%d)", purpose, n, it == deep.end() ? 0 : it->second));
    }
    md += absl::StrFormat("- %s: %s\n", m.method.Name(),
                          parts.empty() ? std::string("none") : absl::StrJoin(parts, ", "));
  }
  if (HasThresholdSweep(run)) {
    md +=
        "\nThreshold sweep (the planner's every check at that threshold; choose the operating "
        "point on scenes of its own, then measure it on others):\n\n"
        "| checker/variant | threshold | grasps tried | grasped | placed | robot-scene contacts "
        "| > 1 cm | contacts per placed object |\n|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : Sweeps(run)) {
      for (size_t i : g) {
        const MethodSummary& m = run.methods[i];
        const int placed = m.Sum(&EpisodeResult::placements_succeeded);
        md += absl::StrFormat(
            "| %s | %g | %d | %d | %d | %d | %d | %s |\n", m.method.Group(), m.method.threshold,
            m.Sum(&EpisodeResult::grasps_attempted), m.Sum(&EpisodeResult::grasps_succeeded),
            placed, RobotSceneContacts(m), m.Sum(&EpisodeResult::robot_scene_deeper_than_1cm),
            placed > 0 ? absl::StrFormat("%.2f", double(RobotSceneContacts(m)) / placed)
                       : std::string("-"));
      }
    }
  }
  return md;
}

absl::Status WriteRearrangePng(const std::string& path, const RearrangeRun& run) {
  BarChartOptions o;
  o.title = absl::StrFormat("Rearrangement%s: %d scenes x %d objects", ProtocolTitle(run),
                            run.scenes, run.objects_per_scene);
  std::vector<BarGroup> groups = {{"objects grasped", {}},  {"objects placed", {}},
                                  {"robot-scene hits", {}}, {"other collisions", {}},
                                  {"total time (min)", {}}, {"planning time (min)", {}},
                                  {"MPPI call (s)", {}},    {"drops", {}}};
  for (const MethodSummary& m : run.methods) {
    o.series.push_back(m.method.Name());
    int other = 0;
    for (const char* t : kCollisionTypes)
      if (std::string(t) != "ROBOT_OBJECT") other += m.Collisions(t);
    groups[0].values.push_back(m.Sum(&EpisodeResult::grasps_succeeded));
    groups[1].values.push_back(m.Sum(&EpisodeResult::placements_succeeded));
    groups[2].values.push_back(m.Collisions("ROBOT_OBJECT"));
    groups[3].values.push_back(other);
    groups[4].values.push_back(m.Sum(&EpisodeResult::wall_s) / 60);
    groups[5].values.push_back(m.Sum(&EpisodeResult::planning_s) / 60);
    groups[6].values.push_back(m.MedianMppiCall());
    groups[7].values.push_back(m.Sum(&EpisodeResult::drops));
  }
  return WriteBarChart(path, groups, o);
}

bool HasThresholdSweep(const RearrangeRun& run) { return !Sweeps(run).empty(); }

absl::Status WriteThresholdSweepPng(const std::string& path, const RearrangeRun& run,
                                    const std::vector<RearrangeRun>& compared) {
  std::vector<PlotSeries> placed, contacts, tradeoff;
  int color = 0;
  // The compared runs' curves thinner, without their deeper-than-1-cm line.
  const auto add = [&](const RearrangeRun& r, bool own) {
    for (const auto& g : Sweeps(r)) {
      std::string name = r.methods[g[0]].method.Group();
      if (!compared.empty() && !r.model.empty()) name = ModelLabel(r.model) + " " + name;
      // Runs on other scenes say so (a fair comparison has none).
      if (r.seed != run.seed) absl::StrAppend(&name, " seed ", r.seed);
      const auto rgb = PaletteColor(color++);
      const std::array<int, 3> c = {rgb[0], rgb[1], rgb[2]};
      PlotSeries p{name, {}, {}, c, own ? 2 : 1, true};
      PlotSeries all{name + " all", {}, {}, c, own ? 2 : 1, true};
      PlotSeries deep{name + " > 1 cm", {}, {}, c, 1, true};
      PlotSeries trade{name, {}, {}, c, own ? 2 : 1, true};
      for (size_t i : g) {
        const MethodSummary& m = r.methods[i];
        const double t = m.method.threshold;
        const double n_placed = m.Sum(&EpisodeResult::placements_succeeded);
        p.x.push_back(t);
        p.y.push_back(n_placed);
        all.x.push_back(t);
        all.y.push_back(RobotSceneContacts(m));
        deep.x.push_back(t);
        deep.y.push_back(m.Sum(&EpisodeResult::robot_scene_deeper_than_1cm));
        trade.x.push_back(RobotSceneContacts(m));
        trade.y.push_back(n_placed);
      }
      placed.push_back(p);
      contacts.push_back(all);
      if (own) contacts.push_back(deep);  // the compared runs' would crowd the panel
      tradeoff.push_back(trade);
    }
  };
  add(run, true);
  if (placed.empty()) return absl::FailedPreconditionError("no checker ran at two thresholds");
  for (const RearrangeRun& r : compared) add(r, false);
  PlotOptions o;
  o.width = 560;
  o.height = 440;
  o.x_label = "threshold (collision iff p > threshold)";
  o.title = absl::StrFormat("Placed (%d scenes x %d objects)", run.scenes, run.objects_per_scene);
  o.y_label = "objects placed";
  o.y_min = 0;
  o.legend_position = LegendPosition::kBottomRight;
  RgbImage image(3 * o.width, o.height);
  DrawLinePlot(placed, o, &image, 0, 0);
  o.title = "Robot-scene contacts (simulator)";
  o.y_label = "contacts";
  o.legend_position = LegendPosition::kTopLeft;
  DrawLinePlot(contacts, o, &image, o.width, 0);
  o.title = "Trade-off: up and left is better";
  o.x_label = "robot-scene contacts (all)";
  o.y_label = "objects placed";
  o.x_min = 0;
  o.legend_position = LegendPosition::kBottomRight;
  DrawLinePlot(tradeoff, o, &image, 2 * o.width, 0);
  return WritePng(path, image);
}

}  // namespace scn::planner
