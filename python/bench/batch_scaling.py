"""solve_batch on 1 and 2 threads over 10 000 free-space UR10 goals (not a test).

    python python/bench/batch_scaling.py [--goals 10000]

Goals are the tip poses of random configurations within the limits (numpy
seed 0); each thread count runs twice. Answers do not depend on the thread
count; the times do.
"""

import argparse
import pathlib
import time

import numpy as np

import edmik

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--goals", type=int, default=10000)
    args = parser.parse_args()
    robot = edmik.Robot.from_urdf(str(ROOT / "scenes/robots/ur10.urdf"), "world", "ee_link")
    rng = np.random.default_rng(0)
    lim = robot.limits
    qs = rng.uniform(lim[:, 0], lim[:, 1], size=(args.goals, robot.dof))
    poses = np.stack([robot.fk(q) for q in qs])
    solver = edmik.Solver(robot)
    first = None
    for threads in (1, 2, 1, 2):
        t = time.perf_counter()
        out = solver.solve_batch(poses, threads=threads)
        dt = time.perf_counter() - t
        if first is None:
            first = out["q"]
        assert np.array_equal(first, out["q"]), "answers differ between thread counts"
        solved = int((out["status"] == int(edmik.Status.SOLVED)).sum())
        print(f"threads {threads}: {dt:.2f} s, {solved} of {args.goals} solved")


if __name__ == "__main__":
    main()
