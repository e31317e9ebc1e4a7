#!/usr/bin/env python3
"""deploy/docker-compose.yml (with its override files, --override) against
the binaries it runs (no container runtime needed).

Static (always): the file parses; the image is a Dockerfile stage that holds
the build tree its paths name; every entrypoint and health-check binary is
one of the given build outputs at that path; every --flag in a command or
health check is in that binary's --help, and every environment variable is
one the binary reads (its (Env:NAME) markers); every ${VAR} has a default;
each service's listen ports are its published ports, its health check's
target and what Prometheus scrapes; the planner's --service and --driver
name services in the file at their listen ports; depends_on targets exist
(and have health checks where a healthy one is awaited); read-only mounts
exist; the planner's --out is mounted; the server's stop grace covers its
drain. Readable by docker-compose 1.29 as well as Compose v2: no top-level
`name:`, no `required:` in depends_on, so a service outside a profile may
not depend on a profiled one in the main file: that dependency lives in an
override file used with the profile (docker-compose.sim.yml), which may
only add depends_on to services of the main file, on services of a profile.

--loopback DIR also runs the files' own commands (main file and overrides
merged, as `-f main -f override` merges them) on loopback: hosts become
127.0.0.1, listen ports free ones, mounts their host folders, with the
compose variables of --set (a tiny episode): scn_server and scn_sim_driver
start in depends_on order and must pass their health-check commands, the
planner must exit 0 and write report.json, /metrics must answer, and
SIGTERM must stop each service with exit 0 within its stop_grace_period.
Exit 77 (skipped) without python3-yaml.
"""
import argparse
import copy
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from k8s_check import check, failures, help_of, port_of, summary  # noqa: E402  (exits 77 without yaml)
import yaml  # noqa: E402

IMAGE_ROOT = "/src/build/"  # where the Dockerfile's build stage builds
VAR = re.compile(r"\$(?:\$|\{([A-Za-z_][A-Za-z0-9_]*)(?:(:?-)([^}]*))?\}|([A-Za-z_][A-Za-z0-9_]*))")


def interpolate(node, env, used):
    """Compose's ${VAR}, ${VAR:-default}, ${VAR-default}, $VAR and $$ on
    every string; records each variable and whether it has a default."""
    if isinstance(node, dict):
        return {k: interpolate(v, env, used) for k, v in node.items()}
    if isinstance(node, list):
        return [interpolate(v, env, used) for v in node]
    if not isinstance(node, str):
        return node

    def one(m):
        if m.group(0) == "$$":
            return "$"
        name = m.group(1) or m.group(4)
        used[name] = used.get(name, False) or m.group(2) is not None
        value = env.get(name)
        if m.group(2) == ":-" and not value:
            return m.group(3)
        if m.group(2) == "-" and value is None:
            return m.group(3)
        return value or ""

    return VAR.sub(one, node)


def seconds(duration):
    m = re.fullmatch(r"(\d+)(ms|s|m)", str(duration))
    check(m is not None, f"duration {duration!r} is not N(ms|s|m)")
    return int(m.group(1)) * {"ms": 0.001, "s": 1, "m": 60}[m.group(2)] if m else 0


def flag_value(args, flag):
    return args[args.index(flag) + 1] if flag in args[:-1] else None


class Service:
    """One image service: its binary, command, environment and addresses."""

    def __init__(self, name, spec, a):
        self.name, self.spec = name, spec
        entry = spec.get("entrypoint", [])
        self.image_bin = entry[0] if entry else ""
        self.bin = a.resolve(self.image_bin)
        self.help = help_of(self.bin) if self.bin else None
        self.args = list(entry[1:]) + list(spec.get("command", []))
        self.env = {k: str(v) for k, v in (spec.get("environment") or {}).items()}
        # gRPC and metrics listen addresses: the flag, else the variable.
        self.listen = flag_value(self.args, "--listen") or self.env.get("SCN_LISTEN")
        self.metrics = flag_value(self.args, "--metrics-listen") or self.env.get("SCN_METRICS_LISTEN")
        self.health = (spec.get("healthcheck") or {}).get("test", [])
        self.mounts = [v.split(":") for v in spec.get("volumes", [])]

    def listen_ports(self):
        return [port_of(x) for x in (self.listen, self.metrics) if x]


