//! Polish (sequential QP with clarabel): convergence, joint limits, contacts,
//! warm starts, closed form against QP, goal kinds.

mod common;

use edmik::collision::{Body, Contact};
use edmik::nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, Point3, Unit, Vector3};
use edmik::polish::{ContactSource, PolishSettings, Polisher, QpMode};
use edmik::{Chain, Goal};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The project's URDF robots (`scenes/robots/`).
fn urdf_robots() -> Vec<(&'static str, Chain)> {
    vec![
        ("ur10", common::ur10()),
        ("panda", common::panda()),
        ("iiwa14", common::iiwa14()),
    ]
}

/// Every URDF robot plus built-in chains with some limits.
fn all_robots() -> Vec<(String, Chain)> {
    let mut out: Vec<(String, Chain)> = urdf_robots()
        .into_iter()
        .map(|(n, c)| (n.to_string(), c))
        .collect();
    let mut planar = Chain::planar(6);
    planar.set_symmetric_limits(&[2.5; 6]);
    out.push(("planar-6".into(), planar));
    out
}

fn perturbed(q: &[f64], noise: f64, rng: &mut impl Rng) -> Vec<f64> {
    q.iter()
        .map(|&t| t + rng.random_range(-noise..=noise))
        .collect()
}

/// A configuration in the middle part of every joint range (`frac` of it).
fn inner_config(chain: &Chain, frac: f64, rng: &mut impl Rng) -> Vec<f64> {
    chain
        .joints
        .iter()
        .map(|j| match j.limits {
            Some(l) => {
                let h = 0.5 * frac * l.width();
                rng.random_range(l.mid() - h..=l.mid() + h)
            }
            None => rng.random_range(-3.0..3.0),
        })
        .collect()
}

/// Smallest singular value of the tip Jacobian at `q`.
fn smallest_singular_value(chain: &Chain, q: &[f64]) -> f64 {
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    chain.body_frames(q, &mut frames);
    let mut jac = Matrix6xX::zeros(chain.dof());
    chain.tip_jacobian_into(&frames, &mut jac);
    let j = DMatrix::from_iterator(6, chain.dof(), jac.iter().copied());
    j.singular_values().min()
}

#[test]
fn converges_from_perturbed_solutions() {
    let settings = PolishSettings::default();
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut polisher = Polisher::new(&chain);
        let (mut failures, mut steps, mut qp) = (0, 0, 0);
        let cases = 300;
        for _ in 0..cases {
            let target = chain.random_config(&mut rng);
            let goal = Goal::Pose(chain.fk(&target));
            let mut q = perturbed(&target, 0.05, &mut rng);
            let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
            assert!(chain.within_limits(&q, 0.0));
            let (p, o) = goal.errors(&chain.fk(&q));
            assert_eq!((p, o), (r.position_error, r.orientation_error));
            if !r.converged {
                // Only goals next to a singularity may converge this slowly.
                let sigma = smallest_singular_value(&chain, &target);
                eprintln!("{name}: not converged (σ_min {sigma:.1e} at the goal): {r:?}");
                assert!(sigma < 1e-2, "{name}: failed away from singularities");
                failures += 1;
            } else {
                assert!(p <= 1e-6 && o <= 1e-6);
            }
            steps += r.steps;
            qp += r.qp_solves;
        }
        eprintln!(
            "{name}: {failures}/{cases} failed, {:.2} steps, {:.2} QP solves per case",
            steps as f64 / cases as f64,
            qp as f64 / cases as f64
        );
        assert!(failures * 100 <= cases, "{name}: {failures}/{cases} failed");
    }
}

