//! Can any controller keep the prescribed funnel on this scenario at all?
//! A sweep gives every row its draw's verdict, so that a success rate can
//! be taken over the draws where the drives and the grip allow success:
//!
//! - **feasible**: `check`'s sufficient condition holds with the grip
//!   ([`crate::studies::feasibility`]): a motion inside the funnel exists
//!   that the drives (torque limit) and the floor (friction) can carry;
//! - **infeasible**: a necessary condition fails, so no controller can:
//!   the drives cannot hold the reference's own motion over the
//!   steady-state window (a negative reference torque margin), or they
//!   cannot move the robot fast enough to catch up with the reference
//!   inside the funnel ([`catch_up_bound`]);
//! - **unknown**: neither shown.
//!
//! The speed bound is the steady state of each wheel's own balance in (15),
//! `|tau_i| >= D_i |w_i| - |d_i|`: a wheel turning faster than
//!
//! ```text
//! wbar_i = (tau_max + max_t |d_i(t)|) / min_t D_i(t)
//! ```
//!
//! needs more than the limit to hold its speed. With `r w_i = s_i v_x +
//! v_y + l_i thetadot` (13) and the diagonal wheels sharing `s_i` with
//! opposite `l_i`, the body's translation `v` then satisfies
//! `|s v_x + v_y| <= r max(wbar_i)` over each diagonal pair, so
//!
//! ```text
//! |v| <= vbar = sqrt((A^2 + B^2) / 2),   A = r max(wbar_1, wbar_3),   B = r max(wbar_2, wbar_4)
//! ```
//!
//! and on each world axis `|e_i(t)| >= |e_i(0)| - integral_0^t (vbar +
//! |qdot_d,i|) ds`. Where that lower bound reaches the funnel `eta(t)`
//! the funnel cannot be kept. It takes the bound as holding from the
//! start (the robot may not start faster than `vbar`; if it does, the
//! condition is not applied) and ignores the time it takes to reach the
//! speed, so it claims infeasible only where even an instant start at the
//! steady-state top speed is too slow. The wheels' coupling through the
//! chassis's inertia can let one wheel run past `wbar_i` for a while, which
//! this bound leaves out; it is a condition of the steady state.

use std::collections::BTreeMap;
use std::sync::Mutex;

use mecanum_control::Reference;
use serde::{Deserialize, Serialize};

use crate::simulation::scenario::Scenario;
use crate::studies::feasibility::{feasibility, reference_torque_margin};

/// Step of the catch-up bound's integral, s.
const STEP: f64 = 1e-3;

/// Whether a draw lets any controller keep the prescribed funnel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// `check`'s sufficient condition holds, torque limit and grip included.
    Feasible,
    /// A necessary condition fails: no controller can keep the funnel.
    Infeasible,
    /// Neither shown.
    Unknown,
}

impl Verdict {
    /// `feasible`, `infeasible` or `unknown`.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Feasible => "feasible",
            Verdict::Infeasible => "infeasible",
            Verdict::Unknown => "unknown",
        }
    }
}

/// A draw's verdict and, for `infeasible`, the condition that failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Judgement {
    /// The verdict.
    pub verdict: Verdict,
    /// Why, for an infeasible draw.
    pub reason: Option<String>,
}

/// Verdicts already given in this process, by everything a verdict reads
/// ([`memo_key`]): the rows of one sweep draw (one per controller) and the
/// candidates of a tuning (which change gains, not the draw) share one.
static MEMO: Mutex<BTreeMap<String, Judgement>> = Mutex::new(BTreeMap::new());

/// The most verdicts [`MEMO`] keeps (it starts afresh past it).
const MEMO_SIZE: usize = 100_000;

/// What a verdict of `scenario` reads, as text: the true robot, its
/// friction, disturbance and floor, the start, the reference, the torque
/// limit, the scoring funnel, the horizon and the steady-state window;
/// not the controllers' gains.
fn memo_key(scenario: &Scenario, steady_state_from: f64) -> Option<String> {
    serde_json::to_string(&(
        scenario.plant_parameters(),
        &scenario.friction,
        &scenario.mismatch,
        &scenario.disturbance,
        scenario.plant.floor_friction,
        &scenario.initial,
        &scenario.reference,
        scenario.actuator.torque_limit,
        scenario.scoring_funnel(),
        scenario.simulation.t_end,
        steady_state_from,
    ))
    .ok()
}

