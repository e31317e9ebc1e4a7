#!/usr/bin/env python3
"""Structural check of deploy/k8s (no cluster needed).

The manifests parse; the StatefulSet's flags are scn_server flags (from
scn_server --help) and its ports, probes, headless Service, Prometheus
annotations and termination grace agree with those flags; the balancer's
ConfigMap is exactly deploy/nginx/scn-balancer.conf.in rendered with the
arguments it records, its upstreams are the StatefulSet's pods, and its
listen port is the Deployment's and Service's port; nginx accepts the
config (with the upstream names swapped for loopback, which resolve here).
The same for the docker-compose scale-out: deploy/nginx/compose.conf is the
template rendered with the arguments on its first line, and its upstreams
are the compose file's replicas. Exit 77 (skipped) without python3-yaml.
"""
import argparse
import collections
import os
import re
import shlex
import subprocess
import sys
import tempfile

try:
    import yaml
except ImportError:
    print("SKIP: python3-yaml is not installed (scripts/install_deps.sh)")
    sys.exit(77)

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def load(path):
    with open(path) as f:
        return [d for d in yaml.safe_load_all(f) if d]


def summary(name):
    """Prints the failures; the exit status."""
    for f in failures:
        print("FAIL:", f)
    print(f"{name}: {'FAILED' if failures else 'ok'} ({len(failures)} problems)")
    return 1 if failures else 0


def by_kind(docs, kind, name=None):
    out = [d for d in docs if d["kind"] == kind and (name is None or d["metadata"]["name"] == name)]
    check(len(out) == 1, f"expected one {kind} {name or ''}, found {len(out)}")
    return out[0] if out else {}


def flag_values(args):
    vals = {}
    for a in args:
        check(a.startswith("--") and "=" in a, f"argument {a!r} is not --flag=value")
        k, _, v = a.partition("=")
        vals[k] = v
    return vals


def port_of(address):
    return int(address.rsplit(":", 1)[1])


Help = collections.namedtuple("Help", "flags envs subcommands")


def help_of(binary):
    """What BINARY --help lists: its --flags, the (Env:NAME) variables it
    reads, and its subcommands (CLI11's layout)."""
    text = subprocess.run([binary, "--help"], capture_output=True, text=True).stdout
    _, _, subs = text.partition("\nSubcommands:\n")
    return Help(set(re.findall(r"(--[a-z][a-z0-9-]*)", text)),
                set(re.findall(r"\(Env:([A-Z][A-Z0-9_]*)\)", text)),
                set(re.findall(r"^  ([a-z][a-z0-9-]*) ", subs, re.M)))