#[test]
fn robust_from_farther_away() {
    // A few cm / 0.1 rad off: the adaptive damping and trust region must cope.
    let settings = PolishSettings {
        max_steps: 30,
        ..PolishSettings::default()
    };
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut polisher = Polisher::new(&chain);
        let mut failures = 0;
        for _ in 0..200 {
            let target = chain.random_config(&mut rng);
            let goal = Goal::Pose(chain.fk(&target));
            let mut q = perturbed(&target, 0.1, &mut rng);
            let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
            assert!(chain.within_limits(&q, 0.0));
            if !r.converged {
                failures += 1;
                eprintln!("{name}: not converged from 0.1 rad: {r:?}");
            }
        }
        assert!(failures <= 2, "{name}: {failures}/200 failed from 0.1 rad");
    }
}

#[test]
fn never_leaves_joint_limits() {
    let settings = PolishSettings::default();
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut polisher = Polisher::new(&chain);
        for case in 0..80 {
            // Goals from configurations up to 0.3 rad beyond the limits, starts
            // at, near or beyond them.
            let mut target = chain.random_config(&mut rng);
            let mut start = target.clone();
            for (i, j) in chain.joints.iter().enumerate() {
                let Some(l) = j.limits else { continue };
                match (case + i) % 4 {
                    0 => {
                        target[i] = l.upper + rng.random_range(0.0..0.3);
                        start[i] = l.upper;
                    }
                    1 => {
                        target[i] = l.lower - rng.random_range(0.0..0.3);
                        start[i] = l.lower - 0.05;
                    }
                    2 => start[i] = target[i] + rng.random_range(-0.05..0.05),
                    _ => start[i] = l.lower + rng.random_range(0.0..1e-3),
                }
            }
            let goal = Goal::Pose(chain.fk(&target));
            let mut q = start.clone();
            let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
            assert!(
                chain.within_limits(&q, 0.0),
                "{name}: left the limits: {q:?} ({r:?})"
            );
        }
    }
}

#[test]
fn panda_asymmetric_limits() {
    let chain = common::panda();
    // Joint 4 lives in [−3.07, −0.07] and joint 6 in [−0.02, 3.75].
    let l4 = chain.joints[3].limits.unwrap();
    let l6 = chain.joints[5].limits.unwrap();
    assert!(l4.upper < 0.0 && l6.lower < 0.0 && l6.upper > 3.0);
    let mut polisher = Polisher::new(&chain);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let settings = PolishSettings::default();
    let mut converged = 0;
    for _ in 0..100 {
        // A reachable goal with joints 4 and 6 close to their upper/lower limits.
        let mut target = chain.random_config(&mut rng);
        target[3] = l4.upper - rng.random_range(0.0..0.02);
        target[5] = l6.lower + rng.random_range(0.0..0.02);
        let goal = Goal::Pose(chain.fk(&target));
        // Symmetric-looking starts (0 for joint 4, 0 for joint 6) are outside.
        let mut q = perturbed(&target, 0.05, &mut rng);
        q[3] = 0.0;
        q[5] = -0.1;
        let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
        assert!(chain.within_limits(&q, 0.0), "{q:?}");
        converged += usize::from(r.converged);
    }
    eprintln!("panda near asymmetric limits: {converged}/100 converged");
    assert!(converged >= 90);
}

/// An analytic ball obstacle against capsules around the chain's segments
/// (joint origin to joint origin, the last one to the tip).
struct Ball {
    center: Point3<f64>,
    radius: f64,
    /// Radius of the capsule around each segment.
    link_radius: f64,
}

