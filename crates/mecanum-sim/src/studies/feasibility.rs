//! Can the prescribed funnel be followed under the torque limit? A
//! sufficient condition, checked before any run (`mecanum check`;
//! docs/model.md §12).
//!
//! The witness: each axis catches up with the reference bang-coast-bang,
//! `e_i'' = -a_i sign(e_i + e_i' |e_i'| / (2 a_i))` with the error rate
//! capped at `v_c` (coasting at the cap), from the initial error and error
//! rate. For each of 25 accelerations `a_i` from 0.02 to 20, `v_c` is the
//! least cap (by bisection) that keeps the witness inside `0.9 eta_i(t)`;
//! of these the one with the best torque margin is the axis's witness (the
//! slowest catch-up is not the cheapest: friction grows with speed). The
//! robot then moves along `q = q_d + e`, heading included, and the wheel
//! torques of that motion follow from the design model (18) and the input
//! map (17) of the true robot (with `[mismatch]`):
//!
//! ```text
//! taubar = qddot - F(theta) qdot - dbar(theta, t),   tau = M J+ R(theta)^T taubar
//! ```
//!
//! If `|tau_k(t)| <` the limit at every time, a motion inside the prescribed
//! funnel exists that the drives can produce: the funnel *can* be followed.
//! The condition is sufficient, not necessary (the witness is one motion of
//! many), and it says nothing about whether a given controller finds such a
//! motion. It is evaluated along the witness's own heading: a bound over
//! every heading (`|A_k,xy| |a_xy| + ...`) was tried and is useless here,
//! since it declares even the reference alone infeasible for the paper's
//! robot (a margin of -1.6 N m against the paper's 12 N m).

use mecanum_control::{PrescribedPerformance, Reference};
use nalgebra::Vector3;

use crate::simulation::grip::{WheelGrip, least_for_motion, world_wheel_accelerations};
use crate::simulation::plant::Plant;
use crate::simulation::scenario::Scenario;

/// The share of the funnel the witness may use.
pub const WITNESS_SHARE: f64 = 0.9;

/// Step of the witness, s.
const WITNESS_STEP: f64 = 1e-3;

/// The most time steps a margin is evaluated at: a longer span is sampled
/// more coarsely, so `check` stays quick whatever the horizon.
const MAX_GRID_POINTS: f64 = 1e6;

/// The grid step for a span of `span` seconds.
fn grid_step(span: f64) -> f64 {
    (span / MAX_GRID_POINTS).max(WITNESS_STEP)
}

/// How long a witness is followed: to `t_end`, but no longer than a minute
/// after the funnel has reached its final width (to 0.1 % of `eta_inf`).
fn witness_horizon(funnel: &PrescribedPerformance, t_end: f64) -> f64 {
    let closed =
        ((funnel.eta0 - funnel.eta_inf) / (1e-3 * funnel.eta_inf)).ln() / funnel.decay_rate;
    t_end.min(closed.max(0.0) + 60.0)
}

/// A torque margin below this share of the limit is "tight".
pub const TIGHT_SHARE: f64 = 0.15;

/// The witness and its torque margin on one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisFeasibility {
    /// `a_i`: the witness's catch-up acceleration (m/s^2 or rad/s^2).
    pub authority: f64,
    /// `v_c`: the least cap on its error rate that keeps it inside
    /// `0.9 eta_i` at that acceleration (m/s or rad/s).
    pub speed_cap: f64,
    /// When the witness reaches the reference, s.
    pub caught_up_at: f64,
    /// `min_t min_k (limit - |tau_k|)` with this axis catching up and the
    /// other two on the reference, N m.
    pub torque_margin: f64,
    /// When that margin is smallest, s.
    pub tightest_at: f64,
}

