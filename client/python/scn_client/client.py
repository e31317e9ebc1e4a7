"""The collision service client (scn.collision.v1) over one gRPC channel.

Frames (proto/scn/collision/v1/collision_service.proto; X_AB is the pose of
frame B in frame A, mapping B-frame points into A): W the caller's world
frame, M the checker's model frame (the learned model: table top at z = 0,
its centre at the origin), O an object's own frame, B the robot base
(panda_link0), H the hand (panda_hand). Units: metres and radians.

Thread-safety: a Client may be shared by threads; each call is independent.
"""

import itertools
import threading
from typing import Any, Dict, Iterable, Iterator, List, Optional, Sequence, Tuple, Union

import grpc
import numpy as np

from . import arrays, convert, errors, pipeline, wire
from ._proto.scn.collision.v1 import collision_service_pb2 as pb
from ._proto.scn.collision.v1 import collision_service_pb2_grpc as pb_grpc
from ._proto.scn.health.v1 import health_pb2, health_pb2_grpc
from .arrays import ArrayLike
from .channel import TlsOption, call_metadata, make_channel
from .types import (Held, Limits, Object, PoseResult, RobotResult, Scene, ServerInfo,
                    TrajectoryResult)

_SERVICE = "/scn.collision.v1.CollisionService/"
# Field numbers of the sub-messages and packed arrays sent as raw bytes
# (collision_service.proto).
_F_QUERY_POSES, _F_POSES = 3, 2  # QueryRequest.poses, PoseQuery.poses
_F_QUERY_ROBOT, _F_JOINTS, _F_OPENINGS = 4, 1, 2  # QueryRequest.robot, RobotQuery.*
_F_QUERY_TRAJECTORY, _F_TRAJECTORY_JOINTS = 6, 2  # QueryRequest.trajectory, .joints
_F_POINTS = 1  # Upload{Scene,Object}Request.points
# Room for a request's or response's small fields within max_message_bytes.
_MESSAGE_SLACK_BYTES = 4096
_POSE_REQUEST_BYTES = 48   # 12 float32
_POSE_RESPONSE_BYTES = 6   # probability, collision, out_of_volume
_CONFIG_REQUEST_BYTES = 64  # 7 float64 joints and an opening
_CONFIG_RESPONSE_BYTES = 8  # probability and four flags
_LINK_RESPONSE_BYTES = 5    # probability and out_of_volume per link
_TRAJECTORY_CONFIG_BYTES = 28  # 7 float32 joints a waypoint
_STEP_RESPONSE_BYTES = 4       # a step probability

_ROBOT_ARRAYS = ("probabilities", "collision", "out_of_volume", "self_collision", "within_limits")
_LINK_ARRAYS = ("link_probabilities", "link_out_of_volume")

HeldLike = Union[Held, Tuple[Object, ArrayLike], None]