impl ContactSource for Ball {
    fn contacts(
        &self,
        chain: &Chain,
        frames: &[Isometry3<f64>],
        influence: f64,
        out: &mut Vec<Contact>,
    ) {
        out.clear();
        let n = chain.dof();
        for body in 1..=n {
            let a = Point3::from(frames[body].translation.vector);
            let b = if body < n {
                Point3::from(
                    (frames[body] * chain.joints[body].origin)
                        .translation
                        .vector,
                )
            } else {
                Point3::from(chain.tip_pose(frames).translation.vector)
            };
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((self.center - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let p = a + ab * t;
            let v = p - self.center;
            let distance = v.norm() - self.radius - self.link_radius;
            if distance < influence {
                out.push(Contact {
                    link: chain.links.iter().position(|l| l.body == body).unwrap(),
                    other: Body::Obstacle(0),
                    distance,
                    point: p,
                    normal: v / v.norm(),
                });
            }
        }
    }
}

impl Ball {
    fn clearance(&self, chain: &Chain, q: &[f64]) -> f64 {
        let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
        chain.body_frames(q, &mut frames);
        let mut out = Vec::new();
        self.contacts(chain, &frames, f64::INFINITY, &mut out);
        out.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min)
    }

    /// A point on a random segment of the chain at `q`.
    fn point_on_chain(chain: &Chain, q: &[f64], rng: &mut impl Rng) -> Point3<f64> {
        let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
        chain.body_frames(q, &mut frames);
        let n = chain.dof();
        let body = rng.random_range(n / 2..=n);
        let a = Point3::from(frames[body].translation.vector);
        let b = if body < n {
            Point3::from(
                (frames[body] * chain.joints[body].origin)
                    .translation
                    .vector,
            )
        } else {
            Point3::from(chain.tip_pose(&frames).translation.vector)
        };
        a + (b - a) * rng.random_range(0.2..0.8)
    }
}

#[test]
fn never_turns_free_into_colliding() {
    for margin in [0.0, 0.01] {
        let settings = PolishSettings {
            margin,
            ..PolishSettings::default()
        };
        for (name, chain) in all_robots() {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut polisher = Polisher::new(&chain);
            let (mut cases, mut qp) = (0, 0);
            while cases < 60 {
                // The goal configuration has the ball on one of its links; the
                // start is near it but clear.
                let start = chain.random_config(&mut rng);
                let target = perturbed(&start, 0.08, &mut rng);
                let ball = Ball {
                    center: Ball::point_on_chain(&chain, &target, &mut rng),
                    radius: 0.04,
                    link_radius: 0.03,
                };
                if ball.clearance(&chain, &start) < margin {
                    continue;
                }
                cases += 1;
                let goal = Goal::Pose(chain.fk(&target));
                let mut q = start.clone();
                let r = polisher.polish(&chain, &goal, &mut q, Some(&ball), &settings);
                let d = ball.clearance(&chain, &q);
                assert!(
                    d >= margin,
                    "{name}: clearance {d} < margin {margin} after polish ({r:?})"
                );
                assert!(chain.within_limits(&q, 0.0));
                qp += r.qp_solves + r.active_set_solves;
            }
            assert!(qp > 0, "{name}: contacts never reached the QP");
        }
    }
}

#[test]
fn converges_next_to_an_obstacle() {
    // The goal configuration clears the ball by 2 cm: polish gets there
    // through the linearised clearance constraints.
    let settings = PolishSettings::default();
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let mut polisher = Polisher::new(&chain);
        let (mut cases, mut converged, mut qp) = (0, 0, 0);
        while cases < 60 {
            let target = chain.random_config(&mut rng);
            let mut ball = Ball {
                center: Ball::point_on_chain(&chain, &target, &mut rng),
                radius: 0.04,
                link_radius: 0.03,
            };
            // Push the ball off until it clears the goal configuration by 2 cm.
            let dir = Unit::new_normalize(Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ));
            let mut k = 0;
            while ball.clearance(&chain, &target) < 0.02 && k < 1000 {
                ball.center += dir.into_inner() * 1e-3;
                k += 1;
            }
            let d = ball.clearance(&chain, &target);
            if !(0.02..0.025).contains(&d) {
                continue;
            }
            let start = perturbed(&target, 0.05, &mut rng);
            if ball.clearance(&chain, &start) < 0.0 {
                continue;
            }
            cases += 1;
            let goal = Goal::Pose(chain.fk(&target));
            let mut q = start.clone();
            let r = polisher.polish(&chain, &goal, &mut q, Some(&ball), &settings);
            assert!(ball.clearance(&chain, &q) >= 0.0);
            converged += usize::from(r.converged);
            qp += r.qp_solves;
        }
        eprintln!("{name}: {converged}/{cases} converged next to a ball, {qp} QP solves");
        assert!(converged >= 57, "{name}: {converged}/60");
    }
}

