"""Collision-free inverse kinematics (edmik) from Python.

Poses are 4×4 homogeneous matrices in the robot's base frame (metres), or
``(position, quaternion_xyzw)`` pairs, or 3-vectors (position only: any
orientation will do). Joint angles are float64 arrays in radians. Bad input
raises ``ValueError`` with the engine's message, which names the file and the
field; a goal that cannot be reached is a ``Status``, not an error. Every
solve releases the GIL, and one ``Solver`` may be used from several threads.
"""

from __future__ import annotations

from os import PathLike
from typing import Any, Callable, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "Robot",
    "Sphere",
    "Box",
    "Capsule",
    "Status",
    "Solution",
    "Solver",
    "Path",
    "line",
    "Scene",
    "load_scene",
    "batch",
    "__version__",
]

ArrayLike = npt.ArrayLike
Pose = Union[npt.ArrayLike, Tuple[npt.ArrayLike, npt.ArrayLike]]
"""A 4×4 matrix, a (position, quaternion [x, y, z, w]) pair, or a position."""
ObstacleLike = Union["Sphere", "Box", "Capsule", dict]
"""An obstacle object, or a dict ``{"shape": "sphere"|"box"|"capsule", ...}``
(``"type"`` is taken for ``"shape"``) whose other keys are the constructor's
arguments, e.g. ``{"shape": "box", "center": [0.5, 0, 0], "size": [0.2, 0.2, 0.2]}``."""

@final
class Robot:
    """A serial chain of revolute (and fixed) joints from a base link to a tip."""

    @staticmethod
    def from_urdf(path: Union[str, PathLike[str]], base: str, tip: str) -> Robot:
        """The chain of a URDF file from link ``base`` to link ``tip``.

        Raises ValueError naming the file (unreadable, not URDF, a missing
        link, an unsupported joint)."""
    @staticmethod
    def planar(n: int) -> Robot:
        """The built-in planar chain of ``n`` unit links (1 ≤ n ≤ 10000)."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip."""
    @property
    def limits(self) -> np.ndarray:
        """(dof, 2) float64: lower and upper limit per joint, radians; nan for
        continuous joints."""
    def fk(self, q: ArrayLike) -> np.ndarray:
        """Tip pose at joint angles ``q`` (dof finite numbers): a 4×4 matrix."""

@final
class Sphere:
    """A ball obstacle (base frame, metres)."""
    def __new__(cls, center: ArrayLike, radius: float) -> Sphere: ...
    @property
    def center(self) -> np.ndarray: ...
    @property
    def radius(self) -> float: ...

@final
class Box:
    """A box obstacle: centre, full side lengths, orientation quaternion
    ``[x, y, z, w]`` (default: axis-aligned)."""
    def __new__(
        cls, center: ArrayLike, size: ArrayLike, quaternion: Optional[ArrayLike] = None
    ) -> Box: ...
    @property
    def center(self) -> np.ndarray: ...
    @property
    def size(self) -> np.ndarray:
        """Full side lengths."""
    @property
    def quaternion(self) -> np.ndarray:
        """Orientation, ``[x, y, z, w]``."""

@final
class Capsule:
    """A capsule obstacle: the points within ``radius`` of the segment a–b."""
    def __new__(cls, a: ArrayLike, b: ArrayLike, radius: float) -> Capsule: ...
    @property
    def a(self) -> np.ndarray: ...
    @property
    def b(self) -> np.ndarray: ...
    @property
    def radius(self) -> float: ...

@final
class Status:
    """Outcome of a solve. ``int(status)`` is the code ``solve_batch`` returns."""

    SOLVED: Status
    """Every check passed: pose within tolerance, limits, clearance."""
    APPROXIMATE: Status
    """Within limits and clear, outside the tolerance but within 0.01."""
    UNREACHABLE: Status
    """Provably out of reach (see ``Solution.unreachable_by``)."""
    NO_COLLISION_FREE_SOLUTION: Status
    """Reaches the goal within limits, but collides."""
    REJECTED: Status
    """A validity check rejected every valid answer."""
    NOT_CONVERGED: Status
    """No attempt reached the goal within limits."""
    @property
    def label(self) -> str:
        """The status as the CLI's JSON writes it: ``"solved"``, ..."""
    def __int__(self) -> int: ...

