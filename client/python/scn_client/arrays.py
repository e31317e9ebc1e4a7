"""NumPy inputs to the service's packed layouts (proto/scn/collision/v1).

Layouts on the wire, all row-major:
  points  n x 3 float32   [x y z], metres
  a pose  12 float32      [R00 R01 R02 R10 R11 R12 R20 R21 R22 tx ty tz]
  joints  Q x 7 float64   radians, joints 1..7 of the Franka Panda

Poses are accepted as (N, 4, 4) homogeneous matrices or (N, 12) rows; one
pose (for frames such as X_WM) as (4, 4) or (12,). Shapes are checked here;
values (finite, orthonormal rotations, ranges) are checked by the server,
which names the offending value.
"""

from typing import Optional

import numpy as np
import numpy.typing as npt

from .errors import invalid_argument

ArrayLike = npt.ArrayLike


def points_n3(points: ArrayLike, what: str) -> np.ndarray:
    """(n, 3) float32, C-contiguous."""
    a = np.asarray(points)
    if a.ndim != 2 or a.shape[1] != 3:
        raise invalid_argument("%s: expected an (n, 3) array of points, got shape %s"
                               % (what, a.shape))
    return np.ascontiguousarray(a, dtype=np.float32)


def _rows_from_matrices(m: np.ndarray, what: str) -> np.ndarray:
    # The bottom row is not sent: refuse matrices that are not rigid
    # transforms rather than silently dropping what they say.
    bottom = m[:, 3, :]
    if not np.allclose(bottom, [0.0, 0.0, 0.0, 1.0], atol=1e-6):
        bad = int(np.argmax(np.any(np.abs(bottom - [0.0, 0.0, 0.0, 1.0]) > 1e-6, axis=1)))
        raise invalid_argument("%s: pose %d's bottom row is %s, not [0 0 0 1]"
                               % (what, bad, bottom[bad].tolist()))
    rows = np.empty((m.shape[0], 12), dtype=np.float32)
    rows[:, :9] = m[:, :3, :3].reshape(-1, 9)
    rows[:, 9:] = m[:, :3, 3]
    return rows


def poses_n12(poses: ArrayLike, what: str = "poses") -> np.ndarray:
    """(N, 4, 4) or (N, 12) poses as (N, 12) float32 rows [R row-major | t]."""
    a = np.asarray(poses)
    if a.ndim == 3 and a.shape[1:] == (4, 4):
        return _rows_from_matrices(a, what)
    if a.ndim == 2 and a.shape[1] == 12:
        return np.ascontiguousarray(a, dtype=np.float32)
    raise invalid_argument("%s: expected (N, 4, 4) or (N, 12) poses, got shape %s"
                           % (what, a.shape))


def one_pose(pose: Optional[ArrayLike], what: str) -> Optional[np.ndarray]:
    """A single pose, (4, 4) or (12,), as 12 float32 values; None stays None."""
    if pose is None:
        return None
    a = np.asarray(pose)
    if a.shape == (4, 4):
        return _rows_from_matrices(a[None], what)[0]
    if a.shape == (12,):
        return a.astype(np.float32)
    raise invalid_argument("%s: expected a (4, 4) or (12,) pose, got shape %s" % (what, a.shape))


def joints_q7(q: ArrayLike, what: str = "q") -> np.ndarray:
    """(Q, 7) float64 joint angles, radians."""
    a = np.asarray(q)
    if a.ndim != 2 or a.shape[1] != 7:
        raise invalid_argument("%s: expected (Q, 7) joint angles, got shape %s" % (what, a.shape))
    return np.ascontiguousarray(a, dtype=np.float64)


def matrices_from_rows(rows: ArrayLike) -> np.ndarray:
    """(N, 12) rows [R row-major | t] back to (N, 4, 4) homogeneous matrices."""
    r = np.asarray(rows, dtype=np.float64).reshape(-1, 12)
    m = np.zeros((r.shape[0], 4, 4))
    m[:, :3, :3] = r[:, :9].reshape(-1, 3, 3)
    m[:, :3, 3] = r[:, 9:]
    m[:, 3, 3] = 1.0
    return m
