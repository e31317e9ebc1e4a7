#include "bench/rearrange/paired.h"

#include <algorithm>
#include <map>
#include <random>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace scn::planner {
namespace {

struct SceneCounts {
  int placed = 0, contacts = 0;
};

// One method of one side, its episodes pooled over that side's runs and
// keyed by scene seed.
struct PooledMethod {
  RearrangeMethod method;
  std::string label;  // "MODEL checker/variant@threshold"
  std::map<uint64_t, SceneCounts> scenes;
};

std::string Label(const RearrangeRun& run, const RearrangeMethod& m) {
  const std::string model = ModelLabel(run.model);
  return model.empty() ? m.Name() : absl::StrCat(model, " ", m.Name());
}

// A side's methods by label, in first-seen order.
absl::StatusOr<std::vector<PooledMethod>> Collect(const std::vector<RearrangeRun>& runs,
                                                  const char* side) {
  std::vector<PooledMethod> out;
  for (const RearrangeRun& run : runs) {
    for (const MethodSummary& m : run.methods) {
      const std::string label = Label(run, m.method);
      auto it = std::find_if(out.begin(), out.end(),
                             [&](const PooledMethod& x) { return x.label == label; });
      if (it == out.end()) it = out.insert(out.end(), PooledMethod{m.method, label, {}});
      for (const EpisodeResult& e : m.episodes) {
        const uint64_t scene_seed = run.seed + static_cast<uint64_t>(e.scene);
        const SceneCounts counts{e.placements_succeeded, e.RobotSceneContacts()};
        if (!it->scenes.emplace(scene_seed, counts).second) {
          return absl::InvalidArgumentError(absl::StrCat(side, ": ", label, " ran scene seed ",
                                                         scene_seed, " twice; pairing needs one"));
        }
      }
    }
  }
  return out;
}

// The 5th and 95th percentiles of the resampled sum of `d`.
std::pair<double, double> Interval(const std::vector<int>& d, const PairedOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<size_t> pick(0, d.size() - 1);
  std::vector<double> sums(static_cast<size_t>(o.resamples));
  for (double& s : sums) {
    long total = 0;
    for (size_t i = 0; i < d.size(); ++i) total += d[pick(rng)];
    s = static_cast<double>(total);
  }
  std::sort(sums.begin(), sums.end());
  const auto at = [&](double q) {
    return sums[std::min(sums.size() - 1,
                         static_cast<size_t>(q * static_cast<double>(sums.size())))];
  };
  return {at(0.05), at(0.95)};
}

}  // namespace

absl::StatusOr<std::vector<PairedDifference>> PairEpisodes(
    const std::vector<RearrangeRun>& runs, const std::vector<RearrangeRun>& reference,
    const PairedOptions& options) {
  if (options.resamples < 100 || options.resamples > 1000000)
    return absl::InvalidArgumentError(
        absl::StrCat("resamples ", options.resamples, " outside [100, 1000000]"));
  auto mine = Collect(runs, "runs");
  if (!mine.ok()) return mine.status();
  auto theirs = Collect(reference, "reference");
  if (!theirs.ok()) return theirs.status();
  std::vector<PairedDifference> rows;
  for (const PooledMethod& m : *mine) {
    for (const PooledMethod& r : *theirs) {
      if (options.across_methods ? m.label == r.label : m.method.Group() != r.method.Group())
        continue;
      PairedDifference row;
      row.method = m.label;
      row.reference = r.label;
      std::vector<int> dp, dc;
      for (const auto& [scene, c] : m.scenes) {
        const auto it = r.scenes.find(scene);
        if (it == r.scenes.end()) continue;
        row.placed += c.placed;
        row.reference_placed += it->second.placed;
        row.contacts += c.contacts;
        row.reference_contacts += it->second.contacts;
        dp.push_back(c.placed - it->second.placed);
        dc.push_back(c.contacts - it->second.contacts);
      }
      row.scenes = static_cast<int>(dp.size());
      if (row.scenes == 0) continue;
      std::tie(row.placed_low, row.placed_high) = Interval(dp, options);
      std::tie(row.contacts_low, row.contacts_high) = Interval(dc, options);
      rows.push_back(std::move(row));
    }
  }
  if (rows.empty())
    return absl::InvalidArgumentError(
        "no scene was run by both sides with the same checker/variant (same --seed and "
        "--scenes?)");
  return rows;
}

std::string PairedMarkdown(const std::vector<PairedDifference>& rows) {
  std::string md =
      "Paired by scene (the difference of the summed counts, method minus reference, with the "
      "5th-95th percentile of scenes resampled with replacement; contacts are robot-scene):\n\n"
      "| method | reference | scenes | placed | difference (90% interval) | contacts | "
      "difference (90% interval) |\n|---|---|---|---|---|---|---|\n";
  for (const PairedDifference& r : rows) {
    absl::StrAppendFormat(
        &md, "| %s | %s | %d | %d vs %d | %+d (%+.0f, %+.0f) | %d vs %d | %+d (%+.0f, %+.0f) |\n",
        r.method, r.reference, r.scenes, r.placed, r.reference_placed,
        r.placed - r.reference_placed, r.placed_low, r.placed_high, r.contacts,
        r.reference_contacts, r.contacts - r.reference_contacts, r.contacts_low, r.contacts_high);
  }
  return md;
}

}  // namespace scn::planner
