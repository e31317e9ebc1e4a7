"""Fixtures: a real scn_server on loopback, started per test module.

ctest sets SCN_SERVER_BIN (the built scn_server) and PYTHONPATH (the build
tree's scn_client package); see tests/client/CMakeLists.txt.
"""

import os
import subprocess
import tempfile
import time
from typing import Iterator, List

import numpy as np
import pytest

import scn_client

SERVER_BIN = os.environ.get("SCN_SERVER_BIN", "build/server/scn_server")


class Server:
    """scn_server as a child process on 127.0.0.1 with a free port."""

    def __init__(self, args: List[str]) -> None:
        self.dir = tempfile.mkdtemp(prefix="scn_py_client_")
        ports = os.path.join(self.dir, "ports")
        self.log_path = os.path.join(self.dir, "server.log")
        cmd = [SERVER_BIN, "--listen", "127.0.0.1:0", "--metrics-listen", "",
               "--port-file", ports, "--robot-points-per-link", "256", "--workers", "2",
               "--no-log-requests"] + args
        self._log = open(self.log_path, "w")
        self.process = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 60
        self.port = 0
        while time.monotonic() < deadline and self.process.poll() is None:
            if os.path.exists(ports):
                with open(ports) as f:
                    fields = dict(line.strip().split("=", 1) for line in f if "=" in line)
                if "grpc" in fields:
                    self.port = int(fields["grpc"])
                    break
            time.sleep(0.05)
        if not self.port:
            self.stop()
            raise RuntimeError("scn_server did not start: %s" % self.log())
        self.target = "127.0.0.1:%d" % self.port

    def log(self) -> str:
        with open(self.log_path) as f:
            return f.read()

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._log.close()


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    """point-distance (exact, the default) and learned-random (probabilistic,
    no model file needed) with robot support and default limits."""
    s = Server(["--checkers", "point-distance,learned-random"])
    yield s
    s.stop()


@pytest.fixture()
def client(server: Server) -> Iterator[scn_client.Client]:
    with scn_client.Client(server.target, timeout_s=30) as c:
        yield c


def table_scene(n: int = 8192, seed: int = 1) -> np.ndarray:
    """n points on a 1.0 x 1.6 m flat table top at z = 0 (frame M), float32."""
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(-0.5, 0.5, n), rng.uniform(-0.8, 0.8, n),
                 np.zeros(n)].astype(np.float32)


def box_object(n: int = 512, size=(0.06, 0.04, 0.10), seed: int = 2) -> np.ndarray:
    """n points on the surface of a box centred on its frame's origin."""
    rng = np.random.default_rng(seed)
    half = np.asarray(size) / 2
    p = rng.uniform(-1, 1, (n, 3)) * half
    axis = rng.integers(0, 3, n)
    p[np.arange(n), axis] = np.where(rng.random(n) < 0.5, -1, 1) * half[axis]
    return p.astype(np.float32)


def lifted(zs, xs=None) -> np.ndarray:
    """(N, 4, 4) identity-rotation poses at heights zs (and x offsets xs)."""
    zs = np.asarray(zs, dtype=np.float64)
    P = np.tile(np.eye(4), (len(zs), 1, 1))
    P[:, 2, 3] = zs
    if xs is not None:
        P[:, 0, 3] = xs
    return P
