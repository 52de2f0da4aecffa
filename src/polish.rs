//! Polish: a few sequential QP steps on the joint angles, so an approximate
//! answer meets the goal to 1e-6 while staying within joint limits and never
//! trading a collision-free configuration for a colliding one.
//!
//! # The problem
//!
//! At the current angles θ each step solves, for Δθ,
//!
//! ```text
//! minimise    ½‖J Δθ − e‖² + ½ λ ‖Δθ‖²
//! subject to  lo − θ ≤ Δθ ≤ hi − θ              (joint limits, exact; none for continuous joints)
//!             −δ ≤ Δθ_i ≤ δ                      (box trust region)
//!             d_k + n_kᵀ J_k Δθ ≥ margin          (each contact k within `influence`)
//! ```
//!
//! where `e` and `J` depend on the goal ([`Goal`]):
//!
//! - [`Goal::Pose`]: `e = (p_goal − p, log(R_goal Rᵀ))`, the position error and
//!   the rotation-vector error in the base frame; `J` the 6 × dof geometric
//!   Jacobian of the tip.
//! - [`Goal::Position`]: the position error and the linear rows of `J`.
//! - [`Goal::Aim`]: the position error and the z-axis error `z × z_goal`, with
//!   the angular rows of `J` projected off `z` (turning about the tip's own z
//!   axis does not change where it points).
//!
//! For a contact, `d_k` is the signed distance, `n_k` the unit normal along
//! which moving the witness point increases the distance and `J_k` the 3 × dof
//! linear Jacobian of the witness point on its link's body. A contact that is
//! already closer than `margin` gets `n_kᵀ J_k Δθ ≥ 0` instead (do not come
//! closer), which keeps Δθ = 0 feasible.
//!
//! # The steps
//!
//! λ is adapted Levenberg–Marquardt style: a step is accepted only if the true
//! error `‖e‖²` (from forward kinematics at θ + Δθ) went down and, with a
//! [`ContactSource`], the true minimum contact distance did not fall below
//! `min(current, margin)`. On acceptance λ is scaled by
//! `max(1/3, 1 − (2ρ − 1)³)`, ρ the ratio of true to predicted decrease
//! (Nielsen's rule), and the trust region grows back towards
//! [`PolishSettings::trust_radius`]; a step that does not lower the error
//! raises λ by 2, 4, 8, …; a step that would come too close to an obstacle
//! halves the trust region instead. Polish stops when the position error is at most
//! [`PolishSettings::tolerance`] metres and the orientation error at most
//! `tolerance` radians (as [`Goal::errors`] measures them), or after
//! [`PolishSettings::max_steps`] trial steps.
//!
//! When the unconstrained minimiser — the damped least-squares step
//! `Δθ = Jᵀ (J Jᵀ + λ I)⁻¹ e` — lies strictly inside every inequality, it *is*
//! the solution of the QP and is taken without calling clarabel (the fast
//! path; no heap allocation). Otherwise a few rounds of an active-set method
//! guess which inequalities hold with equality: the most violated one joins,
//! those whose multipliers come out negative leave, and the equality-
//! constrained QP is solved exactly each round. A guess whose answer meets
//! every inequality with non-negative multipliers is the QP's solution (the
//! QP is strictly convex; to the multipliers' absolute tolerance of 1e-9).
//! Where no guess does within ten rows added, or a guess's system is
//! singular, the QP goes to clarabel.
//!
//! ```
//! use edmik::{Chain, Goal};
//! use edmik::polish::{PolishSettings, Polisher};
//!
//! let chain = Chain::planar(3);
//! let goal = Goal::Pose(chain.fk(&[0.3, -0.2, 0.4]));
//! let mut q = [0.35, -0.25, 0.45];
//! let mut polisher = Polisher::new(&chain);
//! let report = polisher.polish(&chain, &goal, &mut q, None, &PolishSettings::default());
//! assert!(report.converged);
//! assert!(report.position_error <= 1e-6 && report.orientation_error <= 1e-6);
//! ```

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{
    Cholesky, DMatrix, DVector, Isometry3, Matrix6, Matrix6xX, Point3, Vector3, Vector6,
};

use crate::collision::{CollisionModel, Contact};
use crate::goal::Goal;
use crate::robot::Chain;

/// Where polish gets its contacts from: the pairs (link, something) closer
/// than `influence`, with signed distance, witness point and normal.
///
/// [`CollisionModel`] is the real one; tests and callers with their own
/// geometry can write another.
pub trait ContactSource {
    /// Every pair closer than `influence` at the given body frames
    /// ([`Chain::body_frames`]), written into `out` (cleared first).
    fn contacts(
        &self,
        chain: &Chain,
        frames: &[Isometry3<f64>],
        influence: f64,
        out: &mut Vec<Contact>,
    );
}

impl ContactSource for CollisionModel {
    fn contacts(
        &self,
        chain: &Chain,
        frames: &[Isometry3<f64>],
        influence: f64,
        out: &mut Vec<Contact>,
    ) {
        CollisionModel::contacts(self, chain, frames, influence, out);
    }
}

/// When polish calls the QP solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QpMode {
    /// Take the closed-form damped least-squares step when it satisfies every
    /// inequality strictly (it is then the QP's solution); otherwise the
    /// solution on a guessed active set where a few rounds find one that
    /// meets the optimality conditions (see the [module](self) docs); call
    /// clarabel otherwise.
    #[default]
    Auto,
    /// Always call clarabel, even when the closed form or a guessed active
    /// set would do (to measure them against each other).
    Always,
    /// Never call clarabel: the joints at a limit that a damped step pushes
    /// beyond it are held there (the step solved again for the others), a
    /// step that still leaves the box (limits and trust region) is
    /// shortened into it, and polish stops where the linearised clearances
    /// would be violated (a cheap probe, not the QP's solution).
    Never,
}

