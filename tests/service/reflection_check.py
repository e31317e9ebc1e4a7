#!/usr/bin/env python3
"""Checks that the server answers gRPC server reflection (what grpcurl and
similar tools use): list_services must include the collision service and the
health service. Raw bytes, so it needs no reflection stubs:
ServerReflectionRequest{list_services = "*"} is field 7, a string."""
import argparse
import sys

import grpc

ap = argparse.ArgumentParser()
ap.add_argument("--target", required=True)
ap.add_argument("--service", action="append",
                help="a service that must be listed (default: the collision service)")
args = ap.parse_args()

channel = grpc.insecure_channel(args.target)
call = channel.stream_stream(
    "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
    request_serializer=None, response_deserializer=None)
responses = list(call(iter([b"\x3a\x01*"]), timeout=10))
body = b"".join(responses)
services = args.service or ["scn.collision.v1.CollisionService"]
wanted = [name.encode() for name in services] + [b"grpc.health.v1.Health"]
missing = [w.decode() for w in wanted if w not in body]
if missing:
    print("reflection: missing " + ", ".join(missing))
    sys.exit(1)
print("reflection lists: " + ", ".join(w.decode() for w in wanted))
