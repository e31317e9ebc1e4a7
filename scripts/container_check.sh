#!/usr/bin/env bash
# The images and the planning cell in real containers (podman, root):
#   1. installs podman, runc, docker-compose and debootstrap when absent and
#      sets podman up as docs/service.md ("Containers") says;
#   2. makes the base image debian:12 from the Debian mirror apt uses when
#      it is absent (no registry needed);
#   3. builds the Dockerfile's `service` and `tools` stages and a Debian
#      Prometheus (deploy/prometheus.Dockerfile); the layer cache stays
#      between runs, and a host compiler cache is mounted into the build when
#      there is one (SCN_CCACHE_DIR, default ~/.cache/ccache);
#   4. `ldd` inside the service image finds every library;
#   5. starts the service image and queries it from the host with
#      build/client/scn_client: health, scene and object uploads, a pose
#      query, a robot query;
#   6. brings up deploy/docker-compose.yml with docker-compose.sim.yml and
#      the sim profile (docker-compose 1.29 over podman's Docker API) for one
#      small episode: the planner exits 0 with report.json on the host, the
#      simulated driver counts no ground-truth collision, Prometheus scrapes
#      the server;
#   7. tears everything down (also on failure or Ctrl-C) and prints its time.
# Needs root and the host build's clients (build/client/scn_client,
# scn_robot_client; built here when missing). Images are built under
# `nice -n 19`.
#   sudo scripts/container_check.sh
# Exit 0: passed; 1: failed; 77: containers cannot run on this machine
# (podman runs no container), nothing checked.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
T0=$(date +%s)
BUILD=${SCN_BUILD_DIR:-build}
WORK=${SCN_CONTAINER_WORK:-/var/tmp/scn-container-check}
CCACHE_HOST=${SCN_CCACHE_DIR:-$HOME/.cache/ccache}
BASE=docker.io/library/debian:12
SERVICE_IMAGE=localhost/scenecollisionnet-service:latest
TOOLS_IMAGE=localhost/scenecollisionnet:latest
PROM_IMAGE=localhost/scn-prometheus:latest
PROJECT=scn-container-check
SERVICE_CTR=scn-container-check-service
COMPOSE_FILES=(-f deploy/docker-compose.yml -f deploy/docker-compose.sim.yml --profile sim)

