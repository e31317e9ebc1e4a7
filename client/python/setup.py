"""setuptools hook: generates the gRPC stubs into the built package.

pyproject.toml holds the metadata; this only adds the stubs (scn_client/_proto)
to what build_py copies, generated from the checkout's proto/ by
gen_stubs.py, the same generator the CMake build runs. The source tree is
never written to.
"""

import os
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))


class BuildWithStubs(build_py):
    def run(self) -> None:
        super().run()
        sys.path.insert(0, HERE)
        import gen_stubs  # noqa: E402 (next to this file)

        proto_dir = os.environ.get("SCN_PROTO_DIR", os.path.join(HERE, "..", "..", "proto"))
        if not os.path.isdir(proto_dir):
            raise SystemExit("scn_client: proto/ not found at %s (set SCN_PROTO_DIR)" % proto_dir)
        # install and bdist_wheel take everything under build_lib.
        gen_stubs.generate(proto_dir, os.path.join(self.build_lib, "scn_client", "_proto"))


setup(cmdclass={"build_py": BuildWithStubs})
