#include "sim_driver/grasp_hints.h"

#include <cmath>
#include <deque>
#include <mutex>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/planning/given_grasps.h"
#include "sim_driver/convert.h"

namespace scn::sim_driver {
namespace {

// The answers already given: a pure function of (model, pose, seed,
// options), so a repeated question is answered from here. The entry keeps
// its model alive, so a model address is never reused by another.
class GraspCache {
 public:
  struct Key {
    std::shared_ptr<const ObjectModel> model;
    Pose X_WO;
    uint64_t seed;
    std::string options;
  };
  bool Find(const Key& key, std::vector<planning::GivenGrasp>* out) {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [k, grasps] : entries_) {
      if (k.model == key.model && k.seed == key.seed && k.options == key.options &&
          k.X_WO.matrix() == key.X_WO.matrix()) {
        *out = grasps;
        return true;
      }
    }
    return false;
  }
  void Add(Key key, std::vector<planning::GivenGrasp> grasps) {
    std::lock_guard<std::mutex> lock(mu_);
    if (entries_.size() >= kMaxEntries) entries_.erase(entries_.begin());
    entries_.emplace_back(std::move(key), std::move(grasps));
  }

 private:
  static constexpr size_t kMaxEntries = 64;  // a few scenes' objects
  std::mutex mu_;
  std::deque<std::pair<Key, std::vector<planning::GivenGrasp>>> entries_;
};

GraspCache& Cache() {
  static GraspCache* cache = new GraspCache;  // for the process's lifetime
  return *cache;
}

std::string OptionsKey(const planning::TrueMeshGraspOptions& o) {
  return absl::StrCat(o.num_grasps, " ", o.opening, " ", o.pregrasp_offset, " ", o.approach_checks,
                      " ", o.usable_on_table, " ", o.table_z_W, " ", o.table_clearance, " ",
                      o.max_approach_elevation_deg, " ", o.oversample);
}

planning::TrueMeshGraspOptions Options(const pb::SimGraspHintsRequest& request) {
  planning::TrueMeshGraspOptions o;
  o.num_grasps = request.grasps_per_object() == 0 ? 100 : request.grasps_per_object();
  if (request.opening() != 0) o.opening = request.opening();
  o.pregrasp_offset = request.pregrasp_offset();
  return o;
}

}  // namespace

absl::Status CollectGraspHintTargets(const sim::Workcell& workcell,
                                     const pb::SimGraspHintsRequest& request,
                                     std::vector<GraspHintTarget>* targets) {
  targets->clear();
  if (request.object_ids().empty() || request.object_ids().size() > 30)
    return absl::InvalidArgumentError("SimGraspHints: give 1 to 30 object ids");
  const planning::TrueMeshGraspOptions o = Options(request);
  if (o.num_grasps < 0 || o.num_grasps > 1000 ||
      !(o.opening > 0 && o.opening <= panda::kMaxOpening) ||
      !(o.pregrasp_offset >= 0 && o.pregrasp_offset <= 0.3)) {
    return absl::InvalidArgumentError(
        "SimGraspHints: grasps_per_object in [0, 1000], opening in [0, 0.08] m (0: open), "
        "pregrasp_offset in [0, 0.3] m");
  }
  const std::vector<sim::ObjectState> objects = workcell.Objects();
  for (int id : request.object_ids()) {
    if (id < 0 || id >= static_cast<int>(objects.size()))
      return absl::NotFoundError(absl::StrCat("SimGraspHints: no object ", id, " in the scene"));
    GraspHintTarget t;
    t.id = id;
    t.X_WO = objects[id].X_WO;
    t.table_z_W = workcell.table().present ? 0.0 : -1e3;
    if (!objects[id].held && !objects[id].on_floor) t.model = workcell.ObjectModelOf(id);
    targets->push_back(std::move(t));
  }
  return absl::OkStatus();
}

absl::Status SampleGraspHints(const std::vector<GraspHintTarget>& targets,
                              const pb::SimGraspHintsRequest& request,
                              pb::SimGraspHintsResponse* response) {
  planning::TrueMeshGraspOptions o = Options(request);
  for (const GraspHintTarget& t : targets) {
    o.table_z_W = t.table_z_W;
    pb::SimObjectGrasps* out = response->add_objects();
    out->set_object_id(t.id);
    if (t.model == nullptr) continue;
    const uint64_t seed = Rng::Mix(request.seed(), static_cast<uint64_t>(t.id));
    GraspCache::Key key{t.model, t.X_WO, seed, OptionsKey(o)};
    std::vector<planning::GivenGrasp> grasps;
    if (!Cache().Find(key, &grasps)) {
      SCN_ASSIGN_OR_RETURN(grasps,
                           planning::SampleTrueMeshGrasps(t.model->mesh_O, t.X_WO, o, seed));
      Cache().Add(std::move(key), grasps);
    }
    for (const planning::GivenGrasp& g : grasps) {
      pb::SimGrasp* m = out->add_grasps();
      ToProto(g.X_WH, m->mutable_x_wh());
      m->set_width(g.width);
      m->set_standoff(g.standoff);
      for (int k = 0; k < 3; ++k) {
        m->add_contact1_w(g.contact1_W[k]);
        m->add_contact2_w(g.contact2_W[k]);
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace scn::sim_driver
