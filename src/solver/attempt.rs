//! One attempt from a start: a probe from the start itself (in a search's
//! first attempt, then from the start pool's entries nearest the goal),
//! then (where that does not answer) the Riemannian solve (after the goal
//! path, where one runs), recovery, probes and polish, flips of an answer
//! in collision, and the checks by forward kinematics, limits and parry.

use std::time::Instant;

use nalgebra::Point3;

use super::{Continuation, Failures, GraphRef, Setup, Solver, redundant};
use crate::collision::{Body, Clearance};
use crate::goal::{Goal, GoalKind};
use crate::goal_path::GoalPath;
use crate::graph::Graph;
use crate::polish::{ContactSource, PolishReport, PolishSettings};
use crate::recover;
use crate::riemannian::{self, Anchors, Cost, Report, TrustRegionSettings};
use crate::robot::{Chain, ChainKind};

/// How far (metres) below the margin an answer's colliding pair must be for
/// the exact flips that move neither of its bodies to be skipped: the
/// bodies those flips return end within 1e-9 of the reach
/// ([`Chain::flip`]), far closer.
const FLIP_SLACK: f64 = 1e-6;

/// What one attempt produced.
#[derive(Clone, Copy)]
pub(super) struct Attempt {
    pub(super) failures: Failures,
    pub(super) position_error: f64,
    pub(super) orientation_error: f64,
    pub(super) clearance: Option<Clearance>,
    pub(super) report: Option<Report>,
    pub(super) residual: f64,
    pub(super) polish: Option<PolishReport>,
    /// Whether it is the answer of the probe from the attempt's start (or
    /// a flip of it), with no trust-region solve.
    pub(super) start_probe: bool,
    /// The rank (0: nearest the goal) of the start-pool entry whose probe
    /// gave this answer (or a flip of it), with no trust-region solve.
    pub(super) pool_probe: Option<usize>,
}

/// The probes an attempt makes before its solve; the first answer of one
/// that passes every check ends the attempt (but see [`PoolProbes::Keep`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Probes {
    /// From the start ([`Tuning::start_probe`](super::Tuning::start_probe));
    /// not where the caller has just polished or probed from it (a warm
    /// start, `nearest`'s reference, a restart from a pool entry the first
    /// attempt probed).
    pub(super) start: bool,
    /// Then from the start pool's entries nearest the goal
    /// ([`Tuning::pool_probes`](super::Tuning::pool_probes)): a search's
    /// first attempt, but for a warm start's and within consistency limits.
    pub(super) pool: PoolProbes,
}

/// Whether an attempt probes from the start pool, and what its answer does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum PoolProbes {
    /// No probes from the pool.
    Off,
    /// The first answer that passes every check is the attempt's.
    Answer,
    /// The first such answer goes to `Solver::pool_kept` and the attempt
    /// goes on to its solve: `nearest` holds the answer `fast` returns
    /// among its candidates, while its own first answer, whose branches it
    /// compares, comes from its start's basin.
    Keep,
}

impl Attempt {
    /// Sort key: fewer pose failures, then no collision, then not rejected,
    /// then a converged polish, then smaller error, then more clearance.
    pub(super) fn key(&self) -> (usize, bool, bool, bool, f64, f64) {
        (
            self.failures.pose(),
            self.failures.collision,
            self.failures.rejected,
            self.polish.is_some_and(|p| !p.converged),
            self.position_error + self.orientation_error,
            -self.clearance.map_or(0.0, |c| c.distance),
        )
    }
}

/// How many trust-region iterations an attempt may spend on its goal
/// (after its goal path) where another start follows
/// ([`Tuning::attempt_iterations`](super::Tuning::attempt_iterations)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Cap {
    /// Not capped: a lone attempt, a path's step.
    Off,
    /// The attempt's number in the restart loop (from 1): the cap doubles
    /// with each.
    Attempt(usize),
    /// An attempt that looks for more answers of a chain with isolated
    /// solutions ([`Solver::solve_many`](super::Solver::solve_many)): the
    /// first attempt's cap in one run, its end judged by a probe (the full
    /// polish only where that comes near the goal).
    Explore,
}

