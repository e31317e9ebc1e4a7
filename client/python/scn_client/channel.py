"""One gRPC channel to the collision service: TLS, retries, call metadata."""

import json
import os
from typing import List, Optional, Tuple, Union

import grpc

# What `tls` may be: None (plaintext), True (TLS with the system's roots),
# PEM root certificates as bytes, a path to a PEM file, or ready
# grpc.ChannelCredentials (e.g. with a client certificate for mutual TLS).
TlsOption = Union[None, bool, bytes, str, os.PathLike, grpc.ChannelCredentials]

Metadata = List[Tuple[str, str]]

_SERVICE = "scn.collision.v1.CollisionService"
# Every unary call is idempotent (ids are content hashes), so UNAVAILABLE
# (a restarting server, a dropped connection) is retried by gRPC itself,
# with jittered exponential backoff, inside the call's deadline.
_RETRY_CONFIG = json.dumps({
    "methodConfig": [{
        "name": [{"service": _SERVICE, "method": m} for m in
                 ("UploadScene", "UploadObject", "Query", "Release", "GetServerInfo")] +
                [{"service": "grpc.health.v1.Health", "method": "Check"}],
        "retryPolicy": {
            "maxAttempts": 4,
            "initialBackoff": "0.05s",
            "maxBackoff": "2s",
            "backoffMultiplier": 2.0,
            "retryableStatusCodes": ["UNAVAILABLE"],
        },
    }]
})


def credentials(tls: TlsOption) -> Optional[grpc.ChannelCredentials]:
    """Channel credentials for `tls`; None for a plaintext channel."""
    if tls is None or tls is False:
        return None
    if isinstance(tls, grpc.ChannelCredentials):
        return tls
    if tls is True:
        return grpc.ssl_channel_credentials()
    if isinstance(tls, bytes):
        return grpc.ssl_channel_credentials(root_certificates=tls)
    with open(os.fspath(tls), "rb") as f:
        return grpc.ssl_channel_credentials(root_certificates=f.read())


def make_channel(target: str, tls: TlsOption, tls_server_name: Optional[str],
                 max_send_bytes: int) -> grpc.Channel:
    """A channel with unlimited receive size (the server bounds its answers)
    and the send size the server accepts."""
    options = [
        ("grpc.max_receive_message_length", -1),
        ("grpc.max_send_message_length", max_send_bytes),
        ("grpc.enable_retries", 1),
        ("grpc.service_config", _RETRY_CONFIG),
    ]
    if tls_server_name:
        options.append(("grpc.ssl_target_name_override", tls_server_name))
    creds = credentials(tls)
    if creds is None:
        return grpc.insecure_channel(target, options=options)
    return grpc.secure_channel(target, creds, options=options)


def call_metadata(token: Optional[str], route_key: Optional[str]) -> Metadata:
    """`authorization: Bearer <token>` (what --auth-token-file requires) and
    `x-scn-route-key` (what a balancer hashes on to keep one caller's uploads
    and queries on one replica)."""
    md: Metadata = []
    if token:
        md.append(("authorization", "Bearer " + token))
    if route_key:
        md.append(("x-scn-route-key", route_key))
    return md
