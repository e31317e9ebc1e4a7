#!/usr/bin/env python3
"""Renders deploy/nginx/scn-balancer.conf.in into an nginx.conf.

The loopback scale-out test, scripts/bench_balancer.sh and the Kubernetes
ConfigMap use this one renderer, so the three configs cannot drift apart.
"""
import argparse
import os
import pwd
import re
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


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--listen", required=True, help="host:port nginx listens on")
    ap.add_argument("--server", action="append", default=[], help="replica host:port (repeat)")
    ap.add_argument("--run-dir", required=True, help="pid file and temp paths")
    ap.add_argument("--error-log", help="default: RUN_DIR/error.log")
    ap.add_argument("--access-log", help="default: RUN_DIR/access.log; off: none")
    ap.add_argument("--workers", default="1", help="worker_processes (a number or auto)")
    ap.add_argument("--user", default=None,
                    help="user directive; default: the current user when running as root "
                         "(nginx otherwise drops workers to nobody)")
    ap.add_argument("-o", "--output", default="-")
    a = ap.parse_args()
    user = a.user
    if user is None and os.geteuid() == 0:
        user = pwd.getpwuid(os.geteuid()).pw_name
    with open(TEMPLATE) as f:
        text = render(f.read(), a.listen, a.server, a.run_dir,
                      a.error_log or os.path.join(a.run_dir, "error.log"),
                      a.access_log or os.path.join(a.run_dir, "access.log"), a.workers, user)
    if a.output == "-":
        sys.stdout.write(text)
    else:
        with open(a.output, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
