//! What the controller measures in sampled-data mode: the true pose and
//! velocity with seeded Gaussian noise, optional quantisation, an optional
//! delay of whole samples, and optionally a velocity estimated from pose
//! differences instead of measured.
//!
//! At sample `k` (period `Ts`) the sensor returns, in this order:
//!
//! ```text
//! q_k   = Q_q(q(t_k) + sigma_q .* n_k)            n_k ~ N(0, I3)
//! v_k   = Q_v(qdot(t_k) + sigma_v .* m_k)         m_k ~ N(0, I3)
//!       or (q_k - q_{k-1}) / Ts                   (velocity_from_pose; 0 at k = 0)
//! y_k   = (q_{k-d}, v_{k-d})                      (delay d samples; the first sample before that)
//! ```
//!
//! with `Q_r(x) = r round(x / r)` (no quantisation where `r = 0`). Six normal
//! numbers are drawn at every sample whatever the standard deviations, so
//! changing one channel's noise level does not change another channel's noise.
//! The stream is ChaCha8 seeded with `seed`: the same seed gives the same bits.

use mecanum_control::error::Num;
use std::collections::VecDeque;

use mecanum_control::Measurement;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The `[sensor]` table of a scenario (sampled-data mode only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSettings {
    /// Standard deviation of the pose noise `(x, y, theta)`, (m, m, rad).
    #[serde(default)]
    pub pose_noise: [f64; 3],
    /// Standard deviation of the velocity noise, (m/s, m/s, rad/s).
    #[serde(default)]
    pub velocity_noise: [f64; 3],
    /// Quantisation step of the pose, (m, m, rad); 0 = none.
    #[serde(default)]
    pub pose_resolution: [f64; 3],
    /// Quantisation step of the velocity; 0 = none.
    #[serde(default)]
    pub velocity_resolution: [f64; 3],
    /// Measurement delay in whole samples.
    #[serde(default)]
    pub delay_samples: u32,
    /// Estimate the velocity by differencing the measured pose instead of measuring it.
    #[serde(default)]
    pub velocity_from_pose: bool,
    /// Seed of the noise stream.
    #[serde(default)]
    pub seed: u64,
}

impl Default for SensorSettings {
    fn default() -> Self {
        SensorSettings {
            pose_noise: [0.0; 3],
            velocity_noise: [0.0; 3],
            pose_resolution: [0.0; 3],
            velocity_resolution: [0.0; 3],
            delay_samples: 0,
            velocity_from_pose: false,
            seed: 0,
        }
    }
}

impl SensorSettings {
    /// Checks the values; returns the offending key (inside `[sensor]`) and a message.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, values) in [
            ("pose_noise", self.pose_noise),
            ("velocity_noise", self.velocity_noise),
            ("pose_resolution", self.pose_resolution),
            ("velocity_resolution", self.velocity_resolution),
        ] {
            if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err((
                    key,
                    format!("entries must be finite and >= 0, got {}", Num(*v)),
                ));
            }
        }
        if self.delay_samples > MAX_DELAY_SAMPLES {
            return Err((
                "delay_samples",
                format!(
                    "at most {MAX_DELAY_SAMPLES} samples, got {}",
                    self.delay_samples
                ),
            ));
        }
        Ok(())
    }
}

/// The largest delay accepted, in samples.
pub const MAX_DELAY_SAMPLES: u32 = 100_000;

/// A running sensor: noise stream, previous pose and delay line.
#[derive(Clone, Debug)]
pub struct Sensor {
    settings: SensorSettings,
    period: f64,
    rng: ChaCha8Rng,
    previous_pose: Option<Vector3<f64>>,
    delay_line: VecDeque<Measurement>,
}

impl Sensor {
    /// A sensor sampled every `period` seconds.
    pub fn new(settings: SensorSettings, period: f64) -> Self {
        Sensor {
            settings,
            period,
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            previous_pose: None,
            delay_line: VecDeque::with_capacity(settings.delay_samples as usize + 1),
        }
    }

