"""Protobuf messages to the package's types (the only place that reads them)."""

from typing import Any, Dict, NamedTuple, Sequence, Tuple

import numpy as np

from . import wire
from ._proto.scn.collision.v1 import collision_service_pb2 as pb
from .types import CacheStats, CheckerInfo, EncodingInfo, Limits, ServerInfo


def floats(values: Any) -> np.ndarray:
    """A repeated float field as a float32 array."""
    return np.fromiter(values, dtype=np.float32, count=len(values))


def bools(values: Any) -> np.ndarray:
    """A repeated bool field as a bool array."""
    return np.fromiter(values, dtype=bool, count=len(values))


def encoding_info(m: Any) -> EncodingInfo:
    return EncodingInfo(
        checker=m.checker, points_in=m.points_in, points_kept=m.points_kept,
        points_outside=m.points_outside, encode_seconds=m.encode_seconds, bytes=m.bytes,
        centroid_O=floats(m.centroid_o) if len(m.centroid_o) else None)


def _same_fields(cls: Any, m: Any) -> Any:
    # Limits and CacheStats mirror their messages field for field; a field
    # this server's proto does not have keeps the dataclass default.
    names = [f for f in cls.__dataclass_fields__ if hasattr(m, f)]
    return cls(**{f: getattr(m, f) for f in names})


def server_info(m: Any) -> ServerInfo:
    checkers = [CheckerInfo(
        name=c.name, description=c.description, exact=c.exact, probabilistic=c.probabilistic,
        default_threshold=c.default_threshold, volume_min_M=floats(c.volume_min_m),
        volume_max_M=floats(c.volume_max_m), metadata=dict(c.metadata),
        robot_queries=c.robot_queries) for c in m.checkers]
    return ServerInfo(
        server_version=m.server_version, api_version=m.api_version,
        grpc_version=m.grpc_version, protobuf_version=m.protobuf_version, checkers=checkers,
        default_checker=m.default_checker, limits=_same_fields(Limits, m.limits),
        cache=_same_fields(CacheStats, m.cache), robot_model=m.robot.model,
        robot_links=list(m.robot.links), auth_required=m.auth_required, tls=m.tls,
        uptime_seconds=m.uptime_seconds, replica_name=m.replica_name)


class Answer(NamedTuple):
    """A QueryResponse: the parsed message (ids, status, threshold, timing)
    and its bytes, from which the per-pose arrays are read without a
    per-element conversion."""
    message: Any
    raw: bytes


def parse_answer(raw: bytes) -> Answer:
    return Answer(pb.QueryResponse.FromString(raw), raw)


# QueryResponse's per-pose and per-configuration arrays: field number, type.
ANSWER_ARRAYS: Dict[str, Tuple[int, type]] = {
    "probabilities": (4, np.float32),
    "collision": (5, bool),
    "out_of_volume": (6, bool),
    "self_collision": (7, bool),
    "within_limits": (8, bool),
    "link_probabilities": (10, np.float32),
    "link_out_of_volume": (11, bool),
}


def answer_arrays(answer: Answer, names: Sequence[str]) -> Dict[str, np.ndarray]:
    """The named repeated fields of `answer` as arrays (float32 or bool)."""
    wanted = {name: ANSWER_ARRAYS[name] for name in names}
    got = wire.packed_arrays(answer.raw, {num: dtype for num, dtype in wanted.values()})
    if got is not None:
        return {name: got[num] for name, (num, _) in wanted.items()}
    return {name: (floats if dtype is np.float32 else bools)(getattr(answer.message, name))
            for name, (_, dtype) in wanted.items()}