impl Solver {
    /// One attempt from `self.q`: its `probes` (whose answer, where valid,
    /// ends the attempt: [`Probes`]), then the Riemannian solve, recovery,
    /// polish and verification, the answer left in `self.q`. With polish on, the solve
    /// runs in chunks of `polish_probe` iterations and hands over as soon as
    /// the recovered angles polish to a precise, verified answer. `path`:
    /// whether the solve may follow a goal path first. `cap`: how many
    /// iterations it may spend where another start follows.
    pub(super) fn attempt(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        obstacles: bool,
        path: bool,
        cap: Cap,
        probes: Probes,
    ) -> (Attempt, Report) {
        let chain = &setup.chain;
        let polish = self.setup.config.polish;
        let goal_path = path.then(|| self.goal_path(setup, goal)).flatten();
        // A start already in the goal's basin for polish: its probe answers
        // (`Tuning::start_probe`), or one from a pool entry near the goal
        // does, and the solve never runs (`PoolProbes::Keep`: that answer is
        // kept for the search, and the solve runs).
        if polish && goal_path.is_none() && self.setup.config.tuning.start_probe {
            let start = self.q.clone();
            match self.probes(setup, goal, probes) {
                Some(a) if probes.pool == PoolProbes::Keep && a.pool_probe.is_some() => {
                    self.pool_kept = Some((a, self.q.clone()));
                }
                Some(a) => {
                    let radius = self.setup.config.tuning.trust_region.initial_radius;
                    return (a, Report::none(radius));
                }
                None => {}
            }
            self.q = start;
        }
        let kind = GoalKind::of(goal);
        let own = self.graph_for(setup, kind, obstacles);
        let graph = match &own {
            GraphRef::Shared => setup.graph(kind, obstacles),
            GraphRef::Window(g) => g,
        };
        let len = graph.len() * graph.dim;
        self.x.resize(len, 0.0);
        self.target.resize(len, 0.0);
        graph.points_at(chain, &self.q, &mut self.frames, &mut self.x);
        // Both variants start with the anchors at their known places.
        self.anchor_at(graph, chain, goal, true);
        let anchors = self.setup.config.anchors;
        self.q_start.clone_from(&self.q);
        let mut tr = self.setup.config.tuning.trust_region.clone();
        let strict = tr.cost_tolerance;
        if polish {
            tr.cost_tolerance = tr
                .cost_tolerance
                .max(self.setup.config.tuning.polish_handoff);
        }
        let mut budget = tr.max_iterations;
        let t = &self.setup.config.tuning;
        let (probe, stall_ratio, iterations) = if setup.obstacles.is_empty() {
            (t.polish_probe, t.stall_ratio, t.attempt_iterations)
        } else {
            (
                t.polish_probe_among_obstacles,
                t.stall_ratio_among_obstacles,
                t.attempt_iterations_among_obstacles,
            )
        };
        let explore = cap == Cap::Explore && iterations > 0;
        let chunk = match (polish && probe > 0, explore) {
            (false, _) => budget,
            (true, false) => probe,
            (true, true) => iterations.max(probe),
        };
        let more_attempts = self.options.max_attempts > 1;
        let give_up = more_attempts && !redundant(chain, goal);
        let mut total: Option<Report> = None;
        // Iterations and cost where the current stall window began.
        let mut mark = (0, f64::INFINITY);
        if let Some((path, stages)) = goal_path {
            total = Some(self.follow(graph, chain, goal, &path, stages, &tr));
        }
        // Where another start follows, an attempt that has not converged
        // within a few iterations on its goal rarely does: the next start
        // costs less. The cap doubles with each attempt, so that a goal that
        // needs a long solve still gets one (past 2²⁰ the budget binds).
        let index = match cap {
            Cap::Off => None,
            Cap::Attempt(k) => Some(k),
            Cap::Explore => Some(1),
        };
        if let Some(k) = index.filter(|_| chunk < budget && more_attempts && iterations > 0) {
            let cap = iterations.saturating_mul(1 << k.saturating_sub(1).min(20));
            budget = budget.min(total.map_or(0, |t| t.iterations) + cap);
        }
        loop {
            let used = total.map_or(0, |t| t.iterations);
            tr.max_iterations = chunk.min(budget.saturating_sub(used));
            let cost = Cost {
                graph,
                extra: &self.extra,
            };
            let report = riemannian::solve(&cost, anchors, &mut self.x, &mut self.ws, &tr);
            tr.initial_radius = report.radius;
            let sum = total.map_or(report, |t| t.then(report));
            total = Some(sum);
            // A window of iterations that hardly lowers the cost is a local
            // minimum: give the budget to the next start instead.
            let mut stalled = false;
            if sum.iterations >= mark.0 + self.setup.config.tuning.stall_window {
                stalled = chunk < budget && more_attempts && report.cost > stall_ratio * mark.1;
                mark = (sum.iterations, report.cost);
            }
            let finished =
                stalled || report.stop != riemannian::Stop::Iterations || sum.iterations >= budget;
            // Recover into a copy of the point set: with free anchors the
            // alignment must not disturb the solve's own coordinates.
            self.x_aligned.clone_from(&self.x);
            if anchors == Anchors::Free {
                recover::align_anchors(graph, &mut self.x_aligned, &self.target);
            }
            self.q.clone_from(&self.q_start);
            let limited = match &self.windowed {
                Some(w) if self.window_on => w,
                _ => chain,
            };
            let residual = recover::recover(
                limited,
                graph,
                goal,
                &self.x_aligned,
                &mut self.q,
                &mut self.frames,
            );
            // The bounds hold up to the solver's tolerance; the answer must
            // hold exactly (forward kinematics then judges the clamped angles).
            self.clamp(chain);
            // A probe is a cheap polish (no QP, few steps); the last try is
            // the full one.
            if !finished && polish {
                let saved = self.q.clone();
                let p = self.probe(setup, goal);
                if p.converged {
                    let a = self.verify(setup, goal, Some(sum), residual, Some(p));
                    let a = self.flipped(setup, goal, a);
                    // A non-redundant chain's precise answer in collision
                    // ends the attempt too where another follows: the next
                    // start costs less than going on from here (a redundant
                    // one's solve may still move along its solutions).
                    if a.failures.none() || a.failures.collision_only() && give_up {
                        return (a, sum);
                    }
                }
                self.q = saved;
                continue;
            }
            // A stalled solve sits in a local minimum, and the next start
            // follows: a probe judges it, and the full polish runs only where
            // the probe comes near the goal (see `Settings::stall_ratio`).
            let near = self.setup.config.tuning.stall_polish_within;
            // So is an exploring attempt at its cap.
            let judge = stalled || explore && sum.iterations >= budget;
            // A stalled or capped attempt may end at a local minimum beside
            // the goal's branches (a stretched elbow, a joint at its limit):
            // where it ends off the goal, its recovered angles are the start
            // of its branch moves, the way out before the next start
            // (`Tuning::escape_moves`).
            let escape = polish
                && (stalled || sum.iterations >= budget)
                && self.setup.config.tuning.escape_moves
                && chain.dof() >= 3;
            let recovered = escape.then(|| self.q.clone());
            let polished = polish.then(|| match judge.then(|| self.probe(setup, goal)) {
                Some(p) if p.converged || p.position_error > near || p.orientation_error > near => {
                    p
                }
                _ => self.polish(setup, goal),
            });
            let a = self.verify(setup, goal, Some(sum), residual, polished);
            let a = self.flipped(setup, goal, a);
            // Handed over too early: polish could not finish from there, so
            // the solve goes on to its own tolerance.
            let early = report.stop == riemannian::Stop::Cost
                && tr.cost_tolerance > strict
                && sum.iterations < budget;
            // An answer that only collides stays one there.
            let precise = a.failures.none() && polished.is_none_or(|p| p.converged);
            if early && !precise && !(a.failures.collision_only() && more_attempts) {
                tr.cost_tolerance = strict;
                continue;
            }
            let off_goal = recovered.filter(|_| a.failures.pose() > 0);
            if let Some(b) =
                off_goal.and_then(|from| self.move_answer(setup, goal, &from, Some(sum), residual))
            {
                return (b, sum);
            }
            return (a, sum);
        }
    }

