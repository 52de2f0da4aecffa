//! Where attempts start: the default first start for a goal, the start pool
//! of collision-free configurations, and random restarts.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{Setup, Solver};
use crate::goal::Goal;

/// Collision-free configurations within limits and their tip poses.
pub(super) struct Pool {
    /// `tips.len()` configurations of `dof` angles each, one after another.
    q: Vec<f64>,
    tips: Vec<Isometry3<f64>>,
}

/// A start-pool entry in [`Solver::rank_pool`]'s heap. Ordered by score,
/// then index.
#[derive(Clone, Copy, Debug)]
pub(super) struct Ranked {
    /// The entry's closeness to the goal plus its travel from the
    /// reference (where `exact`), or a lower bound of that.
    score: f64,
    /// The entry's index in the pool.
    index: usize,
    /// Its travel from the reference ([`Solver::travel`]), computed once.
    travel: f64,
    /// Whether `score` is the closeness itself, not a bound.
    exact: bool,
}

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.score
            .total_cmp(&other.score)
            .then(self.index.cmp(&other.index))
    }
}

impl Pool {
    /// The angles of entry `i`.
    pub(super) fn config(&self, i: usize) -> &[f64] {
        let n = self.q.len() / self.tips.len();
        &self.q[i * n..(i + 1) * n]
    }
}

impl Setup {
    /// The start pool (drawn on first use; the same on every thread).
    pub(super) fn pool(&self) -> &Pool {
        let margin = self.config.margin;
        self.pool.get_or_init(|| {
            let chain = &self.chain;
            let (size, draws) = (self.config.start_pool, self.config.tuning.start_pool_draws);
            let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_9001);
            let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
            let mut q = vec![0.0; chain.dof()];
            let mut pool = Pool {
                q: Vec::with_capacity(size * chain.dof()),
                tips: Vec::with_capacity(size),
            };
            for _ in 0..draws {
                if pool.tips.len() >= size {
                    break;
                }
                chain.random_config_into(&mut rng, &mut q);
                chain.body_frames(&q, &mut frames);
                if self.clear(&frames, margin) {
                    pool.q.extend_from_slice(&q);
                    pool.tips.push(chain.tip_pose(&frames));
                }
            }
            pool
        })
    }
}

impl Solver {
    /// The default first start for `goal`.
    ///
    /// In free space: of a few candidate configurations, the one whose tip
    /// pose comes closest to the goal. Every candidate has each limited joint
    /// at the middle of its range (others at 0), the second to fourth joints
    /// turned by −π/4, 0 or +π/4 (clamped into the limits; 27 candidates on
    /// arms), and the first joint turned so that the tip faces the goal.
    /// Closeness is the position error plus `0.3 · reach / π` per radian of
    /// orientation error. A few microseconds on a 7-joint arm; the joints
    /// beyond the fourth are not recomputed per candidate.
    ///
    /// Among obstacles: the [neutral](crate::Chain::neutral) configuration with the
    /// first joint turned to face the goal (there the first attempt from the
    /// closest candidate solved fewer goals on most bundled and reference
    /// scenes).
    pub fn start_for(&self, goal: &Goal) -> Vec<f64> {
        let chain = self.chain();
        let n = chain.dof();
        let grid = self.setup.obstacles.is_empty();
        let mut base: Vec<f64> = if grid {
            chain
                .joints
                .iter()
                .map(|j| j.limits.map_or(0.0, |l| l.mid()))
                .collect()
        } else {
            chain.neutral()
        };
        // Joints 0..varied change per candidate; the rest of the chain, from
        // the frame after joint `varied - 1` to the tip, does not.
        let varied = n.min(4);
        let mut frames = vec![Isometry3::identity(); n + 1];
        chain.body_frames(&base, &mut frames);
        let distal = frames[varied].inverse() * chain.tip_pose(&frames);
        let tip_at = |q: &[f64]| {
            let mut f = Isometry3::identity();
            for (j, &t) in chain.joints.iter().zip(&q[..varied]) {
                f = f * j.origin * UnitQuaternion::from_axis_angle(&j.axis, t);
            }
            f * distal
        };
        let first = &chain.joints[0];
        let axis = first.axis.into_inner();
        let perp = |v: Vector3<f64>| v - axis * axis.dot(&v);
        let target = perp((first.origin.inverse() * goal.point()).coords);
        let mut best = (f64::INFINITY, base.clone());
        let mid = base.clone();
        let candidates = if grid {
            3usize.pow(varied.saturating_sub(1) as u32)
        } else {
            1
        };
        for code in 0..candidates {
            base.copy_from_slice(&mid);
            let mut c = code;
            // Digits of `code`, base 3: 0, −π/4 or +π/4 (code 0: no turn).
            for t in &mut base[1..varied] {
                *t += [0.0, -1.0, 1.0][c % 3] * std::f64::consts::FRAC_PI_4;
                c /= 3;
            }
            chain.clamp(&mut base);
            // Face the goal: turn the first joint by the angle between the
            // tip and the goal about its axis.
            let tip = first.origin.inverse() * Point3::from(tip_at(&base).translation.vector);
            let now = perp(tip.coords);
            if now.norm() > 1e-9 && target.norm() > 1e-9 {
                base[0] += axis.dot(&now.cross(&target)).atan2(now.dot(&target));
                chain.clamp(&mut base);
            }
            let score = self.setup.closeness(goal, &tip_at(&base));
            if score < best.0 {
                best = (score, base.clone());
            }
        }
        best.1
    }