#[test]
fn warm_start_follows_a_moving_goal() {
    let settings = PolishSettings::default();
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut polisher = Polisher::new(&chain);
        let n = chain.dof();
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut jac = Matrix6xX::zeros(n);
        for _ in 0..10 {
            // The goal follows a straight line in joint space, scaled so the
            // tip moves about 1 cm or 0.05 rad per step (whichever is larger).
            let mut path = inner_config(&chain, 0.6, &mut rng);
            let dir = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
            let mut q = path.clone();
            for step in 0..30 {
                chain.body_frames(&path, &mut frames);
                chain.tip_jacobian_into(&frames, &mut jac);
                let twist = &jac * &dir;
                let lin = twist.fixed_rows::<3>(0).norm() / 0.01;
                let ang = twist.fixed_rows::<3>(3).norm() / 0.05;
                let scale = 1.0 / lin.max(ang);
                for (t, d) in path.iter_mut().zip(dir.iter()) {
                    *t += scale * d;
                }
                chain.clamp(&mut path);
                let goal = Goal::Pose(chain.fk(&path));
                let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
                assert!(r.converged, "{name}: step {step} did not converge: {r:?}");
                assert!(chain.within_limits(&q, 0.0));
            }
        }
    }
}

/// The goal's 6-D error and the damped least-squares step (JᵀJ + λI)⁻¹Jᵀe,
/// computed independently of the crate.
/// The step QP's linear model at `q`: the tip Jacobian and the pose error.
fn linear_model(chain: &Chain, goal: &Isometry3<f64>, q: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let n = chain.dof();
    let mut frames = vec![Isometry3::identity(); n + 1];
    chain.body_frames(q, &mut frames);
    let tip = chain.tip_pose(&frames);
    let mut jac = Matrix6xX::zeros(n);
    chain.tip_jacobian_into(&frames, &mut jac);
    let dp = goal.translation.vector - tip.translation.vector;
    let dr = (goal.rotation * tip.rotation.inverse()).scaled_axis();
    let e = DVector::from_iterator(6, dp.iter().chain(dr.iter()).copied());
    let j = DMatrix::from_iterator(6, n, jac.iter().copied());
    (j, e)
}

fn damped_step(chain: &Chain, goal: &Isometry3<f64>, q: &[f64], lambda: f64) -> DVector<f64> {
    let (j, e) = linear_model(chain, goal, q);
    let h = j.transpose() * &j + DMatrix::identity(chain.dof(), chain.dof()) * lambda;
    h.cholesky().unwrap().solve(&(j.transpose() * e))
}

/// The step QP's clearance rows at `q`, as polish writes them: `a·Δθ ≤ r`
/// with `a = −nᵀ J` (the witness point's linear Jacobian) and
/// `r = max(d − margin, 0)`, for every contact closer than `influence`.
fn contact_rows(
    chain: &Chain,
    src: &dyn ContactSource,
    q: &[f64],
    influence: f64,
    margin: f64,
) -> Vec<(Vec<f64>, f64)> {
    let n = chain.dof();
    let mut frames = vec![Isometry3::identity(); n + 1];
    chain.body_frames(q, &mut frames);
    let mut contacts = Vec::new();
    src.contacts(chain, &frames, influence, &mut contacts);
    let mut jac = Matrix6xX::zeros(n);
    contacts
        .iter()
        .filter(|c| chain.links[c.link].body != 0)
        .map(|c| {
            chain.jacobian_into(&frames, chain.links[c.link].body, &c.point, &mut jac);
            let a = (0..n)
                .map(|j| -c.normal.dot(&jac.fixed_view::<3, 1>(0, j)))
                .collect();
            (a, (c.distance - margin).max(0.0))
        })
        .collect()
}

