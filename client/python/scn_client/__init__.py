"""Python client for the SceneCollisionNet collision service (scn.collision.v1).

    import numpy as np, scn_client
    with scn_client.Client("localhost:50051") as client:
        scene = client.upload_scene(cloud_W)            # (n, 3) float32, metres
        obj = client.upload_object(cloud_O)
        collides, probability = client.query_poses(scene, obj, poses_WO)  # (N, 4, 4)

Frames and units follow proto/scn/collision/v1/collision_service.proto:
X_AB is the pose of frame B in frame A; W the caller's world frame, M the
checker's model frame, O an object's frame, B the robot base, H the hand;
metres and radians. Errors are ScnError subclasses carrying the gRPC code and
the server's message.
"""

from .arrays import matrices_from_rows
from .client import Client
from .errors import (DeadlineExceededError, FailedPreconditionError, InvalidArgumentError,
                     NotFoundError, ResourceExhaustedError, ScnError, UnauthenticatedError,
                     UnavailableError)
from .types import (CacheStats, CheckerInfo, EncodingInfo, Held, Limits, Object, PoseResult,
                    RobotResult, Scene, ServerInfo, TrajectoryResult)

__version__ = "1.0.0"

__all__ = [
    "CacheStats", "CheckerInfo", "Client", "DeadlineExceededError", "EncodingInfo",
    "FailedPreconditionError", "Held", "InvalidArgumentError", "Limits", "NotFoundError",
    "Object", "PoseResult", "ResourceExhaustedError", "RobotResult", "Scene", "ScnError",
    "ServerInfo", "TrajectoryResult", "UnauthenticatedError", "UnavailableError", "matrices_from_rows",
]