@final
class Solution:
    """The answer to one goal."""

    @property
    def status(self) -> Status: ...
    @property
    def q(self) -> np.ndarray:
        """Joint angles of the best attempt (float64, radians)."""
    @property
    def position_error(self) -> float:
        """Metres, by forward kinematics (nan when no attempt ran)."""
    @property
    def orientation_error(self) -> float:
        """Radians, by forward kinematics (nan when no attempt ran)."""
    @property
    def unreachable_by(self) -> Optional[float]:
        """For UNREACHABLE: how far beyond the reach the goal lies, metres."""
    @property
    def clearance(self) -> Optional[Tuple[float, str]]:
        """None without obstacles, else (smallest signed distance in metres,
        ``"link ↔ obstacle i"`` or ``"link ↔ link"``)."""
    @property
    def failed(self) -> list[str]:
        """Checks failed: position, orientation, limits, collision, rejected."""
    @property
    def travel(self) -> float: ...
    @property
    def attempts(self) -> int: ...
    @property
    def time_ms(self) -> float:
        """Wall-clock time of the solve (one-time setup excluded)."""
    @property
    def setup_ms(self) -> float:
        """One-time setup (graphs, start pool) this solve did first."""
    @property
    def seed(self) -> int: ...
    def to_dict(self) -> dict[str, Any]:
        """The fields of ``edmik solve --json`` for this goal (status, q,
        position_error, ..., joints, clearance_pair)."""
    def __bool__(self) -> bool:
        """True only when SOLVED."""

@final
class Solver:
    """A solver for one robot among fixed obstacles.

    Build it once and solve many goals: the graphs and start pool are built
    on the first solve of each goal kind (``prepare`` does it ahead) and
    shared by every copy. Thread-safe; every call releases the GIL.
    """

    def __new__(
        cls,
        robot: Robot,
        obstacles: Optional[Sequence[ObstacleLike]] = None,
        margin: float = 0.0,
        attempts: int = 50,
        time_budget_ms: Optional[float] = None,
        seed: int = 0,
        tolerance: Union[float, Tuple[float, float], dict[str, Any], None] = None,
        prefer: str = "fast",
        self_collision: bool = False,
        reference: Optional[ArrayLike] = None,
        consistency: Union[float, ArrayLike, None] = None,
        joint_weights: Optional[ArrayLike] = None,
        clearance_slack: Optional[float] = None,
        validity: Optional[Callable[[np.ndarray], bool]] = None,
    ) -> Solver:
        """``margin``: clearance every link keeps from every obstacle (m).
        ``attempts``: most attempts per goal. ``time_budget_ms``: wall-clock
        budget per goal (None or 0: attempts only, deterministic answers).
        ``tolerance``: metres and radians, or (position m, orientation rad),
        or a dict as a scene's ``tolerance``: ``position`` (ball radius) or
        ``position_box`` ([x, y, z] half-sizes in the goal frame), and
        ``orientation`` (angle) or ``free_axis`` (the roll about the tool's z
        axis free, the axis within this angle); None: 1e-6 m and 1e-6 rad.
        ``prefer``: "fast", "nearest" (least weighted joint travel from
        ``reference``, else the start) or "clearance". ``consistency``: every
        joint within ± this (one value or one per joint) of the reference.
        ``joint_weights``: per joint, for travel and separation.
        ``clearance_slack``: what polish aims for beyond the margin (m,
        default 1e-4). ``validity``: the planner's own check, called with the
        joint angles (a float64 array) of every answer that passes the
        others; False rejects it and the search goes on; an exception in it
        rejects the candidate and is raised by the call."""
    def with_options(
        self,
        attempts: Optional[int] = None,
        time_budget_ms: Optional[float] = None,
        seed: Optional[int] = None,
        tolerance: Union[float, Tuple[float, float], dict[str, Any], None] = None,
        prefer: Optional[str] = None,
        reference: Optional[ArrayLike] = None,
        consistency: Union[float, ArrayLike, None] = None,
        joint_weights: Optional[ArrayLike] = None,
        clearance_slack: Optional[float] = None,
        validity: Optional[Callable[[np.ndarray], bool]] = None,
    ) -> Solver:
        """A solver sharing this one's setup, with these options changed
        (None: kept; ``time_budget_ms=0``: no budget)."""
    @property
    def robot(self) -> Robot: ...
    @property
    def obstacles(self) -> list[Union[Sphere, Box, Capsule]]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def options(self) -> dict[str, Any]:
        """attempts, time_budget_ms, seed, prefer, margin."""
    def prepare(self, pose: Pose) -> float:
        """Builds the one-time setup for goals of this kind; milliseconds spent."""
    def solve(self, pose: Pose, q0: Optional[ArrayLike] = None) -> Solution:
        """Solves for ``pose``; the first attempt starts from ``q0`` if given."""
    def track(self, pose: Pose, q_prev: ArrayLike) -> Solution:
        """Warm start from ``q_prev``, an earlier answer for a nearby goal:
        polish first, the full search only if that fails."""
    def solve_many(
        self, pose: Pose, k: int, min_separation: float = 0.1, q0: Optional[ArrayLike] = None
    ) -> list[Solution]:
        """Up to ``k`` answers pairwise at least ``min_separation`` apart in
        joint space (never empty: without a valid answer, the best attempt)."""
    def solve_batch(self, poses: ArrayLike, threads: Optional[int] = None) -> dict[str, np.ndarray]:
        """Solves an (N, 4, 4) array of poses (or (N, 3) positions) in
        parallel, with the same answers as ``solve`` one by one. Returns
        ``status`` (int codes of Status), ``q`` (N, dof), ``position_error``,
        ``orientation_error``, ``time_ms``. ``threads=None`` uses rayon's
        global pool: RAYON_NUM_THREADS if set before the first parallel
        call, else one thread per core."""
    def clearance(self, q: ArrayLike) -> Optional[Tuple[float, str]]:
        """The smallest clearance at configuration ``q`` (m, negative in
        collision) and between what; None with nothing to check."""
    def timed_track(self, poses: ArrayLike, q_prev: ArrayLike) -> np.ndarray:
        """For benchmarks: ``track`` over an (N, 4, 4) array in Rust, each
        pose from the answer before, as a Python loop would; each call's
        milliseconds measured in Rust (the Rust figure for the same goals)."""
    def path(
        self,
        waypoints: ArrayLike,
        q0: Optional[ArrayLike] = None,
        max_joint_step: float = 0.1,
        jump_factor: float = 10.0,
        refinements: int = 6,
        start_candidates: int = 8,
    ) -> Path:
        """Follows the tool through ``waypoints`` ((N, 4, 4) poses, or a
        sequence of poses; ``line`` makes a straight move) with no joint
        moving more than ``max_joint_step`` rad between points nor faster
        than ``jump_factor`` times its mean rate, each failing step halved
        up to ``refinements`` times, and the motion between points proved
        collision-free. From ``q0`` (the robot's current configuration), or
        from whichever of ``start_candidates`` solutions of the first
        waypoint completes the most. Raises ValueError on bad input; a path
        that cannot be completed returns how far it got (``stop``)."""

