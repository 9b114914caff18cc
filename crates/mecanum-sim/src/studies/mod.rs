//! **What is built on many runs.** Monte Carlo sweeps ([`sweep`]), gain
//! tuning over a sweep's samples ([`tune`], feature `tune`), FXAFC-G
//! ablations ([`ablation`]), the paper's claims and `metrics.json`
//! ([`claims`]), whether the prescribed funnel can be followed under the
//! torque limit ([`feasibility`]), whether any controller can keep it on a
//! sweep's draw ([`verdict`]), the theory behind `check` ([`theory`]),
//! where measurement noise goes ([`noise_gain`]), open-loop replay of a
//! torque log ([`replay`]) and the model's error against a robot's logged
//! poses ([`model_error`], feature `mcap`), the model fitted to a robot's
//! logs ([`identify`]) and the torques that excite it ([`excitation`]), and the fixtures of the benchmarks and tests,
//! read from the shipped scenarios ([`bench`](mod@bench)).
//!
//! It stands on [`crate::simulation`] and [`crate::files`].

pub mod ablation;
pub mod bench;
pub mod claims;
pub mod excitation;
pub mod feasibility;
pub mod identify;
#[cfg(feature = "mcap")]
pub mod model_error;
pub mod noise_gain;
pub mod replay;
pub mod sweep;
pub mod theory;
#[cfg(feature = "tune")]
pub mod tune;
pub mod verdict;