class Client:
    """A client of one collision service endpoint (a server or a balancer).

    Args:
      target: "host:port".
      token: bearer token, sent as "authorization: Bearer <token>" on every
        service call (servers started with --auth-token-file require it).
      tls: None for plaintext; True for TLS with the system's roots; PEM root
        certificates (bytes) or a path to them; or grpc.ChannelCredentials.
      route_key: sent as "x-scn-route-key", which a balancer hashes on to keep
        this caller's uploads and queries on one replica.
      tls_server_name: the name to expect in the server's certificate.
      timeout_s: deadline of each unary call (retries of UNAVAILABLE included).
      reupload: upload a scene or object again when the server answers
        NOT_FOUND (it restarted, evicted it, or a balancer moved the route
        key) and repeat the query once.
      upload_chunk_points: clouds above this many points are uploaded in a
        client stream of chunks of this size.
      max_in_flight: requests in flight on one stream (bounded further by the
        server's max_inflight_per_stream and max_queued_poses).

    Use as a context manager, or call close().
    """

    def __init__(self, target: str, token: Optional[str] = None, tls: TlsOption = None,
                 route_key: Optional[str] = None, *, tls_server_name: Optional[str] = None,
                 timeout_s: float = 60.0, reupload: bool = True,
                 upload_chunk_points: int = 65536, max_in_flight: int = 4) -> None:
        if upload_chunk_points < 1 or max_in_flight < 1 or timeout_s <= 0:
            raise errors.invalid_argument(
                "upload_chunk_points and max_in_flight must be >= 1 and timeout_s > 0")
        self.target = target
        self._channel = make_channel(target, tls, tls_server_name, max_send_bytes=-1)
        self._metadata = call_metadata(token, route_key)
        self._timeout_s = timeout_s
        self._reupload = reupload
        self._chunk_points = upload_chunk_points
        self._max_in_flight = max_in_flight
        self._stub = pb_grpc.CollisionServiceStub(self._channel)
        self._health = health_pb2_grpc.HealthStub(self._channel)

        def raw(kind: str, name: str) -> Any:
            # Requests go out as bytes built by `wire` (no serializer).
            make = getattr(self._channel, kind)
            return make(_SERVICE + name, request_serializer=None,
                        response_deserializer=(convert.parse_answer if "Query" in name
                                               else pb.UploadResponse.FromString))

        self._query = raw("unary_unary", "Query")
        self._stream_query = raw("stream_stream", "StreamQuery")
        self._upload_unary = {"scene": raw("unary_unary", "UploadScene"),
                              "object": raw("unary_unary", "UploadObject")}
        self._upload_stream = {"scene": raw("stream_unary", "UploadSceneStream"),
                               "object": raw("stream_unary", "UploadObjectStream")}
        self._request_ids = itertools.count(1)
        self._info: Optional[ServerInfo] = None
        self._info_lock = threading.Lock()

    # -- connection -------------------------------------------------------

    def close(self) -> None:
        """Closes the channel; calls in progress are cancelled."""
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def health(self, service: str = "", wait_s: Optional[float] = None) -> str:
        """The standard gRPC health status: "SERVING", "NOT_SERVING" (draining)
        or "UNKNOWN"; `service` "" is the server as a whole. With wait_s, waits
        up to that long for the channel to connect first. Health needs no
        token."""
        if wait_s is not None:
            try:
                grpc.channel_ready_future(self._channel).result(timeout=wait_s)
            except grpc.FutureTimeoutError:
                raise errors.make_error(grpc.StatusCode.UNAVAILABLE,
                                        "%s not reachable within %.1f s" % (self.target, wait_s),
                                        "Health.Check") from None
        try:
            r = self._health.Check(health_pb2.HealthCheckRequest(service=service),
                                   timeout=self._timeout_s)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, "Health.Check") from None
        return health_pb2.HealthCheckResponse.ServingStatus.Name(r.status)

    def server_info(self) -> ServerInfo:
        """Versions, checkers (with their model metadata and scene volume in
        M), limits and cache statistics, fetched now. The limits are kept for
        splitting later queries."""
        try:
            m = self._stub.GetServerInfo(pb.GetServerInfoRequest(), metadata=self._metadata,
                                         timeout=self._timeout_s)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, "GetServerInfo") from None
        info = convert.server_info(m)
        with self._info_lock:
            self._info = info
        return info

    @property
    def limits(self) -> Limits:
        """The server's limits (from the first server_info(), fetched when needed)."""
        with self._info_lock:
            info = self._info
        return (info or self.server_info()).limits

    # -- uploads ----------------------------------------------------------

    def upload_scene(self, points_W: ArrayLike, X_WM: Optional[ArrayLike] = None,
                     checker: Optional[str] = None) -> Scene:
        """Uploads a scene cloud and returns its handle.

        Args:
          points_W: (n, 3) points in W, metres (converted to float32).
          X_WM: the pose of the checker's scene volume in W, (4, 4) or 12
            values; None: W is M. Query poses against this scene are then
            given in W (the server converts at its edge).
          checker: the checker that encodes it (ServerInfo.checkers); None:
            the server's default. Objects queried against this scene must be
            uploaded for the same checker.

        Raises ResourceExhaustedError beyond the server's max_cloud_points,
        InvalidArgumentError for non-finite points or a bad X_WM.
        """
        points = arrays.points_n3(points_W, "points_W")
        x_wm = arrays.one_pose(X_WM, "X_WM")
        r = self._upload("scene", points, x_wm, checker or "")
        return Scene(id=r.id, checker=r.info.checker, cache_hit=r.cache_hit,
                     info=convert.encoding_info(r.info), points_W=points, X_WM=x_wm)

    def upload_object(self, points_O: ArrayLike, checker: Optional[str] = None) -> Object:
        """Uploads an object cloud, (n, 3) points in its own frame O, metres;
        `checker` as in upload_scene. Query poses X_WO place O in W."""
        points = arrays.points_n3(points_O, "points_O")
        r = self._upload("object", points, None, checker or "")
        return Object(id=r.id, checker=r.info.checker, cache_hit=r.cache_hit,
                      info=convert.encoding_info(r.info), points_O=points)

    def release(self, *items: Union[Scene, Object, str]) -> int:
        """Drops scenes and objects (handles or ids) from the server's cache;
        returns how many were released (ids it no longer had are not
        counted). Queries already running on them finish normally."""
        ids = [i if isinstance(i, str) else i.id for i in items]
        try:
            r = self._stub.Release(pb.ReleaseRequest(ids=ids), metadata=self._metadata,
                                   timeout=self._timeout_s)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, "Release") from None
        return r.released

    def _upload(self, kind: str, points: np.ndarray, x_wm: Optional[np.ndarray],
                checker: str) -> Any:
        method = "Upload%s" % kind.capitalize()
        make = pb.UploadSceneRequest if kind == "scene" else pb.UploadObjectRequest
        n = points.shape[0]
        # Chunks fit the server's message size as well as the chosen size.
        chunk = max(1, min(self._chunk_points,
                           (self.limits.max_message_bytes - _MESSAGE_SLACK_BYTES) // 12))
        try:
            if n <= chunk:
                header = make(checker=checker)
                if x_wm is not None:
                    header.x_wm.extend(x_wm.tolist())
                return self._upload_unary[kind](
                    header.SerializeToString() + wire.packed(_F_POINTS, points),
                    metadata=self._metadata, timeout=self._timeout_s)

            def chunks() -> Iterator[bytes]:
                # The first chunk names the frame, the checker and the total,
                # so an oversize cloud is refused before the rest is sent.
                first = make(checker=checker, total_points=n)
                if x_wm is not None:
                    first.x_wm.extend(x_wm.tolist())
                for start in range(0, n, chunk):
                    head = first.SerializeToString() if start == 0 else b""
                    yield head + wire.packed(_F_POINTS, points[start:start + chunk])

            return self._upload_stream[kind](chunks(), metadata=self._metadata,
                                             timeout=self._timeout_s)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, method + ("Stream" if n > chunk else "")) from None

    def _upload_again(self, handles: Sequence[Union[Scene, Object]], cause: errors.ScnError) -> bool:
        """Re-uploads the clouds a NOT_FOUND query named; False when disabled.
        Ids are content hashes: the same cloud must come back with the same
        id, or the query would silently change meaning."""
        if not self._reupload:
            return False
        for h in handles:
            if isinstance(h, Scene):
                r = self._upload("scene", h.points_W, h.X_WM, h.checker)
            else:
                r = self._upload("object", h.points_O, None, h.checker)
            if r.id != h.id:
                raise errors.make_error(
                    grpc.StatusCode.NOT_FOUND,
                    "%s (uploading %s again gave %s instead)" % (cause.message, h.id, r.id),
                    cause.method)
        return True

    # -- pose queries -----------------------------------------------------

    def query_poses(self, scene: Scene, obj: Object, poses_WO: ArrayLike,
                    threshold: Optional[float] = None,
                    batch_poses: Optional[int] = None) -> PoseResult:
        """Scores N poses of `obj` in `scene` for collision.

        Args:
          poses_WO: (N, 4, 4) or (N, 12) poses X_WO of the object frame O in
            W (X_MO when the scene was uploaded without X_WM); rows of 12 are
            [R row-major | t], metres.
          threshold: collision iff probability > threshold; None: the
            checker's default.
          batch_poses: poses per request (at most the server's limit). Any N
            is split into requests within the server's max_poses_per_request
            and max_message_bytes; several requests go out on one stream at
            once.

        Returns PoseResult (collides bool (N,), probability float32 (N,)),
        with .out_of_volume and .threshold. Poses whose object centroid lies
        outside the scene volume are not scored: probability 0, collides
        False, out_of_volume True.
        """
        # Read the stream to its end (not just its one result), so that it
        # closes with OK rather than being cancelled when dropped.
        (result,) = self.query_poses_stream(scene, obj, [poses_WO], threshold, batch_poses)
        return result

    def query_poses_stream(self, scene: Scene, obj: Object, batches: Iterable[ArrayLike],
                           threshold: Optional[float] = None,
                           batch_poses: Optional[int] = None,
                           max_in_flight: Optional[int] = None) -> Iterator[PoseResult]:
        """Scores a sequence of pose batches over one StreamQuery stream with
        several requests in flight, yielding one PoseResult per batch in the
        order given. `batches` may be a generator (read as the stream goes);
        each batch is as poses_WO in query_poses, split to the server's
        limits. A single request is sent as a unary Query instead."""
        chunk = self._pose_chunk(batch_poses)
        in_flight = self._in_flight(chunk, max_in_flight)
        header = pb.QueryRequest(scene_id=scene.id)
        header.poses.object_id = obj.id
        if threshold is not None:
            header.threshold = threshold
        assembling: Dict[int, List[Any]] = {}

        def requests() -> Iterator[pipeline.Request]:
            for b, batch in enumerate(batches):
                rows = arrays.poses_n12(batch, "poses_WO")
                n = rows.shape[0]
                assembling[b] = [np.zeros(n, bool), np.zeros(n, np.float32), np.zeros(n, bool),
                                 n, float("nan")]
                for start in range(0, n, chunk):
                    request_id = next(self._request_ids)
                    header.request_id = request_id
                    yield ((b, start), request_id,
                           wire.with_packed(header.SerializeToString(), _F_QUERY_POSES,
                                            [(_F_POSES, rows[start:start + chunk])]))

        done = 0
        for (b, start), answer in self._answers(requests(), in_flight, (scene, obj)):
            collides, probability, out_of_volume, remaining, _ = assembling[b]
            got = convert.answer_arrays(answer, ("probabilities", "collision", "out_of_volume"))
            n = len(got["probabilities"])
            if any(len(a) != n for a in got.values()) or start + n > len(probability):
                raise errors.make_error(grpc.StatusCode.INTERNAL,
                                        "answer of %d values does not fit its request" % n,
                                        "StreamQuery")
            probability[start:start + n] = got["probabilities"]
            collides[start:start + n] = got["collision"]
            out_of_volume[start:start + n] = got["out_of_volume"]
            assembling[b][3] = remaining - n
            assembling[b][4] = answer.message.threshold
            # Batches come out in the order given, each once complete.
            while done in assembling and assembling[done][3] == 0:
                c, p, o, _, t = assembling.pop(done)
                done += 1
                yield PoseResult(c, p, o, t)
        # Empty batches send nothing; they are still answered, in order.
        while done in assembling:
            c, p, o, _, t = assembling.pop(done)
            done += 1
            yield PoseResult(c, p, o, t)

    def _pose_chunk(self, batch_poses: Optional[int]) -> int:
        lim = self.limits
        by_bytes = (lim.max_message_bytes - _MESSAGE_SLACK_BYTES) // _POSE_REQUEST_BYTES
        chunk = min(lim.max_poses_per_request, by_bytes)
        if batch_poses is not None:
            if batch_poses < 1:
                raise errors.invalid_argument("batch_poses must be >= 1, not %d" % batch_poses)
            chunk = min(chunk, batch_poses)
        return max(1, chunk)

    def _in_flight(self, chunk_rows: int, wanted: Optional[int]) -> int:
        lim = self.limits
        n = wanted if wanted is not None else self._max_in_flight
        if n < 1:
            raise errors.invalid_argument("max_in_flight must be >= 1, not %d" % n)
        if lim.max_inflight_per_stream > 0:
            n = min(n, lim.max_inflight_per_stream)
        if lim.max_queued_poses > 0:
            # Leave the server's queue room for other callers' requests.
            n = min(n, max(1, lim.max_queued_poses // (2 * chunk_rows)))
        return n

    def _answers(self, requests: Iterator[pipeline.Request], in_flight: int,
                 handles: Sequence[Union[Scene, Object]]) -> Iterator[Tuple[Any, Any]]:
        """(key, QueryResponse) for every request: one request alone is a
        unary Query, more go out pipelined on a StreamQuery. NOT_FOUND uploads
        `handles` again and repeats the request once."""
        first = next(requests, None)
        if first is None:
            return
        second = next(requests, None)
        if second is None:
            key, _, data = first
            yield key, self._unary_query(data, handles)
            return
        yield from pipeline.run(
            lambda it: self._stream_query(it, metadata=self._metadata),
            itertools.chain([first, second], requests), in_flight,
            lambda e: self._upload_again(handles, e), "StreamQuery")

    def _unary_query(self, data: bytes, handles: Sequence[Union[Scene, Object]]) -> Any:
        for attempt in range(2):
            try:
                return self._query(data, metadata=self._metadata, timeout=self._timeout_s)
            except grpc.RpcError as e:
                error = errors.from_rpc_error(e, "Query")
                if (attempt == 0 and isinstance(error, errors.NotFoundError) and
                        self._upload_again(handles, error)):
                    continue
                raise error from None
        raise AssertionError("unreachable")

    # -- robot queries ----------------------------------------------------

    def query_robot(self, scene: Scene, q: ArrayLike, held: HeldLike = None, *,
                    X_WB: Optional[ArrayLike] = None,
                    openings: Union[None, float, ArrayLike] = None,
                    return_links: bool = False, skip_self_collision: bool = False,
                    threshold: Optional[float] = None) -> RobotResult:
        """Scores Q Franka Panda configurations against `scene`: the arm links
        (panda_link1..7, hand, both fingers) and an optional held object;
        self-collision from the published capsules; joint limits.

        Args:
          q: (Q, 7) joint angles, radians, joints 1..7.
          held: an object in the hand, Held(object, X_HO) or (object, X_HO):
            X_HO its pose in the hand frame H, (4, 4) or 12 values, metres.
            The object must be uploaded for the scene's checker.
          X_WB: the pose of the robot base B in W, (4, 4) or 12 values; None:
            W is B.
          openings: finger opening (distance between the fingers, metres, in
            [0, 0.08]): None for 0.08, one value, or Q values.
          return_links: also return (Q, L) per-link answers.
          skip_self_collision: self_collision is then all False.
          threshold: as in query_poses.

        Any Q is split to the server's max_configs_per_request and message
        size. Raises FailedPreconditionError when the server has no robot
        support.
        """
        joints = arrays.joints_q7(q, "q")
        Q = joints.shape[0]
        opening_values: Optional[np.ndarray] = None
        header = pb.QueryRequest(scene_id=scene.id)
        robot = header.robot
        robot.SetInParent()
        if openings is not None:
            o = np.asarray(openings, dtype=np.float64)
            if o.ndim == 0:
                robot.openings.append(float(o))
            elif o.shape == (Q,):
                opening_values = o
            else:
                raise errors.invalid_argument(
                    "openings: expected one value or (%d,), got shape %s" % (Q, o.shape))
        handles = _set_arm(robot, scene, X_WB, held, skip_self_collision)
        robot.return_links = return_links
        if threshold is not None:
            header.threshold = threshold

        # The server's link list ends with the held object's slot; its
        # answers carry the held object's column only when there is one.
        links = len(self._links())
        lim = self.limits
        per_config = max(_CONFIG_REQUEST_BYTES,
                         _CONFIG_RESPONSE_BYTES + (links * _LINK_RESPONSE_BYTES
                                                   if return_links else 0))
        chunk = max(1, min(lim.max_configs_per_request,
                           (lim.max_message_bytes - _MESSAGE_SLACK_BYTES) // per_config))

        def requests() -> Iterator[pipeline.Request]:
            for start in range(0, Q, chunk):
                request_id = next(self._request_ids)
                header.request_id = request_id
                fields = [(_F_JOINTS, joints[start:start + chunk])]
                if opening_values is not None:
                    fields.append((_F_OPENINGS, opening_values[start:start + chunk]))
                yield start, request_id, wire.with_packed(header.SerializeToString(),
                                                          _F_QUERY_ROBOT, fields)

        out = {name: np.zeros(Q, bool) for name in
               ("collides", "out_of_volume", "self_collision", "within_limits")}
        probability = np.zeros(Q, np.float32)
        link_p: Optional[np.ndarray] = None
        link_oov: Optional[np.ndarray] = None
        threshold_used = float("nan")
        for start, answer in self._answers(requests(), self._in_flight(chunk, None), handles):
            r = answer.message
            got = convert.answer_arrays(answer, _ROBOT_ARRAYS + (_LINK_ARRAYS if return_links
                                                                 else ()))
            n = len(got["probabilities"])
            s = slice(start, start + n)
            probability[s] = got["probabilities"]
            for name, key in (("collides", "collision"), ("out_of_volume", "out_of_volume"),
                              ("self_collision", "self_collision"),
                              ("within_limits", "within_limits")):
                out[name][s] = got[key]
            if return_links:
                L = r.num_links
                if link_p is None:
                    link_p = np.zeros((Q, L), np.float32)
                    link_oov = np.zeros((Q, L), bool)
                if L != link_p.shape[1] or len(got["link_probabilities"]) != n * L:
                    raise errors.make_error(grpc.StatusCode.INTERNAL,
                                            "answer has %d links x %d values, expected %d links"
                                            % (L, len(got["link_probabilities"]),
                                               link_p.shape[1]), "Query")
                link_p[s] = got["link_probabilities"].reshape(n, L)
                link_oov[s] = got["link_out_of_volume"].reshape(n, L)
            threshold_used = r.threshold
        names: Tuple[str, ...] = ()
        if link_p is not None:
            names = tuple(self._links()[:link_p.shape[1]])
        return RobotResult(probability=probability, threshold=threshold_used,
                           link_probability=link_p, link_out_of_volume=link_oov,
                           link_names=names, **out)

    # -- trajectory queries -----------------------------------------------

    def query_trajectory(self, scene: Scene, starts: ArrayLike,
                         waypoints: Union[ArrayLike, Sequence[ArrayLike]],
                         checks_per_segment: int, held: HeldLike = None, *,
                         X_WB: Optional[ArrayLike] = None, opening: Optional[float] = None,
                         return_steps: bool = False, skip_self_collision: bool = False,
                         threshold: Optional[float] = None) -> TrajectoryResult:
        """Checks R Panda rollouts along straight joint-space segments.

        Rollout r starts at starts[r] and visits its W_r >= 1 waypoints;
        segment k runs from waypoint k - 1 (the start for k = 0) to waypoint
        k and is checked at C = checks_per_segment configurations
        a + (s / C) (b - a), s = 1..C (its end included, its start not). The
        server scores a rollout's checks in order and stops at its first
        collision (scene probability above the threshold, self-collision
        unless skipped, or outside the joint limits); its answers equal
        query_robot's on the same configurations.

        Args:
          starts: (R, 7) joint angles, radians.
          waypoints: (R, W, 7), or R arrays of (W_r, 7), radians.
          checks_per_segment: C >= 1.
          held, X_WB, skip_self_collision, threshold: as in query_robot.
          opening: finger opening for every check, metres in [0, 0.08];
            None: 0.08.
          return_steps: also return each rollout's step probabilities.

        Rollouts are grouped into requests within the server's
        max_configs_per_request (starts and waypoints),
        max_checks_per_request and message size. Sent as float32, as the
        proto carries them.
        """
        if not hasattr(pb, "TrajectoryQuery"):
            raise errors.make_error(grpc.StatusCode.FAILED_PRECONDITION,
                                    "this scn_client was built from a proto without "
                                    "TrajectoryQuery", "Query")
        start_q = arrays.joints_q7(starts, "starts")
        R = start_q.shape[0]
        ways = list(waypoints)  # an (R, W, 7) array is R arrays of (W, 7)
        if len(ways) != R:
            raise errors.invalid_argument("waypoints: %d rollouts for %d starts" % (len(ways), R))
        ways = [arrays.joints_q7(w, "waypoints[%d]" % r) for r, w in enumerate(ways)]
        empty = [r for r, w in enumerate(ways) if len(w) == 0]
        if empty:
            raise errors.invalid_argument("waypoints[%d]: a rollout needs at least one waypoint"
                                          % empty[0])
        if checks_per_segment < 1:
            raise errors.invalid_argument(
                "checks_per_segment must be >= 1, not %d" % checks_per_segment)
        C = int(checks_per_segment)
        header = pb.QueryRequest(scene_id=scene.id)
        traj = header.trajectory
        traj.checks_per_segment = C
        if opening is not None:
            traj.opening = opening
        handles = _set_arm(traj, scene, X_WB, held, skip_self_collision)
        traj.return_step_probabilities = return_steps
        if threshold is not None:
            header.threshold = threshold

        lim = self.limits
        max_configs = lim.max_configs_per_request
        max_checks = lim.max_checks_per_request or (1 << 62)
        budget_bytes = lim.max_message_bytes - _MESSAGE_SLACK_BYTES
        groups: List[Tuple[int, int]] = []  # [first, end) rollouts per request
        first = configs = checks = 0
        for r, w in enumerate(ways):
            c_r, k_r = 1 + len(w), len(w) * C
            size = (configs + c_r) * _TRAJECTORY_CONFIG_BYTES + (
                (checks + k_r) * _STEP_RESPONSE_BYTES if return_steps else 0)
            if r > first and (configs + c_r > max_configs or checks + k_r > max_checks or
                              size > budget_bytes):
                groups.append((first, r))
                first, configs, checks = r, 0, 0
            configs += c_r
            checks += k_r
        if R:
            groups.append((first, R))

        def requests() -> Iterator[pipeline.Request]:
            for lo, hi in groups:
                request_id = next(self._request_ids)
                header.request_id = request_id
                del traj.waypoint_counts[:]
                traj.waypoint_counts.extend(len(w) for w in ways[lo:hi])
                joints = np.concatenate([np.vstack([start_q[r:r + 1], ways[r]])
                                         for r in range(lo, hi)]).astype(np.float32)
                yield lo, request_id, wire.with_packed(header.SerializeToString(),
                                                       _F_QUERY_TRAJECTORY,
                                                       [(_F_TRAJECTORY_JOINTS, joints)])

        first_collision = np.full(R, -1, np.int32)
        cause = np.zeros(R, np.int32)
        max_probability = np.zeros(R, np.float32)
        steps: Optional[List[np.ndarray]] = [] if return_steps else None
        by_start: Dict[int, List[np.ndarray]] = {}
        checks_scored = 0
        threshold_used = float("nan")
        sizes = dict(groups)
        for lo, answer in self._answers(requests(), self._in_flight(1, None), handles):
            t = answer.message.trajectory
            hi = sizes[lo]
            if len(t.first_collision) != hi - lo or len(t.cause) != hi - lo:
                raise errors.make_error(grpc.StatusCode.INTERNAL,
                                        "trajectory answer for %d rollouts, sent %d"
                                        % (len(t.first_collision), hi - lo), "Query")
            first_collision[lo:hi] = np.asarray(t.first_collision, np.int32)
            cause[lo:hi] = np.asarray(t.cause, np.int32)
            max_probability[lo:hi] = convert.floats(t.max_probability)
            checks_scored += t.checks_scored
            threshold_used = answer.message.threshold
            if return_steps:
                flat = convert.floats(t.step_probabilities)
                # Each rollout's checks up to its first collision, or all.
                counts = [fc + 1 if fc >= 0 else len(ways[r]) * C
                          for r, fc in zip(range(lo, hi), first_collision[lo:hi])]
                if sum(counts) != len(flat):
                    raise errors.make_error(grpc.StatusCode.INTERNAL,
                                            "%d step probabilities, expected %d"
                                            % (len(flat), sum(counts)), "Query")
                by_start[lo] = np.split(flat, np.cumsum(counts)[:-1])
        if steps is not None:
            for lo, _ in groups:
                steps += by_start[lo]
        return TrajectoryResult(first_collision=first_collision, cause=cause,
                                max_probability=max_probability, threshold=threshold_used,
                                checks_scored=checks_scored, step_probability=steps)

    def _links(self) -> List[str]:
        with self._info_lock:
            info = self._info
        return (info or self.server_info()).robot_links


def _set_arm(query: Any, scene: Scene, X_WB: Optional[ArrayLike], held: HeldLike,
             skip_self_collision: bool) -> List[Union[Scene, Object]]:
    """Sets the fields RobotQuery and TrajectoryQuery share (x_wb, the held
    object and x_ho, skip_self_collision); returns the clouds a NOT_FOUND
    would upload again."""
    x_wb = arrays.one_pose(X_WB, "X_WB")
    if x_wb is not None:
        query.x_wb.extend(x_wb.tolist())
    handles: List[Union[Scene, Object]] = [scene]
    if held is not None:
        held_object, X_HO = (held.object, held.X_HO) if isinstance(held, Held) else held
        query.attached_object_id = held_object.id
        query.x_ho.extend(arrays.one_pose(X_HO, "X_HO").tolist())
        handles.append(held_object)
    query.skip_self_collision = skip_self_collision
    return handles