    /// The goal path an attempt from `self.q` follows first, and its
    /// stages, if any: in free space where the settings ask for one, the
    /// start's tip must turn about the first joint's axis by more than the
    /// gate, and it is more than one stage away from `goal`.
    fn goal_path(&mut self, setup: &Setup, goal: &Goal) -> Option<(GoalPath, usize)> {
        let chain = &setup.chain;
        let on = match self.setup.config.continuation {
            Continuation::Off => false,
            Continuation::RedundantArms => chain.kind == ChainKind::Arm && redundant(chain, goal),
            Continuation::Redundant => redundant(chain, goal),
        };
        if !on || !setup.obstacles.is_empty() || self.setup.config.tuning.continuation_stages < 2 {
            return None;
        }
        chain.body_frames(&self.q, &mut self.frames);
        let first = &chain.joints[0];
        let path = GoalPath::new(
            Point3::from(first.origin.translation.vector),
            first.origin.rotation * first.axis,
            &chain.tip_pose(&self.frames),
            goal,
        );
        let s = &self.setup.config.tuning;
        let stages = path.stages(
            s.continuation_step * chain.reach(),
            s.continuation_turn,
            s.continuation_stages,
        );
        (path.turn().abs() > s.continuation_gate && stages > 1).then_some((path, stages))
    }

