"""Timings of the edmik Python bindings on UR10 goals (not a test).

    python python/bench/bench.py [--goals 200] [--seed 0] [--rtb]

Per-call `solve` (cold: first attempt from the solver's default start),
`track` (warm start from the answer to the previous goal on a path of nearby
goals), and `solve_batch` on 1 and 2 threads (a rayon pool of that size:
`threads=n`; without it, solve_batch uses rayon's global pool, sized by
RAYON_NUM_THREADS if set before the first parallel call, else one thread per
core). Times are wall clock from Python, so they include the binding's
overhead (argument checks, numpy conversion, GIL release); `engine ms` is the
engine's own per-goal time (Solution.time_ms). No time budget: every run
makes the same attempts.
"""

import argparse
import math
import pathlib
import platform
import statistics
import time

import numpy as np

import edmik

ROOT = pathlib.Path(__file__).resolve().parents[2]


def random_q(robot, rng):
    lim = robot.limits
    lo = np.maximum(np.nan_to_num(lim[:, 0], nan=-math.pi), -math.pi)
    hi = np.minimum(np.nan_to_num(lim[:, 1], nan=math.pi), math.pi)
    return lo + (hi - lo) * rng.random(robot.dof)


def row(name, calls_ms, engine_ms, solved, n):
    mean = statistics.fmean(calls_ms)
    med = statistics.median(calls_ms)
    p95 = sorted(calls_ms)[int(0.95 * (len(calls_ms) - 1))]
    eng = f"{statistics.fmean(engine_ms):9.3f}" if engine_ms else "        -"
    print(f"{name:<22} {n:>6} {solved:>7} {mean:9.3f} {med:9.3f} {p95:9.3f} {eng}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--goals", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rtb", action="store_true",
                    help="also time Robotics Toolbox's ik_LM (pip install roboticstoolbox-python)")
    a = ap.parse_args()

    robot = edmik.Robot.from_urdf(str(ROOT / "scenes/robots/ur10.urdf"), "world", "ee_link")
    solver = edmik.Solver(robot, attempts=50, time_budget_ms=None, seed=a.seed)
    rng = np.random.default_rng(a.seed)
    poses = np.stack([robot.fk(random_q(robot, rng)) for _ in range(a.goals)])
    setup = solver.prepare(poses[0])

    print(f"edmik {edmik.__version__}, Python {platform.python_version()}, {platform.machine()}, "
          f"{a.goals} random UR10 goals, 50 attempts, no time budget; setup {setup:.1f} ms")
    print(f"{'':<22} {'goals':>6} {'solved':>7} {'mean ms':>9} {'median':>9} {'p95':>9} {'engine ms':>9}")

    # Per call, cold.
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
    path = [robot.fk(q + 0.001 * k) for k in range(a.goals)]
    prev = solver.solve(path[0]).q
    ms, eng, ok = [], [], 0
    for p in path[1:]:
        t0 = time.perf_counter()
        s = solver.track(p, prev)
        ms.append((time.perf_counter() - t0) * 1e3)
        eng.append(s.time_ms)
        ok += bool(s)
        if s:
            prev = s.q
    row("track (path, per call)", ms, eng, ok, len(path) - 1)

    # Batches: whole-batch wall clock per goal.
    for threads in (1, 2):
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            out = solver.solve_batch(poses, threads=threads)
            walls.append((time.perf_counter() - t0) * 1e3 / len(poses))
        ok = int((out["status"] == int(edmik.Status.SOLVED)).sum())
        print(f"{'solve_batch, ' + str(threads) + ' thr':<22} {len(poses):>6} {ok:>7} "
              f"{statistics.fmean(walls):9.3f} {statistics.median(walls):9.3f} {'-':>9} "
              f"{statistics.fmean(out['time_ms']):9.3f}   (ms per goal, wall clock of 3 batches)")

    if a.rtb:
        rtb_row(a)


def rtb_row(a):
    """Robotics Toolbox for Python's C++ Levenberg-Marquardt (ik_LM, Chan's
    damping, its defaults: 30 iterations x 100 searches, joint limits on, tol
    1e-6 on 0.5 e'We) on its own DH UR10, goals from its own FK: free space
    only (it has no obstacles), a timing reference, not the same problem."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("roboticstoolbox is not installed: pip install roboticstoolbox-python")
        return
    r = rtb.models.DH.UR10()
    rng = np.random.default_rng(a.seed)
    lo, hi = np.maximum(r.qlim[0], -math.pi), np.minimum(r.qlim[1], math.pi)
    goals = [r.fkine(lo + (hi - lo) * rng.random(r.n)).A for _ in range(a.goals)]
    ms, ok, worst = [], 0, 0.0
    for T in goals:
        t0 = time.perf_counter()
        sol = r.ik_LM(T)
        ms.append((time.perf_counter() - t0) * 1e3)
        if sol.success:
            ok += 1
            worst = max(worst, float(np.linalg.norm(r.fkine(sol.q).A[:3, 3] - T[:3, 3])))
    row(f"rtb ik_LM {rtb.__version__}", ms, [], ok, len(goals))
    print(f"  (rtb: largest position error of its successes {worst:.1e} m)")


if __name__ == "__main__":
    main()
