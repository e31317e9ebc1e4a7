#!/usr/bin/env python3
"""Generates the scn_client package's gRPC stubs from proto/.

One generator for both ways the package is built: CMake runs it at build
time into the build tree's copy of the package, and setup.py runs it when
pip builds the package from client/python. It uses the system `protoc` with
Debian's `grpc_python_plugin` (python3-grpc-tools' bundled protoc is too old
for proto3 `optional`).

protoc writes absolute imports (`from scn.collision.v1 import ...`); they are
rewritten to `scn_client._proto.scn...` so the stubs live inside the package
and no top-level `scn` module is installed. The descriptors keep their
proto file names, so they do not clash with stubs generated elsewhere.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

# The services the client calls, relative to proto/, without ".proto".
PROTO_STEMS = ("scn/collision/v1/collision_service", "scn/health/v1/health")
PACKAGE_PREFIX = "scn_client._proto."

_IMPORT = re.compile(r"^from scn\.", re.MULTILINE)
_PLAIN_IMPORT = re.compile(r"^import scn\.", re.MULTILINE)


def generate(proto_dir: str, out_dir: str, protoc: str = "protoc",
             plugin: str = "grpc_python_plugin") -> None:
    """Writes <out_dir>/scn/.../*_pb2{,_grpc}.py(i) with package-relative imports."""
    plugin_path = shutil.which(plugin) or plugin
    if not os.path.exists(plugin_path):
        raise SystemExit("gen_stubs: %s not found (install protobuf-compiler-grpc)" % plugin)
    protos = [os.path.join(proto_dir, stem + ".proto") for stem in PROTO_STEMS]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([protoc, "--proto_path=" + proto_dir, "--python_out=" + tmp,
                        "--pyi_out=" + tmp, "--grpc_python_out=" + tmp,
                        "--plugin=protoc-gen-grpc_python=" + plugin_path] + protos, check=True)
        for root, _, files in os.walk(tmp):
            rel = os.path.relpath(root, tmp)
            dest = os.path.normpath(os.path.join(out_dir, rel))
            os.makedirs(dest, exist_ok=True)
            for name in files:
                with open(os.path.join(root, name)) as f:
                    text = f.read()
                text = _IMPORT.sub("from " + PACKAGE_PREFIX + "scn.", text)
                text = _PLAIN_IMPORT.sub("import " + PACKAGE_PREFIX + "scn.", text)
                _write_if_changed(os.path.join(dest, name), text)
    # Every folder a regular package, so the stubs import without namespace
    # package look-ups and ship with setuptools' package discovery.
    for root, _, _ in os.walk(out_dir):
        init = os.path.join(root, "__init__.py")
        if not os.path.exists(init):
            _write_if_changed(init, "")


def _write_if_changed(path: str, text: str) -> None:
    # Unchanged outputs keep their time stamps: no needless rebuilds.
    if os.path.exists(path):
        with open(path) as f:
            if f.read() == text:
                return
    with open(path, "w") as f:
        f.write(text)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--proto-dir", required=True, help="the proto/ import root")
    ap.add_argument("--out", required=True, help="the package's _proto folder")
    ap.add_argument("--protoc", default="protoc")
    ap.add_argument("--plugin", default="grpc_python_plugin")
    ap.add_argument("--stamp", help="touched when done (a build-system output)")
    args = ap.parse_args()
    generate(args.proto_dir, args.out, args.protoc, args.plugin)
    if args.stamp:
        with open(args.stamp, "w") as f:
            f.write("ok\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