/// The feasibility of a scenario's prescribed funnel under its torque limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feasibility {
    /// Per axis `x, y, theta`.
    pub axes: [AxisFeasibility; 3],
    /// The margin with all three axes catching up together, N m: the
    /// sufficient condition holds if it is positive.
    pub torque_margin: f64,
    /// When that margin is smallest, s.
    pub tightest_at: f64,
    /// The wheel (1-4) with that margin.
    pub tightest_wheel: usize,
    /// The margin of following the reference alone (zero error), N m.
    pub reference_margin: f64,
    /// The torque limit, N m.
    pub torque_limit: f64,
    /// What the witness's motion asks of the floor (all three axes catching
    /// up, then the reference), with the torque pattern that asks least of
    /// it: its peak traction ratio `|F_i| / (mu N_i)` and that pattern's
    /// torque margin.
    pub grip: GripDemand,
    /// The same of following the reference alone.
    pub reference_grip: GripDemand,
    /// The floor's friction coefficient `mu` it was measured against.
    pub floor_friction: f64,
}

impl Feasibility {
    /// True if the sufficient condition holds: the witness needs less
    /// torque than the limit at every time.
    pub fn holds(&self) -> bool {
        self.torque_margin > 0.0
    }

    /// True if, besides, the floor can carry the witness's motion: with the
    /// torque pattern that asks least of the floor, the motion asks less
    /// than the floor's friction gives and the drives' limit at every time.
    pub fn holds_with_grip(&self) -> bool {
        self.holds() && self.grip.holds()
    }

    /// True if the margin of `axis` is below [`TIGHT_SHARE`] of the limit.
    pub fn is_tight(&self, axis: usize) -> bool {
        self.axes[axis].torque_margin < TIGHT_SHARE * self.torque_limit
    }
}

/// A torque margin, N m, with when it is smallest (s) and at which wheel (0-3).
type Margin = (f64, f64, usize);

/// The condition cannot be evaluated: on this axis no witness of the family
/// tried (25 accelerations from 0.02 to 20, speed caps up to 1000) stays
/// inside the funnel, so nothing is shown either way (the funnel may still
/// be followable by another motion).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error(
    "not shown feasible: no catch-up of the witness family (accelerations 0.02 to 20, error rates up to 1000 per second) stays inside {:.0} % of the prescribed funnel on axis {}, so the sufficient condition says nothing here (the funnel may be too narrow or too fast for the initial error)",
    100.0 * WITNESS_SHARE,
    mecanum_control::error::AXIS_NAMES[*axis]
)]
pub struct NoWitness {
    /// The axis (0 = x, 1 = y, 2 = theta).
    pub axis: usize,
}

/// The wheel torques of a motion of the true robot: (17) of the design model (18).
struct MotionTorque {
    plant: Plant,
    /// Whether to evaluate the grip too (only where it is reported: the
    /// witness search compares torque margins alone).
    grip: bool,
}

/// What a motion asks at one time: the largest `|tau_k|` of the design
/// model's torques (17), its wheel (0-3), and, for the torque pattern that
/// asks least of the floor ([`least_for_motion`]), the largest traction
/// ratio and the largest `|tau_k|` of that pattern.
#[derive(Clone, Copy, Debug)]
struct Demand {
    torque: f64,
    wheel: usize,
    traction: f64,
    grip_torque: f64,
    design_traction: f64,
}

impl MotionTorque {
    /// What the motion with `pose`, `velocity` and `acceleration` at `t` asks.
    fn worst(
        &self,
        t: f64,
        pose: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
    ) -> Demand {
        let model = &self.plant.model;
        let theta = pose.z;
        let signals = self.plant.signals(t);
        let taubar = acceleration
            - model.drift(theta, &signals.friction, velocity)
            - model.design_disturbance(theta, &signals.disturbance);
        let tau = model.wheel_torques(theta, &taubar);
        let (torque, wheel) =
            (0..4)
                .map(|k| (tau[k].abs(), k))
                .fold(
                    (f64::NEG_INFINITY, 0),
                    |best, x| if x.0 > best.0 { x } else { best },
                );
        if !self.grip {
            return Demand {
                torque,
                wheel,
                traction: 0.0,
                grip_torque: 0.0,
                design_traction: 0.0,
            };
        }
        let (f, grip) = least_for_motion(&self.plant, theta, acceleration);
        let w = model.kinematics.wheel_speeds_from_world(theta, velocity);
        let wdot = world_wheel_accelerations(&model.kinematics, theta, velocity, acceleration);
        let design = WheelGrip::of_wheels(&self.plant, &signals, &w, &wdot, &tau);
        let p = &model.parameters;
        let grip_pattern =
            f * p.wheel_radius + wdot * p.wheel_inertia + signals.friction.component_mul(&w)
                - signals.disturbance;
        Demand {
            torque,
            wheel,
            traction: grip.peak_traction_ratio(),
            grip_torque: grip_pattern.amax(),
            design_traction: design.peak_traction_ratio(),
        }
    }
}

