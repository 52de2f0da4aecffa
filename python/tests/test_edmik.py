"""Tests of the edmik Python bindings (run: python -m pytest python/tests -q)."""

import json
import math
import pathlib
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import edmik

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "scenes" / "robots"
SCENES = ROOT / "scenes"
BINARY = ROOT / "target" / "release" / "edmik"

ARMS = [
    ("ur10.urdf", "world", "ee_link"),
    ("panda.urdf", "panda_link0", "panda_link8"),
    ("iiwa14.urdf", "base_link", "tool0"),
]


def robot(name="ur10.urdf", base="world", tip="ee_link"):
    return edmik.Robot.from_urdf(str(ROBOTS / name), base, tip)


def random_q(r, rng):
    lim = r.limits
    lo = np.where(np.isnan(lim[:, 0]), -math.pi, np.maximum(lim[:, 0], -math.pi))
    hi = np.where(np.isnan(lim[:, 1]), math.pi, np.minimum(lim[:, 1], math.pi))
    return lo + (hi - lo) * rng.random(r.dof)


def rotation_angle(a, b):
    r = a[:3, :3].T @ b[:3, :3]
    return math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2)))


# --- robots and FK -----------------------------------------------------------


@pytest.mark.parametrize("urdf,base,tip", ARMS)
def test_fk_round_trip(urdf, base, tip):
    r = robot(urdf, base, tip)
    assert r.dof == 6 if urdf == "ur10.urdf" else r.dof == 7
    assert len(r.joint_names) == r.dof
    assert r.limits.shape == (r.dof, 2)
    solver = edmik.Solver(r, seed=1)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = random_q(r, rng)
        target = r.fk(q)
        assert target.shape == (4, 4)
        np.testing.assert_allclose(target[3], [0, 0, 0, 1])
        sol = solver.solve(target)
        assert sol.status == edmik.Status.SOLVED, sol
        assert bool(sol)
        reached = r.fk(sol.q)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-5
        assert rotation_angle(reached, target) < 1e-5
        assert sol.position_error < 1e-5 and sol.orientation_error < 1e-5
        assert sol.q.dtype == np.float64 and sol.q.shape == (r.dof,)


def test_goal_forms_agree():
    r = robot()
    q = np.array([0.3, -1.0, 1.2, 0.2, 0.5, 0.1])
    t = r.fk(q)
    # quaternion x, y, z, w of t's rotation
    m = t[:3, :3]
    w = math.sqrt(max(0.0, 1 + np.trace(m))) / 2
    quat = [(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w), (m[1, 0] - m[0, 1]) / (4 * w), w]
    s = edmik.Solver(r)
    a = s.solve(t)
    b = s.solve((t[:3, 3], quat))
    assert a and b
    assert np.linalg.norm(r.fk(b.q)[:3, 3] - t[:3, 3]) < 1e-5
    assert rotation_angle(r.fk(b.q), t) < 1e-5
    c = s.solve(t[:3, 3])  # position only
    assert c and np.linalg.norm(r.fk(c.q)[:3, 3] - t[:3, 3]) < 1e-5


def test_planar_and_continuous_limits():
    p = edmik.Robot.planar(4)
    assert p.dof == 4
    np.testing.assert_allclose(p.fk(np.zeros(4))[:3, 3], [4.0, 0.0, 0.0], atol=1e-12)
    # The built-in planar chain's joints are continuous: nan limits.
    assert p.limits.shape == (4, 2) and np.isnan(p.limits).all()
    # The UR10's are finite.
    lim = robot().limits
    assert np.isfinite(lim).all() and (lim[:, 0] < lim[:, 1]).all()


# --- obstacles and clearance -------------------------------------------------


def test_obstacles_and_clearance():
    r = robot()
    obstacles = [
        edmik.Sphere([0.6, 0.3, 0.6], 0.12),
        edmik.Box([0.0, -0.9, 0.3], [0.4, 0.2, 0.6], quaternion=[0.0, 0.0, 0.0998, 0.995]),
        {"shape": "capsule", "a": [-0.6, 0.4, 0.0], "b": [-0.6, 0.4, 0.8], "radius": 0.05},
    ]
    solver = edmik.Solver(r, obstacles=obstacles, margin=0.01, seed=3)
    assert len(solver.obstacles) == 3
    assert isinstance(solver.obstacles[1], edmik.Box)
    np.testing.assert_allclose(solver.obstacles[1].size, [0.4, 0.2, 0.6])
    pose = (np.array([0.7, -0.2, 0.5]), [1.0, 0.0, 0.0, 0.0])
    sol = solver.solve(pose)
    assert sol.status == edmik.Status.SOLVED, sol
    assert sol.clearance is not None
    distance, pair = sol.clearance
    assert distance >= 0.01 - 1e-9
    assert "↔" in pair and ("obstacle" in pair or "link" in pair)
    d = sol.to_dict()
    assert d["min_clearance"] == pytest.approx(distance)
    assert d["clearance_pair"] == pair
    # Without obstacles there is no clearance.
    assert edmik.Solver(r).solve(pose).clearance is None


