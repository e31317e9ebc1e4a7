"""`pip install ./client/python` gives a package with its stubs inside."""

import os
import shutil
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def test_pip_install_ships_the_generated_stubs(tmp_path, server):
    # A copy of the two folders the build reads, so pip's in-tree build
    # leaves the checkout untouched.
    src = tmp_path / "src"
    shutil.copytree(os.path.join(ROOT, "client", "python"), src / "client" / "python",
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    shutil.copytree(os.path.join(ROOT, "proto"), src / "proto")
    venv = tmp_path / "venv"
    # Debian's grpcio, protobuf and numpy come from the system site packages;
    # nothing is fetched from an index.
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                   check=True)
    py = str(venv / "bin" / "python")
    r = subprocess.run([py, "-m", "pip", "install", "-q", "--no-build-isolation", "--no-index",
                        str(src / "client" / "python")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)  # the installed copy, not the build tree's
    probe = ("import scn_client, numpy as np\n"
             "from scn_client._proto.scn.collision.v1 import collision_service_pb2\n"
             "print(scn_client.__file__)\n"
             "with scn_client.Client(%r) as c:\n"
             "    print(c.health(wait_s=10))\n" % server.target)
    r = subprocess.run([py, "-c", probe], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert str(venv) in r.stdout and "SERVING" in r.stdout
