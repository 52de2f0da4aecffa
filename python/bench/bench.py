"""Timings of the edmik Python bindings (not a test).

    python python/bench/bench.py [--goals 200] [--seed 0] [--rtb]

1. UR10 per call from Python against the Rust figure on the same goals:
   `solve` (first attempt from the solver's default start) and `track` (warm
   start from the answer to the previous goal on a path of nearby goals).
   The Rust figure for `track` is `Solver.timed_track`, the same loop run in
   Rust and timed around the engine's call; the overhead is the median, over
   20 alternating pairs of runs, of the difference of their medians. `engine ms` is the engine's own per-goal time
   (Solution.time_ms, which leaves out argument checks).
2. `solve_batch` on 1 and 2 threads (a rayon pool of that size).
3. With `--rtb`, side by side with Robotics Toolbox's `ik_LM` called from
   Python on the same goals, loading the same URDF (its kinematics checked
   equal to edmik's to 1e-12): UR10 and Panda in free space, and the Panda
   beside the table of scenes/panda-table.toml, where each peer answer is
   checked for collisions with edmik's parry model (`Solver.clearance`) and
   the peer restarts from a random configuration until an answer is clear,
   up to 50 times (edmik's attempts). Success for both: within the joint
   limits, position and orientation errors ≤ 1e-6 by forward kinematics, and
   clear where there are obstacles. roboticstoolbox is not a dependency:
   `pip install roboticstoolbox-python` in the bench's environment.

No time budget: every run makes the same attempts.
"""

import argparse
import math
import os
import pathlib
import platform
import statistics
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np

import edmik

ROOT = pathlib.Path(__file__).resolve().parents[2]
ARMS = {
    "ur10": ("scenes/robots/ur10.urdf", "world", "ee_link"),
    "panda": ("scenes/robots/panda.urdf", "panda_link0", "panda_link8"),
}


def random_q(robot, rng):
    lim = robot.limits
    lo = np.maximum(np.nan_to_num(lim[:, 0], nan=-math.pi), -math.pi)
    hi = np.minimum(np.nan_to_num(lim[:, 1], nan=math.pi), math.pi)
    return lo + (hi - lo) * rng.random(robot.dof)


def stats(ms):
    return statistics.fmean(ms), statistics.median(ms), sorted(ms)[int(0.95 * (len(ms) - 1))]


def row(name, calls_ms, engine_ms, solved, n):
    mean, med, p95 = stats(calls_ms)
    eng = f"{statistics.fmean(engine_ms):9.4f}" if engine_ms else "        -"
    print(f"{name:<30} {n:>6} {solved:>7} {mean:9.4f} {med:9.4f} {p95:9.4f} {eng}")


def header():
    print(f"{'':<30} {'goals':>6} {'solved':>7} {'mean ms':>9} {'median':>9} {'p95':>9} {'engine ms':>9}")


def bindings(a):
    urdf, base, tip = ARMS["ur10"]
    robot = edmik.Robot.from_urdf(str(ROOT / urdf), base, tip)
    solver = edmik.Solver(robot, attempts=50, time_budget_ms=None, seed=a.seed)
    rng = np.random.default_rng(a.seed)
    poses = np.stack([robot.fk(random_q(robot, rng)) for _ in range(a.goals)])
    setup = solver.prepare(poses[0])
    print(f"UR10, {a.goals} random goals, 50 attempts, no time budget; setup {setup:.1f} ms")
    header()

    ms, eng, ok = [], [], 0
    for p in poses:
        t0 = time.perf_counter()
        s = solver.solve(p)
        ms.append((time.perf_counter() - t0) * 1e3)
        eng.append(s.time_ms)
        ok += bool(s)
    row("solve (per call)", ms, eng, ok, len(poses))

    # Track along a path: goals 1 mrad (all joints) apart from a start.
    q = random_q(robot, rng)
    path = np.stack([robot.fk(q + 0.001 * k) for k in range(a.goals)])
    first = solver.solve(path[0]).q
    for _ in range(3):  # warm the caches and the allocator
        solver.timed_track(path[1:], first)
    rust = solver.timed_track(path[1:], first)
    ms, eng, ok, prev = [], [], 0, first
    for p in path[1:]:
        t0 = time.perf_counter()
        s = solver.track(p, prev)
        ms.append((time.perf_counter() - t0) * 1e3)
        eng.append(s.time_ms)
        ok += bool(s)
        if s:
            prev = s.q
    row("track (path, per call)", ms, eng, ok, len(path) - 1)
    row("track, Rust (timed_track)", list(rust), [], ok, len(path) - 1)
    # The machine's speed drifts: Rust and Python runs alternate, 20 of
    # each, and the overhead is the median of their medians' differences.
    diffs = []
    for _ in range(20):
        rust = solver.timed_track(path[1:], first)
        ms, prev = [], first
        for p in path[1:]:
            t0 = time.perf_counter()
            s = solver.track(p, prev)
            ms.append((time.perf_counter() - t0) * 1e3)
            if s:
                prev = s.q
        diffs.append((statistics.median(ms) - statistics.median(rust)) * 1e3)
    q1, q2, q3 = statistics.quantiles(diffs, n=4)
    print(f"  Python overhead over the Rust call (track, median of 20 alternating runs): "
          f"{q2:.2f} µs (quartiles {q1:.2f}, {q3:.2f})")

    for threads in (1, 2):
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            out = solver.solve_batch(poses, threads=threads)
            walls.append((time.perf_counter() - t0) * 1e3 / len(poses))
        ok = int((out["status"] == int(edmik.Status.SOLVED)).sum())
        print(f"{'solve_batch, ' + str(threads) + ' thr':<30} {len(poses):>6} {ok:>7} "
              f"{statistics.fmean(walls):9.4f} {statistics.median(walls):9.4f} {'-':>9} "
              f"{statistics.fmean(out['time_ms']):9.4f}   (ms a goal, wall clock of 3 batches)")