    /// Puts the anchors at `goal`: in `self.target`, in the free variant's
    /// anchor edges, and in the point set `self.x` with fixed anchors or
    /// where `into_x` asks.
    fn anchor_at(&mut self, graph: &Graph, chain: &Chain, goal: &Goal, into_x: bool) {
        let free = self.setup.config.anchors == Anchors::Free;
        graph.place_anchors(chain, goal, &mut self.target);
        if !free || into_x {
            graph.place_anchors(chain, goal, &mut self.x);
        }
        self.extra.clear();
        if free {
            graph.anchor_edges(&self.target, &mut self.extra);
        }
    }

    /// Solves for the goals of the first `stages - 1` of `stages` stages
    /// along `path`, each from the answer to the one before, and puts the
    /// anchors back at `goal`. The iterations spent, in a report.
    fn follow(
        &mut self,
        graph: &Graph,
        chain: &Chain,
        goal: &Goal,
        path: &GoalPath,
        stages: usize,
        tr: &TrustRegionSettings,
    ) -> Report {
        let anchors = self.setup.config.anchors;
        let mut stage_tr = tr.clone();
        stage_tr.cost_tolerance = self.setup.config.tuning.continuation_tolerance;
        // At most half the attempt's budget; the rest is the goal's own.
        let cap = tr.max_iterations / 2;
        let mut total: Option<Report> = None;
        for k in 1..stages {
            let used = total.map_or(0, |t| t.iterations);
            stage_tr.max_iterations = self
                .setup
                .config
                .tuning
                .continuation_iterations
                .min(cap - used);
            // Fixed anchors move with the stage's goal; free ones start there
            // and then follow their known distances.
            self.anchor_at(graph, chain, &path.at(k as f64 / stages as f64), k == 1);
            let cost = Cost {
                graph,
                extra: &self.extra,
            };
            let report = riemannian::solve(&cost, anchors, &mut self.x, &mut self.ws, &stage_tr);
            total = Some(total.map_or(report, |t| t.then(report)));
            if total.is_some_and(|t| t.iterations >= cap) {
                break;
            }
        }
        self.anchor_at(graph, chain, goal, false);
        total.expect("a path of at least two stages")
    }