@final
class Path:
    """The answer to ``Solver.path``; true when complete."""

    @property
    def complete(self) -> bool: ...
    @property
    def fraction(self) -> float:
        """Waypoints reached / waypoints asked."""
    @property
    def reached(self) -> int: ...
    @property
    def q(self) -> np.ndarray:
        """The joint path, (M, dof)."""
    @property
    def s(self) -> np.ndarray:
        """Where along the waypoints each point lies: i at waypoint i,
        fractions between (refinement), -1 for the start."""
    @property
    def waypoint(self) -> np.ndarray:
        """The waypoint each point reaches, -1 for added points and the start."""
    @property
    def stop(self) -> Optional[dict[str, Any]]:
        """None, or ``waypoint``, ``s``, ``reason`` (unreachable, limit,
        collision, jump, rejected, not_converged) and ``message``."""
    @property
    def min_clearance(self) -> Optional[Tuple[float, str]]:
        """The least clearance along the motion and between what."""
    @property
    def clearance_bound(self) -> Optional[float]:
        """A proved lower bound on the clearance over the whole motion."""
    @property
    def largest_joint_step(self) -> float: ...
    @property
    def time_ms(self) -> float: ...
    def to_dict(self) -> dict[str, Any]:
        """The fields of ``edmik path --json`` for this path."""
    def __bool__(self) -> bool: ...
    def __len__(self) -> int: ...

def line(start: Pose, end: Pose, step: float = 0.001, turn: float = 0.01) -> np.ndarray:
    """The waypoints of a straight tool move, at most ``step`` metres and
    ``turn`` radians apart, both ends included: (N, 4, 4)."""

@final
class Scene:
    """A scene file: robot, obstacles, goals and options."""

    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def obstacles(self) -> list[Union[Sphere, Box, Capsule]]: ...
    @property
    def goals(self) -> list[Union[np.ndarray, Tuple[np.ndarray, np.ndarray]]]:
        """4×4 poses, 3-vector positions, or (position, direction) aim goals."""
    def solver(
        self,
        goal: Optional[int] = None,
        attempts: Optional[int] = None,
        time_budget_ms: Optional[float] = None,
    ) -> Solver:
        """A solver with the scene's robot, obstacles and options. With
        ``goal=i``: the options ``edmik solve`` uses for goal i (its own
        tolerance, preference, ... and seed). ``attempts`` and
        ``time_budget_ms`` override the scene's (0: no budget)."""

def load_scene(path: Union[str, PathLike[str]]) -> Scene:
    """Loads a scene file (TOML or JSON). Raises ValueError naming the file
    and the field."""

def batch(
    paths: Sequence[Union[str, PathLike[str]]],
    attempts: Optional[int] = None,
    time_budget_ms: Optional[float] = None,
    threads: int = 1,
    ablation: bool = True,
) -> dict[str, Any]:
    """What ``edmik batch --json`` prints for these files (``scenes``,
    ``errors``), as a dict. ``attempts``/``time_budget_ms`` override the
    scenes' (0: no budget); ``ablation=False`` is ``--no-ablation``."""
