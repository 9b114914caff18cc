//! External wheel disturbances `d(t)`: none, the paper's, or any sum of sinusoids.

use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

/// One term `amplitude sin(frequency t + phase)` on one wheel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sinusoid {
    /// Wheel number, 1..=4 (the order of `J`, (12)).
    pub wheel: usize,
    /// Amplitude, N m.
    pub amplitude: f64,
    /// Angular frequency, rad/s.
    pub frequency: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
}

/// `d(t)`, the sum of its sinusoids per wheel (N m), with the sign of (15).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelDisturbance {
    /// The terms; empty means no disturbance.
    #[serde(default)]
    pub sinusoids: Vec<Sinusoid>,
}

impl WheelDisturbance {
    /// No disturbance (scenario A).
    pub fn none() -> Self {
        WheelDisturbance::default()
    }

    /// The paper's `d = [sin 5t, sin 4t, cos 5t, cos 4t]` N m (scenario B).
    pub fn paper() -> Self {
        let half_pi = core::f64::consts::FRAC_PI_2;
        let term = |wheel, frequency, phase| Sinusoid {
            wheel,
            amplitude: 1.0,
            frequency,
            phase,
        };
        WheelDisturbance {
            sinusoids: vec![
                term(1, 5.0, 0.0),
                term(2, 4.0, 0.0),
                term(3, 5.0, half_pi),
                term(4, 4.0, half_pi),
            ],
        }
    }

    /// `d(t)`.
    #[inline]
    pub fn value(&self, t: f64) -> Vector4<f64> {
        let mut d = Vector4::zeros();
        for s in &self.sinusoids {
            d[s.wheel - 1] += s.amplitude * libm::sin(s.frequency * t + s.phase);
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_disturbance() {
        let d = WheelDisturbance::paper();
        let t = 0.77;
        let v = d.value(t);
        let e = [
            (5.0 * t).sin(),
            (4.0 * t).sin(),
            (5.0 * t).cos(),
            (4.0 * t).cos(),
        ];
        for i in 0..4 {
            assert!((v[i] - e[i]).abs() < 1e-15);
        }
        assert_eq!(WheelDisturbance::none().value(3.0), Vector4::zeros());
    }
}
