#!/usr/bin/env python3
"""Example Python client for the SceneCollisionNet collision service.

Uses Debian's python3-grpcio and stubs generated at build time from
proto/ (the proto is the contract for every language):

    PYTHONPATH=build/client/python/gen \\
        /usr/bin/python3 client/python/scn_client_example.py --target localhost:50051

It checks health, prints the server info, uploads a small synthetic table
scene and a box object (the second upload of the scene is a cache hit),
scores three poses with the unary Query (resting on the table, high above
it, and outside the volume), streams a few requests over StreamQuery, shows
an error, and releases what it uploaded. With --check it exits non-zero when
an answer is not what that scene implies.

With --checker NAME[,NAME...] (or --checker all: every checker the server
lists) it also uploads the same scene and object encoded by each named
checker and asks each the same poses and one robot configuration:

    scn_server --checkers learned,mc-sdf-scene,mc-fcl,point-distance --model M
    ... scn_client_example.py --checker all --check
"""

import argparse
import random
import sys

import grpc

from scn.collision.v1 import collision_service_pb2 as pb
from scn.collision.v1 import collision_service_pb2_grpc as pb_grpc
from scn.health.v1 import health_pb2, health_pb2_grpc

IDENTITY = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]


def pose(x, y, z):
    """A pose [R row-major | t] with identity rotation."""
    return IDENTITY + [x, y, z]


def table_scene(n, seed=1):
    """n points on a 1.0 x 1.6 m table top at z = 0 (model frame), flat."""
    rng = random.Random(seed)
    pts = []
    for _ in range(n):
        pts += [rng.uniform(-0.5, 0.5), rng.uniform(-0.8, 0.8), 0.0]
    return pts