    /// An attempt's `probes` before its solve, from `self.q` and then from
    /// the start pool's entries nearest `goal` (recorded in
    /// `self.pool_probed`): the first answer that passes every check, left
    /// in `self.q`.
    fn probes(&mut self, setup: &Setup, goal: &Goal, probes: Probes) -> Option<Attempt> {
        if probes.start
            && let Some(mut a) = self.probe_answer(setup, goal, None, 0.0)
        {
            a.start_probe = true;
            return Some(a);
        }
        if probes.pool == PoolProbes::Off {
            return None;
        }
        self.rank_pool(setup, goal, None);
        for rank in 0..self.setup.config.tuning.pool_probes {
            // They stop with the time budget, as the search's attempts do.
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            let Some(i) = self.next_nearest(setup, goal) else {
                break;
            };
            self.q.copy_from_slice(setup.pool().config(i));
            self.pool_probed.push(i);
            if let Some(mut a) = self.probe_answer(setup, goal, None, 0.0) {
                a.pool_probe = Some(rank);
                return Some(a);
            }
        }
        None
    }

    /// A probe from `self.q` and, where it converges, its answer verified
    /// (with `report` and `residual` of the solve before it), or the clear
    /// flip of one that only collides: `Some` where that passes every
    /// check, left in `self.q`.
    fn probe_answer(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        report: Option<Report>,
        residual: f64,
    ) -> Option<Attempt> {
        let p = self.probe(setup, goal);
        if !p.converged {
            return None;
        }
        let a = self.verify(setup, goal, report, residual, Some(p));
        let a = self.flipped(setup, goal, a);
        a.failures.none().then_some(a)
    }

    /// An answer `a` (in `self.q`) that reaches the goal but collides: the
    /// first of its flips that passes every check replaces it (in `self.q`);
    /// where none does and the solutions are isolated
    /// ([`Tuning::collision_moves`](super::Tuning::collision_moves)), the
    /// first valid answer of its branch moves; else `a` stays.
    fn flipped(&mut self, setup: &Setup, goal: &Goal, a: Attempt) -> Attempt {
        if !a.failures.collision_only() {
            return a;
        }
        if let Some(f) = self.clear_flip(setup, goal, &a) {
            return f;
        }
        let moves = self.setup.config.tuning.collision_moves
            && setup.branch_moves
            && self.setup.config.polish
            && !redundant(&setup.chain, goal);
        if !moves {
            return a;
        }
        let from = self.q.clone();
        self.move_answer(setup, goal, &from, a.report, a.residual)
            .unwrap_or(a)
    }

    /// The first flip of the answer `a` in `self.q` that passes every
    /// check, left in `self.q` (with flips on among obstacles); else `None`,
    /// `self.q` unchanged.
    fn clear_flip(&mut self, setup: &Setup, goal: &Goal, a: &Attempt) -> Option<Attempt> {
        if !setup.flip_collisions {
            return None;
        }
        self.try_flips(setup, goal, a, |_, f| f.failures.none())
    }

    /// The branch moves from `from` (each far flip, the
    /// [mirror](crate::Chain::mirror), then the mirror with each far flip),
    /// each followed by a probe: the first answer that passes every check
    /// (verified with the `report` and `residual` of the solve before it),
    /// or the clear flip of one that only collides, left in `self.q`. Else
    /// `None`, `self.q` unchanged.
    fn move_answer(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        from: &[f64],
        report: Option<Report>,
        residual: f64,
    ) -> Option<Attempt> {
        let chain = &setup.chain;
        let answer = self.q.clone();
        let mirrored = self.mirror_of(chain, from);
        for m in setup.moves(true) {
            if !self.start_move(chain, from, mirrored.as_deref(), m) {
                continue;
            }
            self.clamp(chain);
            let p = self.probe(setup, goal);
            if !p.converged {
                continue;
            }
            let a = self.verify(setup, goal, report, residual, Some(p));
            let a = if a.failures.collision_only() {
                self.clear_flip(setup, goal, &a).unwrap_or(a)
            } else {
                a
            };
            if a.failures.none() {
                return Some(a);
            }
        }
        self.q = answer;
        None
    }

