"""scn_client against a real scn_server on loopback: every method."""

import grpc
import numpy as np
import pytest

import scn_client
from conftest import box_object, lifted, table_scene

# Sunk 2 cm into the table, 20 cm above it, and outside the scene volume.
SUNK, ABOVE, OUTSIDE = 0.03, 0.25, 3.0


@pytest.fixture()
def scene_and_object(client):
    return client.upload_scene(table_scene()), client.upload_object(box_object())


def known_poses() -> np.ndarray:
    return lifted([SUNK, ABOVE, 0.1], xs=[0.0, 0.1, OUTSIDE])


def test_health_and_server_info(client):
    assert client.health(wait_s=10) == "SERVING"
    assert client.health("scn.collision.v1.CollisionService") == "SERVING"
    info = client.server_info()
    assert info.api_version == "scn.collision.v1"
    assert info.default_checker == "point-distance"
    assert sorted(c.name for c in info.checkers) == ["learned-random", "point-distance"]
    pd = info.checker()
    assert pd.exact and not pd.probabilistic
    assert info.checker("learned-random").probabilistic
    assert pd.volume_min_M.shape == (3,) and np.all(pd.volume_min_M < pd.volume_max_M)
    assert info.limits.max_poses_per_request == 1_000_000
    assert info.limits.max_inflight_per_stream == 32
    assert client.limits == info.limits
    assert info.robot_links[:2] == ["link1", "link2"]
    assert not info.auth_required and not info.tls
    with pytest.raises(KeyError, match="not served"):
        info.checker("mc-fcl")


def test_upload_ids_are_content_hashes(client):
    cloud = table_scene()
    scene = client.upload_scene(cloud)
    assert scene.id.startswith("scene-") and len(scene.id) == len("scene-") + 32
    assert scene.checker == "point-distance"
    assert scene.info.points_in == len(cloud) and scene.info.points_kept == len(cloud)
    again = client.upload_scene(cloud.astype(np.float64))  # converted to the same float32
    assert again.id == scene.id and again.cache_hit
    other = client.upload_scene(cloud, checker="learned-random")
    assert other.id != scene.id and other.checker == "learned-random"
    obj = client.upload_object(box_object())
    assert obj.id.startswith("object-")
    np.testing.assert_allclose(obj.info.centroid_O, box_object().mean(axis=0), atol=1e-5)


def test_large_clouds_are_streamed_in_chunks_with_the_same_id(server):
    cloud = table_scene(5000)
    with scn_client.Client(server.target) as whole, \
            scn_client.Client(server.target, upload_chunk_points=1024) as chunked:
        a = whole.upload_scene(cloud, X_WM=np.eye(4))
        b = chunked.upload_scene(cloud, X_WM=np.eye(4))  # 5 chunks on UploadSceneStream
        assert a.id == b.id and b.cache_hit
        assert b.info.points_in == 5000
        o = chunked.upload_object(box_object(3000))
        assert o.id == whole.upload_object(box_object(3000)).id


def test_query_poses_known_answers_in_both_layouts(client, scene_and_object):
    scene, obj = scene_and_object
    P = known_poses()
    collides, probability = client.query_poses(scene, obj, P)
    assert collides.dtype == bool and probability.dtype == np.float32
    assert collides.tolist() == [True, False, False]
    r = client.query_poses(scene, obj, P)
    assert r.out_of_volume.tolist() == [False, False, True]
    assert r.threshold == pytest.approx(0.5)
    rows = np.c_[P[:, :3, :3].reshape(-1, 9), P[:, :3, 3]]
    c12, p12 = client.query_poses(scene, obj, rows)
    assert np.array_equal(c12, collides) and np.array_equal(p12, probability)
    np.testing.assert_allclose(scn_client.matrices_from_rows(rows), P)
    empty = client.query_poses(scene, obj, np.zeros((0, 4, 4)))
    assert empty.collides.shape == (0,) and empty.probability.shape == (0,)


