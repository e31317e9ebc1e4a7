#include "client/sim_control_client.h"

#include <grpcpp/grpcpp.h>

#include "client/robot_proto.h"
#include "scn/robot/v1/robot_driver.grpc.pb.h"

namespace scn::client {
namespace {

namespace pb = ::scn::robot::v1;
using internal::FromProto;

}  // namespace

struct SimControlClient::Impl {
  SimControlClientOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<pb::SimControl::Stub> control;

  // One unary call with the options' deadline.
  template <typename Req, typename Resp, typename Fn>
  absl::Status Call(const char* name, const Req& req, Resp* resp, Fn fn) const {
    return internal::UnaryCall(name, options.deadline, req, resp, fn);
  }
};

SimControlClient::SimControlClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SimControlClient::~SimControlClient() = default;

absl::StatusOr<std::unique_ptr<SimControlClient>> SimControlClient::Connect(
    const SimControlClientOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      internal::ConnectDriverChannel("SimControlClient", options.target, options.connect_timeout);
  if (!channel.ok()) return channel.status();
  impl->channel = std::move(*channel);
  impl->control = pb::SimControl::NewStub(impl->channel);
  return std::unique_ptr<SimControlClient>(new SimControlClient(std::move(impl)));
}

absl::StatusOr<int> SimControlClient::SimReset(const SimSceneRequest& request) {
  pb::ResetRequest req;
  req.set_scene(request.scene);
  req.set_seed(request.seed);
  req.set_num_objects(request.num_objects);
  for (const std::string& c : request.categories) req.add_categories(c);
  req.set_max_object_width(request.max_object_width);
  pb::ResetResponse r;
  absl::Status s = impl_->Call(
      "Reset", req, &r, [&](auto* c, auto& q, auto* p) { return impl_->control->Reset(c, q, p); });
  if (!s.ok()) return s;
  return r.num_objects();
}

absl::Status SimControlClient::SimSetPlacementZone(const SimPlacementZone& zone) {
  pb::SetPlacementZoneRequest req;
  req.set_min_x(zone.min_x_W);
  req.set_min_y(zone.min_y_W);
  req.set_max_x(zone.max_x_W);
  req.set_max_y(zone.max_y_W);
  pb::SetPlacementZoneResponse r;
  return impl_->Call("SetPlacementZone", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->control->SetPlacementZone(c, q, p);
  });
}

absl::StatusOr<SimMetrics> SimControlClient::SimGetMetrics() {
  pb::EpisodeMetrics r;
  absl::Status s = impl_->Call(
      "GetEpisodeMetrics", pb::GetEpisodeMetricsRequest(), &r,
      [&](auto* c, auto& q, auto* p) { return impl_->control->GetEpisodeMetrics(c, q, p); });
  if (!s.ok()) return s;
  SimMetrics out;
  out.grasps_attempted = r.grasps_attempted();
  out.grasps_succeeded = r.grasps_succeeded();
  out.placements_attempted = r.placements_attempted();
  out.placements_succeeded = r.placements_succeeded();
  out.placements_in_zone = r.placements_in_zone();
  out.toppled = r.toppled();
  out.drops = r.drops();
  for (const auto& c : r.collisions()) out.collisions.push_back(FromProto(c));
  for (const auto& c : r.collisions_by_type())
    out.collisions_by_type.emplace_back(pb::ContactType_Name(c.type()), c.count());
  out.sim_time_s = r.sim_time_s();
  out.wall_time_s = r.wall_time_s();
  out.compute_time_s = r.compute_time_s();
  out.collision_checks = r.collision_checks();
  out.watchdog_stops = r.watchdog_stops();
  return out;
}