class Args:
    """The command line, and image paths resolved in the build tree."""

    def __init__(self, ns):
        self.ns = ns
        self.binaries = {os.path.realpath(b) for b in ns.binary}

    def resolve(self, image_path):
        """An image path under /src/build -> the build output it names."""
        check(image_path.startswith(IMAGE_ROOT), f"{image_path} is not under {IMAGE_ROOT}")
        local = os.path.join(self.ns.build_dir, image_path[len(IMAGE_ROOT):])
        ok = os.path.realpath(local) in self.binaries and os.access(local, os.X_OK)
        check(ok, f"{image_path}: {local} is not one of the built binaries {sorted(self.binaries)}")
        return local if ok else None


def check_image(compose, dockerfile):
    """The image's stage descends from the stage that runs scripts/build.sh in /src."""
    with open(dockerfile) as f:
        text = f.read()
    stages, body = {}, {}
    for m in re.finditer(r"^FROM\s+(\S+)\s+AS\s+(\S+)\s*\n(.*?)(?=^FROM|\Z)", text, re.M | re.S):
        stages[m.group(2)], body[m.group(2)] = m.group(1), m.group(3)
    targets = {s["build"].get("target") for s in compose["services"].values() if "build" in s}
    check(len(targets) == 1, f"services build different Dockerfile targets {targets}")
    stage = next(iter(targets)) or list(stages)[-1]  # no target: the last stage
    seen = []
    while stage in stages and "scripts/build.sh" not in body[stage]:
        seen.append(stage)
        stage = stages[stage]
    check(stage in body and "WORKDIR /src" in body[stage],
          f"Dockerfile stage {targets} does not descend from the /src build stage (via {seen})")


