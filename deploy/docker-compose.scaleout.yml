# Three replicas behind Envoy (envoy.yaml), consistent-hash routing on the
# x-scn-route-key header. Clients connect to envoy:50051.
#   docker compose -f deploy/docker-compose.scaleout.yml up --build
name: scenecollisionnet-scaleout

x-server: &server
  image: scenecollisionnet:latest
  build:
    context: ..
    dockerfile: Dockerfile
  entrypoint: ["/src/build/server/scn_server"]
  environment:
    SCN_LISTEN: "0.0.0.0:50051"
    SCN_METRICS_LISTEN: "0.0.0.0:9090"
    SCN_CHECKERS: "point-distance"
    SCN_DRAIN_GRACE_MS: "5000"   # > Envoy's health-check interval x threshold
    SCN_SHUTDOWN_TIMEOUT_MS: "10000"
  volumes:
    - ../models:/models:ro
  stop_grace_period: 20s

services:
  scn-server-1: *server
  scn-server-2: *server
  scn-server-3: *server
  envoy:
    image: envoyproxy/envoy:v1.27-latest
    volumes:
      - ./envoy.yaml:/etc/envoy/envoy.yaml:ro
    ports:
      - "50051:50051"
      - "9901:9901"
    depends_on: [scn-server-1, scn-server-2, scn-server-3]
