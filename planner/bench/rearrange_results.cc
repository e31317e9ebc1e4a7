#include "planner/bench/rearrange_results.h"

#include <algorithm>
#include <fstream>
#include <iterator>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/common/bar_chart.h"
#include "nlohmann/json.hpp"

namespace scn::planner {
namespace {

constexpr const char* kCollisionTypes[] = {"ROBOT_OBJECT", "ROBOT_TABLE", "SELF", "HELD_OBJECT",
                                           "HELD_TABLE"};

}  // namespace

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
  j["model"] = run.model;
  j["planner_args"] = run.planner_args;
  for (const MethodSummary& m : run.methods) {
    nlohmann::json jm;
    jm["checker"] = m.method.checker;
    jm["variant"] = m.method.variant;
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

std::string RearrangeMarkdown(const RearrangeRun& run) {
  std::string md = absl::StrFormat(
      "Rearrangement benchmark: %d scenes x %d objects (seed %d), each object tried up to "
      "twice; ground truth from the simulated workcell.\n\n",
      run.scenes, run.objects_per_scene, run.seed);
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
  return md;
}

absl::Status WriteRearrangePng(const std::string& path, const RearrangeRun& run) {
  BarChartOptions o;
  o.title = absl::StrFormat("Rearrangement: %d scenes x %d objects", run.scenes,
                            run.objects_per_scene);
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

}  // namespace scn::planner