def check_static(compose, a, merged=None):
    services = compose["services"]
    image = {n: Service(n, s, a) for n, s in services.items() if "build" in s}
    for name in ("scn-server", "sim-driver", "planner"):
        check(name in image, f"no image service {name}")
    if failures:
        return image
    for svc in image.values():
        if not svc.help:
            continue
        for arg in svc.args:
            if arg.startswith("--"):
                check(arg.split("=")[0] in svc.help.flags,
                      f"{svc.name}: {arg} is not a {os.path.basename(svc.bin)} flag")
        for var in svc.env:
            check(var in svc.help.envs,
                  f"{svc.name}: {os.path.basename(svc.bin)} reads no variable {var}")
        # The health check: a built client, its flags, a subcommand, our port.
        if svc.health:
            check(svc.health[0] == "CMD", f"{svc.name}: health check is not exec form")
            client = a.resolve(svc.health[1])
            if client:
                h = help_of(client)
                for arg in svc.health[2:]:
                    check(not arg.startswith("--") or arg in h.flags,
                          f"{svc.name}: health check flag {arg} is not a {svc.health[1]} flag")
                check(svc.health[-1] in h.subcommands,
                      f"{svc.name}: health check subcommand {svc.health[-1]} unknown")
                target = flag_value(svc.health, "--target") or ""
                check(target.startswith("localhost:") and svc.listen and
                      port_of(target) == port_of(svc.listen),
                      f"{svc.name}: health check target {target} is not its listen port")
        # Published ports are the ports it listens on, and each of those is published.
        published = {int(str(p).split(":")[-1]) for p in svc.spec.get("ports", [])}
        if published or svc.listen:
            check(published == set(svc.listen_ports()),
                  f"{svc.name}: ports {sorted(published)} != listen ports {svc.listen_ports()}")
        for m in svc.mounts:
            if m[-1] == "ro":
                host = os.path.join(os.path.dirname(a.ns.compose), m[0])
                check(os.path.exists(host), f"{svc.name}: mount {m[0]} does not exist")
                # Files the service is told about under that mount exist too.
                for v in list(svc.env.values()) + svc.args:
                    if v.startswith(m[1] + "/"):
                        check(os.path.exists(host + v[len(m[1]):]), f"{svc.name}: {v} is not in {m[0]}")

    # The planner's two peers are services of this file at their listen ports.
    planner = image.get("planner")
    for flag, peer in (("--service", "scn-server"), ("--driver", "sim-driver")):
        addr = flag_value(planner.args, flag) if planner else None
        host = addr.rsplit(":", 1)[0] if addr else None
        check(host == peer and image[peer].listen and port_of(addr) == port_of(image[peer].listen),
              f"planner {flag} {addr} is not {peer} at its listen port")
    out = flag_value(planner.args, "--out") if planner else None
    check(out is not None and any(m[1] == out for m in planner.mounts),
          f"planner --out {out} is not a mounted folder")

    for name, spec in services.items():
        for dep, cond in depends(spec).items():
            cond = cond or {}
            check(dep in services, f"{name} depends on a missing service {dep}")
            if dep not in services:
                continue
            if cond.get("condition") == "service_healthy":
                check("healthcheck" in services[dep], f"{name} awaits {dep} healthy; it has no health check")
            if services[dep].get("profiles") and not spec.get("profiles"):
                check(False, f"{name} needs {dep}, which is only in profiles "
                      f"{services[dep]['profiles']}: without the profile Compose refuses to start "
                      f"{name}; put the dependency in an override file used with the profile")

    # With the overrides: what they add is awaited the same way.
    for name, spec in (merged or {}).get("services", {}).items():
        for dep, cond in depends(spec).items():
            if (cond or {}).get("condition") == "service_healthy" and dep in services:
                check("healthcheck" in services[dep], f"{name} awaits {dep} healthy; it has no health check")

    # Prometheus (the file it mounts) scrapes the server's metrics port.
    prom_files = [v.split(":")[0] for s in services.values() for v in s.get("volumes", [])
                  if ":/etc/prometheus/prometheus.yml" in v]
    check(len(prom_files) == 1, f"{len(prom_files)} services mount a prometheus.yml")
    if len(prom_files) != 1:
        return image
    with open(os.path.join(os.path.dirname(a.ns.compose), prom_files[0])) as f:
        prom = yaml.safe_load(f)
    scraped = [t for job in prom["scrape_configs"] for sc in job["static_configs"] for t in sc["targets"]]
    server = image.get("scn-server")
    check(server and server.metrics and f"scn-server:{port_of(server.metrics)}" in scraped,
          f"prometheus.yml scrapes {scraped}, not scn-server's metrics port")
    if server:
        drain_ms = (int(server.env.get("SCN_DRAIN_GRACE_MS", 1000)) +
                    int(server.env.get("SCN_SHUTDOWN_TIMEOUT_MS", 10000)))
        check(seconds(server.spec.get("stop_grace_period", "10s")) * 1000 > drain_ms,
              f"scn-server stop_grace_period does not cover drain + shutdown ({drain_ms} ms)")
    return image


def depends(spec):
    """depends_on in its long form: {service: {condition...}}."""
    deps = spec.get("depends_on") or {}
    return dict(deps) if isinstance(deps, dict) else {d: {} for d in deps}


def check_portable(compose, label):
    """Keys docker-compose 1.29 rejects (Compose 2.20 and later only)."""
    check("name" not in compose, f"{label}: top-level `name:` (docker-compose 1.29 rejects it; "
          "COMPOSE_PROJECT_NAME in .env names the project)")
    for name, spec in (compose.get("services") or {}).items():
        for dep, cond in depends(spec).items():
            check("required" not in (cond or {}),
                  f"{label}: {name} depends_on {dep} has `required:` (docker-compose 1.29 rejects it)")