def test_unreachable_is_a_status_not_an_error():
    sol = edmik.Solver(robot()).solve([5.0, 0.0, 0.0])
    assert sol.status == edmik.Status.UNREACHABLE
    assert not sol
    assert sol.unreachable_by > 3.0
    assert sol.to_dict()["status"] == "unreachable"


def test_solve_many_distinct():
    r = robot()
    s = edmik.Solver(r)
    sols = s.solve_many(r.fk([0.4, -1.1, 1.3, -0.5, 1.0, 0.2]), 4, min_separation=0.2)
    assert 2 <= len(sols) <= 4
    assert all(sol for sol in sols)
    for i in range(len(sols)):
        for j in range(i):
            assert np.linalg.norm(sols[i].q - sols[j].q) >= 0.2 - 1e-9


def test_track_follows_a_path():
    r = robot()
    s = edmik.Solver(r)
    q = np.array([0.2, -1.0, 1.2, -0.3, 0.8, 0.0])
    prev = s.solve(r.fk(q)).q
    for k in range(1, 6):
        target = r.fk(q + 0.01 * k)
        sol = s.track(target, prev)
        assert sol, sol
        assert np.abs(sol.q - prev).max() < 0.2  # stays on the branch
        prev = sol.q


# --- batch and threads -------------------------------------------------------


def ur10_goals(n, seed=11):
    r = robot()
    rng = np.random.default_rng(seed)
    return r, np.stack([r.fk(random_q(r, rng)) for _ in range(n)])


def test_solve_batch_equals_one_by_one():
    r, poses = ur10_goals(12)
    poses[3] = np.eye(4)
    poses[3][:3, 3] = [3.0, 0.0, 0.0]  # unreachable
    s = edmik.Solver(r, obstacles=[edmik.Sphere([0.5, 0.5, 0.5], 0.1)], seed=5)
    out = s.solve_batch(poses)
    assert out["q"].shape == (12, 6)
    assert out["status"].shape == (12,)
    singles = [s.solve(p) for p in poses]
    for i, sol in enumerate(singles):
        assert out["status"][i] == int(sol.status)
        np.testing.assert_array_equal(out["q"][i], sol.q)
        # nan (an unreachable goal) equals nan here
        np.testing.assert_array_equal(out["position_error"][i], sol.position_error)
        np.testing.assert_array_equal(out["orientation_error"][i], sol.orientation_error)
    assert out["status"][3] == int(edmik.Status.UNREACHABLE)
    assert (out["status"] == int(edmik.Status.SOLVED)).sum() >= 10
    out2 = s.solve_batch(poses, threads=2)
    np.testing.assert_array_equal(out2["q"], out["q"])


def test_threads_give_the_sequential_answers():
    r, poses = ur10_goals(16, seed=12)
    s = edmik.Solver(r, seed=2)
    sequential = [s.solve(p).q for p in poses]
    with ThreadPoolExecutor(max_workers=4) as ex:
        parallel = list(ex.map(lambda p: s.solve(p).q, poses))
    for a, b in zip(sequential, parallel):
        np.testing.assert_array_equal(a, b)


# --- bad input ---------------------------------------------------------------


def test_bad_urdf_path_names_the_file():
    with pytest.raises(ValueError, match="no-such-robot.urdf"):
        edmik.Robot.from_urdf("no-such-robot.urdf", "a", "b")


def test_missing_link_names_it():
    with pytest.raises(ValueError, match="nowhere"):
        robot("ur10.urdf", "world", "nowhere")