/// Settings of [`Polisher::polish`].
#[derive(Clone, Debug, PartialEq)]
pub struct PolishSettings {
    /// Most trial steps (accepted or rejected) per call. Default 20.
    pub max_steps: usize,
    /// Convergence: position error at most this many metres and orientation
    /// error at most this many radians. Default 1e-6.
    pub tolerance: f64,
    /// Initial Levenberg–Marquardt damping λ (m², as `JᵀJ`). λ then adapts
    /// to how well the linear model predicted each step (Nielsen's rule),
    /// never below `1e-6 · damping`. Default 1e-6.
    pub damping: f64,
    /// Initial half-width δ of the box trust region on each Δθ_i (radians).
    /// Default 0.2.
    pub trust_radius: f64,
    /// Contacts closer than this (metres) are linearised into constraints.
    /// Default 0.05.
    pub influence: f64,
    /// Clearance (metres) a contact must keep; a step that takes the true
    /// minimum distance below it (from at or above it) is rejected. Default
    /// 0 (the solver sets its own margin).
    pub margin: f64,
    /// When to call the QP solver. Default [`QpMode::Auto`].
    pub qp: QpMode,
    /// Stagnation: stop once `stall_steps` accepted steps in a row have
    /// together cut the weighted pose error by less than the fraction
    /// `stall_progress` (a configuration held at a joint limit or an
    /// obstacle, away from the goal; 0 steps: never). Default 3.
    pub stall_steps: usize,
    /// See `stall_steps`. Default 1e-3.
    pub stall_progress: f64,
}

impl Default for PolishSettings {
    fn default() -> Self {
        PolishSettings {
            max_steps: 20,
            tolerance: 1e-6,
            damping: 1e-6,
            trust_radius: 0.2,
            influence: 0.05,
            margin: 0.0,
            qp: QpMode::Auto,
            stall_steps: 3,
            stall_progress: 1e-3,
        }
    }
}

/// What [`Polisher::polish`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolishReport {
    /// Trial steps taken, accepted or rejected.
    pub steps: usize,
    /// How many of them went to clarabel.
    pub qp_solves: usize,
    /// How many were solved on a guessed active set instead (see
    /// [`QpMode::Auto`]).
    pub active_set_solves: usize,
    /// Final position error (metres).
    pub position_error: f64,
    /// Final orientation error (radians; 0 for a position goal).
    pub orientation_error: f64,
    /// Whether both errors are within [`PolishSettings::tolerance`].
    pub converged: bool,
}

/// Workspace for polishing one chain: build once with [`Polisher::new`], then
/// call [`Polisher::polish`] as often as needed.
#[derive(Clone, Debug)]
pub struct Polisher {
    dof: usize,
    frames: Vec<Isometry3<f64>>,
    trial_frames: Vec<Isometry3<f64>>,
    q_trial: Vec<f64>,
    jac: Matrix6xX<f64>,
    /// `jac` with the columns of the joints held at a limit zeroed.
    held_jac: Matrix6xX<f64>,
    /// Joints held at a limit in the current step ([`QpMode::Never`]).
    held: Vec<bool>,
    point_jac: Matrix6xX<f64>,
    step: DVector<f64>,
    /// Bounds on Δθ (limits and trust region combined).
    lo: Vec<f64>,
    hi: Vec<f64>,
    contacts: Vec<Contact>,
    trial_contacts: Vec<Contact>,
    /// Contact constraint rows `a_k` (dof each) and right-hand sides: `a_kᵀ Δθ ≤ r_k`.
    rows: Vec<f64>,
    rhs: Vec<f64>,
    /// ‖e‖ after each accepted step of the current call.
    history: Vec<f64>,
    qp: Qp,
}

/// λ never falls below this fraction of [`PolishSettings::damping`].
const LAMBDA_FLOOR: f64 = 1e-6;

/// Buffers of the clarabel problem `min ½xᵀPx + cᵀx, Ax + s = b, s ≥ 0`.
#[derive(Clone, Debug)]
struct Qp {
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    c: Vec<f64>,
    b: Vec<f64>,
    /// The active set being tried (by [`Polisher::solve_guessed`], or read
    /// off clarabel's solution by [`Polisher::refine_active_set`]); kept to
    /// reuse its allocation.
    active: Vec<usize>,
    settings: DefaultSettings<f64>,
}