def merge_override(compose, override, label):
    """`-f main -f override`: the override adds depends_on entries to services
    of the main file, on services of a profile, and nothing else."""
    check_portable(override, label)
    services = compose["services"]
    for name, spec in (override.get("services") or {}).items():
        check(name in services, f"{label}: {name} is not a service of the main file")
        extra = set(spec) - {"depends_on"}
        check(not extra, f"{label}: {name} sets {sorted(extra)}; an override only adds depends_on")
        if name not in services:
            continue
        for dep, cond in depends(spec).items():
            check(dep in services and services[dep].get("profiles"),
                  f"{label}: {name} depends on {dep}, which is not a profiled service of the main file")
        services[name]["depends_on"] = dict(depends(services[name]), **depends(spec))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback(compose_raw, a, settings):
    """Runs scn-server, sim-driver and planner from the file's commands."""
    used = {}
    compose = interpolate(compose_raw, settings, used)
    for name in settings:
        check(name in used, f"--set {name}: the compose file uses no such variable")
    image = {n: Service(n, s, a) for n, s in compose["services"].items() if "build" in s}
    if failures:
        return
    compose_dir = os.path.dirname(a.ns.compose)
    ports = {}  # (service, container port) -> loopback port
    for svc in image.values():
        for p in svc.listen_ports():
            ports[(svc.name, p)] = free_port()

    def local(svc, value):
        if ":" in value and re.fullmatch(r"[\w.-]+:\d+", value):
            host, port = value.rsplit(":", 1)
            owner = svc.name if host in ("0.0.0.0", "localhost") else host
            if (owner, int(port)) in ports:
                return f"127.0.0.1:{ports[(owner, int(port))]}"
        for m in svc.mounts:
            if value == m[1] or value.startswith(m[1] + "/"):
                base = m[0] if m[-1] == "ro" else os.path.join(a.ns.loopback, m[1].strip("/"))
                return os.path.normpath(os.path.join(compose_dir, base)) + value[len(m[1]):]
        return value

    def argv(svc, tokens):
        return [a.resolve(tokens[0])] + [local(svc, t) for t in tokens[1:]]

    base_env = {k: v for k, v in os.environ.items() if not k.startswith("SCN_")}
    procs, logs = {}, {}

    def start(svc):
        for m in svc.mounts:
            if m[-1] != "ro":
                os.makedirs(local(svc, m[1]), exist_ok=True)
        env = dict(base_env, **{k: local(svc, v) for k, v in svc.env.items()})
        logs[svc.name] = os.path.join(a.ns.loopback, svc.name + ".log")
        cmd = argv(svc, [svc.image_bin] + svc.args)
        shown = " ".join(f"{k}={env[k]}" for k in svc.env)
        print(f"{svc.name}: {shown + ' ' if shown else ''}{' '.join(cmd)}", flush=True)
        with open(logs[svc.name], "w") as log:
            procs[svc.name] = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)

    def tail(name):
        with open(logs[name]) as f:
            return "".join(f.readlines()[-30:])

    def healthy(svc, limit_s=90):
        # Each try gets the health check's timeout, as Docker gives it (a
        # client may wait longer than that for a peer that is not up yet).
        cmd = argv(svc, svc.health[1:])
        timeout = seconds(svc.spec["healthcheck"].get("timeout", "30s"))
        deadline = time.monotonic() + limit_s
        while time.monotonic() < deadline and procs[svc.name].poll() is None:
            try:
                if subprocess.run(cmd, capture_output=True, timeout=timeout).returncode == 0:
                    return True
            except subprocess.TimeoutExpired:
                pass
            time.sleep(0.3)
        return False

    # Services (a health check) in depends_on order, each healthy before the
    # next starts; jobs (no health check, restart "no": the planner) run to
    # their end.
    order = start_order(compose["services"], image)
    try:
        for name in order:
            svc = image[name]
            start(svc)
            if svc.health:
                ok = healthy(svc)
                check(ok, f"{name} never passed its health check:\n{tail(name)}")
                if not ok:
                    return
                continue
            check(svc.spec.get("restart") == "no", f"{name} has no health check and restarts")
            limit = float(flag_value(svc.args, "--time-limit") or 60) + 60
            try:
                code = procs[name].wait(timeout=limit)
            except subprocess.TimeoutExpired:
                code = "killed after %.0f s" % limit
            check(code == 0, f"{name} exit {code}:\n{tail(name)}")
        check_report(image["planner"], local, a.ns.min_moved, tail)
        metrics = local(image["scn-server"], image["scn-server"].metrics)
        body = urllib.request.urlopen(f"http://{metrics}/metrics", timeout=5).read().decode()
        # The planner's calls reached this server's counters.
        check(re.search(r"^scn_rpc_requests_total\{.*\} [1-9]", body, re.M) is not None,
              f"scn-server /metrics at {metrics} counts no RPC")
    finally:
        # Jobs are killed; services must drain on SIGTERM within their grace.
        for name in reversed([n for n in order if n in procs]):
            p = procs[name]
            if p.poll() is not None:
                continue
            if not image[name].health:
                p.kill()
                p.wait()
                continue
            p.terminate()
            grace = seconds(image[name].spec.get("stop_grace_period", "10s"))
            try:
                check(p.wait(timeout=grace) == 0, f"{name} exited {p.returncode} on SIGTERM")
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
                check(False, f"{name} outlived its stop_grace_period ({grace} s) after SIGTERM")