def test_threshold_is_applied(client):
    scene = client.upload_scene(table_scene(), checker="learned-random")
    obj = client.upload_object(box_object(), checker="learned-random")
    P = lifted(np.linspace(0.0, 0.25, 200))
    default = client.query_poses(scene, obj, P)
    threshold = float(np.median(default.probability))
    r = client.query_poses(scene, obj, P, threshold=threshold)
    assert r.threshold == pytest.approx(threshold) != default.threshold
    assert np.array_equal(r.probability, default.probability)
    assert np.array_equal(r.collides, r.probability > threshold)
    assert 0 < r.collides.sum() < 200


def test_scene_frame_X_WM(client, scene_and_object):
    """A scene uploaded in W with X_WM answers poses in W as the same scene
    in M answers the same poses in M."""
    _, obj = scene_and_object
    c, s = np.cos(0.4), np.sin(0.4)
    X_WM = np.array([[c, -s, 0, 0.6], [s, c, 0, -0.2], [0, 0, 1, -0.1], [0, 0, 0, 1.0]])
    cloud_M = table_scene()
    cloud_W = cloud_M @ X_WM[:3, :3].T + X_WM[:3, 3]
    scene_M = client.upload_scene(cloud_M)
    scene_W = client.upload_scene(cloud_W, X_WM=X_WM)
    assert scene_W.id != scene_M.id
    X_MO = lifted(np.linspace(0.0, 0.2, 50), xs=np.linspace(-0.4, 0.4, 50))
    X_WO = X_WM @ X_MO
    in_M = client.query_poses(scene_M, obj, X_MO)
    in_W = client.query_poses(scene_W, obj, X_WO)
    assert np.array_equal(in_M.collides, in_W.collides)
    assert in_M.collides.any() and not in_M.collides.all()


def test_query_poses_split_into_requests_gives_the_same_answers(client, scene_and_object):
    scene, obj = scene_and_object
    rng = np.random.default_rng(3)
    P = lifted(rng.uniform(0, 0.2, 5000), xs=rng.uniform(-0.4, 0.4, 5000))
    whole = client.query_poses(scene, obj, P)
    split = client.query_poses(scene, obj, P, batch_poses=700)  # 8 requests, pipelined
    assert np.array_equal(whole.collides, split.collides)
    assert np.array_equal(whole.probability, split.probability)
    assert 0 < whole.collides.sum() < 5000


def test_query_poses_stream_keeps_order(client, scene_and_object):
    scene, obj = scene_and_object
    rng = np.random.default_rng(4)
    sizes = [300, 0, 1, 2500, 40]
    batches = [lifted(rng.uniform(0, 0.2, n), xs=rng.uniform(-0.4, 0.4, n)) for n in sizes]
    expected = [client.query_poses(scene, obj, b) for b in batches]
    got = list(client.query_poses_stream(scene, obj, (b for b in batches), batch_poses=1000,
                                         max_in_flight=3))
    assert [len(r.collides) for r in got] == sizes
    for e, g in zip(expected, got):
        assert np.array_equal(e.collides, g.collides)
        assert np.array_equal(e.probability, g.probability)


READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]


def test_query_robot(client, scene_and_object):
    scene, obj = scene_and_object
    # The ready configuration above this flat table is free; a configuration
    # past joint 4's limit is not within limits.
    q = np.array([READY, READY, READY[:3] + [0.5] + READY[4:]])
    r = client.query_robot(scene, q)
    assert r.probability.shape == (3,) and r.link_probability is None
    assert r.collides[:2].tolist() == [False, False]
    assert r.within_limits.tolist() == [True, True, False]
    links = client.query_robot(scene, q, return_links=True, openings=[0.0, 0.08, 0.04])
    assert links.link_probability.shape == (3, 10)
    assert links.link_names[-1] == "rightfinger"
    held = client.query_robot(scene, q, held=scn_client.Held(obj, np.eye(4)),
                              return_links=True, skip_self_collision=True)
    assert held.link_probability.shape == (3, 11) and held.link_names[-1] == "attached"
    assert not held.self_collision.any()
    # The base 0.4 m below the table top sinks the arm into it; 1 m below,
    # no link reaches the scene volume.
    X_WB = np.tile(np.eye(4), (2, 1, 1))
    X_WB[:, 2, 3] = [-0.4, -1.0]
    sunk = client.query_robot(scene, q[:1], X_WB=X_WB[0])
    assert sunk.collides.tolist() == [True] and not sunk.out_of_volume[0]
    deep = client.query_robot(scene, q[:1], X_WB=X_WB[1])
    assert deep.collides.tolist() == [False] and deep.out_of_volume[0]