def check_compose(a):
    with open(a.compose) as f:
        compose = yaml.safe_load(f)
    conf_path = os.path.join(os.path.dirname(a.compose), "nginx", "compose.conf")
    with open(conf_path) as f:
        text = f.read()
    first, _, _ = text.partition("\n")
    check(first.startswith("# render_conf.py "), "compose.conf does not record its arguments")
    args = shlex.split(first[len("# render_conf.py "):])
    rendered = subprocess.run([sys.executable, a.render] + args, capture_output=True, text=True,
                              check=True).stdout
    check(first + "\n" + rendered == text, "compose.conf differs from the rendered template (render_conf.py --refresh)")
    services = compose["services"]
    replicas = sorted(n for n, s in services.items()
                      if str(s.get("entrypoint", [""])[0]).endswith("scn_server"))
    grpc = {n: port_of(services[n]["environment"]["SCN_LISTEN"]) for n in replicas}
    servers = re.findall(r"^\s*server\s+(\S+)\s+max_fails=\d+", text, re.M)
    check(servers == [f"{n}:{grpc[n]}" for n in replicas],
          f"compose.conf upstreams {servers} are not the compose replicas {replicas}")
    bal = services.get("balancer", {})
    check(any(v.startswith("./nginx/compose.conf:") for v in bal.get("volumes", [])),
          "the compose balancer does not mount nginx/compose.conf")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--k8s", required=True)
    ap.add_argument("--server-bin", required=True)
    ap.add_argument("--render", required=True)
    ap.add_argument("--nginx", default="/usr/sbin/nginx")
    ap.add_argument("--compose", help="deploy/docker-compose.scaleout.yml")
    a = ap.parse_args()

    server_docs = load(os.path.join(a.k8s, "server.yaml"))
    balancer_docs = load(os.path.join(a.k8s, "balancer.yaml"))

    # --- the service -------------------------------------------------------
    sts = by_kind(server_docs, "StatefulSet")
    headless = by_kind(server_docs, "Service")
    known = help_of(a.server_bin).flags
    check("--listen" in known, "scn_server --help lists no --listen (is it the server binary?)")
    pod = sts["spec"]["template"]
    c = pod["spec"]["containers"][0]
    flags = flag_values(c["args"])
    for f in flags:
        check(f in known, f"StatefulSet flag {f} is not an scn_server flag")
    grpc_port, metrics_port = port_of(flags["--listen"]), port_of(flags["--metrics-listen"])
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}
    check(ports.get("grpc") == grpc_port, f"container port grpc {ports.get('grpc')} != --listen")
    check(ports.get("metrics") == metrics_port, "container port metrics != --metrics-listen")
    for probe in ("readinessProbe", "livenessProbe"):
        check(c.get(probe, {}).get("grpc", {}).get("port") == grpc_port,
              f"{probe} is not a grpc.health.v1 probe on the gRPC port")
    check(headless["spec"].get("clusterIP") == "None", "the Service is not headless")
    check(sts["spec"]["serviceName"] == headless["metadata"]["name"],
          "StatefulSet serviceName is not the headless Service")
    check(headless["spec"]["selector"].items() <= pod["metadata"]["labels"].items(),
          "headless Service selects no StatefulSet pod")
    svc_ports = {p["name"]: p for p in headless["spec"]["ports"]}
    check(svc_ports.get("grpc", {}).get("port") == grpc_port, "headless Service grpc port")
    check(svc_ports.get("metrics", {}).get("port") == metrics_port, "headless Service metrics port")
    ann = pod["metadata"].get("annotations", {})
    check(ann.get("prometheus.io/scrape") == "true", "no prometheus.io/scrape annotation")
    check(ann.get("prometheus.io/port") == str(metrics_port), "prometheus.io/port != metrics port")
    grace_ms = pod["spec"]["terminationGracePeriodSeconds"] * 1000
    drain = int(flags.get("--drain-grace-ms", 1000)) + int(flags.get("--shutdown-timeout-ms", 10000))
    check(grace_ms > drain, f"terminationGracePeriodSeconds ({grace_ms} ms) does not cover "
                            f"--drain-grace-ms + --shutdown-timeout-ms ({drain} ms)")
    mem = c["resources"]["requests"]["memory"]
    mem_bytes = int(mem[:-2]) * {"Mi": 2**20, "Gi": 2**30}[mem[-2:]]
    check(mem_bytes > int(flags.get("--cache-bytes", 2**30)),
          "memory request does not cover --cache-bytes")

    # --- the balancer ------------------------------------------------------
    cm = by_kind(balancer_docs, "ConfigMap")
    dep = by_kind(balancer_docs, "Deployment")
    bsvc = by_kind(balancer_docs, "Service")
    conf = cm["data"]["nginx.conf"]
    args = shlex.split(cm["metadata"]["annotations"]["scn.render-args"])
    rendered = subprocess.run([sys.executable, a.render] + args, capture_output=True, text=True,
                              check=True).stdout
    check(rendered == conf, "ConfigMap nginx.conf differs from the rendered template (render_conf.py --refresh)")
    check("hash $http_x_scn_route_key consistent;" in conf, "no consistent hash on the route key")
    check("grpc_pass grpc://" in conf, "no grpc_pass")
    servers = re.findall(r"^\s*server\s+(\S+)\s+max_fails=\d+", conf, re.M)
    name = sts["metadata"]["name"]
    expected = [f"{name}-{i}.{headless['metadata']['name']}:{grpc_port}"
                for i in range(sts["spec"]["replicas"])]
    check(servers == expected, f"upstreams {servers} are not the StatefulSet's pods {expected}")
    listen = re.search(r"^\s*listen\s+(\S+)\s+http2;", conf, re.M)
    check(listen is not None, "nginx listens without http2")
    nport = port_of(listen.group(1)) if listen else -1
    bc = dep["spec"]["template"]["spec"]["containers"][0]
    check({p["name"]: p["containerPort"] for p in bc["ports"]}.get("grpc") == nport,
          "balancer container port != nginx listen port")
    check(bsvc["spec"]["ports"][0]["targetPort"] in ("grpc", nport), "balancer Service targetPort")
    check(any(v.get("configMap", {}).get("name") == cm["metadata"]["name"]
              for v in dep["spec"]["template"]["spec"]["volumes"]), "ConfigMap not mounted")

    # nginx itself accepts the config (upstream names swapped for loopback).
    if os.access(a.nginx, os.X_OK):
        with tempfile.TemporaryDirectory() as d:
            local = list(args)
            for i, v in enumerate(local):
                if i > 0 and local[i - 1] == "--server":
                    local[i] = f"127.0.0.1:{20000 + i}"
                if i > 0 and local[i - 1] in ("--run-dir",):
                    local[i] = d
                if i > 0 and local[i - 1] in ("--error-log", "--access-log"):
                    local[i] = os.path.join(d, "log")
            local[local.index("--listen") + 1] = "127.0.0.1:1"
            path = os.path.join(d, "nginx.conf")
            subprocess.run([sys.executable, a.render] + local + ["-o", path], check=True)
            t = subprocess.run([a.nginx, "-t", "-p", d, "-c", path, "-e", os.path.join(d, "e")],
                               capture_output=True, text=True)
            check(t.returncode == 0, f"nginx -t rejects the config: {t.stderr}")
    else:
        print(f"note: {a.nginx} not found; nginx -t not run")

    if a.compose:
        check_compose(a)

    return summary("k8s_check")


if __name__ == "__main__":
    sys.exit(main())