/// Settings for one polish step: the default mode and clarabel every step.
fn one_step_settings() -> (PolishSettings, PolishSettings) {
    let one = PolishSettings {
        max_steps: 1,
        tolerance: 0.0,
        ..PolishSettings::default()
    };
    let always = PolishSettings {
        qp: QpMode::Always,
        ..one.clone()
    };
    (one, always)
}

#[test]
fn qp_agrees_with_closed_form_when_nothing_is_active() {
    let (one, always) = one_step_settings();
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut polisher = Polisher::new(&chain);
        let mut compared = 0;
        let mut worst: f64 = 0.0;
        while compared < 100 {
            let target = inner_config(&chain, 0.7, &mut rng);
            let pose = chain.fk(&target);
            let goal = Goal::Pose(pose);
            let start = perturbed(&target, 0.05, &mut rng);
            let step = damped_step(&chain, &pose, &start, one.damping);
            // Only cases where the closed-form step is strictly inside the
            // trust box and the limits.
            let inside = step
                .iter()
                .zip(&start)
                .zip(&chain.joints)
                .all(|((s, t), j)| {
                    s.abs() < one.trust_radius - 1e-6
                        && j.limits
                            .is_none_or(|l| l.contains(t + s, 0.0) && l.contains(*t, 0.0))
                });
            if !inside {
                continue;
            }
            compared += 1;
            let mut q_fast = start.clone();
            let r_fast = polisher.polish(&chain, &goal, &mut q_fast, None, &one);
            let mut q_qp = start.clone();
            let r_qp = polisher.polish(&chain, &goal, &mut q_qp, None, &always);
            assert_eq!((r_fast.steps, r_fast.qp_solves), (1, 0), "{name}");
            assert_eq!((r_qp.steps, r_qp.qp_solves), (1, 1), "{name}");
            for i in 0..chain.dof() {
                let closed = start[i] + step[i];
                assert!((q_fast[i] - closed).abs() < 1e-9, "{name}: fast path");
                worst = worst.max((q_qp[i] - closed).abs());
                assert!(
                    (q_qp[i] - closed).abs() < 1e-6,
                    "{name}: QP {} vs closed form {closed}",
                    q_qp[i]
                );
            }
        }
        eprintln!("{name}: QP vs closed form, worst |Δθ| difference {worst:.1e}");
    }
}