/// The grip of a motion over a span: the largest traction ratio of the
/// pattern that asks least of the floor, and that pattern's smallest
/// torque margin, N m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripDemand {
    /// `max_t max_i |F_i| / (mu N_i)`.
    pub peak_traction: f64,
    /// `min_t (limit - max_k |tau_k|)` of that pattern.
    pub torque_margin: f64,
    /// The peak traction ratio of the design model's own torques (17) on
    /// wheels that roll: what a controller's command asks of the floor.
    pub design_peak_traction: f64,
}

impl GripDemand {
    const NONE: GripDemand = GripDemand {
        peak_traction: 0.0,
        torque_margin: f64::INFINITY,
        design_peak_traction: 0.0,
    };

    fn add(&mut self, demand: &Demand, limit: f64) {
        self.peak_traction = self.peak_traction.max(demand.traction);
        self.torque_margin = self.torque_margin.min(limit - demand.grip_torque);
        self.design_peak_traction = self.design_peak_traction.max(demand.design_traction);
    }

    fn worse(self, other: GripDemand) -> GripDemand {
        GripDemand {
            peak_traction: self.peak_traction.max(other.peak_traction),
            torque_margin: self.torque_margin.min(other.torque_margin),
            design_peak_traction: self.design_peak_traction.max(other.design_peak_traction),
        }
    }

    /// True if the floor can carry the motion with torques the drives give.
    pub fn holds(&self) -> bool {
        self.peak_traction < 1.0 && self.torque_margin > 0.0
    }
}

/// One axis's catch-up: bang-coast-bang with acceleration `a` and the
/// error rate capped at `v_c`.
#[derive(Clone, Copy, Debug)]
struct Witness {
    authority: f64,
    speed_cap: f64,
    error: f64,
    rate: f64,
    caught_up_at: Option<f64>,
}

impl Witness {
    fn new(authority: f64, speed_cap: f64, error: f64, rate: f64) -> Self {
        Witness {
            authority,
            speed_cap,
            error,
            rate,
            caught_up_at: None,
        }
    }

    /// The acceleration it applies now: `a` towards the reference, nothing
    /// while coasting at the cap, and, once braking at `a` just suffices,
    /// exactly the deceleration `e'^2 / (2 |e|)` that stops it on the
    /// reference (the discrete switching would otherwise overshoot).
    fn acceleration(&self) -> f64 {
        if self.caught_up_at.is_some() {
            return 0.0;
        }
        let (a, e, v) = (self.authority, self.error, self.rate);
        if e * v < 0.0 {
            let stop = v * v / (2.0 * e.abs());
            if stop >= a {
                return -v.signum() * stop;
            }
            if v.abs() >= self.speed_cap {
                return 0.0;
            }
            return -a * e.signum();
        }
        if e != 0.0 {
            -a * e.signum()
        } else {
            -a * v.signum()
        }
    }

    /// Advances by `h` at constant acceleration (exact, the rate clipped at
    /// the cap); `t` is the time after the step.
    fn step(&mut self, h: f64, t: f64) {
        if self.caught_up_at.is_some() {
            return;
        }
        let u = self.acceleration();
        let (e, v) = (self.error, self.rate);
        // Braking that ends within this step ends on the reference.
        if e * v < 0.0 && u * v < 0.0 && 2.0 * e.abs() <= v.abs() * h {
            self.error = 0.0;
            self.rate = 0.0;
            self.caught_up_at = Some(t);
            return;
        }
        self.error += v * h + 0.5 * u * h * h;
        let rate = v + u * h;
        self.rate = if u * rate > 0.0 {
            rate.clamp(-self.speed_cap, self.speed_cap)
        } else {
            rate
        };
        if self.error == 0.0 && self.rate == 0.0 {
            self.caught_up_at = Some(t);
        }
    }

