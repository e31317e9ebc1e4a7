#!/usr/bin/env python3
"""Objects grasped again within one episode of a rearrangement benchmark run
(scn_bench_rearrange --out RUN), per method: successful grasps, the objects
they held, and the grasps of an object held before in the same episode (a
placed object taken again, or one dropped and picked up). Read from the
simulator's log (RUN/driver.log): each episode starts with a Reset line, and
each held grasp names the object under both fingers. The benchmark runs the
episodes scene by scene, every method in the order of RUN/rearrange.json.

  scripts/taken_again.py RUN [RUN ...]
"""
import collections
import json
import os
import re
import sys

HELD = re.compile(r"GripperGrasp: .* grasped true .*fingers on (\d+) / (\d+)")


def episodes(driver_log):
    """The held objects' ids of each episode, in the log's order."""
    out = []
    with open(driver_log) as f:
        for line in f:
            if "Reset:" in line:
                out.append([])
                continue
            m = HELD.search(line)
            if m and out and m.group(1) == m.group(2):
                out[-1].append(int(m.group(1)))
    return out


def main(runs):
    print("| run | method | grasps held | objects held | held again |")
    print("|---|---|---:|---:|---:|")
    for run in runs:
        with open(os.path.join(run, "rearrange.json")) as f:
            methods = [f"{m['checker']}/{m['variant']}" for m in json.load(f)["methods"]]
        held = collections.Counter()
        distinct = collections.Counter()
        for k, ids in enumerate(episodes(os.path.join(run, "driver.log"))):
            method = methods[k % len(methods)]
            held[method] += len(ids)
            distinct[method] += len(set(ids))
        for method in methods:
            print(f"| {os.path.basename(os.path.normpath(run))} | {method} | {held[method]} "
                  f"| {distinct[method]} | {held[method] - distinct[method]} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
