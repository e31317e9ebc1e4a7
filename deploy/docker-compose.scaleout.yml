# Three replicas behind nginx (nginx/compose.conf, rendered from
# nginx/scn-balancer.conf.in like the loopback test's config), consistent-
# hash routing on the x-scn-route-key header. Clients connect to
# balancer:50051 (localhost:50051 from the host). Envoy (envoy.yaml) is the
# untested alternative: `--profile envoy` starts it on port 50052 instead.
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
  balancer:
    image: nginx:1.22
    command: ["nginx", "-c", "/etc/scn-balancer/nginx.conf", "-g", "daemon off;"]
    volumes:
      - ./nginx/compose.conf:/etc/scn-balancer/nginx.conf:ro
    ports:
      - "50051:50051"
    depends_on: [scn-server-1, scn-server-2, scn-server-3]
  envoy:
    profiles: [envoy]
    image: envoyproxy/envoy:v1.27-latest
    volumes:
      - ./envoy.yaml:/etc/envoy/envoy.yaml:ro
    ports:
      - "50052:50051"
      - "9901:9901"
    depends_on: [scn-server-1, scn-server-2, scn-server-3]