    /// Tries the flips of the answer `a` in `self.q` (single ones first, then
    /// pairs, then all three), but those that cannot move its colliding
    /// pair: each within limits is verified and handed to `take`, and the
    /// first it takes is returned, left in `self.q`. Where it takes none,
    /// `self.q` is the answer again (`self.frames` is scratch).
    pub(super) fn try_flips(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        a: &Attempt,
        mut take: impl FnMut(&mut Solver, Attempt) -> bool,
    ) -> Option<Attempt> {
        let flips = &setup.flippable;
        if flips.is_empty() {
            return None;
        }
        self.q_flip.clone_from(&self.q);
        let all = 1usize << flips.len();
        let masks =
            (1..=flips.len()).flat_map(|k| (1..all).filter(move |m| m.count_ones() as usize == k));
        // An exact flip of joint j moves bodies j and j + 1 only: flips that
        // move neither body of the answer's colliding pair leave it in
        // collision (by more than the flips' error), and are not tried.
        let stuck = a
            .clearance
            .filter(|c| c.distance < self.setup.config.margin - FLIP_SLACK);
        let body = |l: usize| setup.chain.links[l].body;
        let stuck = stuck.map(|c| {
            let other = match c.other {
                Body::Link(l) => Some(body(l)),
                Body::Obstacle(_) => None,
            };
            (body(c.link), other)
        });
        for mask in masks {
            let chosen = || {
                let bits = flips.iter().enumerate();
                bits.filter(move |(bit, _)| mask >> bit & 1 == 1)
                    .map(|(_, &j)| j)
            };
            let inexact = chosen().any(|j| setup.inexact_flips.contains(&j));
            let moves = |b: usize| chosen().any(|j| b == j || b == j + 1);
            if !inexact && stuck.is_some_and(|(b, o)| !moves(b) && o.is_none_or(|o| !moves(o))) {
                continue;
            }
            self.q.clone_from(&self.q_flip);
            let mut exact = true;
            for j in chosen() {
                let near = setup.inexact_flips.contains(&j);
                exact &= setup.chain.flip(&mut self.q, j, &mut self.frames) || near;
            }
            // A flip off by a little is the start of a probe to the branch.
            let mut polish = a.polish;
            if exact && inexact {
                self.clamp(&setup.chain);
                let p = self.probe(setup, goal);
                exact = p.converged;
                polish = Some(p);
            }
            // Limits first: they cost no parry query.
            if exact && self.within_limits(&setup.chain) {
                let f = self.verify(setup, goal, a.report, a.residual, polish);
                if take(self, f) {
                    return Some(f);
                }
            }
        }
        self.q.clone_from(&self.q_flip);
        None
    }

    /// A cheap polish of `self.q`: the closed-form steps only, at most
    /// `polish_probe_steps` of them, each up to `probe_trust_radius` a joint
    /// where the solutions are isolated and the search is not held local
    /// (`local_probes`), without contact constraints (parry judges
    /// the answer; against probes with them: 10 % less work on the Panda and
    /// iiwa14 scenes, as many or fewer attempts).
    pub(super) fn probe(&mut self, setup: &Setup, goal: &Goal) -> PolishReport {
        let mut ps = self.setup.config.tuning.polish.clone();
        ps.qp = crate::polish::QpMode::Never;
        ps.max_steps = self.setup.config.tuning.polish_probe_steps;
        if !redundant(&setup.chain, goal) && !self.local_probes {
            ps.trust_radius = self.setup.config.tuning.probe_trust_radius;
        }
        self.polish_with(setup, goal, ps, false)
    }

