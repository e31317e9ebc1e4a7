"""scn_client on servers with small limits, a bearer token, and TLS."""

import shutil
import subprocess

import grpc
import numpy as np
import pytest

import scn_client
from conftest import Server, box_object, lifted, table_scene

READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]


@pytest.fixture(scope="module")
def small():
    """Limits a client must split to: 1,000 poses and 50 configurations a
    request, 64 KiB messages, 5,000-point clouds, 2 requests in flight."""
    s = Server(["--max-poses-per-request", "1000", "--max-configs-per-request", "50",
                "--max-message-bytes", "65536", "--max-cloud-points", "5000",
                "--max-inflight-per-stream", "2"])
    yield s
    s.stop()


def test_queries_are_split_to_the_servers_limits(small):
    with scn_client.Client(small.target) as c:
        lim = c.limits
        assert (lim.max_poses_per_request, lim.max_configs_per_request,
                lim.max_message_bytes) == (1000, 50, 65536)
        scene = c.upload_scene(table_scene(4000))
        obj = c.upload_object(box_object())
        rng = np.random.default_rng(5)
        P = lifted(rng.uniform(0, 0.2, 2500), xs=rng.uniform(-0.4, 0.4, 2500))
        # 64 KiB holds about 1,280 poses: requests of 1,000 would pass, the
        # whole 2,500 in one request would not.
        r = c.query_poses(scene, obj, P, batch_poses=10_000)
        reference = c.query_poses(scene, obj, P, batch_poses=100)
        assert np.array_equal(r.collides, reference.collides)
        assert 0 < r.collides.sum() < 2500
        q = np.tile(READY, (120, 1))
        robot = c.query_robot(scene, q, return_links=True)  # 3 requests of at most 50
        assert robot.link_probability.shape == (120, 10)
        assert not robot.collides.any()


def test_a_server_limit_is_resource_exhausted_with_its_message(small):
    with scn_client.Client(small.target) as c:
        # 6,000 points are 72 KB: streamed in chunks that fit 64 KiB, and
        # refused on the first chunk, which states the total.
        for chunk in (65536, 1000):
            with pytest.raises(scn_client.ResourceExhaustedError) as e:
                scn_client.Client(small.target, upload_chunk_points=chunk).upload_scene(
                    table_scene(6000))
            assert e.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
            assert "5000" in e.value.message
        scene = c.upload_scene(table_scene(5000))  # at the limit is fine
        assert scene.info.points_in == 5000
        with pytest.raises(scn_client.ResourceExhaustedError, match="5000"):
            c.upload_object(box_object(5001))


def test_bearer_token(tmp_path):
    token = tmp_path / "token"
    token.write_text("s3cret\n")
    s = Server(["--auth-token-file", str(token)])
    try:
        with scn_client.Client(s.target) as anonymous:
            assert anonymous.health(wait_s=10) == "SERVING"  # health stays open
            with pytest.raises(scn_client.UnauthenticatedError) as e:
                anonymous.upload_scene(table_scene(100))
            assert e.value.code == grpc.StatusCode.UNAUTHENTICATED
        with pytest.raises(scn_client.UnauthenticatedError):
            scn_client.Client(s.target, token="wrong").server_info()
        with scn_client.Client(s.target, token="s3cret", route_key="planner-7") as c:
            assert c.server_info().auth_required
            scene = c.upload_scene(table_scene())
            obj = c.upload_object(box_object())
            assert c.query_poses(scene, obj, lifted([0.03, 0.25])).collides.tolist() == [True,
                                                                                        False]
    finally:
        s.stop()


@pytest.mark.skipif(shutil.which("openssl") is None, reason="no openssl to make a certificate")
def test_tls(tmp_path):
    key, cert = tmp_path / "key.pem", tmp_path / "cert.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=localhost", "-addext", "subjectAltName=DNS:localhost",
                    "-keyout", str(key), "-out", str(cert)], check=True, capture_output=True)
    s = Server(["--tls-cert", str(cert), "--tls-key", str(key)])
    try:
        with scn_client.Client(s.target, tls=str(cert), tls_server_name="localhost") as c:
            assert c.server_info().tls
            scene = c.upload_scene(table_scene())
            assert c.query_poses(scene, c.upload_object(box_object()),
                                 lifted([0.03])).collides.tolist() == [True]
        with scn_client.Client(s.target, tls=cert.read_bytes(), tls_server_name="localhost",
                               timeout_s=5) as c:
            assert c.health(wait_s=10) == "SERVING"
        with scn_client.Client(s.target, timeout_s=3) as plaintext:  # not TLS: refused
            with pytest.raises(scn_client.ScnError):
                plaintext.server_info()
    finally:
        s.stop()