    /// True if it stays inside `WITNESS_SHARE eta(t)` until it reaches the
    /// reference (or the funnel's end); it is left where it stopped.
    fn stays_inside(mut self, funnel: &WitnessFunnel) -> bool {
        for (k, bound) in (1u64..).zip(&funnel.bounds) {
            let t = k as f64 * WITNESS_STEP;
            self.step(WITNESS_STEP, t);
            if self.error.abs() >= *bound {
                return false;
            }
            if self.caught_up_at.is_some() {
                return true;
            }
        }
        true
    }

    /// When it reaches the reference (`t_end` if not by then).
    fn arrival(mut self, t_end: f64) -> f64 {
        let steps = (t_end / WITNESS_STEP).ceil() as u64;
        for k in 1..=steps {
            self.step(WITNESS_STEP, k as f64 * WITNESS_STEP);
            if let Some(t) = self.caught_up_at {
                return t;
            }
        }
        t_end
    }
}

/// `WITNESS_SHARE eta(k h)` at the witness's steps `k = 1, 2, ...` to
/// `t_end`: computed once, since every witness tried (thousands per axis
/// in the speed caps' bisections) reads the same funnel.
struct WitnessFunnel {
    bounds: Vec<f64>,
}

impl WitnessFunnel {
    fn new(funnel: &PrescribedPerformance, t_end: f64) -> Self {
        let steps = (t_end / WITNESS_STEP).ceil() as u64;
        WitnessFunnel {
            bounds: (1..=steps)
                .map(|k| WITNESS_SHARE * funnel.bound(k as f64 * WITNESS_STEP).0)
                .collect(),
        }
    }
}

/// The accelerations tried for a witness, m/s^2 or rad/s^2.
fn authorities() -> impl Iterator<Item = f64> {
    (0..25).map(|k| 0.02 * 10f64.powf(k as f64 / 8.0))
}

/// The least speed cap with which the catch-up at `authority` stays inside
/// the funnel (bisection on a log scale), if any does.
fn least_speed_cap(authority: f64, e0: f64, r0: f64, funnel: &WitnessFunnel) -> Option<f64> {
    let inside = |cap: f64| Witness::new(authority, cap, e0, r0).stays_inside(funnel);
    let (mut low, mut high) = (1e-4f64, 1e3f64);
    if !inside(high) {
        return None;
    }
    if inside(low) {
        return Some(low);
    }
    for _ in 0..40 {
        let mid = (low * high).sqrt();
        if inside(mid) {
            high = mid;
        } else {
            low = mid;
        }
    }
    Some(high)
}

/// The torque margin over `[0, until]` of the motion `q_d + e` where the
/// axes in `correcting` follow their witnesses and the others the
/// reference, `(margin, time, wheel)`, and its grip.
fn margin_of(
    scenario: &Scenario,
    torque: &MotionTorque,
    witnesses: &[Witness; 3],
    correcting: [bool; 3],
    until: f64,
) -> (Margin, GripDemand) {
    let limit = scenario.actuator.torque_limit;
    let mut w = *witnesses;
    let h = grid_step(until);
    let steps = (until / h).ceil() as u64;
    let mut worst = ((f64::INFINITY, 0.0, 0), GripDemand::NONE);
    for k in 0..=steps {
        let t = (k as f64 * h).min(until);
        let r = scenario.reference.sample(t);
        let (mut pose, mut velocity, mut acceleration) = (r.pose, r.velocity, r.acceleration);
        for i in 0..3 {
            if correcting[i] {
                pose[i] += w[i].error;
                velocity[i] += w[i].rate;
                acceleration[i] += w[i].acceleration();
            }
        }
        let demand = torque.worst(t, &pose, &velocity, &acceleration);
        if limit - demand.torque < worst.0.0 {
            worst.0 = (limit - demand.torque, t, demand.wheel);
        }
        worst.1.add(&demand, limit);
        for wi in w.iter_mut() {
            wi.step(h, t + h);
        }
    }
    worst
}