#[test]
fn a_guessed_active_set_is_the_qp_solution() {
    // One step from starts far off the goal, some next to a ball: the damped
    // step leaves the trust box or the limits, or crosses the ball, so the
    // step QP has active rows. Where `Auto` solves it on a guessed active
    // set, its step is feasible and no worse than clarabel's (`Always`);
    // they differ where the damping leaves directions almost free and
    // clarabel stops short (the planar chain's pose has three free rows).
    let (one, always) = one_step_settings();
    for (name, chain) in all_robots() {
        let n = chain.dof();
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        let mut polisher = Polisher::new(&chain);
        let (mut compared, mut with_contacts, mut agree, mut tries) = (0, 0, 0, 0);
        let mut contact_rows_active = 0;
        while compared < 60 && tries < 20_000 {
            tries += 1;
            let target = chain.random_config(&mut rng);
            let mut start = perturbed(&target, 0.3, &mut rng);
            chain.clamp(&mut start);
            let ball = Ball {
                center: Ball::point_on_chain(&chain, &target, &mut rng),
                radius: 0.04,
                link_radius: 0.03,
            };
            let d = ball.clearance(&chain, &start);
            let src = (0.0..one.influence)
                .contains(&d)
                .then_some(&ball as &dyn ContactSource);
            let pose = chain.fk(&target);
            let goal = Goal::Pose(pose);
            let mut q_guess = start.clone();
            let r = polisher.polish(&chain, &goal, &mut q_guess, src, &one);
            let mut q_qp = start.clone();
            let r_qp = polisher.polish(&chain, &goal, &mut q_qp, src, &always);
            // Both steps taken (a step that does not lower the error is not).
            if r.active_set_solves != 1 || q_guess == start || q_qp == start {
                continue;
            }
            assert_eq!(r.qp_solves, 0, "{name}");
            assert_eq!((r_qp.qp_solves, r_qp.active_set_solves), (1, 0), "{name}");
            compared += 1;
            with_contacts += usize::from(src.is_some());
            let (j, e) = linear_model(&chain, &pose, &start);
            let objective = |q: &[f64]| {
                let step = DVector::from_iterator(n, q.iter().zip(&start).map(|(a, b)| a - b));
                0.5 * (&j * &step - &e).norm_squared() + 0.5 * one.damping * step.norm_squared()
            };
            let (f_guess, f_qp) = (objective(&q_guess), objective(&q_qp));
            assert!(
                f_guess <= f_qp + 1e-9 * (1.0 + f_qp),
                "{name}: guessed step {f_guess} worse than clarabel's {f_qp}"
            );
            for (a, b) in q_guess.iter().zip(&start) {
                assert!((a - b).abs() <= one.trust_radius + 1e-12, "{name}");
            }
            // The linearised clearance rows at the start hold for the step.
            if let Some(src) = src {
                let step: Vec<f64> = q_guess.iter().zip(&start).map(|(a, b)| a - b).collect();
                for (lhs, rhs) in contact_rows(&chain, src, &start, one.influence, one.margin) {
                    let moved: f64 = lhs.iter().zip(&step).map(|(a, s)| a * s).sum();
                    assert!(
                        moved <= rhs + 1e-9 * (1.0 + rhs.abs()),
                        "{name}: contact row {moved} > {rhs}"
                    );
                    contact_rows_active += usize::from(moved >= rhs - 1e-9);
                }
            }
            let diff = q_guess
                .iter()
                .zip(&q_qp)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            agree += usize::from(diff < 1e-6);
        }
        eprintln!(
            "{name}: {compared} steps on a guessed active set ({with_contacts} next to the ball, \
             {contact_rows_active} contact rows active), {agree} within 1e-6 of clarabel's"
        );
        assert_eq!(compared, 60, "{name}: too few constrained steps");
        assert!(with_contacts > 0, "{name}: never next to the ball");
        assert!(
            contact_rows_active > 0,
            "{name}: no contact row was ever active"
        );
    }
}

#[test]
fn qp_mode_always_converges_too() {
    let settings = PolishSettings {
        qp: QpMode::Always,
        ..PolishSettings::default()
    };
    for (name, chain) in all_robots() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut polisher = Polisher::new(&chain);
        for _ in 0..50 {
            let target = chain.random_config(&mut rng);
            let goal = Goal::Pose(chain.fk(&target));
            let mut q = perturbed(&target, 0.05, &mut rng);
            let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
            assert!(r.converged, "{name}: {r:?}");
            assert_eq!(r.qp_solves, r.steps);
        }
    }
}

#[test]
fn position_goals() {
    let settings = PolishSettings::default();
    let mut chains = all_robots();
    chains.push(("spherical-3".into(), Chain::spherical(3)));
    for (name, chain) in chains {
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        let mut polisher = Polisher::new(&chain);
        for _ in 0..100 {
            let target = chain.random_config(&mut rng);
            let goal = Goal::Position(Point3::from(chain.fk(&target).translation.vector));
            let mut q = perturbed(&target, 0.05, &mut rng);
            let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
            assert!(r.converged, "{name}: {r:?}");
            assert_eq!(r.orientation_error, 0.0);
            assert!(chain.within_limits(&q, 0.0));
        }
    }
}

