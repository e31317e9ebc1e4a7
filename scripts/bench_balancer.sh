#!/usr/bin/env bash
# Balancer overhead: latency of 64-pose unary Query calls sent straight to
# one scn_server replica and through nginx (deploy/nginx, rendered into a
# temporary prefix) to the same replica, alternating in one run so that both
# see the same machine load. Prints p50/p99 per pass and the added latency,
# and the replica's resident memory (the figure deploy/k8s sizes from).
#
#   scripts/bench_balancer.sh [build-dir]
#   DURATION=10 CONCURRENCY=1 PASSES=2 BATCH=64 scripts/bench_balancer.sh
#   SCN_MODEL=models/<file>.scnm scripts/bench_balancer.sh   # learned checker
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
DURATION=${DURATION:-10}
CONCURRENCY=${CONCURRENCY:-1}
PASSES=${PASSES:-2}
BATCH=${BATCH:-64}
NGINX=${NGINX:-$(command -v nginx || echo /usr/sbin/nginx)}
[ -x "$NGINX" ] || { echo "bench_balancer: nginx not found (install nginx-light)" >&2; exit 1; }

work=$(mktemp -d /tmp/scn_bench_balancer_XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

checker_args=(--checkers point-distance)
checker=point-distance
if [ -n "${SCN_MODEL:-}" ]; then
  checker_args=(--checkers learned,point-distance --model "$SCN_MODEL")
  checker=learned
fi
"$BUILD/server/scn_server" --listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0 \
  --port-file "$work/ports" --replica-name bench-0 --no-log-requests "${checker_args[@]}" \
  >"$work/server.log" 2>&1 &
pids+=($!)
for _ in $(seq 300); do grep -q metrics= "$work/ports" 2>/dev/null && break; sleep 0.1; done
grpc=$(sed -n 's/^grpc=//p' "$work/ports")
metrics=$(sed -n 's/^metrics=//p' "$work/ports")
[ -n "$grpc" ] || { cat "$work/server.log"; exit 1; }

nginx_port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
python3 deploy/nginx/render_conf.py --listen "127.0.0.1:$nginx_port" --server "127.0.0.1:$grpc" \
  --run-dir "$work" --access-log off -o "$work/nginx.conf"
"$NGINX" -p "$work" -c "$work/nginx.conf" -e "$work/error.log" -g 'daemon off;' &
pids+=($!)
for _ in $(seq 100); do (exec 3<>"/dev/tcp/127.0.0.1/$nginx_port") 2>/dev/null && break; sleep 0.1; done

run() {  # run NAME TARGET
  "$BUILD/bench/load/scn_loadtest" --target "$2" --route-key bench --mode unary \
    -c "$CONCURRENCY" -b "$BATCH" -z "$DURATION" --warmup 2 --checker "$checker" \
    --metrics "127.0.0.1:$metrics" --json "$work/$1.json" >"$work/$1.txt"
  python3 - "$work/$1.json" "$1" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
l = j["latency_ms"]
print(f"{sys.argv[2]:<10} {j['requests_ok']:>8} {l['p50']:>9.3f} {l['p99']:>9.3f} {l['mean']:>9.3f}"
      f" {j.get('server_rss_bytes', {}).get('max', 0) / 1e6:>9.1f}")
PY
}

echo "checker $checker, $BATCH poses a request, $CONCURRENCY caller(s), ${DURATION}s a pass, $(nproc) cores"
printf '%-10s %8s %9s %9s %9s %9s\n' pass requests p50_ms p99_ms mean_ms rss_MB
for p in $(seq "$PASSES"); do
  run "direct-$p" "127.0.0.1:$grpc"
  run "nginx-$p" "127.0.0.1:$nginx_port"
done
python3 - "$work" "$PASSES" <<'PY'
import json, sys, statistics as st
work, passes = sys.argv[1], int(sys.argv[2])
def med(kind, q):
    return st.median(json.load(open(f"{work}/{kind}-{p}.json"))["latency_ms"][q]
                     for p in range(1, passes + 1))
for q in ("p50", "p99"):
    d, n = med("direct", q), med("nginx", q)
    print(f"added by nginx at {q}: {n - d:+.3f} ms ({d:.3f} -> {n:.3f}, median of passes)")
PY
