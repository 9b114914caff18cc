//! Viscous wheel friction `D(t)`: constant or the paper's time-varying coefficients.

use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

/// Per-wheel viscous coefficients `D_i(t) = base_i + amplitude_i sin(frequency_i t + phase_i)`,
/// N m s/rad.
///
/// The paper (Section 4) uses `D(t) = diag(0.3, 0.4, 0.35, 0.45) +
/// diag(0.06 sin 0.2t, 0.08 cos 0.1t, 0.07 sin 0.15t, 0.09 cos 0.25t)`
/// ([`ViscousFriction::paper`]); a constant `D` has zero amplitudes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscousFriction {
    /// Mean coefficients, N m s/rad.
    pub base: [f64; 4],
    /// Amplitudes of the variation, N m s/rad.
    #[serde(default)]
    pub amplitude: [f64; 4],
    /// Angular frequencies of the variation, rad/s.
    #[serde(default)]
    pub frequency: [f64; 4],
    /// Phases, rad (pi/2 turns a sine into a cosine).
    #[serde(default)]
    pub phase: [f64; 4],
}

impl ViscousFriction {
    /// The paper's time-varying friction.
    pub fn paper() -> Self {
        let half_pi = core::f64::consts::FRAC_PI_2;
        ViscousFriction {
            base: [0.3, 0.4, 0.35, 0.45],
            amplitude: [0.06, 0.08, 0.07, 0.09],
            frequency: [0.2, 0.1, 0.15, 0.25],
            phase: [0.0, half_pi, 0.0, half_pi],
        }
    }

    /// A constant `D = diag(base)`.
    pub fn constant(base: [f64; 4]) -> Self {
        ViscousFriction {
            base,
            amplitude: [0.0; 4],
            frequency: [0.0; 4],
            phase: [0.0; 4],
        }
    }

    /// `diag(D(t))`.
    #[inline]
    pub fn coefficients(&self, t: f64) -> Vector4<f64> {
        Vector4::from_fn(|i, _| {
            if self.amplitude[i] == 0.0 {
                self.base[i]
            } else {
                self.base[i] + self.amplitude[i] * libm::sin(self.frequency[i] * t + self.phase[i])
            }
        })
    }

    /// The smallest value any coefficient can take, `min_i (base_i - |amplitude_i|)`.
    pub fn lower_bound(&self) -> f64 {
        (0..4)
            .map(|i| self.base[i] - self.amplitude[i].abs())
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_friction_matches_section_4() {
        let f = ViscousFriction::paper();
        for t in [0.0, 1.3, 17.0] {
            let d = f.coefficients(t);
            let expected = [
                0.3 + 0.06 * (0.2 * t).sin(),
                0.4 + 0.08 * (0.1 * t).cos(),
                0.35 + 0.07 * (0.15 * t).sin(),
                0.45 + 0.09 * (0.25 * t).cos(),
            ];
            for i in 0..4 {
                assert!((d[i] - expected[i]).abs() < 1e-15);
            }
        }
        assert!((f.lower_bound() - 0.24).abs() < 1e-15);
    }
}