def test_bad_q():
    r = robot()
    s = edmik.Solver(r)
    with pytest.raises(ValueError, match="q: expected 6 numbers"):
        r.fk([0.0] * 5)
    with pytest.raises(ValueError, match="q0"):
        s.solve(r.fk(np.zeros(6)), q0=np.zeros(7))
    with pytest.raises(ValueError, match="q_prev"):
        s.track(r.fk(np.zeros(6)), [0.0, 0.0, math.nan, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="not a finite number"):
        r.fk([0.0, 0.0, math.inf, 0.0, 0.0, 0.0])


def test_bad_poses():
    s = edmik.Solver(robot())
    with pytest.raises(ValueError, match="pose"):
        s.solve(np.zeros((3, 3)))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(ValueError, match="rotation"):
        s.solve(bad)
    with pytest.raises(ValueError, match="quaternion"):
        s.solve(([0.5, 0, 0.5], [0, 0, 0, 0]))
    with pytest.raises(ValueError, match="finite"):
        s.solve([math.nan, 0.0, 0.5])
    with pytest.raises(ValueError, match="poses"):
        s.solve_batch(np.zeros((2, 3, 3)))
    with pytest.raises(ValueError, match=r"poses\[1\]"):
        p = np.stack([np.eye(4), np.eye(4)])
        p[1, 0, 3] = math.inf
        s.solve_batch(p)


def test_bad_arguments_raise_value_error_not_panic():
    s = edmik.Solver(edmik.Robot.planar(3))
    with pytest.raises(ValueError, match="k must be at least 1"):
        s.solve_many([1.0, 1.0, 0.0], 0)
    with pytest.raises(ValueError, match="min_separation"):
        s.solve_many([1.0, 1.0, 0.0], 2, min_separation=math.nan)
    with pytest.raises(ValueError, match="threads"):
        s.solve_batch(np.zeros((1, 3)), threads=0)
    with pytest.raises(ValueError, match="planar"):
        edmik.Robot.planar(0)
    with pytest.raises(ValueError, match="attempts"):
        edmik.batch([str(SCENES / "example.toml")], attempts=0)


def test_bad_obstacles_and_options():
    r = robot()
    with pytest.raises(ValueError, match="radius"):
        edmik.Sphere([0, 0, 0], -1.0)
    with pytest.raises(ValueError, match="Box size"):
        edmik.Box([0, 0, 0], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"obstacles\[0\]\.radius"):
        edmik.Solver(r, obstacles=[{"shape": "sphere", "center": [0, 0, 0]}])
    with pytest.raises(ValueError, match=r"obstacles\[0\]"):
        edmik.Solver(r, obstacles=[{"shape": "cone"}])
    with pytest.raises(ValueError, match="margin"):
        edmik.Solver(r, margin=-1.0)
    with pytest.raises(ValueError, match="max_attempts"):
        edmik.Solver(r, attempts=0)
    with pytest.raises(ValueError, match="prefer"):
        edmik.Solver(r, prefer="slow")
    with pytest.raises(ValueError, match="time_budget_ms"):
        edmik.Solver(r, time_budget_ms=-5.0)


def test_scene_with_an_error_names_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        f'name = "bad"\n[robot]\nurdf = "{ROBOTS / "ur10.urdf"}"\nbase = "world"\ntip = "ee_link"\n'
        "[[obstacles]]\ncenter = [0.5, 0.0, 0.5]\nradius = -0.1\n"
        "[[goals]]\nposition = [0.5, 0.0, 0.5]\n"
    )
    with pytest.raises(ValueError) as e:
        edmik.load_scene(str(bad))
    assert "bad.toml" in str(e.value) and "radius" in str(e.value)
    with pytest.raises(ValueError, match="nothere.toml"):
        edmik.load_scene(str(tmp_path / "nothere.toml"))


# --- scenes, the CLI and the batch -------------------------------------------


def test_load_scene():
    sc = edmik.load_scene(str(SCENES / "panda-table.toml"))
    assert sc.name == "panda-table"
    assert sc.robot.dof == 7
    assert len(sc.obstacles) == 4
    assert len(sc.goals) == 4
    assert sc.goals[0].shape == (4, 4) and sc.goals[3].shape == (3,)
    sol = sc.solver().solve(sc.goals[0])
    assert sol and sol.clearance[0] >= 0.01 - 1e-9


