//! `excite`: a torque sequence that excites every parameter `identify`
//! fits, within the torque limit and a floor area (docs/model.md §15).
//!
//! The four wheel-torque modes are orthogonal: the body's `x`, `y` and
//! turn (the columns of `J+`, up to scale) and the null-space mode
//! `[1, 1, -1, -1]`, which spins the wheels without moving the chassis and
//! is the only one that separates `I_M` from `m` and `Iz`. Each mode is a
//! multisine (Schroeder phases, a low crest factor) on its own frequencies,
//! interleaved so that no two modes share one, from `1/period` to
//! `4 harmonics / period`: the low ones excite the friction, the high ones
//! the inertias. The sequence repeats every `period` and has zero mean, so
//! the robot returns near its start. It is simulated on the base scenario's
//! model and the chassis modes are scaled down until the motion stays
//! within the area and the heading within its bound; the peak wheel torque
//! is at most `margin` of the limit.

use mecanum_control::RobotParameters;
use mecanum_control::nalgebra::Vector4;
use serde::Serialize;

use crate::simulation::friction::ViscousFriction;
use crate::studies::identify::equations::{ChassisModel, Smoothed};
use crate::studies::identify::prediction::predict;

/// The modes, unit length, in the order x, y, turn, null space.
pub const MODES: [[f64; 4]; 4] = [
    [-0.5, 0.5, -0.5, 0.5],
    [0.5, 0.5, 0.5, 0.5],
    [0.5, -0.5, -0.5, 0.5],
    [0.5, 0.5, -0.5, -0.5],
];

/// The modes' names.
pub const MODE_NAMES: [&str; 4] = ["x", "y", "turn", "null space"];

/// What an excitation must respect.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ExcitationSpec {
    /// Its length, s.
    pub duration: f64,
    /// Its sample rate, Hz.
    pub rate: f64,
    /// The period of the multisine, s.
    pub period: f64,
    /// Harmonics per mode.
    pub harmonics: usize,
    /// The side of the square floor area centred on the start, m.
    pub area: f64,
    /// The largest heading from the start, rad.
    pub max_heading: f64,
    /// The wheel torque limit, N m.
    pub torque_limit: f64,
    /// The share of the limit the peak wheel torque may reach.
    pub margin: f64,
}

impl ExcitationSpec {
    /// 60 s at 1 kHz, a 20 s period, 10 harmonics per mode, within 3 m and
    /// 1 rad, at 80 % of `torque_limit`.
    pub fn new(torque_limit: f64) -> Self {
        ExcitationSpec {
            duration: 60.0,
            rate: 1000.0,
            period: 20.0,
            harmonics: 10,
            area: 3.0,
            max_heading: 1.0,
            torque_limit,
            margin: 0.8,
        }
    }
}

/// One mode's part.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModeExcitation {
    /// Its name.
    pub mode: &'static str,
    /// Its wheel-torque pattern.
    pub pattern: [f64; 4],
    /// Its frequencies, Hz.
    pub frequencies: Vec<f64>,
    /// Its peak amplitude along the pattern, N m.
    pub amplitude: f64,
}

/// The excitation and its predicted motion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Excitation {
    /// What it respects.
    pub spec: ExcitationSpec,
    /// Its modes.
    pub modes: Vec<ModeExcitation>,
    /// Sample times, s.
    #[serde(skip)]
    pub times: Vec<f64>,
    /// Wheel torques at each sample (held to the next), N m.
    #[serde(skip)]
    pub torques: Vec<[f64; 4]>,
    /// The peak wheel torque, N m.
    pub peak_torque: f64,
    /// The predicted extent from the start on the base model: `|x|`, `|y|`
    /// (m) and `|theta|` (rad), at most.
    pub extent: [f64; 3],
    /// The predicted peak speed, m/s.
    pub peak_speed: f64,
}

/// A spec that cannot be met.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ExcitationError(pub String);