/// [`judge`], given once per draw: a draw judged before in this process
/// (another controller's row, another tuning candidate) is not judged again.
pub fn judge_once(scenario: &Scenario, steady_state_from: f64) -> Judgement {
    let key = memo_key(scenario, steady_state_from);
    if let Some(key) = &key {
        let memo = MEMO.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(j) = memo.get(key) {
            return j.clone();
        }
    }
    let judged = judge(scenario, steady_state_from);
    if let Some(key) = key {
        let mut memo = MEMO.lock().unwrap_or_else(|e| e.into_inner());
        if memo.len() >= MEMO_SIZE {
            memo.clear();
        }
        memo.insert(key, judged.clone());
    }
    judged
}

/// The verdict of `scenario` with its scoring funnel, its steady-state
/// window from `steady_state_from`.
pub fn judge(scenario: &Scenario, steady_state_from: f64) -> Judgement {
    let funnel = scenario.scoring_funnel();
    if feasibility(scenario, &funnel).is_ok_and(|f| f.holds_with_grip()) {
        return Judgement {
            verdict: Verdict::Feasible,
            reason: None,
        };
    }
    let t_end = scenario.simulation.t_end;
    let margin = reference_torque_margin(scenario, steady_state_from.min(t_end), t_end);
    let reason = if margin < 0.0 {
        Some(format!(
            "the drives cannot produce the reference's own motion over the steady-state window (it needs {:.3} N m more than the limit)",
            -margin
        ))
    } else {
        catch_up_bound(scenario).err()
    };
    match reason {
        Some(reason) => Judgement {
            verdict: Verdict::Infeasible,
            reason: Some(reason),
        },
        None => Judgement {
            verdict: Verdict::Unknown,
            reason: None,
        },
    }
}

/// `vbar`, the steady-state bound on the robot's translational speed, m/s;
/// infinite where a wheel's friction can vanish.
pub fn speed_bound(scenario: &Scenario) -> f64 {
    let plant = scenario.plant();
    let p = &plant.model.parameters;
    let limit = scenario.actuator.torque_limit;
    let mut disturbance = [0.0f64; 4];
    for s in &plant.disturbance.sinusoids {
        if let Some(d) = disturbance.get_mut(s.wheel.wrapping_sub(1)) {
            *d += s.amplitude.abs();
        }
    }
    let wbar: [f64; 4] = std::array::from_fn(|i| {
        let least = plant.friction.base[i] - plant.friction.amplitude[i].abs();
        if least > 0.0 {
            (limit + disturbance[i]) / least
        } else {
            f64::INFINITY
        }
    });
    let r = p.wheel_radius;
    let a = r * wbar[0].max(wbar[2]);
    let b = r * wbar[1].max(wbar[3]);
    ((a * a + b * b) / 2.0).sqrt()
}

