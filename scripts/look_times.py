#!/usr/bin/env python3
"""The wrist looks' cost in a rearrangement benchmark run (scn_bench_rearrange
--planner-arg=--views=N --out RUN): per method, the looks issued, the
episode time spent on them (the planner's report.json state_seconds["look"]:
the MPPI calls and motions to the viewpoints, the capture and the fusion),
seconds per look, and that time's share of the episodes' wall time.

  scripts/look_times.py RUN [RUN ...]
"""
import glob
import json
import os
import statistics
import sys


def main(runs):
    print("| run | method | episodes | looks | look time | s per look (median over episodes) "
          "| share of episode time |")
    print("|---|---|---|---|---|---|---|")
    for run in runs:
        for method_dir in sorted(glob.glob(os.path.join(run, "*", ""))):
            reports = sorted(glob.glob(os.path.join(method_dir, "scene-*", "report.json")))
            if not reports:
                continue
            looks = look_s = wall_s = 0.0
            per_look = []
            for path in reports:
                with open(path) as f:
                    r = json.load(f)
                n = sum(1 for c in r["policy_calls"] if c.get("command") == "look")
                s = r["state_seconds"].get("look", 0.0)
                looks += n
                look_s += s
                wall_s += r["wall_s"]
                if n:
                    per_look.append(s / n)
            median = statistics.median(per_look) if per_look else float("nan")
            share = look_s / wall_s if wall_s else float("nan")
            print(f"| {os.path.basename(os.path.normpath(run))} | "
                  f"{os.path.basename(os.path.normpath(method_dir))} | {len(reports)} | "
                  f"{int(looks)} | {look_s:.1f} s | {median:.2f} s | {100 * share:.0f}% |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