def test_same_answers_as_the_cli():
    if not BINARY.exists():
        pytest.skip(f"{BINARY} is absent: build it with cargo build --release")
    scene_path = SCENES / "panda-table.toml"
    out = subprocess.run(
        [str(BINARY), "solve", str(scene_path), "--time-budget-ms", "0", "--json"],
        capture_output=True, text=True, check=True,
    )
    cli = json.loads(out.stdout)["scenes"][0]["goals"]
    sc = edmik.load_scene(str(scene_path))
    assert len(cli) == len(sc.goals)
    for i, goal in enumerate(sc.goals):
        sol = sc.solver(goal=i, time_budget_ms=0).solve(goal)
        d = sol.to_dict()
        assert d["status"] == cli[i]["status"]
        assert d["seed"] == cli[i]["seed"]
        assert d["q"] == cli[i]["q"]
        assert d["clearance_pair"] == cli[i]["clearance_pair"]
        assert d["attempts"] == cli[i]["attempts"]
        assert set(cli[i]) - {"time_ms", "setup_ms"} <= set(d)


def test_batch_matches_the_cli_report():
    scenes = [str(SCENES / "ur10-cube.toml"), str(SCENES / "no-such.toml")]
    report = edmik.batch(scenes, attempts=20, time_budget_ms=0, ablation=False)
    assert [r["scene"] for r in report["scenes"]] == ["ur10-cube"]
    run = report["scenes"][0]
    assert run["goals"] > 0 and 0.0 <= run["success_rate"] <= 1.0
    assert len(report["errors"]) == 1 and "no-such.toml" in report["errors"][0]["error"]
    if BINARY.exists():
        out = subprocess.run(
            [str(BINARY), "batch", scenes[0], "--attempts", "20", "--time-budget-ms", "0",
             "--no-ablation", "--json", "--quiet"],
            capture_output=True, text=True, check=True,
        )
        cli = json.loads(out.stdout)["scenes"][0]
        for key in ("scene", "robot", "goals", "success_rate", "collision_free_rate", "statuses"):
            assert run[key] == cli[key], key


def test_solve_batch_releases_the_gil():
    import threading

    r, poses = ur10_goals(8, seed=13)
    s = edmik.Solver(r, attempts=50)

    def watch(batch):
        """The call's window and the ticks this thread made while it ran."""
        window = {}

        def work():
            window["start"] = time.perf_counter()
            s.solve_batch(batch, threads=1)
            window["end"] = time.perf_counter()

        ticks = []
        t = threading.Thread(target=work)
        t.start()
        while t.is_alive():
            ticks.append(time.perf_counter())
            time.sleep(0.001)
        t.join()
        return window, ticks

    # A batch of some 100 ms or more, whatever the machine's speed.
    for copies in (400, 1600, 6400, 25600):
        window, ticks = watch(np.concatenate([poses] * copies))
        if window["end"] - window["start"] > 0.1:
            break
    inside = [x for x in ticks if window["start"] + 0.01 < x < window["end"] - 0.01]
    # With the GIL held for the whole call, this thread could not run inside it.
    assert window["end"] - window["start"] > 0.05, "batch too short to tell"
    assert len(inside) >= 5


def test_status_members():
    names = ["SOLVED", "APPROXIMATE", "UNREACHABLE", "NO_COLLISION_FREE_SOLUTION", "REJECTED", "NOT_CONVERGED"]
    codes = [int(getattr(edmik.Status, n)) for n in names]
    assert codes == list(range(6))
    assert edmik.Status.NO_COLLISION_FREE_SOLUTION.label == "no_collision_free_solution"
    assert edmik.Status.SOLVED != edmik.Status.REJECTED


def test_path_follows_a_straight_line_from_the_current_configuration():
    r = robot()
    q0 = np.array([0.3, -1.2, 1.4, -1.8, -1.5, 0.2])
    start = r.fk(q0)
    end = start.copy()
    end[2, 3] += 0.1
    waypoints = edmik.line(start, end, step=0.001)
    assert waypoints.shape == (101, 4, 4)
    solver = edmik.Solver(r, obstacles=[edmik.Sphere([2.0, 2.0, 2.0], 0.1)])
    path = solver.path(waypoints, q0=q0)
    assert path and path.complete and path.reached == 101 and path.fraction == 1.0
    assert path.stop is None
    q = path.q
    assert q.shape == (len(path), 6)
    assert np.array_equal(q[0], q0)
    assert np.max(np.abs(np.diff(q, axis=0))) <= 0.1
    assert path.largest_joint_step == pytest.approx(np.max(np.abs(np.diff(q, axis=0))))
    for qi, w in zip(q, path.waypoint):
        assert np.allclose(r.fk(qi), waypoints[w], atol=1e-6)
    assert path.clearance_bound is not None and path.clearance_bound > 0
    assert path.to_dict()["status"] == "complete"