namespace {

std::vector<SimObjectTruth> ObjectsFromProto(
    const google::protobuf::RepeatedPtrField<pb::ObjectTruth>& objects) {
  std::vector<SimObjectTruth> out;
  for (const auto& o : objects) {
    SimObjectTruth t;
    t.id = o.id();
    t.name = o.name();
    t.category = o.category();
    t.X_WO = FromProto(o.x_wo());
    for (int i = 0; i < 3 && o.bounds_min_o_size() == 3 && o.bounds_max_o_size() == 3; ++i) {
      t.bounds_O.min[i] = o.bounds_min_o(i);
      t.bounds_O.max[i] = o.bounds_max_o(i);
    }
    t.held = o.held();
    t.on_floor = o.on_floor();
    out.push_back(t);
  }
  return out;
}

}  // namespace

absl::StatusOr<SimGroundTruth> SimControlClient::SimGetGroundTruth() {
  pb::GroundTruth r;
  absl::Status s = impl_->Call(
      "GetGroundTruth", pb::GetGroundTruthRequest(), &r,
      [&](auto* c, auto& q, auto* p) { return impl_->control->GetGroundTruth(c, q, p); });
  if (!s.ok()) return s;
  SimGroundTruth out;
  out.objects = ObjectsFromProto(r.objects());
  for (const pb::WorldSnapshot& w : r.history()) {
    SimWorldSnapshot snapshot;
    snapshot.command = w.command();
    snapshot.time_s = w.time_s();
    snapshot.objects = ObjectsFromProto(w.objects());
    snapshot.held_id = w.held_id();
    snapshot.X_HO = FromProto(w.x_ho());
    out.history.push_back(std::move(snapshot));
  }
  // The proto leaves the table's fields empty when the scene has none.
  if (r.table_center_size() == 2 && r.table_size_size() == 2) {
    TableLayout table;
    table.center_x_W_m = r.table_center(0);
    table.center_y_W_m = r.table_center(1);
    table.size_x_m = r.table_size(0);
    table.size_y_m = r.table_size(1);
    table.thickness_m = r.table_thickness();
    out.table = table;
  }
  out.X_WB = FromProto(r.x_wb());
  out.state = FromProto(r.state());
  return out;
}

absl::StatusOr<std::string> SimControlClient::SimRenderPicture(int width, int height) {
  pb::RenderPictureRequest req;
  req.set_width(width);
  req.set_height(height);
  pb::Picture r;
  absl::Status s = impl_->Call("RenderPicture", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->control->RenderPicture(c, q, p);
  });
  if (!s.ok()) return s;
  return r.png();
}

absl::StatusOr<std::vector<SimObjectGrasps>> SimControlClient::SimGraspHints(
    const SimGraspHintsRequest& request) {
  pb::SimGraspHintsRequest req;
  for (int id : request.object_ids) req.add_object_ids(id);
  req.set_grasps_per_object(request.grasps_per_object);
  req.set_seed(request.seed);
  req.set_opening(request.opening);
  req.set_pregrasp_offset(request.pregrasp_offset);
  pb::SimGraspHintsResponse r;
  absl::Status s = impl_->Call("SimGraspHints", req, &r, [&](auto* c, auto& q, auto* p) {
    return impl_->control->SimGraspHints(c, q, p);
  });
  if (!s.ok()) return s;
  std::vector<SimObjectGrasps> out;
  for (const auto& o : r.objects()) {
    SimObjectGrasps object;
    object.object_id = o.object_id();
    for (const auto& g : o.grasps()) {
      if (g.contact1_w_size() != 3 || g.contact2_w_size() != 3)
        return absl::DataLossError("SimGraspHints: a grasp without its two 3-vector contacts");
      SimGrasp grasp;
      grasp.X_WH = FromProto(g.x_wh());
      grasp.width = g.width();
      grasp.standoff = g.standoff();
      grasp.contact1_W = Vec3(g.contact1_w(0), g.contact1_w(1), g.contact1_w(2));
      grasp.contact2_W = Vec3(g.contact2_w(0), g.contact2_w(1), g.contact2_w(2));
      object.grasps.push_back(std::move(grasp));
    }
    out.push_back(std::move(object));
  }
  return out;
}

}  // namespace scn::client
