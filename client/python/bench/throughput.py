#!/usr/bin/env python3
"""Poses per second from Python (scn_client) against scn_loadtest, one server.

Starts one scn_server (or uses --target) and alternates, round after round,
the C++ load tester and the Python client on the same workload: batches of
--batch poses (default 100,000) a request, a 32,768-point table scene and a
1,024-point box object, poses with uniform rotations and translations over
the table volume (as scn_loadtest draws them). Two pairs each round:

  stream  scn_loadtest -c 1 --pipeline P   vs  Client.query_poses_stream, P in flight
  unary   scn_loadtest --mode unary -c 1   vs  Client.query_poses, one call at a time

The Python side converts (N, 4, 4) float64 matrices and builds every request
as a user's code would; the load tester sends prebuilt requests. Prints the
median poses/s of each side, the Python / loadtest ratio, and writes --json.

    nice -n 19 /usr/bin/python3 client/python/bench/throughput.py \\
        --model models/compact-v2/model.scnmodel --json out/py_throughput.json
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Dict, List

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))


def random_rotations(n: int, rng: np.random.Generator) -> np.ndarray:
    """n uniformly distributed rotation matrices (from unit quaternions)."""
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], 1)


def random_poses(n: int, seed: int) -> np.ndarray:
    """(n, 4, 4) poses X_MO: x in [-0.45, 0.45], y in [-0.75, 0.75], z in [0, 0.28] m."""
    rng = np.random.default_rng(seed)
    P = np.tile(np.eye(4), (n, 1, 1))
    P[:, :3, :3] = random_rotations(n, rng)
    P[:, :3, 3] = np.c_[rng.uniform(-0.45, 0.45, n), rng.uniform(-0.75, 0.75, n),
                        rng.uniform(0.0, 0.28, n)]
    return P


def table_scene(n: int, seed: int = 1) -> np.ndarray:
    """60% of the points on the 1.0 x 1.6 m table top, the rest on six boxes."""
    rng = np.random.default_rng(seed)
    table = (n * 6) // 10
    pts = [np.c_[rng.uniform(-0.5, 0.5, table), rng.uniform(-0.8, 0.8, table), np.zeros(table)]]
    rest = n - table
    for i in range(6):
        size = np.array([rng.uniform(0.05, 0.15), rng.uniform(0.05, 0.15), rng.uniform(0.05, 0.2)])
        centre = np.array([rng.uniform(-0.4, 0.4), rng.uniform(-0.7, 0.7), size[2] / 2])
        pts.append(box_surface(rest // 6 + (1 if i < rest % 6 else 0), size, rng) + centre)
    return np.concatenate(pts).astype(np.float32)


def box_surface(n: int, size: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    p = rng.uniform(-0.5, 0.5, (n, 3)) * size
    axis = rng.integers(0, 3, n)
    p[np.arange(n), axis] = np.where(rng.random(n) < 0.5, -0.5, 0.5) * size[axis]
    return p


def start_server(args: argparse.Namespace, workdir: str) -> subprocess.Popen:
    ports = os.path.join(workdir, "ports")
    cmd = [args.server_bin, "--listen", "127.0.0.1:0", "--metrics-listen", "",
           "--port-file", ports, "--no-log-requests", "--no-robot", "--checkers", args.checker]
    if args.model:
        cmd += ["--model", args.model]
    log = open(os.path.join(workdir, "server.log"), "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if os.path.exists(ports):
            with open(ports) as f:
                for line in f:
                    if line.startswith("grpc="):
                        args.target = "127.0.0.1:" + line.strip().split("=")[1]
                        return proc
        time.sleep(0.1)
    proc.kill()
    raise SystemExit("scn_server did not start; see %s/server.log" % workdir)


def loadtest(args: argparse.Namespace, mode: str, workdir: str) -> float:
    out = os.path.join(workdir, "load.json")
    cmd = [args.loadtest_bin, "--service", args.target, "--mode", mode, "-c", "1",
           "--pipeline", str(args.pipeline if mode == "stream" else 1), "-b", str(args.batch),
           "-z", str(args.duration), "--warmup", str(args.warmup), "--variants", "4",
           "--json", out, "--deadline-ms", "120000"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        report = json.load(f)
    if report["errors"]:
        raise SystemExit("scn_loadtest saw errors: %s" % report["errors_by_code"])
    return float(report["queries_per_second"])


def python_client(args: argparse.Namespace, mode: str, variants: List[np.ndarray]) -> float:
    import scn_client

    with scn_client.Client(args.target, timeout_s=120) as client:
        scene = client.upload_scene(table_scene(32768))
        obj = client.upload_object(box_surface(1024, np.array([0.06, 0.04, 0.10]),
                                               np.random.default_rng(2)).astype(np.float32))
        start = time.perf_counter()
        measure_from = start + args.warmup
        end = measure_from + args.duration
        counted = 0
        if mode == "stream":
            sent = [0]

            def batches():
                while time.perf_counter() < end:
                    yield variants[sent[0] % len(variants)]
                    sent[0] += 1

            for r in client.query_poses_stream(scene, obj, batches(),
                                               max_in_flight=args.pipeline):
                now = time.perf_counter()
                if measure_from <= now <= end:
                    counted += len(r.collides)
        else:
            i = 0
            while True:
                r = client.query_poses(scene, obj, variants[i % len(variants)])
                i += 1
                now = time.perf_counter()
                if now > end:
                    break
                if now >= measure_from:
                    counted += len(r.collides)
        return counted / args.duration


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", default="", help="an existing server (default: start one)")
    ap.add_argument("--server-bin", default=os.path.join(ROOT, "build/server/scn_server"))
    ap.add_argument("--loadtest-bin", default=os.path.join(ROOT, "build/bench/load/scn_loadtest"))
    ap.add_argument("--checker", default="learned")
    ap.add_argument("--model", default=os.path.join(ROOT, "models/compact-v2/model.scnmodel"))
    ap.add_argument("--batch", type=int, default=100_000, help="poses per request")
    ap.add_argument("--pipeline", type=int, default=2, help="stream: requests in flight")
    ap.add_argument("--duration", type=float, default=10.0, help="measured seconds per run")
    ap.add_argument("--warmup", type=float, default=2.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--modes", default="stream,unary")
    ap.add_argument("--json", default="")
    args = ap.parse_args()
    if args.checker != "learned":
        args.model = ""

    try:
        import scn_client  # noqa: F401 (installed, or on PYTHONPATH)
    except ImportError:  # the build tree's copy
        sys.path.insert(0, os.path.join(ROOT, "build/client/python/pkg"))
    workdir = tempfile.mkdtemp(prefix="scn_py_bench_")
    server = start_server(args, workdir) if not args.target else None
    variants = [random_poses(args.batch, 7000 + v) for v in range(4)]
    modes = args.modes.split(",")
    runs: Dict[str, Dict[str, List[float]]] = {m: {"loadtest": [], "python": []} for m in modes}
    try:
        for k in range(args.rounds):
            for mode in modes:
                # Alternate which side goes first, so drift in the machine's
                # load does not favour one.
                order = ("loadtest", "python") if k % 2 == 0 else ("python", "loadtest")
                for side in order:
                    rate = (loadtest(args, mode, workdir) if side == "loadtest"
                            else python_client(args, mode, variants))
                    runs[mode][side].append(rate)
                    print("round %d %-6s %-8s %9.0f poses/s" % (k + 1, mode, side, rate),
                          flush=True)
    finally:
        if server is not None:
            server.kill()
            server.wait()

    report = {"batch": args.batch, "pipeline": args.pipeline, "duration_s": args.duration,
              "rounds": args.rounds, "checker": args.checker, "modes": {}}
    print("\nmedians over %d rounds, %d poses a request, checker %s:" %
          (args.rounds, args.batch, args.checker))
    for mode in modes:
        lt = statistics.median(runs[mode]["loadtest"])
        py = statistics.median(runs[mode]["python"])
        ratios = [p / l for p, l in zip(runs[mode]["python"], runs[mode]["loadtest"])]
        report["modes"][mode] = {"loadtest_poses_per_s": lt, "python_poses_per_s": py,
                                 "ratio_of_medians": py / lt,
                                 "median_paired_ratio": statistics.median(ratios),
                                 "runs": runs[mode]}
        print("  %-6s scn_loadtest %9.0f   python %9.0f   python / loadtest %.2f "
              "(paired per round: median %.2f)" % (mode, lt, py, py / lt,
                                                   statistics.median(ratios)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
