"""Handles and results returned by scn_client.Client.

Frames (as in proto/scn/collision/v1/collision_service.proto; X_AB is the
pose of frame B in frame A): W the caller's world frame, M the checker's
model frame (the learned model: table top at z = 0, its centre at the
origin), O an object's own frame, B the robot base (panda_link0), H the hand
(panda_hand). Units: metres and radians.
"""

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np


@dataclass(frozen=True)
class EncodingInfo:
    """What the server made of an uploaded cloud."""
    checker: str
    points_in: int        # points given
    points_kept: int      # points the encoding uses
    points_outside: int   # scene points dropped outside the volume
    encode_seconds: float
    bytes: int            # what the encoding costs in the server's cache
    centroid_O: Optional[np.ndarray]  # objects: centroid of the cloud in O (3,), metres


@dataclass(frozen=True, eq=False)
class Scene:
    """An uploaded scene cloud. `id` is a content hash ("scene-<32 hex>") of
    the points, X_WM and the checker: the same upload is the same id.

    The client keeps the cloud (`points_W`, `X_WM`) so that it can upload it
    again when a server has lost it (a restart, an eviction, a failover)."""
    id: str
    checker: str
    cache_hit: bool
    info: EncodingInfo
    points_W: np.ndarray = field(repr=False)       # (n, 3) float32, metres, in W
    X_WM: Optional[np.ndarray] = field(repr=False)  # 12 float32; None: W is M


@dataclass(frozen=True, eq=False)
class Object:
    """An uploaded object cloud ("object-<32 hex>"), points in its frame O."""
    id: str
    checker: str
    cache_hit: bool
    info: EncodingInfo
    points_O: np.ndarray = field(repr=False)  # (n, 3) float32, metres, in O


class PoseResult(tuple):
    """(collides, probability) for N poses, unpackable as a pair.

    collides: bool (N,), probability > threshold. probability: float32 (N,)
    in [0, 1] (0 or 1 from exact checkers). Also `out_of_volume` (bool (N,):
    the object's centroid lies outside the scene volume, so the pose was not
    scored and its probability is 0) and `threshold` (the one applied)."""

    out_of_volume: np.ndarray
    threshold: float

    def __new__(cls, collides: np.ndarray, probability: np.ndarray, out_of_volume: np.ndarray,
                threshold: float) -> "PoseResult":
        self = super().__new__(cls, (collides, probability))
        self.out_of_volume = out_of_volume
        self.threshold = threshold
        return self

    @property
    def collides(self) -> np.ndarray:
        return self[0]

    @property
    def probability(self) -> np.ndarray:
        return self[1]


@dataclass(frozen=True)
class RobotResult:
    """Answers for Q Panda configurations.

    Per configuration (Q,): `collides` (probability > threshold, or
    self-collision), `probability` float32 (the largest over the links that
    are in the scene volume), `out_of_volume` (no link is in the volume),
    `self_collision` (all False when skipped), `within_limits` (the joint
    limits). With links asked for: (Q, L) `link_probability` float32 and
    `link_out_of_volume`, columns in the order of `link_names`
    (the server's names: link1..link7, hand, leftfinger, rightfinger, then
    "attached", the held object, when there is one)."""
    collides: np.ndarray
    probability: np.ndarray
    out_of_volume: np.ndarray
    self_collision: np.ndarray
    within_limits: np.ndarray
    threshold: float
    link_probability: Optional[np.ndarray] = None
    link_out_of_volume: Optional[np.ndarray] = None
    link_names: Tuple[str, ...] = ()


@dataclass(frozen=True)
class TrajectoryResult:
    """Answers for R Panda rollouts (query_trajectory), R values per field.

    `first_collision` int32: the first colliding check of each rollout
    (checks numbered from 0 over its W_r * C interpolated configurations),
    -1 when none collides. `cause` int32: CAUSE_NONE, CAUSE_SCENE (probability
    above the threshold), CAUSE_SELF_COLLISION or CAUSE_JOINT_LIMITS.
    `max_probability` float32: the largest probability before the first
    collision (over all checks when none). With steps asked for,
    `step_probability`: one float32 array per rollout, its checks 0 ..
    first_collision (all W_r * C when none collides). `checks_scored`: checks
    scored against the scene over all rollouts."""
    CAUSE_NONE = 0
    CAUSE_SCENE = 1
    CAUSE_SELF_COLLISION = 2
    CAUSE_JOINT_LIMITS = 3

    first_collision: np.ndarray
    cause: np.ndarray
    max_probability: np.ndarray
    threshold: float
    checks_scored: int
    step_probability: Optional[List[np.ndarray]] = None


@dataclass(frozen=True)
class Held:
    """An object held in the hand: the uploaded object and X_HO, its pose in
    the hand frame H ((4, 4) or 12 values, metres)."""
    object: Object
    X_HO: np.ndarray


@dataclass(frozen=True)
class CheckerInfo:
    name: str
    description: str
    exact: bool
    probabilistic: bool
    default_threshold: float
    volume_min_M: np.ndarray  # (3,) metres, in M
    volume_max_M: np.ndarray
    metadata: Dict[str, str]
    robot_queries: bool


@dataclass(frozen=True)
class Limits:
    """The server's limits; the client splits queries to fit them."""
    max_cloud_points: int
    max_poses_per_request: int
    max_configs_per_request: int
    max_message_bytes: int
    max_batch_poses: int
    max_batch_delay_us: int
    max_queued_requests: int
    max_queued_poses: int
    max_inflight_per_stream: int
    max_checks_per_request: int = 0  # trajectory queries; 0: not reported


@dataclass(frozen=True)
class CacheStats:
    entries: int
    bytes: int
    budget_bytes: int
    hits: int
    misses: int
    evictions: int
    releases: int


@dataclass(frozen=True)
class ServerInfo:
    server_version: str
    api_version: str
    grpc_version: str
    protobuf_version: str
    checkers: List[CheckerInfo]
    default_checker: str
    limits: Limits
    cache: CacheStats
    robot_model: str
    robot_links: List[str]
    auth_required: bool
    tls: bool
    uptime_seconds: float
    replica_name: str

    def checker(self, name: str = "") -> CheckerInfo:
        """The named checker (empty: the default); KeyError if not served."""
        wanted = name or self.default_checker
        for c in self.checkers:
            if c.name == wanted:
                return c
        raise KeyError("checker %r is not served (served: %s)"
                       % (wanted, ", ".join(c.name for c in self.checkers)))
