#!/usr/bin/env python3
"""Renders deploy/nginx/scn-balancer.conf.in into an nginx.conf.

The loopback scale-out test, scripts/bench_balancer.sh and the Kubernetes
ConfigMap use this one renderer, so the three configs cannot drift apart.
"""
import argparse
import os
import pwd
import re
import shlex
import subprocess
import sys

TEMPLATE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scn-balancer.conf.in")


def render(template, listen, servers, run_dir, error_log, access_log, workers, user):
    if not servers:
        raise ValueError("at least one --server is needed")
    values = {
        "@LISTEN@": listen,
        "@RUN_DIR@": run_dir,
        "@ERROR_LOG@": error_log,
        # "off" turns the access log off (benchmarks); a path logs in format scn.
        "@ACCESS_LOG@": access_log if access_log == "off" else f"{access_log} scn",
        "@WORKERS@": str(workers),
        "@USER_LINE@": f"user {user};" if user else "",
    }
    out = []
    for line in template.splitlines():
        if "@SERVER@" in line:
            out.extend(line.replace("@SERVER@", s) for s in servers)
            continue
        for k, v in values.items():
            line = line.replace(k, v)
        out.append(line)
    text = "\n".join(out) + "\n"
    leftover = re.findall(r"@[A-Z_]+@", text)
    if leftover:
        raise ValueError(f"unfilled placeholders: {sorted(set(leftover))}")
    return text


def refresh(path):
    """Renders `path` again from the arguments it records: a conf's first
    line (--record-args) or a ConfigMap's scn.render-args annotation, whose
    `nginx.conf: |` block is replaced (deploy/k8s/balancer.yaml)."""
    with open(path) as f:
        text = f.read()
    me = [sys.executable, os.path.abspath(__file__)]
    if path.endswith((".yaml", ".yml")):
        m = re.search(r"scn.render-args: >-\n\s+(.*)\n", text)
        conf = subprocess.run(me + shlex.split(m.group(1)), capture_output=True, text=True,
                              check=True).stdout
        block = "".join(("    " + l if l.strip() else "\n") if l.endswith("\n") else "    " + l
                        for l in conf.splitlines(keepends=True))
        text = re.sub(r"(  nginx.conf: \|\n)(.*?)(?=^---)", lambda mm: mm.group(1) + block,
                      text, count=1, flags=re.S | re.M)
    else:
        first = text.partition("\n")[0]
        args = shlex.split(first[len("# render_conf.py "):])
        text = first + "\n" + subprocess.run(me + args, capture_output=True, text=True,
                                              check=True).stdout
    with open(path, "w") as f:
        f.write(text)


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--refresh":
        for path in sys.argv[2:]:
            refresh(path)
        return
    ap = argparse.ArgumentParser(
        description=__doc__,
        epilog="render_conf.py --refresh FILE...: render files again from their recorded "
               "arguments (deploy/nginx/compose.conf, deploy/k8s/balancer.yaml)")
    ap.add_argument("--listen", required=True, help="host:port nginx listens on")
    ap.add_argument("--server", action="append", default=[], help="replica host:port (repeat)")
    ap.add_argument("--run-dir", required=True, help="pid file and temp paths")
    ap.add_argument("--error-log", help="default: RUN_DIR/error.log")
    ap.add_argument("--access-log", help="default: RUN_DIR/access.log; off: none")
    ap.add_argument("--workers", default="1", help="worker_processes (a number or auto)")
    ap.add_argument("--user", default=None,
                    help="user directive; default: the current user when running as root "
                         "(nginx otherwise drops workers to nobody)")
    ap.add_argument("--record-args", action="store_true",
                    help="first line: these arguments, so a check can render the file again")
    ap.add_argument("-o", "--output", default="-")
    a = ap.parse_args()
    user = a.user
    if user is None and os.geteuid() == 0:
        user = pwd.getpwuid(os.geteuid()).pw_name
    with open(TEMPLATE) as f:
        text = render(f.read(), a.listen, a.server, a.run_dir,
                      a.error_log or os.path.join(a.run_dir, "error.log"),
                      a.access_log or os.path.join(a.run_dir, "access.log"), a.workers, user)
    if a.record_args:
        args = [x for x in sys.argv[1:] if x != "--record-args"]
        if "-o" in args or "--output" in args:
            i = args.index("-o" if "-o" in args else "--output")
            del args[i:i + 2]
        text = "# render_conf.py " + " ".join(shlex.quote(x) for x in args) + "\n" + text
    if a.output == "-":
        sys.stdout.write(text)
    else:
        with open(a.output, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
