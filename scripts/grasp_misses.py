#!/usr/bin/env python3
"""Where the missed grasps of a rearrangement benchmark run went wrong
(scn_bench_rearrange --out RUN): per method, each grasp the simulator
refused as not antipodal, by which finger met the object off its friction
cone (left: the finger on the hand's +y; the planner's line names each
pad's planned contact, measured or inferred; logs written before
2026-12-25's label fix name them the other way round without pad
prediction), with the angles the simulator measured
and how much wider the fingers stopped than the planned width. Read from
the planner logs (RUN/<method>/scene-*/planner.log): the pre-grasp line
names the planned width and contacts, the grasp line the simulator's
verdict.

  scripts/grasp_misses.py RUN [RUN ...]
"""
import re
import statistics
import sys

from bench_runs import method_files

PLAN = re.compile(r"pre-grasp \d+ reached: width ([\d.]+) m.*left (measured|inferred) .*"
                  r"right (measured|inferred)")
MISS = re.compile(r"grasp at ([\d.]+) m: missed \(width ([\d.]+) m\).*not antipodal within "
                  r"the friction cone \(([\d.]+) deg\): left ([\d.]+) deg.*right ([\d.]+) deg")


def quartiles(values, scale=1.0):
    if len(values) < 2:
        return "-"
    return " / ".join(f"{scale * q:.0f}" for q in statistics.quantiles(values, n=4))


def main(runs):
    print("| run | method | not antipodal | off: left only | off: right only | off: both "
          "| a contact inferred | off angle quartiles (deg) | stopped wider by (mm, quartiles) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for run_name, method, logs in method_files(runs, "planner.log"):
        counts = {"left": 0, "right": 0, "both": 0}
        inferred = 0
        angles, wider = [], []
        for path in logs:
            plan = None
            with open(path, encoding="utf-8", errors="replace") as f:
                for line in f:
                    m = PLAN.search(line)
                    if m:
                        plan = m
                        continue
                    m = MISS.search(line)
                    if not m or plan is None:
                        continue
                    cone = float(m.group(3))
                    left, right = float(m.group(4)), float(m.group(5))
                    off_l, off_r = left > cone, right > cone
                    if not (off_l or off_r):
                        continue
                    counts["both" if off_l and off_r else "left" if off_l else "right"] += 1
                    inferred += "inferred" in (plan.group(2), plan.group(3))
                    angles.append(max(left if off_l else 0, right if off_r else 0))
                    wider.append(float(m.group(2)) - float(m.group(1)))
        print(f"| {run_name} | {method} | {sum(counts.values())} | {counts['left']} | "
              f"{counts['right']} | {counts['both']} | {inferred} | {quartiles(angles)} | "
              f"{quartiles(wider, 1000.0)} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1:])