def start_order(services, names):
    """NAMES ordered so each comes after the services it depends on."""
    order = []

    def visit(name, path):
        check(name not in path, f"depends_on cycle through {name}")
        if name in order or name in path:
            return
        for dep in services[name].get("depends_on", {}):
            if dep in names:
                visit(dep, path + (name,))
        order.append(name)

    for name in names:
        visit(name, ())
    return order


def check_report(planner, local, min_moved, tail):
    """The planner's report.json: written, the episode done, enough moved."""
    path = os.path.join(local(planner, flag_value(planner.args, "--out")), "report.json")
    if not os.path.exists(path):
        check(False, f"planner wrote no {path}:\n{tail('planner')}")
        return
    with open(path) as f:
        report = json.load(f)
    print(f"planner: outcome {report.get('outcome')}, {report.get('objects_moved')} moved, "
          f"{report.get('perceptions')} perceptions; report {path}")
    check(report.get("outcome") == "done", f"planner outcome {report.get('outcome')}")
    check(report.get("objects_moved", 0) >= min_moved,
          f"planner moved {report.get('objects_moved')} objects, not {min_moved}:\n{tail('planner')}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--compose", required=True, help="deploy/docker-compose.yml")
    ap.add_argument("--dockerfile", required=True)
    ap.add_argument("--build-dir", required=True, help="the tree the image's /src/build holds")
    ap.add_argument("--binary", action="append", default=[], help="a built binary (repeat)")
    ap.add_argument("--override", action="append", default=[], metavar="FILE",
                    help="an override compose file, merged as -f main -f FILE (repeat)")
    ap.add_argument("--loopback", metavar="DIR", help="also run the services here")
    ap.add_argument("--set", action="append", default=[], metavar="VAR=VALUE",
                    help="compose variable for the loopback run (repeat)")
    ap.add_argument("--min-moved", type=int, default=0, help="loopback: objects the planner must move")
    a = Args(ap.parse_args())
    with open(a.ns.compose) as f:
        raw = yaml.safe_load(f)
    check_portable(raw, os.path.basename(a.ns.compose))
    merged_raw = copy.deepcopy(raw)
    for path in a.ns.override:
        with open(path) as f:
            merge_override(merged_raw, yaml.safe_load(f) or {}, os.path.basename(path))
    used = {}
    compose = interpolate(raw, {}, used)
    merged = interpolate(merged_raw, {}, used)
    for name, has_default in used.items():
        check(has_default, f"${{{name}}} has no default: `docker compose up` would need it set")
    check_image(compose, a.ns.dockerfile)
    check_static(compose, a, merged)
    if a.ns.loopback and not failures:
        # A fresh folder each run, so an old report.json cannot pass for a
        # new one; only a folder this script made is emptied.
        a.ns.loopback = os.path.abspath(a.ns.loopback)
        marker = os.path.join(a.ns.loopback, ".compose_check")
        if os.path.exists(marker):
            shutil.rmtree(a.ns.loopback)
        if os.path.isdir(a.ns.loopback) and os.listdir(a.ns.loopback):
            print(f"--loopback {a.ns.loopback}: not empty and not made by this script")
            return 2
        os.makedirs(a.ns.loopback, exist_ok=True)
        open(marker, "w").close()
        # ctest's timeout sends SIGTERM: stop the services on the way out.
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
        loopback(merged_raw, a, dict(s.split("=", 1) for s in a.ns.set))
    return summary("compose_check")


if __name__ == "__main__":
    sys.exit(main())