def test_release_and_reupload_on_not_found(server):
    with scn_client.Client(server.target) as c:
        scene = c.upload_scene(table_scene(seed=11))
        obj = c.upload_object(box_object(seed=12))
        before = c.query_poses(scene, obj, known_poses())
        assert c.release(scene, obj.id) == 2
        assert c.release(scene) == 0  # already gone
        after = c.query_poses(scene, obj, known_poses())  # uploads both again
        assert np.array_equal(before.collides, after.collides)
        c.release(scene, obj)
        streamed = list(c.query_poses_stream(scene, obj, [known_poses()] * 3, batch_poses=2))
        assert all(np.array_equal(before.collides, r.collides) for r in streamed)
        c.release(obj)
        assert c.query_robot(scene, np.array([READY]), held=(obj, np.eye(4))).probability.shape == (1,)
    with scn_client.Client(server.target, reupload=False) as strict:
        strict.release(scene)
        with pytest.raises(scn_client.NotFoundError) as e:
            strict.query_poses(scene, obj, known_poses())
        assert e.value.code == grpc.StatusCode.NOT_FOUND
        assert scene.id[:20] in e.value.message and e.value.method == "Query"
        with pytest.raises(scn_client.NotFoundError):
            list(strict.query_poses_stream(scene, obj, [known_poses()] * 2, batch_poses=2))


def test_bad_input_is_refused_with_code_and_message(client, scene_and_object):
    scene, obj = scene_and_object
    # Refused by the client before sending: InvalidArgumentError is a ValueError.
    for bad in (np.zeros((3, 13)), np.zeros((3, 4, 3)), np.zeros(12)):
        with pytest.raises(ValueError, match="poses_WO"):
            client.query_poses(scene, obj, bad)
    skew = known_poses()
    skew[1, 3, 0] = 1.0
    with pytest.raises(scn_client.InvalidArgumentError, match="pose 1's bottom row"):
        client.query_poses(scene, obj, skew)
    with pytest.raises(scn_client.InvalidArgumentError, match=r"\(n, 3\)"):
        client.upload_scene(np.zeros((10, 2)))
    with pytest.raises(scn_client.InvalidArgumentError, match=r"\(Q, 7\)"):
        client.query_robot(scene, np.zeros((2, 6)))
    # Refused by the server, which names the value.
    nan = known_poses()
    nan[0, 0, 3] = np.nan
    with pytest.raises(scn_client.InvalidArgumentError) as e:
        client.query_poses(scene, obj, nan)
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT and "NaN" in e.value.message
    scaled = known_poses()
    scaled[2, :3, :3] *= 2.0
    with pytest.raises(scn_client.InvalidArgumentError, match="rotation"):
        client.query_poses(scene, obj, scaled)
    with pytest.raises(scn_client.InvalidArgumentError):
        client.query_poses(scene, obj, known_poses(), threshold=float("nan"))
    with pytest.raises(scn_client.NotFoundError, match="mc-fcll"):
        client.upload_scene(table_scene(), checker="mc-fcll")
    other = client.upload_object(box_object(), checker="learned-random")
    with pytest.raises(scn_client.InvalidArgumentError, match="checker"):
        client.query_poses(scene, other, known_poses())
    with pytest.raises(scn_client.InvalidArgumentError):
        client.upload_scene(np.full((10, 3), np.inf))
    with pytest.raises(scn_client.InvalidArgumentError, match="opening"):
        client.query_robot(scene, np.array([READY]), openings=0.5)
    # The server is unharmed.
    assert client.query_poses(scene, obj, known_poses()).collides.tolist() == [True, False, False]


def test_unreachable_server_is_unavailable():
    with scn_client.Client("127.0.0.1:1", timeout_s=2) as c:
        with pytest.raises(scn_client.UnavailableError):
            c.health(wait_s=0.5)
        with pytest.raises(scn_client.ScnError) as e:
            c.server_info()
        assert e.value.code in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED)