say() { echo "container_check [$(($(date +%s) - T0)) s]: $*"; }
fail() { printf 'container_check: FAILED: %b\n' "$*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "needs root (podman runs rootful here)"
mkdir -p "$WORK"

# 1. Tools and podman's settings.
need=()
for p in podman runc docker-compose debootstrap; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  say "installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" > "$WORK/apt.log"
fi
CONF=/etc/containers/containers.conf
if [ ! -e "$CONF" ]; then
  # runc (crun refuses the hybrid cgroup layout), cgroupfs (no systemd), and
  # limits no higher than the host's (raising one is refused).
  cat > "$CONF" <<'EOF'
[containers]
default_ulimits = ["nofile=4096:4096", "nproc=4096:4096"]

[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
EOF
  say "wrote $CONF"
fi
for key in 'runtime = "runc"' 'cgroup_manager = "cgroupfs"' 'nofile=4096:4096'; do
  grep -qF "$key" "$CONF" || say "warning: $CONF lacks $key (docs/service.md, Containers)"
done

# 2. The base image, from the Debian mirror apt already uses.
if ! podman image exists "$BASE"; then
  MIRROR=$(sed -n 's/^URIs:[[:space:]]*\(\S*\).*/\1/p' /etc/apt/sources.list.d/*.sources 2>/dev/null |
           grep -v security | head -1 || true)
  [ -n "$MIRROR" ] || MIRROR=$(awk '$1 == "deb" && $0 !~ /security/ {print $2; exit}' \
                                 /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null || true)
  [ -n "$MIRROR" ] || fail "no Debian mirror in /etc/apt/sources.list{,.d}"
  say "making $BASE from $MIRROR (debootstrap minbase)"
  rm -rf "$WORK/rootfs"
  debootstrap --variant=minbase bookworm "$WORK/rootfs" "$MIRROR" > "$WORK/debootstrap.log" 2>&1 ||
    { tail -20 "$WORK/debootstrap.log"; fail "debootstrap"; }
  # What debootstrap leaves that an image does not need: the downloaded
  # packages and apt's lists.
  rm -rf "$WORK"/rootfs/var/cache/apt/archives/*.deb "$WORK"/rootfs/var/lib/apt/lists/* \
         "$WORK"/rootfs/var/log/* "$WORK"/rootfs/debootstrap
  tar -C "$WORK/rootfs" -c . | podman import - "$BASE" > "$WORK/import.log" 2>&1
  rm -rf "$WORK/rootfs"
fi

# Can this machine run a container at all? If not, say so and skip.
if ! podman run --rm --network host "$BASE" true > "$WORK/probe.log" 2>&1; then
  cat "$WORK/probe.log" >&2
  echo "container_check: SKIPPED: podman cannot run a container here" >&2
  exit 77
fi

# Teardown from here on, whatever happens.
API_PID=""
HC_PID=""
teardown() {
  local code=$?
  set +e
  [ -z "$HC_PID" ] || { kill "$HC_PID"; wait "$HC_PID"; } 2>/dev/null
  if [ -n "$API_PID" ]; then
    DOCKER_HOST="unix://$WORK/podman.sock" docker-compose -p "$PROJECT" "${COMPOSE_FILES[@]}" \
      down --remove-orphans --timeout 20 > "$WORK/down.log" 2>&1
    kill "$API_PID" 2>/dev/null
    wait "$API_PID" 2>/dev/null
  fi
  podman rm -f -t 15 "$SERVICE_CTR" > /dev/null 2>&1
  for c in $(podman ps -a -q --filter "label=com.docker.compose.project=$PROJECT"); do
    podman rm -f "$c" > /dev/null 2>&1
  done
  left=$( (podman ps -q --filter "name=^$SERVICE_CTR\$"
           podman ps -q --filter "label=com.docker.compose.project=$PROJECT") | sort -u)
  [ -z "$left" ] || echo "container_check: containers left running: $left" >&2
  say "total $(($(date +%s) - T0)) s, exit $code"
  exit $code
}
trap teardown EXIT
trap 'exit 130' INT TERM

# 3. Images, from one copy of the working tree (less .dockerignore's paths),
# so that both stages build the same sources even while the tree changes.
# The build stage is shared by service and tools; a mounted host compiler
# cache makes a changed tree cheap to rebuild.
CTX=$WORK/context
rm -rf "$CTX" && mkdir -p "$CTX"
excludes=()
while read -r pat; do
  pat=${pat%%#*}; pat=${pat%/}
  [ -n "$pat" ] && excludes+=("--exclude=./$pat")
done < .dockerignore
tar -C "$ROOT" "${excludes[@]}" -cf - . | tar -C "$CTX" -xf -
build_args=(--network host)
if [ -d "$CCACHE_HOST" ]; then
  build_args+=(-v "$CCACHE_HOST:/ccache" --build-arg SCN_CCACHE_DIR=/ccache)
fi
for stage in service tools; do
  image=$SERVICE_IMAGE; [ $stage = tools ] && image=$TOOLS_IMAGE
  say "building the $stage image ($image)"
  nice -n 19 podman build "${build_args[@]}" --target $stage -t "$image" "$CTX" \
    > "$WORK/build-$stage.log" 2>&1 || { tail -40 "$WORK/build-$stage.log"; fail "podman build --target $stage"; }
done
say "building $PROM_IMAGE"
nice -n 19 podman build --network host -f deploy/prometheus.Dockerfile -t "$PROM_IMAGE" deploy \
  > "$WORK/build-prometheus.log" 2>&1 || { tail -40 "$WORK/build-prometheus.log"; fail "prometheus image"; }
podman images --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep -E 'scenecollisionnet|scn-prometheus|debian' |
  sed 's/^/  /'

# 4. Every library of the service's binaries is in its image.
ldd_out=$(podman run --rm --network host --entrypoint ldd "$SERVICE_IMAGE" \
            /usr/local/bin/scn_server /usr/local/bin/scn_client /usr/local/bin/scn_loadtest)
if grep -q 'not found' <<<"$ldd_out"; then
  grep 'not found' <<<"$ldd_out" >&2
  fail "libraries missing in the service image"
fi
say "ldd in the service image: every library of scn_server, scn_client and scn_loadtest found"

# The host's clients.
CLIENT=$BUILD/client/scn_client
ROBOT_CLIENT=$BUILD/client/scn_robot_client
if [ ! -x "$CLIENT" ] || [ ! -x "$ROBOT_CLIENT" ]; then
  say "building scn_client and scn_robot_client in $BUILD"
  cmake --build "$BUILD" --target scn_client_cli scn_robot_client
fi
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# 5. The service image on its own, queried from the host.
GRPC=$(free_port); METRICS=$(free_port)
say "starting the service image on 127.0.0.1:$GRPC (metrics $METRICS)"
podman run -d --name "$SERVICE_CTR" --network host \
  -e SCN_LISTEN=127.0.0.1:$GRPC -e SCN_METRICS_LISTEN=127.0.0.1:$METRICS -e SCN_ROBOT=true \
  "$SERVICE_IMAGE" > /dev/null
for _ in $(seq 1 120); do
  "$CLIENT" --target 127.0.0.1:$GRPC --deadline-ms 1000 health > /dev/null 2>&1 && break
  [ "$(podman inspect -f '{{.State.Running}}' "$SERVICE_CTR")" = true ] ||
    { podman logs "$SERVICE_CTR" | tail -20; fail "the service container exited"; }
  sleep 0.5
done
health=$("$CLIENT" --target 127.0.0.1:$GRPC health) || fail "health"
[ "$health" = SERVING ] || fail "health: $health"
# A table top (a 0.6 m grid at z = 0) with a 10 cm box of points on it, a
# 4 cm object; poses: inside the box, then high above the scene volume.
python3 - "$WORK" <<'EOF'
import random, sys
random.seed(1)
def ply(path, pts):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n" % len(pts))
        f.writelines("%g %g %g\n" % p for p in pts)
u = random.uniform
ply(sys.argv[1] + "/scene.ply", [(x * 0.02 - 0.3, y * 0.02 - 0.3, 0.0) for x in range(31) for y in range(31)]
    + [(0.05 * u(-1, 1), 0.05 * u(-1, 1), 0.1 * random.random()) for _ in range(400)])
ply(sys.argv[1] + "/object.ply", [(0.02 * u(-1, 1), 0.02 * u(-1, 1), 0.02 * u(-1, 1)) for _ in range(200)])
open(sys.argv[1] + "/poses.csv", "w").write("1 0 0 0 1 0 0 0 1 0 0 0.05\n1 0 0 0 1 0 0 0 1 0.2 0.2 0.5\n")
open(sys.argv[1] + "/configs.csv", "w").write("0 -0.785 0 -2.356 0 1.571 0.785 0.04\n")
EOF
scene=$("$CLIENT" --target 127.0.0.1:$GRPC upload-scene "$WORK/scene.ply" 2>/dev/null) || fail "upload-scene"
object=$("$CLIENT" --target 127.0.0.1:$GRPC upload-object "$WORK/object.ply" 2>/dev/null) || fail "upload-object"
[[ $scene == scene-* && $object == object-* ]] || fail "upload ids: '$scene' '$object'"
poses=$("$CLIENT" --target 127.0.0.1:$GRPC query --scene "$scene" --object "$object" \
          --poses "$WORK/poses.csv" 2>/dev/null) || fail "query"
# index probability collision out_of_volume: the first in collision, the second outside.
awk 'NR == 2 && $3 != 1 {exit 1} NR == 3 && $4 != 1 {exit 1} END {if (NR != 3) exit 1}' <<<"$poses" ||
  fail "pose query answered:\n$poses"
robot=$("$CLIENT" --target 127.0.0.1:$GRPC robot --scene "$scene" --configs "$WORK/configs.csv" 2>/dev/null) ||
  fail "robot query"
[ "$(wc -l <<<"$robot")" -eq 2 ] || fail "robot query answered:\n$robot"
say "service image: health, uploads, a pose query and a robot query answered"
podman rm -f -t 15 "$SERVICE_CTR" > /dev/null

# 6. The planning cell under Compose, for one small episode (the loopback
# ctest's: seed 4, one object, planner seed 1, MPPI 40 x 20 x 3).
rm -f "$WORK/podman.sock"
podman system service --time=0 "unix://$WORK/podman.sock" > "$WORK/podman-api.log" 2>&1 &
API_PID=$!
for _ in $(seq 1 50); do [ -S "$WORK/podman.sock" ] && break; sleep 0.2; done
export DOCKER_HOST="unix://$WORK/podman.sock"
rm -rf "$WORK/out" && mkdir -p "$WORK/out"
export SCN_PLANNER_OUT="$WORK/out" SCN_PROMETHEUS_IMAGE="$PROM_IMAGE" \
  SCN_SIM_SEED=4 SCN_SIM_OBJECTS=1 SCN_SIM_REAL_TIME_FACTOR=0 SCN_PLANNER_TARGETS=1 \
  SCN_PLANNER_SEED=1 SCN_PLANNER_ROLLOUTS=40 SCN_PLANNER_HORIZON=20 \
  SCN_PLANNER_CHECKS_PER_SEGMENT=3 SCN_PLANNER_TIME_LIMIT_S=120
compose() { docker-compose -p "$PROJECT" "${COMPOSE_FILES[@]}" "$@"; }
compose config -q || fail "docker-compose rejects the compose files"
# Podman runs a container's health check from a systemd timer; with no
# systemd nothing runs it and Compose would wait for "healthy" forever. So
# run each container's own health check (the file's command) every 2 s.
( while true; do
    for c in $(podman ps -q --filter "label=com.docker.compose.project=$PROJECT"); do
      podman healthcheck run "$c" > /dev/null 2>&1 || true
    done
    sleep 2
  done ) &
HC_PID=$!
say "compose up (server, simulated driver, planner, Prometheus)"
compose up -d --no-build > "$WORK/up.log" 2>&1 || { cat "$WORK/up.log"; compose logs --tail 30; fail "compose up"; }
planner=$(compose ps -q planner)
[ -n "$planner" ] || fail "no planner container"
code=$(timeout 300 podman wait "$planner") || { compose logs --tail 30; fail "the planner did not end in 300 s"; }
compose logs --no-color > "$WORK/compose.log" 2>&1 || true
[ "$code" = 0 ] || { grep '^planner' "$WORK/compose.log" | tail -30; fail "planner exit $code"; }
[ -f "$WORK/out/report.json" ] || fail "no report.json in $WORK/out"
python3 - "$WORK/out/report.json" <<'EOF' || fail "report.json"
import json, sys
r = json.load(open(sys.argv[1]))
print(f"  report.json: outcome {r.get('outcome')}, {r.get('objects_moved')} moved, "
      f"{r.get('perceptions')} perceptions")
sys.exit(0 if r.get("outcome") == "done" and r.get("objects_moved", 0) >= 1 else 1)
EOF
metrics=$("$ROBOT_CLIENT" --target 127.0.0.1:50061 metrics) || fail "driver metrics"
echo "  driver: $metrics" | head -1
collisions=$(awk 'NR > 1 && $NF > 0' <<<"$metrics")
[ -z "$collisions" ] || fail "ground-truth collisions in the episode:\n$collisions"
# Prometheus (9091 on the host) scrapes scn-server:9090; every 5 s.
scraped=""
for _ in $(seq 1 30); do
  scraped=$(curl -sf 'http://127.0.0.1:9091/api/v1/query?query=scn_rpc_requests_total' | python3 -c '
import json, sys
r = json.load(sys.stdin)["data"]["result"]
print(sum(float(x["value"][1]) for x in r) if r else "")' 2>/dev/null || true)
  [ -n "$scraped" ] && break
  sleep 2
done
[ -n "$scraped" ] || fail "Prometheus has no scn_rpc_requests_total from scn-server"
say "compose: planner done, 0 ground-truth collisions, Prometheus scraped $scraped RPCs from scn-server"
say "PASSED"
