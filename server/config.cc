#include "server/config.h"

#include <unistd.h>

#include <fstream>
#include <sstream>

#include "CLI/CLI.hpp"
#include "core/common/env_flags.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"

namespace scn::service {
namespace {

template <typename T>
CLI::Option* Opt(CLI::App* app, const std::string& flag, T& value, const std::string& help) {
  return EnvOption(app, flag, value, help);
}

}  // namespace

void AddServerFlags(CLI::App* app, ServerConfig* c) {
  Opt(app, "--listen", c->listen, "gRPC address host:port (port 0 picks a free port)");
  Opt(app, "--metrics-listen", c->metrics_listen,
      "HTTP address for /metrics and /healthz; empty disables");
  Opt(app, "--port-file", c->port_file, "write the bound ports here once listening");
  Opt(app, "--tls-cert", c->tls_cert, "server certificate chain (PEM); enables TLS");
  Opt(app, "--tls-key", c->tls_key, "server private key (PEM)");
  Opt(app, "--tls-client-ca", c->tls_client_ca, "require client certificates signed by this CA");
  Opt(app, "--auth-token", c->auth_token,
      "require 'authorization: Bearer TOKEN' (prefer --auth-token-file or the environment)");
  Opt(app, "--auth-token-file", c->auth_token_file, "read the bearer token from this file");

  app->add_option("--checkers", c->checkers, "checkers to load (comma separated)")
      ->envname("SCN_CHECKERS")
      ->delimiter(',')
      ->capture_default_str();
  Opt(app, "--default-checker", c->default_checker,
      "checker for uploads that name none (default: the first loaded)");
  Opt(app, "--model", c->model_path, "model file for the learned checker");
  Opt(app, "--pd-clearance", c->pd_clearance,
      "point-distance: collision when a point pair is closer than this (m)");
  Opt(app, "--pd-max-object-points", c->pd_max_object_points,
      "point-distance: subsample object clouds to this many points (0: all)");
  Opt(app, "--checker-threads", c->checker_threads, "threads per engine call (0: default)");
  app->add_option("--checker-param", c->checker_params,
                  "checker parameter [CHECKER.]KEY=VALUE (the checkers' parameters are below)")
      ->envname("SCN_CHECKER_PARAM")
      ->delimiter(',');

  app->add_flag("--robot,!--no-robot", c->robot, "answer Franka Panda configuration queries")
      ->envname("SCN_ROBOT")
      ->capture_default_str();
  Opt(app, "--robot-points-per-link", c->robot_points_per_link,
      "points sampled per robot link for its encoding");
  app->add_option("--robot-meshes", c->robot_meshes,
                  "directory of Panda link meshes laid out like franka_description "
                  "(default: the built-in primitive model)")
      ->envname("SCN_ROBOT_MESHES");

  Opt(app, "--workers", c->workers, "query worker threads (engine calls)");
  Opt(app, "--upload-workers", c->upload_workers, "upload (encoding) worker threads");
  Opt(app, "--max-batch-poses", c->max_batch_poses, "largest merged engine call, pose rows");
  Opt(app, "--max-batch-delay-us", c->max_batch_delay_us,
      "longest a request waits for others to merge with while workers are busy (us)");
  app->add_flag("--batch-wait-when-idle", c->batch_wait_when_idle,
                "wait --max-batch-delay-us even when no worker is busy (default: run at once)")
      ->envname("SCN_BATCH_WAIT_WHEN_IDLE");
  Opt(app, "--max-queued-requests", c->max_queued_requests,
      "query queue capacity in requests (RESOURCE_EXHAUSTED beyond)");
  Opt(app, "--max-queued-poses", c->max_queued_poses, "query queue capacity in pose rows");
  Opt(app, "--max-queued-uploads", c->max_queued_uploads, "upload queue capacity");
  Opt(app, "--max-inflight-per-stream", c->max_inflight_per_stream,
      "requests a stream may have in progress before the server stops reading it");
  Opt(app, "--max-upload-buffer-bytes", c->max_upload_buffer_bytes,
      "bytes of streamed uploads buffered across all open upload streams");
  Opt(app, "--max-concurrent-streams", c->max_concurrent_streams,
      "HTTP/2 streams one client connection may have open at once");
  Opt(app, "--keepalive-time-ms", c->keepalive_time_ms,
      "ping a client connection idle this long (ms)");
  Opt(app, "--keepalive-timeout-ms", c->keepalive_timeout_ms,
      "drop a connection whose ping goes unanswered this long (ms)");
  Opt(app, "--min-client-ping-ms", c->min_client_ping_ms,
      "clients pinging more often than this are disconnected (ms)");
  Opt(app, "--metrics-max-connections", c->metrics_max_connections,
      "connections the metrics endpoint holds at once (the oldest is dropped beyond)");
  Opt(app, "--metrics-request-timeout-ms", c->metrics_request_timeout_ms,
      "time a metrics client has to send its whole request (ms)");

  Opt(app, "--max-cloud-points", c->max_cloud_points, "largest scene or object cloud");
  Opt(app, "--max-poses-per-request", c->max_poses_per_request, "largest pose batch");
  Opt(app, "--max-configs-per-request", c->max_configs_per_request,
      "largest robot configuration batch");
  Opt(app, "--max-checks-per-request", c->max_checks_per_request,
      "largest trajectory query, in interpolated checks");
  Opt(app, "--max-message-bytes", c->max_message_bytes, "largest gRPC message");
  Opt(app, "--cache-bytes", c->cache_bytes, "encoding cache budget in bytes");

  Opt(app, "--replica-name", c->replica_name,
      "name reported in ServerInfo (which replica answered); empty: the host name");
  Opt(app, "--log-level", c->log_level, "trace, debug, info, warn, error, off");
  app->add_flag("--log-requests,!--no-log-requests", c->log_requests,
                "one log line per request at info")
      ->envname("SCN_LOG_REQUESTS")
      ->capture_default_str();
  Opt(app, "--drain-grace-ms", c->drain_grace_ms,
      "on SIGTERM: report NOT_SERVING but keep answering this long");
  Opt(app, "--shutdown-timeout-ms", c->shutdown_timeout_ms,
      "then give in-flight work this long before cancelling it");
}

absl::Status FinalizeConfig(ServerConfig* c) {
  auto bad = [](const std::string& what) { return absl::InvalidArgumentError(what); };
  if (c->checkers.empty()) return bad("--checkers is empty: load at least one checker");
  if (c->default_checker.empty()) c->default_checker = c->checkers.front();
  bool found = false;
  for (const auto& n : c->checkers) found |= n == c->default_checker;
  if (!found)
    return bad(
        absl::StrCat("--default-checker '", c->default_checker, "' is not among --checkers"));
  if (c->tls_cert.empty() != c->tls_key.empty()) return bad("--tls-cert and --tls-key go together");
  if (!c->tls_client_ca.empty() && c->tls_cert.empty())
    return bad("--tls-client-ca needs --tls-cert and --tls-key");
  if (!c->auth_token_file.empty()) {
    std::ifstream in(c->auth_token_file);
    if (!in) return bad(absl::StrCat("cannot read --auth-token-file ", c->auth_token_file));
    std::stringstream ss;
    ss << in.rdbuf();
    c->auth_token = std::string(absl::StripAsciiWhitespace(ss.str()));
    if (c->auth_token.empty()) return bad("--auth-token-file is empty");
  }
  if (c->workers < 1) return bad("--workers must be at least 1");
  if (c->upload_workers < 1) return bad("--upload-workers must be at least 1");
  if (c->max_batch_poses < 1) return bad("--max-batch-poses must be at least 1");
  if (c->max_batch_delay_us < 0) return bad("--max-batch-delay-us must be >= 0");
  if (c->max_queued_requests < 1) return bad("--max-queued-requests must be at least 1");
  if (c->max_queued_poses < 1) return bad("--max-queued-poses must be at least 1");
  if (c->max_queued_uploads < 1) return bad("--max-queued-uploads must be at least 1");
  if (c->max_inflight_per_stream < 1) return bad("--max-inflight-per-stream must be at least 1");
  if (c->max_upload_buffer_bytes < 1) return bad("--max-upload-buffer-bytes must be at least 1");
  if (c->max_concurrent_streams < 1) return bad("--max-concurrent-streams must be at least 1");
  if (c->keepalive_time_ms < 1 || c->keepalive_timeout_ms < 1 || c->min_client_ping_ms < 0)
    return bad("--keepalive-time-ms and --keepalive-timeout-ms must be > 0, --min-client-ping-ms >= 0");
  if (c->metrics_max_connections < 1 || c->metrics_request_timeout_ms < 1)
    return bad("--metrics-max-connections and --metrics-request-timeout-ms must be at least 1");
  if (c->max_cloud_points < 1) return bad("--max-cloud-points must be at least 1");
  if (c->max_poses_per_request < 1) return bad("--max-poses-per-request must be at least 1");
  if (c->max_configs_per_request < 1) return bad("--max-configs-per-request must be at least 1");
  if (c->max_checks_per_request < 1) return bad("--max-checks-per-request must be at least 1");
  if (c->max_message_bytes < 1024 || c->max_message_bytes > (int64_t{1} << 31) - 1)
    return bad("--max-message-bytes must be in [1 KiB, 2 GiB)");
  if (c->cache_bytes < 0) return bad("--cache-bytes must be >= 0");
  if (c->robot_points_per_link < 1) return bad("--robot-points-per-link must be at least 1");
  if (c->replica_name.empty()) {
    char host[256] = {};
    if (::gethostname(host, sizeof(host) - 1) == 0) c->replica_name = host;
  }
  if (c->drain_grace_ms < 0 || c->shutdown_timeout_ms < 0)
    return bad("--drain-grace-ms and --shutdown-timeout-ms must be >= 0");
  return absl::OkStatus();
}

}  // namespace scn::service
