#!/usr/bin/env python3
"""The wrist looks' cost in a rearrangement benchmark run (scn_bench_rearrange
[--planner-arg=--views=N] --out RUN): per method, the looks issued, the
episode time spent on them (the planner's report.json state_seconds["look"]:
the MPPI calls and motions to the viewpoints, the capture and the fusion),
seconds per look, that time's share of the episodes' wall time, and the
objects the planner placed per minute of wall time and per minute of the
robot's (simulated) clock, which the machine's load does not stretch.

  scripts/look_times.py RUN [RUN ...]
"""
import json
import statistics
import sys

from bench_runs import method_files


def main(runs):
    print("| run | method | episodes | looks | look time | s per look (median over episodes) "
          "| share of wall time | placed (planner's count) | per wall minute | per robot minute |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for run_name, method, reports in method_files(runs, "report.json"):
        looks = look_s = wall_s = robot_s = 0.0
        moved = 0
        per_look = []
        for path in reports:
            with open(path) as f:
                r = json.load(f)
            n = sum(1 for c in r["policy_calls"] if c.get("command") == "look")
            s = r["state_seconds"].get("look", 0.0)
            looks += n
            look_s += s
            wall_s += r["wall_s"]
            moved += r["objects_moved"]
            if r["policy_calls"]:
                robot_s += r["policy_calls"][-1]["robot_time_s"]
            if n:
                per_look.append(s / n)
        median = statistics.median(per_look) if per_look else 0.0
        share = look_s / wall_s if wall_s else 0.0
        print(f"| {run_name} | {method} | {len(reports)} | "
              f"{int(looks)} | {look_s:.1f} s | {median:.2f} s | {100 * share:.0f}% | {moved} | "
              f"{60 * moved / wall_s if wall_s else 0:.2f} | "
              f"{60 * moved / robot_s if robot_s else 0:.2f} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