/// `min_k (limit - |tau_k|)` of following the reference exactly over
/// `[from, to]`, N m: if it is negative, no controller can keep the error
/// near zero there, because the drives cannot produce the reference's own
/// motion (the torque of a motion within a few millimetres of the reference
/// is that of the reference, friction included).
pub fn reference_torque_margin(scenario: &Scenario, from: f64, to: f64) -> f64 {
    let torque = MotionTorque {
        plant: scenario.plant(),
        grip: false,
    };
    reference_margin(scenario, &torque, from, to).0.0
}

/// The torque margin of following the reference exactly over `[from, to]`,
/// `(margin, time, wheel)`, and its grip.
fn reference_margin(
    scenario: &Scenario,
    torque: &MotionTorque,
    from: f64,
    to: f64,
) -> (Margin, GripDemand) {
    let limit = scenario.actuator.torque_limit;
    let h = grid_step(to - from);
    let steps = ((to - from) / h).ceil().max(0.0) as u64;
    let mut worst = ((f64::INFINITY, from, 0), GripDemand::NONE);
    for k in 0..=steps {
        let t = (from + k as f64 * h).min(to);
        let r = scenario.reference.sample(t);
        let demand = torque.worst(t, &r.pose, &r.velocity, &r.acceleration);
        if limit - demand.torque < worst.0.0 {
            worst.0 = (limit - demand.torque, t, demand.wheel);
        }
        worst.1.add(&demand, limit);
    }
    worst
}

