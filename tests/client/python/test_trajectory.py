"""Client.query_trajectory: rollouts checked along joint-space segments."""

import numpy as np
import pytest

import scn_client
from scn_client._proto.scn.collision.v1 import collision_service_pb2 as pb
from conftest import Server, box_object, table_scene

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])

pytestmark = pytest.mark.skipif(not hasattr(pb, "TrajectoryQuery"),
                                reason="proto/ has no TrajectoryQuery yet")


def interpolated(start, ways, C):
    """The configurations the server checks, in order (float32 as sent)."""
    pts = np.vstack([start, ways]).astype(np.float32)
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        for s in range(1, C + 1):
            out.append(a + (np.float32(s) / np.float32(C)) * (b - a))
    return np.array(out, dtype=np.float64)


def test_free_sunk_and_limit_rollouts(client):
    scene = client.upload_scene(table_scene())
    X_WB = np.eye(4)
    X_WB[2, 3] = -0.4  # the arm's lower links in the table
    lifted = READY.copy()
    lifted[3] = -1.9
    past = READY.copy()
    past[3] = 0.5  # joint 4 past its limit
    starts = np.array([READY, READY, READY])
    ways = [np.array([lifted, READY]), np.array([lifted]), np.array([lifted, past, READY])]
    free = client.query_trajectory(scene, starts, ways, 4, return_steps=True,
                                   skip_self_collision=True)  # the limit, not the links, stops it
    T = scn_client.TrajectoryResult
    assert free.first_collision.tolist() == [-1, -1, 7]  # joint 4 at 0.5, check 4 of segment 2
    assert free.cause.tolist() == [T.CAUSE_NONE, T.CAUSE_NONE, T.CAUSE_JOINT_LIMITS]
    assert [len(s) for s in free.step_probability] == [8, 4, 8]
    sunk = client.query_trajectory(scene, starts[:1], ways[:1], 4, X_WB=X_WB, return_steps=True)
    assert sunk.first_collision.tolist() == [0] and sunk.cause.tolist() == [T.CAUSE_SCENE]
    assert len(sunk.step_probability[0]) == 1
    # The same configurations as a robot query give the same probabilities.
    q = interpolated(READY, ways[0], 4)
    robot = client.query_robot(scene, q, X_WB=X_WB)
    assert robot.collides[0]
    np.testing.assert_allclose(sunk.step_probability[0], robot.probability[:1], atol=1e-5)


def test_rollouts_are_grouped_to_the_servers_limits():
    s = Server(["--max-configs-per-request", "20"])
    try:
        with scn_client.Client(s.target) as c:
            scene = c.upload_scene(table_scene())
            obj = c.upload_object(box_object())
            rng = np.random.default_rng(9)
            R = 25
            starts = np.tile(READY, (R, 1))
            ways = [READY + rng.normal(0, 0.1, (int(rng.integers(1, 5)), 7)) for _ in range(R)]
            grouped = c.query_trajectory(scene, starts, ways, 3, held=(obj, np.eye(4)),
                                         return_steps=True, skip_self_collision=True)
            one_by_one = [c.query_trajectory(scene, starts[r:r + 1], ways[r:r + 1], 3,
                                             held=(obj, np.eye(4)), return_steps=True,
                                             skip_self_collision=True) for r in range(R)]
            assert grouped.first_collision.tolist() == [o.first_collision[0] for o in one_by_one]
            for g, o in zip(grouped.step_probability, one_by_one):
                np.testing.assert_array_equal(g, o.step_probability[0])
            assert grouped.checks_scored == sum(o.checks_scored for o in one_by_one)
    finally:
        s.stop()


def test_bad_trajectories_are_refused(client):
    scene = client.upload_scene(table_scene())
    with pytest.raises(scn_client.InvalidArgumentError, match="2 rollouts for 1 starts"):
        client.query_trajectory(scene, [READY], [np.array([READY])] * 2, 2)
    with pytest.raises(scn_client.InvalidArgumentError, match="checks_per_segment"):
        client.query_trajectory(scene, [READY], [np.array([READY])], 0)
    with pytest.raises(scn_client.InvalidArgumentError):
        client.query_trajectory(scene, [READY], [np.array([READY])], 2, opening=0.5)
    with pytest.raises(scn_client.InvalidArgumentError, match="at least one waypoint"):
        client.query_trajectory(scene, [READY], [np.zeros((0, 7))], 2)