#[test]
fn aim_goals() {
    let settings = PolishSettings::default();
    let mut chains = vec![
        ("spherical-3".to_string(), Chain::spherical(3)),
        ("spherical-5".to_string(), Chain::spherical(5)),
    ];
    chains.extend(all_robots());
    for (name, chain) in chains {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut polisher = Polisher::new(&chain);
        let mut failures = 0;
        for _ in 0..100 {
            let target = chain.random_config(&mut rng);
            let tip = chain.fk(&target);
            let goal = Goal::Aim {
                position: Point3::from(tip.translation.vector),
                direction: Unit::new_normalize(tip.rotation * Vector3::z()),
            };
            let mut q = perturbed(&target, 0.05, &mut rng);
            let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
            let (p, o) = goal.errors(&chain.fk(&q));
            if r.converged {
                assert!(p <= 1e-6 && o <= 1e-6);
            } else {
                eprintln!("{name}: aim goal not converged: {r:?}");
                failures += 1;
            }
        }
        assert!(failures <= 1, "{name}: {failures}/100 aim goals failed");
    }
}

#[test]
fn already_converged_takes_no_step() {
    let chain = Chain::planar(4);
    let q0 = [0.1, 0.2, -0.3, 0.4];
    let goal = Goal::Pose(chain.fk(&q0));
    let mut q = q0;
    let r = Polisher::new(&chain).polish(&chain, &goal, &mut q, None, &PolishSettings::default());
    assert!(r.converged);
    assert_eq!((r.steps, r.qp_solves), (0, 0));
    assert_eq!(q, q0);
}

#[test]
fn stops_early_when_held_at_a_limit() {
    // Planar-3 with the middle joint limited to [0, 0.5]: a goal from the
    // middle joint at −1 cannot be reached; from a start at the limit the
    // error stops falling and polish gives up before its step budget.
    let mut chain = Chain::planar(3);
    chain.joints[1].limits = Some(edmik::robot::Limits {
        lower: 0.0,
        upper: 0.5,
    });
    let goal = Goal::Pose(chain.fk(&[0.3, -1.0, 0.4]));
    let settings = PolishSettings::default();
    let mut polisher = Polisher::new(&chain);
    let mut q = vec![0.3, 0.0, 0.4];
    let r = polisher.polish(&chain, &goal, &mut q, None, &settings);
    assert!(!r.converged, "{r:?}");
    assert!(chain.within_limits(&q, 0.0), "{q:?}");
    assert!(r.steps < settings.max_steps, "{r:?}");
    // Without the stagnation test it spends the whole budget.
    let never = PolishSettings {
        stall_steps: 0,
        ..PolishSettings::default()
    };
    let mut q = vec![0.3, 0.0, 0.4];
    let all = polisher.polish(&chain, &goal, &mut q, None, &never);
    assert!(!all.converged);
    assert!(all.steps > r.steps, "{all:?} vs {r:?}");
}

#[test]
fn a_probe_slides_along_a_limit_it_sits_at() {
    // Planar-3 with its first joint limited to [0, 0.5] and a position goal
    // (one joint to spare) reached with that joint at its limit. From a
    // start at the limit the damped step turns the first joint further;
    // without the QP (`QpMode::Never`, the solver's probes) that joint is
    // held at its limit while the others move, and the probe reaches the
    // goal. Shortening the whole step into the limit left no step at all:
    // the probe stopped after one step, 1.16 m from the goal.
    let mut chain = Chain::planar(3);
    chain.joints[0].limits = Some(edmik::robot::Limits {
        lower: 0.0,
        upper: 0.5,
    });
    let at = chain.fk(&[0.5, 0.9, -0.6]);
    let goal = Goal::Position(at.translation.vector.into());
    let probe = PolishSettings {
        qp: QpMode::Never,
        ..PolishSettings::default()
    };
    let mut polisher = Polisher::new(&chain);
    let mut q = vec![0.5, 0.0, 0.0];
    let r = polisher.polish(&chain, &goal, &mut q, None, &probe);
    assert!(r.converged, "{r:?} {q:?}");
    assert!(chain.within_limits(&q, 0.0), "{q:?}");
    assert!(goal.position_error(&chain.fk(&q)) <= 1e-6);
}
