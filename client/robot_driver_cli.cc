// scn_robot_client: a command-line client of the robot driver protocol.
//   scn_robot_client --target HOST:PORT info | state | metrics
//   scn_robot_client depth --out depth.png [--camera wrist]  (colour-mapped depth)
//   scn_robot_client picture --out workcell.png  (simulation: ground truth)
//   scn_robot_client reset --seed 3 --num-objects 8
//   scn_robot_client move --q "q1 ... q7"
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "CLI/CLI.hpp"
#include "client/robot_driver_client.h"
#include "client/sim_control_client.h"
#include "core/common/png_writer.h"
#include "core/world/camera.h"

namespace {

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "scn_robot_client: %s\n", s.ToString().c_str());
  return 1;
}

void PrintState(const scn::client::RobotJointState& s) {
  std::printf("t=%.3f s seq=%llu q=[", s.stamp_s, static_cast<unsigned long long>(s.sequence));
  for (int i = 0; i < 7; ++i) std::printf("%s%.4f", i ? " " : "", s.q[i]);
  std::printf("] width=%.4f grasped=%d\n", s.finger_width, s.gripper_is_grasped);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scn_robot_client: talk to a robot driver (scn.robot.v1)"};
  scn::client::RobotDriverClientOptions options;
  app.add_option("--driver,--target", options.target,
                 "robot driver host:port (--target: the old spelling)");
  app.require_subcommand(1);
  auto* info = app.add_subcommand("info", "robot and camera facts");
  auto* state = app.add_subcommand("state", "the joint state");
  auto* metrics = app.add_subcommand("metrics", "simulation: episode metrics");
  std::string out = "depth.png";
  bool noise = false;
  auto* depth = app.add_subcommand("depth", "capture a depth image as a PNG");
  depth->add_option("--out", out, "PNG path");
  depth->add_flag("--noise", noise, "simulation: apply the depth noise model");
  std::string camera;
  depth->add_option("--camera", camera, "external (default) or wrist");
  auto* picture = app.add_subcommand("picture", "simulation: ground-truth picture as a PNG");
  picture->add_option("--out", out, "PNG path");
  scn::client::SimSceneRequest scene;
  auto* reset = app.add_subcommand("reset", "simulation: new episode");
  reset->add_option("--scene", scene.scene, "procedural, user or empty");
  reset->add_option("--seed", scene.seed, "scene seed");
  reset->add_option("--num-objects", scene.num_objects, "objects (0: 10 to 20)");
  std::string q_text;
  double scale = 1.0;
  auto* move = app.add_subcommand("move", "execute one joint-space waypoint");
  move->add_option("--q", q_text, "7 joint angles (rad)")->required();
  move->add_option("--velocity-scale", scale, "(0, 1]");
  CLI11_PARSE(app, argc, argv);

  // The simulator's SimControl service, on the driver's address.
  if (*metrics || *picture || *reset) {
    scn::client::SimControlClientOptions sim_options;
    sim_options.target = options.target;
    auto control = scn::client::SimControlClient::Connect(sim_options);
    if (!control.ok()) return Fail(control.status());
    auto& sim = **control;
    if (*metrics) {
      auto m = sim.SimGetMetrics();
      if (!m.ok()) return Fail(m.status());
      std::printf(
          "grasps %d/%d placements %d/%d (in zone %d) toppled %d drops %d sim %.2f s wall %.2f s "
          "checks %lld\n",
          m->grasps_succeeded, m->grasps_attempted, m->placements_succeeded,
          m->placements_attempted, m->placements_in_zone, m->toppled, m->drops, m->sim_time_s,
          m->wall_time_s, static_cast<long long>(m->collision_checks));
      for (const auto& [type, count] : m->collisions_by_type)
        std::printf("  %s: %d\n", type.c_str(), count);
    } else if (*picture) {
      auto png = sim.SimRenderPicture();
      if (!png.ok()) return Fail(png.status());
      std::ofstream(out, std::ios::binary) << *png;
      std::printf("wrote %s\n", out.c_str());
    } else {
      auto n = sim.SimReset(scene);
      if (!n.ok()) return Fail(n.status());
      std::printf("%d objects\n", *n);
    }
    return 0;
  }

  auto client = scn::client::RobotDriverClient::Connect(options);
  if (!client.ok()) return Fail(client.status());
  auto& c = **client;
  if (*info) {
    auto r = c.GetRobotInfo();
    if (!r.ok()) return Fail(r.status());
    auto cam = c.GetCameraInfo(/*camera=*/"");
    if (!cam.ok()) return Fail(cam.status());
    std::printf("%s, %d joints, %.0f Hz, geometry %s, simulated %d\n", r->arm_model.c_str(), r->dof,
                r->control_rate_hz, r->robot_geometry.c_str(), r->simulated);
    std::printf("camera %dx%d fx=%.2f fy=%.2f cx=%.2f cy=%.2f depth %s\n", cam->intrinsics.width,
                cam->intrinsics.height, cam->intrinsics.fx, cam->intrinsics.fy, cam->intrinsics.cx,
                cam->intrinsics.cy, cam->depth_encoding.c_str());
  } else if (*state) {
    auto s = c.GetJointState();
    if (!s.ok()) return Fail(s.status());
    PrintState(*s);
  } else if (*depth) {
    scn::client::DepthCaptureRequest capture;
    capture.camera = camera;
    capture.sim_noise = noise;
    auto f = c.CaptureDepth(capture);
    if (!f.ok()) return Fail(f.status());
    if (auto s = scn::WritePng(out, scn::DepthToImage(f->image)); !s.ok()) return Fail(s);
    std::printf("wrote %s (%dx%d) at t=%.3f s\n", out.c_str(), f->image.width, f->image.height,
                f->state.stamp_s);
  } else if (*move) {
    scn::client::RobotWaypoint w;
    std::istringstream in(q_text);
    for (int i = 0; i < 7; ++i) in >> w.q[i];
    if (!in) return Fail(absl::InvalidArgumentError("--q needs 7 numbers"));
    auto r = c.ExecuteTrajectory({w}, scale, /*on_progress=*/nullptr);
    if (!r.ok()) return Fail(r.status());
    PrintState(r->final_state);
    for (const auto& contact : r->contacts)
      std::printf("  contact %s %s object %d depth %.4f m\n", contact.type.c_str(),
                  contact.link.c_str(), contact.object_id, contact.depth_m);
  }
  return 0;
}
