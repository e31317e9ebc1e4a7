// Paired comparison of two models' rearrangement episodes, scene by scene.
//
// A model's count moves with the draw of scenes (compact-v1 placed 118 on
// one 30-scene set and 150 on another), so summed counts over different
// scenes compare two models poorly. The same seeded scene run under both
// differs only by the models: pairing each scene's counts and resampling
// the scenes gives an interval for the difference that the scene draw
// alone would produce.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "bench/rearrange/rearrange_results.h"

namespace scn::planner {

// One method of the runs under test against one method of the reference
// runs, over the scenes both ran (a scene is its seed: run seed + index).
struct PairedDifference {
  std::string method, reference;  // "MODEL checker/variant@threshold"
  int scenes = 0;
  int placed = 0, reference_placed = 0;
  // Robot-scene contacts (ROBOT_OBJECT and ROBOT_TABLE), as the sweep counts them.
  int contacts = 0, reference_contacts = 0;
  // The 5th and 95th percentiles of the summed difference (method minus
  // reference) over scenes resampled with replacement.
  double placed_low = 0, placed_high = 0;
  double contacts_low = 0, contacts_high = 0;
};

struct PairedOptions {
  int resamples = 4000;
  uint64_t seed = 1;  // of the resampling, so that a report reads the same twice
  // Pair every method with every other method of the reference runs (one
  // checker against another on the same scenes, e.g. one run passed as both
  // sides), not only with the reference's same checker/variant.
  bool across_methods = false;
};

// Every method of `runs` against every method of `reference` with the same
// checker/variant (across_methods: with every other method); the runs of each side are pooled (e.g. two scene sets).
// InvalidArgument when a side ran one scene twice for one method (the
// pairing would be ambiguous), when no scene is shared, or for options
// out of range.
absl::StatusOr<std::vector<PairedDifference>> PairEpisodes(
    const std::vector<RearrangeRun>& runs, const std::vector<RearrangeRun>& reference,
    const PairedOptions& options = {});

// A markdown table of the differences, one row each.
std::string PairedMarkdown(const std::vector<PairedDifference>& rows);

}  // namespace scn::planner