    /// Polishes `self.q` towards `goal` with the QP. A non-redundant chain
    /// polishes without contacts first; where that lands in collision from a
    /// clear start, it polishes again with them, so that polish never trades
    /// a clear answer for one in collision (UR10 in the bundled cube,
    /// icosahedron and reference scenes: 2.5× less work for the same
    /// success than with contacts throughout).
    pub(super) fn polish(&mut self, setup: &Setup, goal: &Goal) -> PolishReport {
        let ps = self.setup.config.tuning.polish.clone();
        if setup.collision.is_none() || redundant(&setup.chain, goal) {
            return self.polish_with(setup, goal, ps, true);
        }
        let chain = &setup.chain;
        let margin = self.setup.config.margin;
        let aim = margin + self.options.clearance_slack;
        self.q_polish.clone_from(&self.q);
        let report = self.polish_with(setup, goal, ps.clone(), false);
        chain.body_frames(&self.q, &mut self.frames);
        if setup.clear(&self.frames, aim) {
            return report;
        }
        chain.body_frames(&self.q_polish, &mut self.frames);
        if !setup.clear(&self.frames, aim) {
            return report;
        }
        // Clear of the margin but within the slack: the contacts' polish
        // may move it off; where that does worse, this one stays.
        let first = (report.converged && setup.clear_at(chain, &self.q, margin))
            .then(|| (self.q.clone(), report));
        self.q.clone_from(&self.q_polish);
        let second = self.polish_with(setup, goal, ps, true);
        match first {
            Some((q, report)) if !second.converged => {
                self.q = q;
                report
            }
            _ => second,
        }
    }

    /// Polishes `self.q` with `ps` (its margin replaced by the solver's), the
    /// contacts as constraints or not. Probes and the first polish of a
    /// non-redundant chain leave them out: its solution is isolated, polish
    /// cannot steer it past an obstacle, and parry judges where it lands.
    pub(super) fn polish_with(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        mut ps: PolishSettings,
        contacts: bool,
    ) -> PolishReport {
        // Aim for the margin plus the slack; the checks use the margin.
        ps.margin = self.setup.config.margin + self.options.clearance_slack;
        ps.tolerance = ps.tolerance.min(self.options.tolerance.tightest());
        let contacts = setup
            .collision
            .as_ref()
            .filter(|_| contacts)
            .map(|c| c as &dyn ContactSource);
        let chain = match &self.windowed {
            Some(w) if self.window_on => w,
            _ => &setup.chain,
        };
        self.polisher
            .polish(chain, goal, &mut self.q, contacts, &ps)
    }

    /// Checks `self.q` by forward kinematics, limits and parry.
    pub(super) fn verify(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        report: Option<Report>,
        residual: f64,
        polish: Option<PolishReport>,
    ) -> Attempt {
        let chain = &setup.chain;
        chain.body_frames(&self.q, &mut self.frames);
        let tip = chain.tip_pose(&self.frames);
        let (pe, oe) = goal.errors(&tip);
        // NaN meets no tolerance.
        let (position, orientation) = self.options.tolerance.meets_with(goal, &tip, (pe, oe));
        let limits = !self.within_limits(chain);
        let clearance = setup
            .collision
            .as_ref()
            .and_then(|c| c.clearance(chain, &self.frames));
        let collision =
            clearance.is_some_and(|c| c.distance.is_nan() || c.distance < self.setup.config.margin);
        let mut failures = Failures {
            position: !position,
            orientation: !orientation,
            limits,
            collision,
            rejected: false,
        };
        // The planner's own check, on answers that pass every other.
        if failures.none()
            && let Some(valid) = &self.validity
            && !valid(&self.q)
        {
            failures.rejected = true;
            self.rejections += 1;
        }
        Attempt {
            failures,
            position_error: pe,
            orientation_error: oe,
            clearance,
            report,
            residual,
            polish,
            start_probe: false,
            pool_probe: None,
        }
    }
}