/// The sufficient condition for `scenario` with the prescribed `funnel` on
/// every axis, from the scenario's initial state, reference, robot (with
/// `[mismatch]`), friction, disturbance and torque limit; [`NoWitness`] where
/// no witness stays inside the funnel on some axis.
pub fn feasibility(
    scenario: &Scenario,
    funnel: &PrescribedPerformance,
) -> Result<Feasibility, NoWitness> {
    let torque = MotionTorque {
        plant: scenario.plant(),
        grip: true,
    };
    let search = MotionTorque {
        grip: false,
        plant: torque.plant.clone(),
    };
    let (pose, velocity) = scenario.initial_state();
    let r0 = scenario.reference.sample(0.0);
    let e0 = pose - r0.pose;
    let rate0 = velocity - r0.velocity;
    let t_end = scenario.simulation.t_end;
    let horizon = witness_horizon(funnel, t_end);
    let on_reference = [Witness::new(1.0, 1.0, 0.0, 0.0); 3];
    let witness_funnel = WitnessFunnel::new(funnel, horizon);
    // After the witnesses arrive the motion is the reference's: its margin
    // over the whole run is computed once.
    let (reference, reference_traction) = reference_margin(scenario, &torque, 0.0, t_end);
    let with_reference = |m: Margin| if reference.0 < m.0 { reference } else { m };
    // Per axis, the witness (acceleration, least speed cap) with the best
    // torque margin while the other two axes stay on the reference.
    let best: [Option<(Witness, Margin)>; 3] = std::array::from_fn(|i| {
        let mut only = [false; 3];
        only[i] = true;
        authorities()
            .filter_map(|a| {
                let cap = least_speed_cap(a, e0[i], rate0[i], &witness_funnel)?;
                let mut witnesses = on_reference;
                witnesses[i] = Witness::new(a, cap, e0[i], rate0[i]);
                let until = witnesses[i].arrival(horizon);
                let (margin, _) = margin_of(scenario, &search, &witnesses, only, until);
                Some((witnesses[i], with_reference(margin)))
            })
            .fold(None, |best: Option<(Witness, Margin)>, x| match best {
                Some(b) if b.1.0 >= x.1.0 => Some(b),
                _ => Some(x),
            })
    });
    let mut found = [(on_reference[0], (0.0, 0.0, 0)); 3];
    for (axis, b) in best.iter().enumerate() {
        found[axis] = b.ok_or(NoWitness { axis })?;
    }
    let best = found;
    let witnesses = [best[0].0, best[1].0, best[2].0];
    let axes = std::array::from_fn(|i| {
        let (w, (torque_margin, tightest_at, _)) = best[i];
        AxisFeasibility {
            authority: w.authority,
            speed_cap: w.speed_cap,
            caught_up_at: w.arrival(horizon),
            torque_margin,
            tightest_at,
        }
    });
    let until = witnesses
        .iter()
        .map(|w| w.arrival(horizon))
        .fold(0.0, f64::max);
    let (together, traction) = margin_of(scenario, &torque, &witnesses, [true; 3], until);
    let (torque_margin, tightest_at, wheel) = with_reference(together);
    let reference_margin = reference.0;
    Ok(Feasibility {
        axes,
        torque_margin,
        tightest_at,
        tightest_wheel: wheel + 1,
        reference_margin,
        torque_limit: scenario.actuator.torque_limit,
        grip: traction.worse(reference_traction),
        reference_grip: reference_traction,
        floor_friction: scenario.plant.floor_friction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_witness_catches_up_in_minimum_time() {
        // From e = -1 at rest with a = 2 and no cap: accelerate for
        // 1/sqrt(2) s, brake for as long: arrives at 2/sqrt(2) = 1.414 s.
        let arrival = Witness::new(2.0, 1e3, -1.0, 0.0).arrival(5.0);
        assert!((arrival - 2f64.sqrt()).abs() < 5e-3, "{arrival}");
        // Capped at 0.5 m/s: 0.25 s up, 1.75 s coasting, 0.25 s down: 2.25 s.
        let arrival = Witness::new(2.0, 0.5, -1.0, 0.0).arrival(5.0);
        assert!((arrival - 2.25).abs() < 5e-3, "{arrival}");
    }

    #[test]
    fn the_least_speed_cap_is_the_boundary_of_staying_inside() {
        let funnel = PrescribedPerformance::PAPER;
        let funnel = WitnessFunnel::new(&funnel, 100.0);
        let cap = least_speed_cap(1.0, -5.0, 0.0, &funnel).unwrap();
        assert!(Witness::new(1.0, cap, -5.0, 0.0).stays_inside(&funnel));
        assert!(!Witness::new(1.0, 0.95 * cap, -5.0, 0.0).stays_inside(&funnel));
        // Too little acceleration cannot catch up at any speed.
        assert_eq!(least_speed_cap(1e-3, -5.0, 0.0, &funnel), None);
    }

    /// Regression (reliability round 3, case 1): a funnel no witness can
    /// stay inside was an assertion failure in `check` and `compare`.
    #[test]
    fn a_funnel_without_a_witness_is_not_shown_feasible_instead_of_a_panic() {
        let base = crate::studies::bench::shipped("beyond/rigid-body-nominal.toml");
        for (key, value) in [
            ("controllers.fxafc-g.funnel.decay_rate", "10.0"),
            ("controllers.fxafc-g.funnel.decay_rate", "1e300"),
            ("controllers.fxafc-g.funnel.decay_rate", "5e3"),
            ("initial.pose", "[50.0, 0.0, 0.0]"),
            ("initial.pose", "[0.0, -80.0, 0.0]"),
        ] {
            let mut s = base.clone();
            if key == "initial.pose" {
                // The funnel must still contain the initial error.
                for id in s.controller_ids() {
                    let spec = s.controllers.get_mut(id).unwrap();
                    if let Some(p) = spec.parameters_mut::<mecanum_control::FxafcParameters>() {
                        if let Some(f) = p.funnel.as_mut() {
                            f.eta0 = 100.0;
                        }
                    }
                }
            }
            let s = s
                .with_overrides([(
                    key,
                    crate::simulation::scenario::parse_value(value).unwrap(),
                )])
                .unwrap();
            let outcome = feasibility(&s, &s.scoring_funnel());
            if let Err(e) = outcome {
                assert!(e.to_string().starts_with("not shown feasible"), "{e}");
            }
        }
        let mut s = base.clone();
        s.controllers
            .get_mut(crate::simulation::controllers::ControllerId::FxafcG)
            .and_then(|c| c.parameters_mut::<mecanum_control::FxafcParameters>())
            .and_then(|p| p.funnel.as_mut())
            .unwrap()
            .decay_rate = 10.0;
        assert_eq!(
            feasibility(&s, &s.scoring_funnel()),
            Err(NoWitness { axis: 0 })
        );
    }
}