/// The excitation of `spec` for the base model.
pub fn excite(
    spec: &ExcitationSpec,
    robot: &RobotParameters,
    friction: &ViscousFriction,
    model: ChassisModel,
) -> Result<Excitation, ExcitationError> {
    let bad = |m: String| Err(ExcitationError(m));
    let positive = |v: f64| v.is_finite() && v > 0.0;
    for (name, v) in [
        ("--duration", spec.duration),
        ("--rate", spec.rate),
        ("--period", spec.period),
        ("--area", spec.area),
        ("--max-heading", spec.max_heading),
        ("torque limit", spec.torque_limit),
    ] {
        if !positive(v) {
            return bad(format!("{name} {v}: must be a finite number > 0"));
        }
    }
    if !(spec.margin > 0.0 && spec.margin <= 1.0) {
        return bad(format!("margin {}: give a share in (0, 1]", spec.margin));
    }
    if spec.duration < spec.period {
        return bad(format!(
            "--duration {} s is shorter than one period ({} s): every frequency needs a whole period",
            spec.duration, spec.period
        ));
    }
    let samples = (spec.duration * spec.rate).round() as usize + 1;
    if samples > 10_000_000 {
        return bad(format!(
            "--duration {} s at --rate {} Hz is {samples} samples; at most 1e7",
            spec.duration, spec.rate
        ));
    }
    let highest = 4.0 * spec.harmonics as f64 / spec.period;
    if highest > spec.rate / 10.0 {
        return bad(format!(
            "the highest frequency, {highest} Hz, is above a tenth of --rate {} Hz; lower the harmonics or raise the rate",
            spec.rate
        ));
    }
    let h = 1.0 / spec.rate;
    let times: Vec<f64> = (0..samples).map(|k| k as f64 * h).collect();
    // Each mode's multisine, peak 1.
    let k = spec.harmonics;
    let base_frequency = 1.0 / spec.period;
    let frequencies: Vec<Vec<f64>> = (0..4)
        .map(|m| {
            (0..k)
                .map(|j| base_frequency * (4 * j + m + 1) as f64)
                .collect()
        })
        .collect();
    let waves: Vec<Vec<f64>> = frequencies
        .iter()
        .map(|fs| {
            let raw: Vec<f64> = times
                .iter()
                .map(|&t| {
                    fs.iter()
                        .enumerate()
                        .map(|(j, f)| {
                            let phase = -core::f64::consts::PI * (j * (j + 1)) as f64 / k as f64;
                            libm::sin(core::f64::consts::TAU * f * t + phase)
                        })
                        .sum()
                })
                .collect();
            let peak = raw.iter().fold(0.0_f64, |a, v| a.max(v.abs())).max(1e-12);
            raw.into_iter().map(|v| v / peak).collect()
        })
        .collect();
    // Each mode's pattern has entries +-1/2: equal amplitudes a peak at most
    // 4 a / 2 on a wheel, held at `margin` of the limit.
    let mut full = 2.0 * spec.margin * spec.torque_limit / 4.0;
    // The modes rarely peak together: raise them until the peak wheel
    // torque is at the margin.
    let peak_at_full = (0..samples)
        .map(|s| {
            (0..4)
                .map(|w| {
                    (0..4)
                        .map(|m| full * waves[m][s] * MODES[m][w])
                        .sum::<f64>()
                        .abs()
                })
                .fold(0.0_f64, f64::max)
        })
        .fold(0.0_f64, f64::max);
    if peak_at_full > 0.0 {
        full *= spec.margin * spec.torque_limit / peak_at_full;
    }
    let mut scale = [1.0f64; 4];
    let mut result = None;
    for _ in 0..12 {
        let torques: Vec<[f64; 4]> = (0..samples)
            .map(|s| {
                let mut tau = [0.0; 4];
                for m in 0..4 {
                    for (w, t) in tau.iter_mut().enumerate() {
                        *t += full * scale[m] * waves[m][s] * MODES[m][w];
                    }
                }
                tau
            })
            .collect();
        let (extent, peak_speed) = simulate(&times, &torques, robot, friction, model);
        let half = spec.area / 2.0;
        let over = (extent[0].max(extent[1]) / half).max(1e-12);
        let turn_over = (extent[2] / spec.max_heading).max(1e-12);
        let fits = over <= 1.0 && turn_over <= 1.0;
        result = Some((torques, extent, peak_speed));
        if fits {
            break;
        }
        // Motion is nearly linear in the amplitude: scale to 90 % of the bound.
        if over > 1.0 {
            scale[0] *= 0.9 / over;
            scale[1] *= 0.9 / over;
        }
        if turn_over > 1.0 {
            scale[2] *= 0.9 / turn_over;
        }
    }
    let (torques, extent, peak_speed) = result.expect("one pass");
    if extent[0].max(extent[1]) > spec.area / 2.0 * 1.0001 || extent[2] > spec.max_heading * 1.0001
    {
        return bad(format!(
            "no excitation found within --area {} m and --max-heading {} rad: the model moves {:.2} m and turns {:.2} rad at the smallest amplitudes tried; give a larger area",
            spec.area,
            spec.max_heading,
            extent[0].max(extent[1]),
            extent[2]
        ));
    }
    let peak_torque = torques
        .iter()
        .flat_map(|t| t.iter())
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    Ok(Excitation {
        spec: *spec,
        modes: (0..4)
            .map(|m| ModeExcitation {
                mode: MODE_NAMES[m],
                pattern: MODES[m],
                frequencies: frequencies[m].clone(),
                amplitude: full * scale[m],
            })
            .collect(),
        times,
        torques,
        peak_torque,
        extent,
        peak_speed,
    })
}