    /// A restart from the start pool into `self.q`: the next entry of the
    /// pool's ranking for `goal` ([`Solver::next_nearest`]; ranked afresh
    /// where `first`), and the entry's index in the pool. `None` once the
    /// pool is used up.
    pub(super) fn pool_start(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        first: bool,
        reference: Option<&[f64]>,
    ) -> Option<usize> {
        if first {
            self.rank_pool(setup, goal, reference);
        }
        let i = self.next_nearest(setup, goal)?;
        self.q.copy_from_slice(setup.pool().config(i));
        Some(i)
    }

    /// Joint travel of pool entry `i` from `reference`, at the closeness
    /// weight per radian (0 without one): a restart of `nearest` ranks the
    /// pool by closeness plus travel.
    fn travel(&self, setup: &Setup, i: usize, reference: Option<&[f64]>) -> f64 {
        reference.map_or(0.0, |r| {
            setup.closeness_weight * self.distance(setup.pool().config(i), r)
        })
    }

    /// Ranks the start pool for `goal` afresh (see [`Solver::next_nearest`]):
    /// each entry enters a heap under a cheap lower bound of its closeness
    /// ([`Setup::closeness_bound`]) plus its travel from `reference`.
    pub(super) fn rank_pool(&mut self, setup: &Setup, goal: &Goal, reference: Option<&[f64]>) {
        let mut ranked = std::mem::take(&mut self.pool_ranking).into_vec();
        ranked.clear();
        if setup.config.start_pool > 0 {
            ranked.extend(setup.pool().tips.iter().enumerate().map(|(index, tip)| {
                let (bound, exact) = setup.closeness_bound(goal, tip);
                let travel = self.travel(setup, index, reference);
                Reverse(Ranked {
                    score: bound + travel,
                    index,
                    travel,
                    exact,
                })
            }));
        }
        self.pool_ranking = BinaryHeap::from(ranked);
    }

    /// The pool entry nearest `goal` (by closeness plus travel from the
    /// reference, as ranked by [`Solver::rank_pool`]) not yet taken: the
    /// entries come in the order of a full ranking, ties in the pool's
    /// order. An entry's exact closeness is computed only when its lower
    /// bound comes first, so taking the nearest few costs a few exact
    /// closenesses, not one for each entry.
    pub(super) fn next_nearest(&mut self, setup: &Setup, goal: &Goal) -> Option<usize> {
        let tips = &setup.pool().tips;
        loop {
            let Reverse(top) = self.pool_ranking.pop()?;
            if top.exact {
                return Some(top.index);
            }
            let i = top.index;
            let exact = Ranked {
                score: setup.closeness(goal, &tips[i]) + top.travel,
                exact: true,
                ..top
            };
            // Nothing left can come before it: every key is at most the
            // score of its entry.
            if self
                .pool_ranking
                .peek()
                .is_none_or(|Reverse(next)| exact <= *next)
            {
                return Some(i);
            }
            self.pool_ranking.push(Reverse(exact));
        }
    }