def kinematic_urdf(path):
    """The URDF without visual and collision elements (Robotics Toolbox's
    parser rejects the bundled meshes; the kinematics are what it needs)."""
    tree = ET.parse(path)
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    out = tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False)
    tree.write(out.name)
    return out.name


def meets(robot, q, T, limits):
    """Within limits and 1e-6 m / 1e-6 rad of T by edmik's forward kinematics."""
    if np.any(q < limits[:, 0] - 1e-9) or np.any(q > limits[:, 1] + 1e-9):
        return False
    A = robot.fk(q)
    r = A[:3, :3].T @ T[:3, :3]
    # atan2 of the rotation's sine and cosine: exact near zero, where acos is not.
    sine = 0.5 * np.linalg.norm([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    angle = math.atan2(sine, (np.trace(r) - 1) / 2)
    return np.linalg.norm(A[:3, 3] - T[:3, 3]) <= 1e-6 and angle <= 1e-6


def peers(a):
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("roboticstoolbox is not installed: pip install roboticstoolbox-python")
        return
    print(f"\nSide by side with Robotics Toolbox {rtb.__version__} ik_LM (its defaults: 30 iterations x "
          f"100 searches; tol 1e-12 on 0.5 e'We so that its answers can meet 1e-6), {a.goals} goals a case")
    header()
    cases = [("ur10", None), ("panda", None), ("panda", "scenes/panda-table.toml")]
    for arm, scene_file in cases:
        urdf, base, tip = ARMS[arm]
        robot = edmik.Robot.from_urdf(str(ROOT / urdf), base, tip)
        peer = rtb.Robot.URDF(kinematic_urdf(str(ROOT / urdf)))
        limits = np.where(np.isnan(robot.limits), np.inf * np.array([-1, 1]), robot.limits)
        if scene_file:
            scene = edmik.load_scene(str(ROOT / scene_file))
            solver = scene.solver(time_budget_ms=0)
            name = f"{arm}, {pathlib.Path(scene_file).stem}"
        else:
            solver = edmik.Solver(robot, attempts=50, time_budget_ms=None, seed=a.seed)
            name = f"{arm}, free space"
        margin = solver.options["margin"]
        rng = np.random.default_rng(a.seed + 1)
        qs = []
        while len(qs) < a.goals:
            q = random_q(robot, rng)
            c = solver.clearance(q)
            if c is None or c[0] >= margin:
                qs.append(q)
        qs = np.array(qs)
        assert max(np.abs(peer.fkine(q, end=tip).A - robot.fk(q)).max() for q in qs[:5]) < 1e-12
        goals = [robot.fk(q) for q in qs]
        solver.prepare(goals[0])
        ms, ok = [], 0
        for T in goals:
            t0 = time.perf_counter()
            s = solver.solve(T)
            ms.append((time.perf_counter() - t0) * 1e3)
            ok += bool(s) and meets(robot, s.q, T, limits)
        row(f"edmik, {name}", ms, [], ok, len(goals))
        ms, ok = [], 0
        for T in goals:
            t0 = time.perf_counter()
            good = False
            for attempt in range(50):
                q0 = None if attempt == 0 else random_q(robot, rng)
                sol = peer.ik_LM(T, end=tip, q0=q0, tol=1e-12)
                if not sol.success:
                    continue
                c = solver.clearance(sol.q) if scene_file else None
                if c is None or c[0] >= margin:
                    good = True
                    break
            ms.append((time.perf_counter() - t0) * 1e3)
            ok += good and meets(robot, np.asarray(sol.q), T, limits)
        row(f"ik_LM, {name}", ms, [], ok, len(goals))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--goals", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rtb", action="store_true",
                    help="also run Robotics Toolbox's ik_LM (pip install roboticstoolbox-python)")
    a = ap.parse_args()
    print(f"edmik {edmik.__version__}, Python {platform.python_version()}, {platform.machine()}, "
          f"{os.cpu_count()} cores")
    bindings(a)
    if a.rtb:
        peers(a)


if __name__ == "__main__":
    main()
