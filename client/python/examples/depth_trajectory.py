#!/usr/bin/env python3
"""Collision probabilities along an object trajectory, from a depth image.

A pinhole camera looks at a table with two boxes on it; its depth image
(ray-cast here, 1 mm noise) is back-projected into a point cloud in the
camera frame C and moved into the robot base frame W by the camera pose
X_WC. The cloud is uploaded with X_WM, where the checker's table volume sits
in W; a box-shaped object then slides across the table through the first
box, turning as it goes; the server scores every pose X_WO along the path,
and the script plots the probabilities (and where the path collides) next to
a top view of the cloud, written as a PNG:

    PYTHONPATH=build/client/python/pkg /usr/bin/python3 \\
        client/python/examples/depth_trajectory.py --target localhost:50051 --out traj.png

Frames: W the robot base, C the camera (x right, y down, z forward), M the
checker's model frame (table top at z = 0, its centre at the origin), O the
object. Units: metres and radians.
"""

import argparse
import sys

import numpy as np

import scn_client

# The workcell, in M: the 1.0 x 1.6 m table top at z = 0 and two boxes on it
# (centre, full size).
TABLE_HALF_M = np.array([0.5, 0.8])
BOXES_M = [(np.array([0.0, 0.0, 0.1]), np.array([0.2, 0.2, 0.2])),
           (np.array([0.25, 0.35, 0.075]), np.array([0.1, 0.1, 0.15]))]
OBJECT_SIZE = np.array([0.06, 0.04, 0.10])


def pose(R: np.ndarray, t) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = t
    return X


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def look_at(eye, target) -> np.ndarray:
    """R_WC of a camera at `eye` looking at `target` (C: x right, y down, z forward)."""
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return np.c_[x, np.cross(z, x), z]


def render_depth(X_MC: np.ndarray, width: int, height: int, f_px: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Depth (metres along the camera's z axis; 0: no return) of the table and
    boxes, seen from camera pose X_MC."""
    u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    # Rays with unit z in C: the ray parameter is the depth itself.
    rays_C = np.stack([(u - width / 2) / f_px, (v - height / 2) / f_px, np.ones_like(u)], -1)
    d_M = rays_C @ X_MC[:3, :3].T
    o_M = X_MC[:3, 3]
    depth = np.full(u.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o_M[2] / d_M[..., 2]
        hit = (t > 0) & np.all(np.abs(o_M[:2] + t[..., None] * d_M[..., :2]) <= TABLE_HALF_M, -1)
        depth = np.where(hit, t, depth)
        for c, s in BOXES_M:  # slab test against each axis-aligned box
            lo = (c - s / 2 - o_M) / d_M
            hi = (c + s / 2 - o_M) / d_M
            t_near = np.max(np.minimum(lo, hi), -1)
            t_far = np.min(np.maximum(lo, hi), -1)
            hit = (t_near <= t_far) & (t_near > 0)
            depth = np.where(hit & (t_near < depth), t_near, depth)
    depth[~np.isfinite(depth)] = 0.0
    noisy = depth + rng.normal(0.0, 0.001, depth.shape) * (depth > 0)
    return noisy.astype(np.float32)


def back_project(depth: np.ndarray, f_px: float) -> np.ndarray:
    """(n, 3) points in C from a depth image (pixels with depth 0 dropped)."""
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    valid = depth > 0
    z = depth[valid]
    return np.c_[(u[valid] - w / 2) / f_px * z, (v[valid] - h / 2) / f_px * z, z]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", default="localhost:50051")
    ap.add_argument("--token", default=None, help="bearer token, if the server needs one")
    ap.add_argument("--checker", default=None, help="checker to encode with (default: the server's)")
    ap.add_argument("--steps", type=int, default=400, help="poses along the path")
    ap.add_argument("--out", default="depth_trajectory.png")
    args = ap.parse_args()

    # The table volume 0.6 m in front of the base and 0.1 m below it, turned
    # by 0.2 rad; the camera 1.1 m above the base, behind and left of the table.
    X_WM = pose(rot_z(0.2), [0.6, 0.0, -0.1])
    eye_W = np.array([0.0, 0.5, 1.0])
    X_WC = pose(look_at(eye_W, X_WM[:3, 3]), eye_W)
    X_MC = np.linalg.inv(X_WM) @ X_WC
    f_px = 280.0
    depth = render_depth(X_MC, 320, 240, f_px, np.random.default_rng(7))
    cloud_C = back_project(depth, f_px)
    cloud_W = cloud_C @ X_WC[:3, :3].T + X_WC[:3, 3]

    # The object's path in M: across the table 4 cm above it, through the
    # first box, turning half a turn; then into W for the query.
    s = np.linspace(0.0, 1.0, args.steps)
    X_MO = np.array([pose(rot_z(np.pi * si), [-0.45 + 0.9 * si, -0.05 + 0.1 * si, 0.09])
                     for si in s])
    X_WO = X_WM @ X_MO

    rng = np.random.default_rng(3)
    half = OBJECT_SIZE / 2
    cloud_O = rng.uniform(-1, 1, (1024, 3)) * half
    axis = rng.integers(0, 3, len(cloud_O))
    cloud_O[np.arange(len(cloud_O)), axis] = np.sign(rng.uniform(-1, 1, len(cloud_O))) * half[axis]

    with scn_client.Client(args.target, token=args.token) as client:
        scene = client.upload_scene(cloud_W, X_WM=X_WM, checker=args.checker)
        obj = client.upload_object(cloud_O, checker=args.checker)
        print("scene %s: %d points from a %dx%d depth image (%d kept, %d outside the volume)"
              % (scene.id, len(cloud_W), depth.shape[1], depth.shape[0], scene.info.points_kept,
                 scene.info.points_outside))
        r = client.query_poses(scene, obj, X_WO)
        client.release(scene, obj)

    hits = np.flatnonzero(r.collides)
    if len(hits):
        print("collides on %d of %d poses, path fraction %.2f to %.2f (checker %s, threshold %.2f)"
              % (len(hits), len(s), s[hits[0]], s[hits[-1]], scene.checker, r.threshold))
    else:
        print("no collision along the path (checker %s)" % scene.checker)

    import matplotlib
    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt

    fig, (top, curve) = plt.subplots(1, 2, figsize=(12, 4.5))
    cloud_M = (cloud_W - X_WM[:3, 3]) @ X_WM[:3, :3]
    top.scatter(cloud_M[:, 0], cloud_M[:, 1], c=cloud_M[:, 2], s=0.5, cmap="viridis")
    path = top.scatter(X_MO[:, 0, 3], X_MO[:, 1, 3], c=r.probability, cmap="inferno_r",
                       vmin=0, vmax=1, s=6)
    fig.colorbar(path, ax=top, label="collision probability")
    top.set(title="depth cloud (colour: height) and object path, table frame M",
            xlabel="x_M (m)", ylabel="y_M (m)", aspect="equal")
    curve.plot(s, r.probability, lw=1.5, label="probability")
    curve.axhline(r.threshold, color="grey", ls="--", label="threshold %.2f" % r.threshold)
    curve.fill_between(s, 0, 1, where=r.collides, color="red", alpha=0.15, label="collides")
    curve.set(title="%s along the path" % scene.checker, xlabel="path fraction",
              ylabel="probability", ylim=(-0.02, 1.02))
    curve.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print("wrote %s" % args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