impl Polisher {
    /// A workspace sized for `chain`.
    pub fn new(chain: &Chain) -> Polisher {
        let n = chain.dof();
        let settings = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            max_iter: 100,
            // Moderate tolerances: the active-set refinement after each solve
            // makes the step exact (against 1e-11: 10 % less work among
            // obstacles, the same answers to within the polish tolerance).
            tol_gap_abs: 1e-7,
            tol_gap_rel: 1e-7,
            tol_feas: 1e-7,
            // Likewise clarabel's own iterative refinement of each KKT
            // solve: without it, 10 % less work on the Panda and iiwa14
            // scenes, the same answers.
            iterative_refinement_enable: false,
            ..DefaultSettings::default()
        };
        Polisher {
            dof: n,
            frames: vec![Isometry3::identity(); n + 1],
            trial_frames: vec![Isometry3::identity(); n + 1],
            q_trial: vec![0.0; n],
            jac: Matrix6xX::zeros(n),
            held_jac: Matrix6xX::zeros(n),
            held: vec![false; n],
            point_jac: Matrix6xX::zeros(n),
            step: DVector::zeros(n),
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            contacts: Vec::new(),
            trial_contacts: Vec::new(),
            rows: Vec::new(),
            rhs: Vec::new(),
            history: Vec::new(),
            qp: Qp {
                p: CscMatrix::zeros((n, n)),
                a: CscMatrix::zeros((2 * n, n)),
                c: vec![0.0; n],
                b: vec![0.0; 2 * n],
                active: Vec::new(),
                settings,
            },
        }
    }

    /// Polishes `q` towards `goal` in place and says how it went.
    ///
    /// `q` is first clamped into the joint limits and never leaves them.
    /// With `contacts`, steps keep the linearised clearance of every contact
    /// within [`PolishSettings::influence`], and a step whose re-queried
    /// minimum distance drops below `min(current, margin)` is rejected.
    ///
    /// # Panics
    ///
    /// If `chain` has another number of joints than the one the workspace was
    /// built for, or `q` has not one angle per joint.
    pub fn polish(
        &mut self,
        chain: &Chain,
        goal: &Goal,
        q: &mut [f64],
        contacts: Option<&dyn ContactSource>,
        settings: &PolishSettings,
    ) -> PolishReport {
        assert_eq!(chain.dof(), self.dof, "polisher built for another chain");
        assert_eq!(q.len(), self.dof, "one angle per joint");
        chain.clamp(q);

        chain.body_frames(q, &mut self.frames);
        let mut tip = chain.tip_pose(&self.frames);
        let mut err = error_vector(goal, &tip);
        let mut merit = err.norm_squared();
        // The orientation error is read only once the position is within
        // the tolerance (`None`: not yet read for this tip).
        let mut pos = goal.position_error(&tip);
        let mut rot = None;
        let mut min_dist = f64::INFINITY;
        if let Some(src) = contacts {
            src.contacts(chain, &self.frames, settings.influence, &mut self.contacts);
            min_dist = min_distance(&self.contacts);
        } else {
            self.contacts.clear();
        }

        let lambda_min = settings.damping.max(f64::MIN_POSITIVE) * LAMBDA_FLOOR;
        let mut lambda = settings.damping.max(lambda_min);
        let mut nu = 2.0;
        let mut delta = settings.trust_radius;
        let mut steps = 0;
        let mut qp_solves = 0;
        let mut active_set_solves = 0;
        self.history.clear();
        self.history.push(merit.sqrt());
        let mut moved = true;
        let converged = loop {
            if pos <= settings.tolerance
                && *rot.get_or_insert_with(|| goal.orientation_error(&tip)) <= settings.tolerance
            {
                break true;
            }
            if steps >= settings.max_steps || delta < 1e-12 || !lambda.is_finite() {
                break false;
            }
            let k = settings.stall_steps;
            if k > 0 && self.history.len() > k {
                let (then, now) = (self.history[self.history.len() - 1 - k], merit.sqrt());
                if now > (1.0 - settings.stall_progress) * then {
                    break false;
                }
            }
            steps += 1;

            // The Jacobian and the contact rows hold until a step is accepted.
            if moved {
                let point = Point3::from(tip.translation.vector);
                chain.jacobian_into(&self.frames, self.dof, &point, &mut self.jac);
                shape_jacobian(goal, &tip, &mut self.jac);
                self.set_contact_rows(chain, settings.margin);
                moved = false;
            }
            self.set_bounds(chain, q, delta);

            self.held.fill(false);
            let solved = self.damped_step(&err, lambda);
            let mut closed_form = solved && self.strictly_feasible();
            if settings.qp == QpMode::Never && solved && !closed_form {
                // No QP: the joints at a limit that the damped step pushes
                // beyond it held there and the step solved again for the
                // others, then shortened into the box, provided the
                // linearised clearances still hold.
                if !self.hold_at_limits(&err, lambda) {
                    break false;
                }
                self.shorten_into_box();
                closed_form = self.strictly_feasible();
                if !closed_form {
                    break false;
                }
            }
            if settings.qp == QpMode::Never && !closed_form {
                lambda *= nu;
                nu *= 2.0;
                continue;
            }
            if settings.qp == QpMode::Always || !closed_form {
                self.set_qp(&err, lambda);
                let guessed = settings.qp == QpMode::Auto && solved && self.solve_guessed();
                active_set_solves += usize::from(guessed);
                qp_solves += usize::from(!guessed);
                if !guessed && !self.solve_qp() {
                    lambda *= nu;
                    nu *= 2.0;
                    delta *= 0.5;
                    continue;
                }
            }
            let step_max = self.step.amax();
            // Gauss–Newton model of the merit after the step.
            let model = model_merit(self.jac.as_slice(), err.as_ref(), self.step.as_slice());
            let predicted = merit - model;
            if step_max == 0.0 || predicted <= 0.0 {
                // Nothing to gain within the constraints.
                break false;
            }

            for ((t, &x), s) in self.q_trial.iter_mut().zip(q.iter()).zip(self.step.iter()) {
                *t = x + s;
            }
            chain.clamp(&mut self.q_trial);
            chain.body_frames(&self.q_trial, &mut self.trial_frames);
            let trial_tip = chain.tip_pose(&self.trial_frames);
            let trial_err = error_vector(goal, &trial_tip);
            let trial_merit = trial_err.norm_squared();
            let rho = (merit - trial_merit) / predicted;
            let better = trial_merit < merit;
            let mut trial_dist = f64::INFINITY;
            if let (true, Some(src)) = (better, contacts) {
                src.contacts(
                    chain,
                    &self.trial_frames,
                    settings.influence,
                    &mut self.trial_contacts,
                );
                trial_dist = min_distance(&self.trial_contacts);
            }
            // Never come closer than the margin, nor closer than now if already inside it.
            let safe = contacts.is_none() || trial_dist >= min_dist.min(settings.margin);
            if better && safe {
                q.copy_from_slice(&self.q_trial);
                std::mem::swap(&mut self.frames, &mut self.trial_frames);
                if contacts.is_some() {
                    std::mem::swap(&mut self.contacts, &mut self.trial_contacts);
                    min_dist = trial_dist;
                }
                tip = trial_tip;
                moved = true;
                err = trial_err;
                merit = trial_merit;
                self.history.push(merit.sqrt());
                pos = goal.position_error(&tip);
                rot = None;
                // Nielsen's update.
                let t = 2.0 * rho - 1.0;
                lambda = (lambda * (1.0 - t * t * t).clamp(1.0 / 3.0, 2.0)).max(lambda_min);
                nu = 2.0;
                delta = (2.0 * delta).min(settings.trust_radius);
            } else if !better {
                lambda *= nu;
                nu *= 2.0;
            } else {
                // Better but closer to an obstacle than allowed: shorter steps.
                delta = 0.5 * delta.min(step_max);
            }
        };
        PolishReport {
            steps,
            qp_solves,
            active_set_solves,
            position_error: pos,
            orientation_error: rot.unwrap_or_else(|| goal.orientation_error(&tip)),
            converged,
        }
    }

    /// Removes from the joint move `d` at `q` its part that changes the
    /// tip's errors for `goal` to first order, orthogonally in the metric of
    /// the joint `weights` (all 1 where `None`): what is left moves along the
    /// goal's solutions, where a redundant chain has them, and where `d` is
    /// the way to a configuration, ends at the solution nearest it in that
    /// metric to first order.
    ///
    /// # Panics
    ///
    /// If `q`, `d` or `weights` has not one entry per joint.
    pub fn along_solutions(
        &mut self,
        chain: &Chain,
        goal: &Goal,
        q: &[f64],
        weights: Option<&[f64]>,
        d: &mut [f64],
    ) {
        assert_eq!(q.len(), self.dof, "one angle per joint");
        assert_eq!(d.len(), self.dof, "one angle per joint");
        let w = |i: usize| weights.map_or(1.0, |w| w[i]);
        chain.body_frames(q, &mut self.frames);
        let tip = chain.tip_pose(&self.frames);
        chain.tip_jacobian_into(&self.frames, &mut self.jac);
        shape_jacobian(goal, &tip, &mut self.jac);
        // d − W⁻¹Jᵀ (J W⁻¹ Jᵀ)⁻¹ J d, the rows a position goal drops held by
        // the tiny diagonal.
        let mut jwj = Matrix6::from_diagonal_element(1e-12);
        let mut jd = Vector6::zeros();
        for (i, col) in self.jac.column_iter().enumerate() {
            jwj.ger(1.0 / w(i), &col, &col, 1.0);
            jd.axpy(d[i], &col, 1.0);
        }
        let Some(chol) = Cholesky::new(jwj) else {
            return;
        };
        let y = chol.solve(&jd);
        for (i, (x, col)) in d.iter_mut().zip(self.jac.column_iter()).enumerate() {
            *x -= col.dot(&y) / w(i);
        }
    }

    /// Bounds on Δθ: joint limits relative to `q`, intersected with the trust box.
    fn set_bounds(&mut self, chain: &Chain, q: &[f64], delta: f64) {
        for (i, (joint, &t)) in chain.joints.iter().zip(q).enumerate() {
            let (mut lo, mut hi) = (-delta, delta);
            if let Some(l) = joint.limits {
                lo = lo.max(l.lower - t);
                hi = hi.min(l.upper - t);
            }
            self.lo[i] = lo.min(0.0);
            self.hi[i] = hi.max(0.0);
        }
    }

    /// Linearised clearance rows `−n_kᵀ J_k Δθ ≤ d_k − margin` (or `≤ 0` for a
    /// contact already inside the margin). Rows with no joint to move them
    /// (contacts on the base) are dropped.
    fn set_contact_rows(&mut self, chain: &Chain, margin: f64) {
        let n = self.dof;
        self.rows.clear();
        self.rhs.clear();
        for c in &self.contacts {
            let body = chain.links[c.link].body;
            if body == 0 {
                continue;
            }
            chain.jacobian_into(&self.frames, body, &c.point, &mut self.point_jac);
            let start = self.rows.len();
            let mut norm = 0.0;
            for j in 0..n {
                let col = self.point_jac.fixed_view::<3, 1>(0, j);
                let a = -c.normal.dot(&col);
                norm += a * a;
                self.rows.push(a);
            }
            if norm <= 1e-24 {
                self.rows.truncate(start);
                continue;
            }
            self.rhs.push((c.distance - margin).max(0.0));
        }
    }

    /// The damped least-squares step `Jᵀ (J Jᵀ + λ I)⁻¹ e` into `self.step`.
    /// False if the factorisation failed.
    fn damped_step(&mut self, err: &Vector6<f64>, lambda: f64) -> bool {
        damped_step(
            self.jac.as_slice(),
            err.as_ref(),
            lambda,
            self.step.as_mut_slice(),
        )
    }

    /// Holds the joints that sit at a limit (within 1e-12 rad) and that
    /// `self.step` pushes beyond it: their columns of the Jacobian zeroed
    /// and the damped step solved again for the others (a joint at its limit
    /// would otherwise shorten the whole step to nothing), until the step
    /// pushes no joint out of its limit. Marks them in `self.held` (clear
    /// before); false where a damped step cannot be solved.
    fn hold_at_limits(&mut self, err: &Vector6<f64>, lambda: f64) -> bool {
        const AT: f64 = 1e-12;
        let mut any = false;
        loop {
            let mut more = false;
            for i in 0..self.dof {
                let s = self.step[i];
                if !self.held[i] && (s > 0.0 && self.hi[i] <= AT || s < 0.0 && self.lo[i] >= -AT) {
                    if !any {
                        self.held_jac.copy_from(&self.jac);
                        any = true;
                    }
                    self.held[i] = true;
                    self.held_jac.column_mut(i).fill(0.0);
                    more = true;
                }
            }
            if !more {
                return true;
            }
            if !damped_step(
                self.held_jac.as_slice(),
                err.as_ref(),
                lambda,
                self.step.as_mut_slice(),
            ) {
                return false;
            }
        }
    }

    /// Scales `self.step` down to lie strictly inside the box bounds.
    fn shorten_into_box(&mut self) {
        let mut alpha: f64 = 1.0;
        for ((&s, &lo), &hi) in self.step.iter().zip(&self.lo).zip(&self.hi) {
            if s > hi && s > 0.0 {
                alpha = alpha.min(hi / s);
            } else if s < lo && s < 0.0 {
                alpha = alpha.min(lo / s);
            }
        }
        self.step *= alpha * (1.0 - 1e-9);
    }

    /// Whether `self.step` satisfies every inequality strictly; a joint held
    /// at its limit ([`Polisher::hold_at_limits`]) by a zero step.
    fn strictly_feasible(&self) -> bool {
        let n = self.dof;
        let step = self.step.as_slice();
        let in_box = (0..n).all(|i| {
            if self.held[i] {
                step[i] == 0.0
            } else {
                self.lo[i] < step[i] && step[i] < self.hi[i]
            }
        });
        in_box
            && self
                .rows
                .chunks_exact(n.max(1))
                .zip(&self.rhs)
                .all(|(a, &r)| {
                    a.iter()
                        .zip(self.step.iter())
                        .map(|(x, y)| x * y)
                        .sum::<f64>()
                        < r
                })
    }

    /// The step QP's data at the current Jacobian, bounds and contact rows.
    fn set_qp(&mut self, err: &Vector6<f64>, lambda: f64) {
        let n = self.dof;
        let m_contacts = self.rhs.len();
        let qp = &mut self.qp;

        // P = JᵀJ + λI, upper triangle, dense by columns.
        qp.p.m = n;
        qp.p.n = n;
        qp.p.colptr.clear();
        qp.p.rowval.clear();
        qp.p.nzval.clear();
        qp.p.colptr.push(0);
        for j in 0..n {
            let cj = self.jac.column(j);
            for i in 0..=j {
                let mut v = self.jac.column(i).dot(&cj);
                if i == j {
                    v += lambda;
                }
                qp.p.rowval.push(i);
                qp.p.nzval.push(v);
            }
            qp.p.colptr.push(qp.p.rowval.len());
        }

        // c = −Jᵀe.
        qp.c.clear();
        qp.c.extend(self.jac.column_iter().map(|col| -col.dot(err)));

        // A: rows 2i (Δθ_i ≤ hi_i), 2i + 1 (−Δθ_i ≤ −lo_i), then the contacts.
        let m = 2 * n + m_contacts;
        qp.a.m = m;
        qp.a.n = n;
        qp.a.colptr.clear();
        qp.a.rowval.clear();
        qp.a.nzval.clear();
        qp.a.colptr.push(0);
        for j in 0..n {
            qp.a.rowval.extend([2 * j, 2 * j + 1]);
            qp.a.nzval.extend([1.0, -1.0]);
            for k in 0..m_contacts {
                let v = self.rows[k * n + j];
                if v != 0.0 {
                    qp.a.rowval.push(2 * n + k);
                    qp.a.nzval.push(v);
                }
            }
            qp.a.colptr.push(qp.a.rowval.len());
        }
        qp.b.clear();
        for (&lo, &hi) in self.lo.iter().zip(&self.hi) {
            qp.b.extend([hi, -lo]);
        }
        qp.b.extend_from_slice(&self.rhs);
    }

    /// Solves the step QP ([`Polisher::set_qp`]) with clarabel into
    /// `self.step`. False if clarabel did not solve it.
    fn solve_qp(&mut self) -> bool {
        let qp = &mut self.qp;
        let cones = [SupportedConeT::NonnegativeConeT(qp.b.len())];
        let Ok(mut solver) =
            DefaultSolver::new(&qp.p, &qp.c, &qp.a, &qp.b, &cones, qp.settings.clone())
        else {
            return false;
        };
        solver.solve();
        if !matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return false;
        }
        for (s, &x) in self.step.iter_mut().zip(&solver.solution.x) {
            *s = x;
        }
        self.refine_active_set(&solver.solution.s, &solver.solution.z);
        self.step.iter().all(|s| s.is_finite())
    }

    /// Row `i` of the QP's `A` times `x` (`i < 2n`: the bounds, then contacts).
    fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let n = self.dof;
        if i < 2 * n {
            if i.is_multiple_of(2) {
                x[i / 2]
            } else {
                -x[i / 2]
            }
        } else {
            let k = i - 2 * n;
            self.rows[k * n..(k + 1) * n]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum()
        }
    }

    /// Clarabel stops with the inactive constraints' multipliers small but
    /// not zero, which in weakly damped directions (the null space of a
    /// redundant arm) leaves errors of 1e-6 and more. Take its active set
    /// (`z_i > s_i`), solve the equality-constrained QP exactly and keep that
    /// if it is primal and dual feasible.
    fn refine_active_set(&mut self, slack: &[f64], dual: &[f64]) {
        let mut active = std::mem::take(&mut self.qp.active);
        active.clear();
        active.extend((0..self.qp.b.len()).filter(|&i| dual[i] > slack[i]));
        if let Some(sol) = self.on_active_set(&active)
            && self.is_solution(&active, &sol)
        {
            self.step.copy_from_slice(&sol.as_slice()[..self.dof]);
        }
        self.qp.active = active;
    }

    /// The step QP ([`Polisher::set_qp`]) solved without clarabel, by a
    /// guess of which rows hold with equality. From the damped step in
    /// `self.step` (no row active), each round adds the most violated row
    /// and solves the QP with the active rows as equalities, then drops the
    /// rows whose multipliers come out negative, the most negative first,
    /// solving again after each. Once no row is violated and no multiplier
    /// is negative, the answer meets the optimality conditions of the
    /// (strictly convex) QP and goes into `self.step`. False, with
    /// `self.step` unchanged, once [`ACTIVE_SET_ROUNDS`] rows have joined
    /// without such an answer, or where a system is singular (exactly
    /// dependent rows; nearly dependent ones give large multipliers of
    /// opposite signs, and the negative one leaves): clarabel then solves it.
    fn solve_guessed(&mut self) -> bool {
        let n = self.dof;
        let m = self.qp.b.len();
        let mut active = std::mem::take(&mut self.qp.active);
        active.clear();
        // The unconstrained minimiser, with no row active.
        let mut sol = DVector::from_column_slice(self.step.as_slice());
        let mut found = false;
        'rounds: for round in 0..=ACTIVE_SET_ROUNDS {
            // The most violated row joins.
            let x = &sol.as_slice()[..n];
            let worst = (0..m)
                .filter(|i| !active.contains(i))
                .map(|i| (self.violation(i, x), i))
                .filter(|&(v, _)| v > 0.0)
                .max_by(|a, b| a.0.total_cmp(&b.0));
            let Some((_, i)) = worst else {
                found = self.is_solution(&active, &sol);
                break;
            };
            if round == ACTIVE_SET_ROUNDS {
                break;
            }
            active.push(i);
            let Some(s) = self.on_active_set(&active) else {
                break;
            };
            sol = s;
            // Rows with negative multipliers leave, the most negative first.
            while let Some(r) = (0..active.len())
                .filter(|&r| sol[n + r] < -MULTIPLIER_TOLERANCE)
                .min_by(|&a, &b| sol[n + a].total_cmp(&sol[n + b]))
            {
                active.remove(r);
                let Some(s) = self.on_active_set(&active) else {
                    break 'rounds;
                };
                sol = s;
            }
        }
        if found {
            self.step.copy_from_slice(&sol.as_slice()[..n]);
        }
        self.qp.active = active;
        found
    }

    /// How far row `i` of the QP is violated at `x` beyond the tolerance of
    /// [`Polisher::satisfies`], scaled by `1 + |b_i|`: positive exactly where
    /// that is false.
    fn violation(&self, i: usize, x: &[f64]) -> f64 {
        let b = self.qp.b[i];
        (self.row_dot(i, x) - row_limit(b)) / (1.0 + b.abs())
    }

    /// The QP ([`Polisher::set_qp`]) with the rows `active` held as
    /// equalities, solved exactly: `Δθ` then the rows' multipliers. `None`
    /// where the system is singular.
    fn on_active_set(&self, active: &[usize]) -> Option<DVector<f64>> {
        let n = self.dof;
        let qp = &self.qp;
        let k = active.len();
        let mut kkt = DMatrix::<f64>::zeros(n + k, n + k);
        for j in 0..n {
            for idx in qp.p.colptr[j]..qp.p.colptr[j + 1] {
                let i = qp.p.rowval[idx];
                kkt[(i, j)] = qp.p.nzval[idx];
                kkt[(j, i)] = qp.p.nzval[idx];
            }
        }
        let mut rhs = DVector::<f64>::zeros(n + k);
        for (i, &c) in qp.c.iter().enumerate() {
            rhs[i] = -c;
        }
        for (r, &row) in active.iter().enumerate() {
            for j in 0..n {
                let v = if row < 2 * n {
                    match (row / 2 == j, row % 2) {
                        (true, 0) => 1.0,
                        (true, _) => -1.0,
                        _ => 0.0,
                    }
                } else {
                    self.rows[(row - 2 * n) * n + j]
                };
                kkt[(n + r, j)] = v;
                kkt[(j, n + r)] = v;
            }
            rhs[n + r] = qp.b[row];
        }
        kkt.lu()
            .solve(&rhs)
            .filter(|sol| sol.iter().all(|v| v.is_finite()))
    }

    /// Whether row `i` of the QP holds at `x` (to a relative 1e-9).
    fn satisfies(&self, i: usize, x: &[f64]) -> bool {
        self.row_dot(i, x) <= row_limit(self.qp.b[i])
    }

    /// Whether `sol` ([`Polisher::on_active_set`]) is the QP's solution: its
    /// multipliers non-negative and every row satisfied.
    fn is_solution(&self, active: &[usize], sol: &DVector<f64>) -> bool {
        let n = self.dof;
        debug_assert_eq!(sol.len(), n + active.len());
        let x = &sol.as_slice()[..n];
        sol.iter().skip(n).all(|&y| y >= -MULTIPLIER_TOLERANCE)
            && (0..self.qp.b.len()).all(|i| self.satisfies(i, x))
    }
}