/// The base model's motion under the torques from rest at the origin: its
/// extent and peak speed.
fn simulate(
    times: &[f64],
    torques: &[[f64; 4]],
    robot: &RobotParameters,
    friction: &ViscousFriction,
    model: ChassisModel,
) -> ([f64; 3], f64) {
    let zero = mecanum_control::nalgebra::Vector3::zeros();
    let smoothed = Smoothed {
        t: times.to_vec(),
        pose: vec![zero; times.len()],
        velocity: vec![zero; times.len()],
        acceleration: vec![zero; times.len()],
        torque: torques.iter().map(|t| Vector4::from(*t)).collect(),
        wheels: None,
    };
    let poses = predict(&smoothed, robot, friction, model, usize::MAX);
    let mut extent = [0.0f64; 3];
    let mut peak_speed = 0.0f64;
    for (i, q) in poses.iter().enumerate() {
        for a in 0..3 {
            extent[a] = extent[a].max(q[a].abs());
        }
        if i > 0 {
            let dt = times[i] - times[i - 1];
            peak_speed = peak_speed.max((q.xy() - poses[i - 1].xy()).norm() / dt);
        }
    }
    (extent, peak_speed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_modes_are_orthonormal_and_the_null_mode_moves_no_chassis() {
        for a in 0..4 {
            for b in 0..4 {
                let dot: f64 = (0..4).map(|w| MODES[a][w] * MODES[b][w]).sum();
                assert!((dot - if a == b { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        let k = mecanum_control::MecanumKinematics::new(&RobotParameters::default());
        let null = k.jacobian * Vector4::from(MODES[3]);
        assert!(null.norm() < 1e-12);
    }

    #[test]
    fn the_excitation_keeps_its_limits() {
        let spec = ExcitationSpec {
            duration: 20.0,
            ..ExcitationSpec::new(12.0)
        };
        let e = excite(
            &spec,
            &RobotParameters::default(),
            &ViscousFriction::paper(),
            ChassisModel::WheelSpace,
        )
        .unwrap();
        assert!(e.peak_torque <= 0.8 * 12.0 + 1e-9, "{}", e.peak_torque);
        assert!(
            e.extent[0] <= 1.5 && e.extent[1] <= 1.5 && e.extent[2] <= 1.0,
            "{:?}",
            e.extent
        );
        // Every mode is there, the null space at full amplitude.
        assert!(e.modes.iter().all(|m| m.amplitude > 0.5));
        assert!(e.modes[3].amplitude >= 4.8);
        assert!(e.peak_torque > 0.6 * 12.0, "{}", e.peak_torque);
        let short = ExcitationSpec {
            duration: 5.0,
            ..spec
        };
        assert!(
            excite(
                &short,
                &RobotParameters::default(),
                &ViscousFriction::paper(),
                ChassisModel::WheelSpace
            )
            .unwrap_err()
            .0
            .contains("shorter than one period")
        );
    }
}
