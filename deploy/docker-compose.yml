# The collision service beside a robot-side client, with Prometheus.
#   docker compose -f deploy/docker-compose.yml up --build
# One image for both services: the repository's Dockerfile, which builds
# every binary into /src/build. The server runs the point-distance baseline
# until a model file is mounted: put it in ./models and set
# SCN_CHECKERS=learned,point-distance and SCN_MODEL=/models/<file>.
name: scenecollisionnet

x-image: &image
  image: scenecollisionnet:latest
  build:
    context: ..
    dockerfile: Dockerfile

services:
  scn-server:
    <<: *image
    entrypoint: ["/src/build/server/scn_server"]
    environment:
      SCN_LISTEN: "0.0.0.0:50051"
      SCN_METRICS_LISTEN: "0.0.0.0:9090"
      SCN_CHECKERS: "learned,point-distance"
      SCN_MODEL: "/models/compact-v1/model.scnmodel"   # the shipped model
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

  # Placeholder for the robot driver / planner process: the same image, a
  # client of the service. Replace the command with the real driver; the
  # demo uploads a generated scene and object and streams queries.
  robot-driver:
    <<: *image
    entrypoint: ["/src/build/client/scn_client"]
    command: ["--target", "scn-server:50051", "demo", "--requests", "200", "--batch", "1024"]
    environment:
      SCN_ROUTE_KEY: "robot-1"   # keeps this robot on one replica behind a load balancer
    depends_on:
      scn-server:
        condition: service_healthy
    restart: "no"

  prometheus:
    image: prom/prometheus:latest
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
    ports:
      - "9091:9090"
    depends_on:
      - scn-server
