"""The example script runs against a real server and writes its chart."""

import os
import subprocess
import sys

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "client", "python",
                       "examples", "depth_trajectory.py")


def test_depth_trajectory_example_writes_a_png(server, tmp_path):
    out = tmp_path / "trajectory.png"
    r = subprocess.run([sys.executable, EXAMPLE, "--target", server.target, "--steps", "200",
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "points from a 320x240 depth image" in r.stdout
    # The path crosses the first box: part of it, not all, collides.
    assert "collides on" in r.stdout and "of 200 poses" in r.stdout, r.stdout
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20_000