/// The catch-up condition: `Err` with what fails where no motion at most
/// [`speed_bound`] fast stays inside the funnel on `x` or `y`.
pub fn catch_up_bound(scenario: &Scenario) -> Result<(), String> {
    let vbar = speed_bound(scenario);
    let (pose, velocity) = scenario.initial_state();
    if !vbar.is_finite() || velocity.xy().norm() > vbar {
        return Ok(());
    }
    let funnel = scenario.scoring_funnel();
    let t_end = scenario.simulation.t_end;
    let r0 = scenario.reference.sample(0.0);
    let steps = (t_end / STEP).ceil() as u64;
    let axes = ["x", "y"];
    let initial = [(pose[0] - r0.pose[0]).abs(), (pose[1] - r0.pose[1]).abs()];
    let mut covered = [0.0f64; 2];
    let mut previous = [r0.velocity.x.abs(), r0.velocity.y.abs()];
    for k in 1..=steps {
        let t = (k as f64 * STEP).min(t_end);
        let r = scenario.reference.sample(t);
        let now = [r.velocity.x.abs(), r.velocity.y.abs()];
        let eta = funnel.bound(t).0;
        for i in 0..2 {
            // |qdot_d,i| at the larger end of the step: the distance covered
            // is not underestimated (the condition claims infeasible only
            // past what the robot could have covered).
            covered[i] += STEP * (vbar + previous[i].max(now[i]));
            let least = initial[i] - covered[i];
            if least >= eta {
                return Err(format!(
                    "the drives cannot move the robot fast enough: at most {vbar:.3} m/s against the friction (steady state), so the error on {} is still at least {least:.3} m at t = {t:.3} s, where the funnel is {eta:.3} m wide",
                    axes[i]
                ));
            }
        }
        previous = now;
        // The lower bound only falls and the funnel never passes below
        // eta_inf: once the bound is below eta_inf on both axes it cannot
        // reach the funnel again.
        if (0..2).all(|i| initial[i] - covered[i] < funnel.eta_inf) {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::scenario::parse_value;

    fn shipped(path: &str) -> Scenario {
        crate::studies::bench::shipped(path)
    }

    fn with(s: &Scenario, changes: &[(&str, &str)]) -> Scenario {
        s.with_overrides(changes.iter().map(|(k, v)| (*k, parse_value(v).unwrap())))
            .unwrap()
    }

    #[test]
    fn the_speed_bound_is_the_wheels_friction_balance() {
        let s = with(
            &shipped("paper-nominal.toml"),
            &[
                ("friction.base", "[0.5, 0.5, 0.5, 0.5]"),
                ("friction.amplitude", "[0.0, 0.0, 0.0, 0.0]"),
            ],
        );
        // wbar = 12 / 0.5 = 24 rad/s on every wheel: vbar = r wbar = 1.2 m/s.
        assert!((speed_bound(&s) - 0.05 * 24.0).abs() < 1e-12);
    }

    /// Eight times the friction cuts the top speed to 0.28 m/s, too slow for
    /// x's catch-up from 5 m before the paper's funnel closes: infeasible
    /// (the reference's own motion is then beyond the drives too); the
    /// paper's own friction is not shown infeasible.
    #[test]
    fn a_robot_too_slow_to_catch_up_is_infeasible() {
        let paper = shipped("paper-nominal.toml");
        assert_eq!(catch_up_bound(&paper), Ok(()));
        assert_ne!(judge(&paper, 20.0).verdict, Verdict::Infeasible);
        let slow = with(&paper, &[("mismatch.friction", "8.0")]);
        let reason = catch_up_bound(&slow).unwrap_err();
        assert!(
            reason.contains("fast enough") && reason.contains("on x"),
            "{reason}"
        );
        let judged = judge(&slow, 20.0);
        assert_eq!(judged.verdict, Verdict::Infeasible);
        assert!(judged.reason.unwrap().contains("cannot"));
    }

    #[test]
    fn a_gentle_funnel_with_room_is_feasible() {
        let s = with(
            &shipped("paper-nominal.toml"),
            &[
                ("actuator.torque_limit", "20.0"),
                ("controllers.fxafc-g.funnel.decay_rate", "0.5"),
            ],
        );
        assert_eq!(judge(&s, 20.0).verdict, Verdict::Feasible);
        // The paper's: not shown feasible (the torque limit), nor
        // infeasible.
        assert_eq!(
            judge(&shipped("paper-nominal.toml"), 20.0).verdict,
            Verdict::Unknown
        );
    }

    /// Tuning candidates differ in their gains, which no verdict reads: they
    /// share their draws' verdicts; a draw with other physics does not.
    #[test]
    fn the_memo_keys_on_the_physics_not_the_gains() {
        let paper = shipped("paper-nominal.toml");
        let key = |s: &Scenario| memo_key(s, 20.0).unwrap();
        let gains = with(&paper, &[("controllers.stsmc.gains.k1", "3.0")]);
        assert_eq!(key(&paper), key(&gains));
        for (k, v) in [
            ("mismatch.friction", "1.2"),
            ("plant.floor_friction", "0.5"),
            ("controllers.fxafc-g.funnel.decay_rate", "0.5"),
            ("actuator.torque_limit", "20.0"),
        ] {
            assert_ne!(key(&paper), key(&with(&paper, &[(k, v)])), "{k}");
        }
        assert_eq!(judge_once(&gains, 20.0), judge(&paper, 20.0));
    }

    #[test]
    fn a_floor_without_grip_takes_feasibility_away() {
        let s = with(
            &shipped("paper-nominal.toml"),
            &[
                ("actuator.torque_limit", "20.0"),
                ("controllers.fxafc-g.funnel.decay_rate", "0.5"),
                ("plant.floor_friction", "0.01"),
            ],
        );
        assert_ne!(judge(&s, 20.0).verdict, Verdict::Feasible);
    }
}
