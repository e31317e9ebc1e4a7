"""Errors of the collision service as Python exceptions.

Every failure the server reports becomes a ScnError carrying the gRPC status
code and the server's message (which names the field and the value). A
subclass per code lets callers catch the cases they handle:

    try:
        client.query_poses(scene, obj, poses)
    except scn_client.ResourceExhaustedError as e:   # a limit or a full queue
        ...

Input the client itself refuses (wrong array shapes) raises
InvalidArgumentError, which is also a ValueError, before anything is sent.
"""

from typing import Dict, Optional, Type

import grpc


class ScnError(Exception):
    """A failed call: `code` (grpc.StatusCode), `message` (the server's), `method`."""

    def __init__(self, code: grpc.StatusCode, message: str, method: str = "") -> None:
        self.code = code
        self.message = message
        self.method = method
        where = " in %s" % method if method else ""
        super().__init__("%s%s: %s" % (code.name, where, message))


class InvalidArgumentError(ScnError, ValueError):
    """Bad input: shapes, NaN or infinite values, bad rotations, bad ids."""


class NotFoundError(ScnError):
    """Unknown, released or evicted scene or object id, or unknown checker."""


class ResourceExhaustedError(ScnError):
    """A cloud, pose, configuration or message limit, or a full queue."""


class FailedPreconditionError(ScnError):
    """The server cannot answer this kind of query (e.g. no robot support)."""


class UnauthenticatedError(ScnError):
    """Missing or wrong bearer token."""


class UnavailableError(ScnError):
    """The server is shutting down or unreachable: retry, maybe elsewhere."""


class DeadlineExceededError(ScnError):
    """The call's deadline passed."""


_BY_CODE: Dict[grpc.StatusCode, Type[ScnError]] = {
    grpc.StatusCode.INVALID_ARGUMENT: InvalidArgumentError,
    grpc.StatusCode.NOT_FOUND: NotFoundError,
    grpc.StatusCode.RESOURCE_EXHAUSTED: ResourceExhaustedError,
    grpc.StatusCode.FAILED_PRECONDITION: FailedPreconditionError,
    grpc.StatusCode.UNAUTHENTICATED: UnauthenticatedError,
    grpc.StatusCode.UNAVAILABLE: UnavailableError,
    grpc.StatusCode.DEADLINE_EXCEEDED: DeadlineExceededError,
}
# StreamQuery reports a failed request as a google.rpc.Code number.
_BY_NUMBER: Dict[int, grpc.StatusCode] = {c.value[0]: c for c in grpc.StatusCode}


def make_error(code: grpc.StatusCode, message: str, method: str = "") -> ScnError:
    """The most specific ScnError subclass for `code`."""
    return _BY_CODE.get(code, ScnError)(code, message, method)


def from_rpc_error(error: grpc.RpcError, method: str) -> ScnError:
    """Converts a failed gRPC call (a grpc.RpcError that is also a grpc.Call)."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details: Optional[str] = error.details() if hasattr(error, "details") else str(error)
    return make_error(code, details or "", method)


def from_status_number(number: int, message: str, method: str) -> ScnError:
    """Converts a StreamQuery response's status_code (google.rpc.Code)."""
    return make_error(_BY_NUMBER.get(number, grpc.StatusCode.UNKNOWN), message, method)


def invalid_argument(message: str, method: str = "") -> InvalidArgumentError:
    """A client-side refusal, raised before anything is sent."""
    return InvalidArgumentError(grpc.StatusCode.INVALID_ARGUMENT, message, method)