    /// A random configuration within limits into `self.q`: the first of a few
    /// draws that is collision-free, else the last draw.
    pub(super) fn random_start(&mut self, setup: &Setup, rng: &mut ChaCha8Rng) {
        let chain = &setup.chain;
        for _ in 0..16 {
            // Within the consistency limits where the solve has them.
            match &self.windowed {
                Some(w) if self.window_on => w.random_config_into(rng, &mut self.q),
                _ => chain.random_config_into(rng, &mut self.q),
            }
            if setup.collision.is_none() {
                return;
            }
            chain.body_frames(&self.q, &mut self.frames);
            if setup.clear(&self.frames, self.setup.config.margin) {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use crate::{Chain, Config, Goal, Solver};

    #[test]
    fn the_nearest_entries_come_in_the_order_of_the_pools_ranking() {
        // `next_nearest` computes an entry's closeness only when its lower
        // bound comes first: the entries and their order must still be
        // those of the full ranking (every entry's closeness plus travel,
        // sorted, ties in the pool's order), for pose, position and aim
        // goals, with and without a reference, on a planar and a spatial
        // chain.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for chain in [Chain::planar(5), Chain::spherical(4)] {
            let mut solver = Solver::new(chain.clone(), Config::default()).unwrap();
            let setup = Arc::clone(&solver.setup);
            let n = setup.pool().tips.len();
            for k in 0..60 {
                let tip = chain.fk(&chain.random_config(&mut rng));
                let goal = match k % 3 {
                    0 => Goal::Pose(tip),
                    1 => Goal::Position(tip.translation.vector.into()),
                    _ => Goal::Aim {
                        position: tip.translation.vector.into(),
                        direction: tip.rotation * nalgebra::Vector3::z_axis(),
                    },
                };
                let reference = chain.random_config(&mut rng);
                let reference = (k % 2 == 1).then_some(reference.as_slice());
                let mut full: Vec<(f64, usize)> = (0..n)
                    .map(|i| {
                        let travel = reference.map_or(0.0, |r| {
                            setup.closeness_weight * solver.distance(setup.pool().config(i), r)
                        });
                        (setup.closeness(&goal, &setup.pool().tips[i]) + travel, i)
                    })
                    .collect();
                full.sort_by(|a, b| a.0.total_cmp(&b.0));
                let full: Vec<usize> = full.iter().map(|&(_, i)| i).collect();
                solver.rank_pool(&setup, &goal, reference);
                let lazy: Vec<usize> =
                    std::iter::from_fn(|| solver.next_nearest(&setup, &goal)).collect();
                assert_eq!(lazy, full, "goal {k}");
                // A restart takes them in the same order.
                let restarts: Vec<usize> = (0..n)
                    .map(|r| solver.pool_start(&setup, &goal, r == 0, reference).unwrap())
                    .collect();
                assert_eq!(restarts, full, "goal {k}");
                assert!(solver.pool_start(&setup, &goal, false, reference).is_none());
            }
        }
    }

    #[test]
    fn the_closeness_bound_is_below_the_closeness() {
        // Near equal rotations too, where the bound is tightest.
        let chain = Chain::spherical(4);
        let solver = Solver::new(chain.clone(), Config::default()).unwrap();
        let setup = &solver.setup;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for k in 0..2000 {
            let q = chain.random_config(&mut rng);
            let tip = chain.fk(&q);
            let turn = [0.0, 1e-9, 1e-7, 1e-4, 0.1, 1.0, 3.0][k % 7];
            let axis = nalgebra::Vector3::new(q[0], q[1], 1.0 + q[2]);
            let rotated = nalgebra::UnitQuaternion::from_scaled_axis(axis.normalize() * turn);
            let goal = Goal::Pose(nalgebra::Isometry3::from_parts(
                tip.translation,
                rotated * tip.rotation,
            ));
            let (bound, exact) = setup.closeness_bound(&goal, &tip);
            assert!(!exact);
            assert!(bound <= setup.closeness(&goal, &tip), "goal {k}");
        }
    }
}
