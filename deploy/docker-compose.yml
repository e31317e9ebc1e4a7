# The planning cell: the collision service, the simulated Franka workcell,
# the planner that rearranges the workcell's objects over both, and
# Prometheus.
#   docker compose -f deploy/docker-compose.yml -f deploy/docker-compose.sim.yml --profile sim up --build
# The planner runs one episode and exits; report.json and the perception
# pictures land in out/planner (SCN_PLANNER_OUT). With a real arm,
# leave the sim profile and docker-compose.sim.yml off and point the planner
# at the arm's driver (a scn.robot.v1.RobotDriver server; deploy/README.md):
#   SCN_DRIVER_ADDRESS=robot-pc:50061 docker compose -f deploy/docker-compose.yml up --build
# One image for every service: the repository's Dockerfile, stage `tools`
# (the whole build tree is in /src/build; the `service` stage has only
# scn_server, scn_client and scn_loadtest). The server loads the shipped
# model and the point-distance baseline; SCN_CHECKERS and SCN_MODEL choose
# others (a model file put in ./models is /models/<file>). Every command
# and variable here is checked against the binaries' --help, and the same
# commands run one episode on loopback, by ctest (scn_compose_check,
# scn_compose_loopback; tests/scaleout/compose_check.py); the containers
# themselves by scripts/container_check.sh.
# Read by Docker Compose v2 and by docker-compose 1.29 alike: no top-level
# `name:` (the project name is COMPOSE_PROJECT_NAME in .env beside this
# file) and no `required:` in depends_on (the planner's dependency on the
# profiled simulator is in docker-compose.sim.yml).
x-image: &image
  image: scenecollisionnet:latest
  build:
    context: ..
    dockerfile: Dockerfile
    target: tools

services:
  scn-server:
    <<: *image
    entrypoint: ["/src/build/server/scn_server"]
    environment:
      SCN_LISTEN: "0.0.0.0:50051"
      SCN_METRICS_LISTEN: "0.0.0.0:9090"
      SCN_CHECKERS: "${SCN_CHECKERS:-learned,point-distance}"   # the first is the planner's
      SCN_MODEL: "${SCN_MODEL:-/models/compact-v2/model.scnmodel}"   # the shipped model
      SCN_ROBOT: "true"                # robot configuration queries: the planner's MPPI needs them
      # The learned checker skips link poses 6 cm clear of every scene point
      # (docs/engine.md, Free-space skip: chosen on recorded questions).
      SCN_CHECKER_PARAM: "${SCN_CHECKER_PARAM:-learned.free_space_margin=0.06}"
      SCN_WORKERS: "2"
      SCN_CACHE_BYTES: "2147483648"
      SCN_DRAIN_GRACE_MS: "3000"       # NOT_SERVING before streams are closed
      SCN_SHUTDOWN_TIMEOUT_MS: "10000"
      # SCN_AUTH_TOKEN_FILE: "/run/secrets/scn_token"
      # SCN_TLS_CERT: "/run/secrets/server.crt"
      # SCN_TLS_KEY: "/run/secrets/server.key"
    volumes:
      - ../models:/models:ro
    ports:
      - "50051:50051"   # gRPC
      - "9090:9090"     # /metrics, /healthz
    healthcheck:
      test: ["CMD", "/src/build/client/scn_client", "--target", "localhost:50051", "health"]
      interval: 5s
      timeout: 3s
      retries: 3
      start_period: 30s
    # SIGTERM drains: grace + timeout above, plus slack.
    stop_signal: SIGTERM
    stop_grace_period: 20s
    restart: unless-stopped

  # The simulated workcell (scn.robot.v1 RobotDriver and SimControl). It
  # reads no environment: its settings are flags, filled in by Compose.
  sim-driver:
    <<: *image
    profiles: [sim]
    entrypoint: ["/src/build/sim_driver/scn_sim_driver"]
    command: ["--listen", "0.0.0.0:50061",
              "--seed", "${SCN_SIM_SEED:-0}",
              "--num-objects", "${SCN_SIM_OBJECTS:-10}",
              "--real-time-factor", "${SCN_SIM_REAL_TIME_FACTOR:-1}"]
    ports:
      - "50061:50061"   # gRPC: scn_robot_client --target localhost:50061 metrics | picture
    healthcheck:
      test: ["CMD", "/src/build/client/scn_robot_client", "--target", "localhost:50061", "info"]
      interval: 5s
      timeout: 3s
      retries: 3
      start_period: 20s
    stop_signal: SIGTERM
    stop_grace_period: 10s
    restart: unless-stopped

  # One rearrangement episode over the collision service and a driver: the
  # simulated one, or a real arm's at SCN_DRIVER_ADDRESS. The base's pose
  # comes from the driver (GetRobotInfo), the table top from perception.
  # SIGTERM stops the arm and still writes the report.
  planner:
    <<: *image
    entrypoint: ["/src/build/planner/scn_planner"]
    command: ["--service", "scn-server:50051",
              "--driver", "${SCN_DRIVER_ADDRESS:-sim-driver:50061}",
              "--camera", "${SCN_PLANNER_CAMERA:-external}",
              "--targets", "${SCN_PLANNER_TARGETS:-0}",
              "--rollouts", "${SCN_PLANNER_ROLLOUTS:-200}",
              "--horizon", "${SCN_PLANNER_HORIZON:-40}",
              "--checks-per-segment", "${SCN_PLANNER_CHECKS_PER_SEGMENT:-10}",
              "--velocity-scale", "${SCN_PLANNER_VELOCITY_SCALE:-1}",
              "--time-limit", "${SCN_PLANNER_TIME_LIMIT_S:-600}",
              "--seed", "${SCN_PLANNER_SEED:-0}",
              "--out", "/out", "--pictures"]
    volumes:
      - ${SCN_PLANNER_OUT:-../out/planner}:/out   # out/ is ignored by git
    depends_on:
      scn-server:
        condition: service_healthy
    stop_signal: SIGTERM
    stop_grace_period: 10s
    restart: "no"

  prometheus:
    # Where prom/prometheus cannot be pulled: SCN_PROMETHEUS_IMAGE=scn-prometheus,
    # built from prometheus.Dockerfile (Debian's package).
    image: "${SCN_PROMETHEUS_IMAGE:-prom/prometheus:latest}"
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
    ports:
      - "9091:9090"
    depends_on:
      - scn-server