/// Most rows [`Polisher::solve_guessed`] adds before clarabel takes over.
const ACTIVE_SET_ROUNDS: usize = 10;

/// A multiplier below this rules an active set out. It is absolute, as the
/// multipliers scale with `‖Jᵀe‖`: close to the goal a guessed step may be
/// optimal only to this (the step stays feasible either way).
const MULTIPLIER_TOLERANCE: f64 = 1e-9;

/// The largest value row `a·x ≤ b` may take: `b` plus a relative 1e-9.
fn row_limit(b: f64) -> f64 {
    b + 1e-9 * (1.0 + b.abs())
}

/// Smallest distance among `contacts` (infinite when there are none).
fn min_distance(contacts: &[Contact]) -> f64 {
    contacts
        .iter()
        .map(|c| c.distance)
        .fold(f64::INFINITY, f64::min)
}

/// The damped least-squares step `Jᵀ (J Jᵀ + λ I)⁻¹ e` of a 6 × n Jacobian
/// (`jac` by columns) into `step`: a Cholesky factorisation of the 6 × 6
/// normal matrix and two triangular solves, on the stack, with nalgebra's
/// operations in nalgebra's order (`ger`, `Cholesky::new`, `solve`,
/// `tr_mul_to`: the same bits; the test `damped_step_is_nalgebras`). False
/// where the factorisation fails or the step is not finite.
// Index loops over the fixed 6 × 6 arrays: the compiler unrolls them (the
// same loops over iterators of sub-slices cost 12 % more of the UR10 suite).
#[allow(clippy::needless_range_loop)]
fn damped_step(jac: &[f64], err: &[f64; 6], lambda: f64, step: &mut [f64]) -> bool {
    // m[j][i], i ≥ j: the lower triangle by columns, J Jᵀ + λI first.
    let mut m = [[0.0f64; 6]; 6];
    for (j, col) in m.iter_mut().enumerate() {
        col[j] = lambda;
    }
    for c in jac.chunks_exact(6) {
        for j in 0..6 {
            for i in j..6 {
                m[j][i] += c[j] * c[i];
            }
        }
    }
    for j in 0..6 {
        for k in 0..j {
            let f = m[k][j];
            for i in j..6 {
                m[j][i] -= f * m[k][i];
            }
        }
        // nalgebra's `try_sqrt`: none of zero, a negative number or NaN.
        let d = m[j][j];
        if d <= 0.0 || d.is_nan() {
            return false;
        }
        let d = d.sqrt();
        m[j][j] = d;
        for i in j + 1..6 {
            m[j][i] /= d;
        }
    }
    // L y = e, then Lᵀ x = y.
    let mut y = *err;
    for i in 0..6 {
        let coeff = y[i] / m[i][i];
        y[i] = coeff;
        for r in i + 1..6 {
            y[r] -= coeff * m[i][r];
        }
    }
    for i in (0..6).rev() {
        let mut dot = 0.0;
        for r in i + 1..6 {
            dot += m[i][r] * y[r];
        }
        y[i] = (y[i] - dot) / m[i][i];
    }
    for (s, c) in step.iter_mut().zip(jac.chunks_exact(6)) {
        let mut dot = 0.0;
        for r in 0..6 {
            dot += c[r] * y[r];
        }
        *s = dot;
    }
    step.iter().all(|s| s.is_finite())
}