def test_path_through_an_obstacle_stops_and_says_where():
    r = robot()
    q0 = np.array([0.3, -1.2, 1.4, -1.8, -1.5, 0.2])
    start = r.fk(q0)
    end = start.copy()
    end[:3, 3] += 0.2 * start[:3, 0]  # along the tool's x axis
    waypoints = edmik.line(start, end)
    ball = edmik.Sphere(start[:3, 3] + 0.12 * start[:3, 0], 0.02)
    path = edmik.Solver(r, obstacles=[ball]).path(waypoints, q0=q0)
    assert not path and 0 < path.reached < 120
    assert path.stop["reason"] == "collision"
    assert "obstacle 0" in path.stop["message"]
    assert path.to_dict()["status"] == "partial"


def test_path_rejects_bad_input():
    solver = edmik.Solver(robot())
    with pytest.raises(ValueError, match="no waypoints"):
        solver.path(np.zeros((0, 4, 4)))
    with pytest.raises(ValueError, match="max_joint_step"):
        solver.path([np.eye(4)], max_joint_step=-1.0)
    with pytest.raises(ValueError, match="step"):
        edmik.line(np.eye(4), np.eye(4), step=0.0)


def test_clearance_and_timed_track():
    r = robot()
    ball = edmik.Sphere([0.0, 0.0, 2.0], 0.1)
    solver = edmik.Solver(r, obstacles=[ball])
    q = np.array([0.3, -1.2, 1.4, -1.8, -1.5, 0.2])
    d, pair = solver.clearance(q)
    assert d > 0 and "obstacle 0" in pair
    assert edmik.Solver(r).clearance(q) is None
    with pytest.raises(ValueError, match="q"):
        solver.clearance([0.0, 1.0])
    path = np.stack([r.fk(q + 0.001 * k) for k in range(1, 11)])
    ms = solver.timed_track(path, q)
    assert ms.shape == (10,) and np.all(ms > 0)


def test_planner_queries_tolerance_preference_consistency():
    r = robot()
    rng = np.random.default_rng(5)
    q = random_q(r, rng)
    pose = r.fk(q)
    # A free tool axis: the roll about z turns, the axis and position hold.
    turned = pose.copy()
    c, s = math.cos(1.0), math.sin(1.0)
    turned[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    free = edmik.Solver(r, tolerance={"position": 1e-6, "free_axis": 1e-6})
    sol = free.solve(turned)
    assert sol, sol
    tip = r.fk(sol.q)
    assert np.linalg.norm(tip[:3, 3] - turned[:3, 3]) <= 1e-6
    assert np.degrees(math.acos(min(1.0, tip[:3, 2] @ turned[:3, 2]))) < 1e-3
    with pytest.raises(ValueError, match="unknown key"):
        edmik.Solver(r, tolerance={"angle": 0.1})
    # Nearest to a reference never travels farther than fast.
    ref = q + 0.05
    fast = edmik.Solver(r).solve(pose, q0=ref)
    near = edmik.Solver(r, prefer="nearest", reference=ref).solve(pose, q0=ref)
    assert near and near.travel <= fast.travel + 1e-9
    # Consistency limits hold in the answer.
    cons = edmik.Solver(r, reference=q + 0.02, consistency=0.1).solve(pose, q0=q + 0.02)
    assert cons and np.all(np.abs(cons.q - (q + 0.02)) <= 0.1 + 1e-9)
    with pytest.raises(ValueError, match="consistency"):
        edmik.Solver(r, consistency=[0.1, 0.2]).solve(pose)


def test_validity_callback_rejects_and_raises():
    r = edmik.Robot.planar(3)
    pose = r.fk([0.3, 0.8, -0.2])
    seen = []

    def elbow_down(q):
        seen.append(q.copy())
        return q[1] < 0.0

    solver = edmik.Solver(r, validity=elbow_down)
    sol = solver.solve(pose)
    assert sol and sol.q[1] < 0.0 and seen
    assert all(isinstance(q, np.ndarray) and q.shape == (3,) for q in seen)
    # The same through with_options, and in a batch.
    out = edmik.Solver(r).with_options(validity=elbow_down).solve_batch(np.stack([pose, pose]))
    assert np.all(out["q"][:, 1] < 0.0)

    def broken(q):
        raise RuntimeError("planner check failed")

    with pytest.raises(RuntimeError, match="planner check failed"):
        edmik.Solver(r, validity=broken).solve(pose)
    with pytest.raises(ValueError, match="callable"):
        edmik.Solver(r, validity=3)