def box_object(n, size=(0.06, 0.04, 0.10), seed=2):
    """n points on the surface of a box centred on its own frame's origin."""
    rng = random.Random(seed)
    pts = []
    for _ in range(n):
        p = [rng.uniform(-0.5, 0.5) * s for s in size]
        axis = rng.randrange(3)
        p[axis] = (0.5 if rng.random() < 0.5 else -0.5) * size[axis]
        pts += p
    return pts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", default="localhost:50051")
    ap.add_argument("--token", default="", help="bearer token, if the server needs one")
    ap.add_argument("--check", action="store_true", help="exit 1 on unexpected answers")
    ap.add_argument("--checker", default="",
                    help="also query these checkers (comma separated, or 'all')")
    args = ap.parse_args()

    metadata = [("authorization", "Bearer " + args.token)] if args.token else []
    channel = grpc.insecure_channel(
        args.target,
        options=[("grpc.max_receive_message_length", -1), ("grpc.max_send_message_length", -1)])
    stub = pb_grpc.CollisionServiceStub(channel)
    failures = []

    def expect(cond, what):
        print(("ok    " if cond else "FAIL  ") + what)
        if not cond:
            failures.append(what)

    health = health_pb2_grpc.HealthStub(channel).Check(
        health_pb2.HealthCheckRequest(service=""), timeout=10)
    expect(health.status == health_pb2.HealthCheckResponse.SERVING, "health is SERVING")

    info = stub.GetServerInfo(pb.GetServerInfoRequest(), metadata=metadata, timeout=10)
    print("server %s (api %s, grpc %s), default checker %s, checkers: %s" %
          (info.server_version, info.api_version, info.grpc_version, info.default_checker,
           ", ".join(c.name for c in info.checkers)))

    scene_points = table_scene(4096)
    scene = stub.UploadScene(pb.UploadSceneRequest(points=scene_points), metadata=metadata,
                             timeout=30)
    print("scene  %s: %d points, %d kept, %.2f ms" %
          (scene.id, scene.info.points_in, scene.info.points_kept,
           scene.info.encode_seconds * 1e3))
    again = stub.UploadScene(pb.UploadSceneRequest(points=scene_points), metadata=metadata,
                             timeout=30)
    expect(again.cache_hit and again.id == scene.id, "re-upload is a cache hit with the same id")

    obj = stub.UploadObject(pb.UploadObjectRequest(points=box_object(512)), metadata=metadata,
                            timeout=30)
    print("object %s: %d points" % (obj.id, obj.info.points_in))

    # Sunk 2 cm into the table (the box's bottom face at z = -0.02), 20 cm
    # above it, and outside the scene volume. Not merely resting: a touch is
    # the contact boundary, where a learned or reconstructed checker's
    # probability sits near its threshold (compact-v1: 0.49 resting, 0.64 at
    # 1 cm, 0.77 at 2 cm on this sparse table; compact-v2, threshold 0.50:
    # 0.62 at 2 cm).
    poses = pose(0.0, 0.0, 0.03) + pose(0.1, 0.2, 0.25) + pose(3.0, 0.0, 0.1)
    resp = stub.Query(
        pb.QueryRequest(request_id=7, scene_id=scene.id,
                        poses=pb.PoseQuery(object_id=obj.id, poses=poses)),
        metadata=metadata, timeout=30)
    for i, (p, c, o) in enumerate(zip(resp.probabilities, resp.collision, resp.out_of_volume)):
        print("  pose %d: probability %.3f collision %s out_of_volume %s" % (i, p, c, o))
    expect(resp.request_id == 7, "unary response echoes request_id")
    expect(list(resp.collision) == [True, False, False], "collision flags [True, False, False]")
    expect(list(resp.out_of_volume) == [False, False, True], "out_of_volume [False, False, True]")

    def requests():
        for k in range(5):
            yield pb.QueryRequest(request_id=100 + k, scene_id=scene.id,
                                  poses=pb.PoseQuery(object_id=obj.id, poses=poses))
        yield pb.QueryRequest(request_id=999, scene_id="scene-does-not-exist",
                              poses=pb.PoseQuery(object_id=obj.id, poses=poses))

    seen = {}
    for r in stub.StreamQuery(requests(), metadata=metadata, timeout=30):
        seen[r.request_id] = r
    expect(sorted(seen) == [100, 101, 102, 103, 104, 999], "stream answers every request id")
    expect(all(list(seen[100 + k].collision) == [True, False, False] for k in range(5)),
           "streamed answers match the unary one")
    expect(seen[999].status_code == grpc.StatusCode.NOT_FOUND.value[0],
           "unknown scene in a stream: NOT_FOUND for that request only (%s)" %
           seen[999].status_message)

    try:
        stub.Query(pb.QueryRequest(scene_id=scene.id,
                                   poses=pb.PoseQuery(object_id=obj.id, poses=[1.0] * 13)),
                   metadata=metadata, timeout=10)
        expect(False, "13 pose values are rejected")
    except grpc.RpcError as e:
        expect(e.code() == grpc.StatusCode.INVALID_ARGUMENT,
               "13 pose values: INVALID_ARGUMENT (%s)" % e.details())

    rel = stub.Release(pb.ReleaseRequest(ids=[scene.id, obj.id]), metadata=metadata, timeout=10)
    expect(rel.released == 2, "released scene and object")

    served = [c.name for c in info.checkers]
    names = served if args.checker == "all" else [n for n in args.checker.split(",") if n]
    for name in names:
        expect(name in served, "checker %s is served" % name)
        if name not in served:
            continue
        # The same clouds, encoded by this checker: ids name the encoding.
        s = stub.UploadScene(pb.UploadSceneRequest(points=scene_points, checker=name),
                             metadata=metadata, timeout=60)
        o = stub.UploadObject(pb.UploadObjectRequest(points=box_object(512), checker=name),
                              metadata=metadata, timeout=60)
        r = stub.Query(pb.QueryRequest(scene_id=s.id,
                                       poses=pb.PoseQuery(object_id=o.id, poses=poses)),
                       metadata=metadata, timeout=60)
        print("  %-15s poses: probabilities %s" %
              (name, " ".join("%.3f" % p for p in r.probabilities)))
        expect(list(r.collision) == [True, False, False] and
               list(r.out_of_volume) == [False, False, True],
               "%s: sunk 2 cm collides, 20 cm above is free, outside is out of volume" % name)
        # The Panda at its base (W = B) in the ready configuration, well
        # above this flat table: answered, and free.
        robot = stub.Query(pb.QueryRequest(scene_id=s.id, robot=pb.RobotQuery(
            joints=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])), metadata=metadata,
            timeout=60)
        print("  %-15s robot: probability %.3f collision %s" %
              (name, robot.probabilities[0], robot.collision[0]))
        expect(len(robot.collision) == 1, "%s answers a robot configuration" % name)
        stub.Release(pb.ReleaseRequest(ids=[s.id, o.id]), metadata=metadata, timeout=10)

    if failures:
        print("%d check(s) failed" % len(failures))
        return 1 if args.check else 0
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
