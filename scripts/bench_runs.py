"""The episodes of rearrangement benchmark runs (scn_bench_rearrange --out
RUN): RUN/<method>/scene-<k>/ holds each episode's report.json and
planner.log. Shared by the scripts that read them."""
import glob
import os


def method_files(runs, name):
    """(run name, method name, sorted paths of `name` in its episodes) for
    every method folder of every run that has at least one."""
    for run in runs:
        for method_dir in sorted(glob.glob(os.path.join(run, "*", ""))):
            paths = sorted(glob.glob(os.path.join(method_dir, "scene-*", name)))
            if paths:
                yield (os.path.basename(os.path.normpath(run)),
                       os.path.basename(os.path.normpath(method_dir)), paths)