/// `‖e − J Δθ‖²`, the Gauss–Newton model of the merit after the step
/// (`jac` by columns), with nalgebra's operations in its order (`gemv`,
/// `norm_squared`).
#[allow(clippy::needless_range_loop)]
fn model_merit(jac: &[f64], err: &[f64; 6], step: &[f64]) -> f64 {
    let mut jd = [0.0f64; 6];
    for (c, &s) in jac.chunks_exact(6).zip(step) {
        for r in 0..6 {
            jd[r] += c[r] * s;
        }
    }
    let mut sum = 0.0;
    for r in 0..6 {
        let d = err[r] - jd[r];
        sum += d * d;
    }
    sum
}

/// The error vector `e` of a tip pose: position error in rows 0–2, the
/// goal's orientation error in rows 3–5 (zero for a position goal).
fn error_vector(goal: &Goal, tip: &Isometry3<f64>) -> Vector6<f64> {
    let p = tip.translation.vector;
    let (dp, dr) = match goal {
        Goal::Pose(g) => (
            g.translation.vector - p,
            (g.rotation * tip.rotation.inverse()).scaled_axis(),
        ),
        Goal::Position(g) => (g.coords - p, Vector3::zeros()),
        Goal::Aim {
            position,
            direction,
        } => {
            let z = tip.rotation * Vector3::z();
            (position.coords - p, z.cross(direction))
        }
    };
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Fits the tip Jacobian to the goal: drops the angular rows for a position
/// goal, projects them off the tip's z axis for an aim goal.
fn shape_jacobian(goal: &Goal, tip: &Isometry3<f64>, jac: &mut Matrix6xX<f64>) {
    match goal {
        Goal::Pose(_) => {}
        Goal::Position(_) => jac.fixed_rows_mut::<3>(3).fill(0.0),
        Goal::Aim { .. } => {
            let z = tip.rotation * Vector3::z();
            for mut col in jac.column_iter_mut() {
                let w = Vector3::new(col[3], col[4], col[5]);
                let w = w - z * z.dot(&w);
                col[3] = w.x;
                col[4] = w.y;
                col[5] = w.z;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::goal::GoalKind;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The step on the stack gives the bits of the nalgebra code it
    /// replaced (`ger`, `Cholesky`, `solve`, `tr_mul_to`; `gemv` and
    /// `norm_squared` for the model), on random Jacobians of 1–8 columns,
    /// with zero rows (position goals) and rank-deficient ones, at dampings
    /// from 1e-14 to 1; and both fail alike where the factorisation does.
    #[test]
    fn damped_step_is_nalgebras() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for case in 0..3000 {
            let n = 1 + case % 8;
            let mut jac = Matrix6xX::<f64>::from_fn(n, |_, _| rng.random_range(-2.0..2.0));
            match case % 5 {
                1 => jac.fixed_rows_mut::<3>(3).fill(0.0),
                2 => jac.column_mut(0).fill(0.0),
                3 if n > 1 => {
                    let c = jac.column(0).clone_owned();
                    jac.set_column(n - 1, &c);
                }
                _ => {}
            }
            let err = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let lambda = [1e-14, 1e-12, 1e-6, 1e-3, 1.0, 0.0][case % 6];
            let mut step = vec![0.0; n];
            let ok = damped_step(jac.as_slice(), err.as_ref(), lambda, &mut step);
            let mut jjt = Matrix6::from_diagonal_element(lambda);
            for col in jac.column_iter() {
                jjt.ger(1.0, &col, &col, 1.0);
            }
            let Some(chol) = Cholesky::new(jjt) else {
                assert!(!ok, "case {case}: nalgebra's factorisation fails");
                continue;
            };
            let y = chol.solve(&err);
            let mut expected = DVector::zeros(n);
            jac.tr_mul_to(&y, &mut expected);
            if !expected.iter().all(|s| s.is_finite()) {
                assert!(!ok, "case {case}");
                continue;
            }
            assert!(ok, "case {case}");
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&step), bits(expected.as_slice()), "case {case}");
            let model = model_merit(jac.as_slice(), err.as_ref(), &step);
            let step = DVector::from_vec(step);
            let expected_model = (err - &jac * &step).norm_squared();
            assert_eq!(model.to_bits(), expected_model.to_bits(), "case {case}");
        }
    }

    /// The QP's objective `½ xᵀPx + cᵀx` ([`Polisher::set_qp`]).
    fn objective(p: &Polisher, x: &[f64]) -> f64 {
        let qp = &p.qp;
        let mut f: f64 = qp.c.iter().zip(x).map(|(c, x)| c * x).sum();
        for j in 0..p.dof {
            for idx in qp.p.colptr[j]..qp.p.colptr[j + 1] {
                let i = qp.p.rowval[idx];
                let v = qp.p.nzval[idx] * x[i] * x[j];
                f += if i == j { 0.5 * v } else { v };
            }
        }
        f
    }

    #[test]
    fn guessed_active_sets_match_an_exhaustive_search() {
        // Random step QPs (box rows and contact rows), small enough to try
        // every active set: the feasible equality-constrained solution of
        // least objective is the QP's optimum, and a guess must match it.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut guessed, mut fallbacks) = (0, 0);
        for case in 0..3000 {
            let n = rng.random_range(1..=4);
            let chain = Chain::planar(n);
            let mut p = Polisher::new(&chain);
            for v in p.jac.iter_mut() {
                *v = rng.random_range(-1.0..1.0);
            }
            let err = Vector6::from_fn(|_, _| rng.random_range(-0.5..0.5));
            let lambda = [1e-6, 1e-3, 1e-1][case % 3];
            for i in 0..n {
                p.lo[i] = rng.random_range(-0.3..=0.0);
                p.hi[i] = rng.random_range(0.0..=0.3);
            }
            p.rows.clear();
            p.rhs.clear();
            for _ in 0..rng.random_range(0..=3) {
                p.rows.extend((0..n).map(|_| rng.random_range(-1.0..1.0)));
                p.rhs.push(rng.random_range(0.0..0.1));
            }
            assert!(p.damped_step(&err, lambda));
            p.set_qp(&err, lambda);
            let before = p.step.clone();
            if !p.solve_guessed() {
                assert_eq!(p.step, before, "a failed guess leaves the step alone");
                fallbacks += 1;
                continue;
            }
            guessed += 1;
            let x: Vec<f64> = p.step.iter().copied().collect();
            let m = p.qp.b.len();
            assert!(
                (0..m).all(|i| p.satisfies(i, &x)),
                "case {case}: infeasible"
            );
            let mut best = f64::INFINITY;
            for mask in 0u32..(1 << m) {
                let active: Vec<usize> = (0..m).filter(|i| mask >> i & 1 == 1).collect();
                if active.len() > n {
                    continue;
                }
                if let Some(sol) = p.on_active_set(&active) {
                    let y = &sol.as_slice()[..n];
                    if (0..m).all(|i| p.satisfies(i, y)) {
                        best = best.min(objective(&p, y));
                    }
                }
            }
            let f = objective(&p, &x);
            assert!(
                f <= best + 1e-9 * (1.0 + best.abs()),
                "case {case}: guessed objective {f} above the best {best}"
            );
        }
        assert!(guessed > 2500, "{guessed} guessed, {fallbacks} to clarabel");
    }

    #[test]
    fn moves_along_solutions_keep_the_goal_to_first_order_and_are_weighted_projections() {
        // A Panda at random configurations, goals of each kind it reaches
        // there: the projected move changes the goal's errors only to second
        // order, and what it removed is W-orthogonal to every move along the
        // solutions (so the whole projected way to a point ends nearest it).
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/robots/panda.urdf");
        let chain = Chain::from_urdf_file(path, "panda_link0", "panda_link8").unwrap();
        let mut p = Polisher::new(&chain);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let weights: Vec<f64> = (0..7).map(|_| rng.random_range(0.5..2.0)).collect();
        for case in 0..60 {
            let q = chain.random_config(&mut rng);
            let kind = [GoalKind::Pose, GoalKind::Position, GoalKind::Aim][case % 3];
            let goal = Goal::reached(&chain, &q, kind);
            let w = (case % 2 == 1).then_some(weights.as_slice());
            let raw: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut d = raw.clone();
            p.along_solutions(&chain, &goal, &q, w, &mut d);
            let mut e: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
            p.along_solutions(&chain, &goal, &q, w, &mut e);
            let error_after = |m: &[f64], t: f64| {
                let x: Vec<f64> = q.iter().zip(m).map(|(a, b)| a + t * b).collect();
                let (pe, oe) = goal.errors(&chain.fk(&x));
                pe + oe
            };
            let t = 1e-4;
            let (along, off) = (error_after(&d, t), error_after(&raw, t));
            assert!(along < 1e-3 * off, "case {case}: {along} along, {off} off");
            let wi = |i: usize| w.map_or(1.0, |w| w[i]);
            let inner: f64 = (0..7).map(|i| wi(i) * (raw[i] - d[i]) * e[i]).sum();
            assert!(
                inner.abs() < 1e-6,
                "case {case}: removed part not orthogonal: {inner}"
            );
        }
    }
}