    /// The measurement the controller receives at this sample, given the truth.
    pub fn sample(&mut self, truth: &Measurement) -> Measurement {
        let s = &self.settings;
        let mut noise = [0.0; 6];
        for n in &mut noise {
            *n = StandardNormal.sample(&mut self.rng);
        }
        let pose = Vector3::from_fn(|i, _| {
            quantize(
                truth.pose[i] + s.pose_noise[i] * noise[i],
                s.pose_resolution[i],
            )
        });
        let velocity = if s.velocity_from_pose {
            match self.previous_pose {
                Some(previous) => (pose - previous) / self.period,
                None => Vector3::zeros(),
            }
        } else {
            Vector3::from_fn(|i, _| {
                quantize(
                    truth.velocity[i] + s.velocity_noise[i] * noise[3 + i],
                    s.velocity_resolution[i],
                )
            })
        };
        self.previous_pose = Some(pose);
        if self.delay_line.len() > s.delay_samples as usize {
            self.delay_line.pop_front();
        }
        self.delay_line.push_back(Measurement { pose, velocity });
        *self.delay_line.front().expect("just pushed")
    }
}

/// `r round(x / r)`, or `x` when `r = 0`.
#[inline]
pub fn quantize(x: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        resolution * (x / resolution).round()
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(k: usize) -> Measurement {
        let t = k as f64 * 1e-3;
        Measurement {
            pose: Vector3::new(t, 2.0 * t, 0.5 * t),
            velocity: Vector3::new(1.0, 2.0, 0.5),
        }
    }

    #[test]
    fn seeded_noise_is_reproducible_bit_for_bit() {
        let settings = SensorSettings {
            pose_noise: [1e-3, 1e-3, 2e-3],
            velocity_noise: [1e-2, 1e-2, 2e-2],
            seed: 42,
            ..SensorSettings::default()
        };
        let run = |seed: u64| {
            let mut s = Sensor::new(SensorSettings { seed, ..settings }, 1e-3);
            (0..500).map(|k| s.sample(&truth(k))).collect::<Vec<_>>()
        };
        let a = run(42);
        let b = run(42);
        assert!(a.iter().zip(&b).all(|(x, y)| {
            x.pose
                .iter()
                .zip(y.pose.iter())
                .all(|(p, q)| p.to_bits() == q.to_bits())
                && x.velocity
                    .iter()
                    .zip(y.velocity.iter())
                    .all(|(p, q)| p.to_bits() == q.to_bits())
        }));
        assert_ne!(a, run(43));
        // The sample standard deviation of the x noise is near 1e-3.
        let var = a
            .iter()
            .enumerate()
            .map(|(k, m)| (m.pose.x - truth(k).pose.x).powi(2))
            .sum::<f64>()
            / a.len() as f64;
        assert!((var.sqrt() / 1e-3 - 1.0).abs() < 0.15, "{}", var.sqrt());
    }

    #[test]
    fn delay_quantisation_and_differencing() {
        let mut s = Sensor::new(
            SensorSettings {
                delay_samples: 2,
                pose_resolution: [0.004, 0.0, 0.0],
                velocity_from_pose: true,
                ..SensorSettings::default()
            },
            1e-3,
        );
        let out: Vec<_> = (0..10).map(|k| s.sample(&truth(k))).collect();
        // Before two samples have passed, the first sample is repeated.
        assert_eq!(out[0], out[1]);
        assert_eq!(out[1], out[2]);
        // Afterwards, sample k returns what was measured at k - 2.
        assert!((out[5].pose.y - truth(3).pose.y).abs() < 1e-15);
        // x is quantised to 4 mm.
        assert!(
            out.iter()
                .all(|m| (m.pose.x / 0.004 - (m.pose.x / 0.004).round()).abs() < 1e-9)
        );
        // The differenced y velocity is exact for a ramp (2 m/s), 0 at the first sample.
        assert_eq!(out[0].velocity, Vector3::zeros());
        assert!(
            (out[6].velocity.y - 2.0).abs() < 1e-9,
            "{}",
            out[6].velocity.y
        );
    }
}
