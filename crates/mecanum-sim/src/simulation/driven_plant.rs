//! The plant and its wheel drives with a torque command held: what a
//! sampled-data loop integrates between two samples (zero-order hold).
//!
//! With `sat(tau_j)` held over `[t_j, t_{j+1})`, the state `[plant | drive
//! lag]` follows
//!
//! ```text
//! plant:  x_p' = f_p(t, x_p, tau_w),   tau_w = the lag state, or sat(tau_j) without a lag
//! drive:  T tau_w' = sat(tau_j) - tau_w                                  (only with a lag)
//! ```
//!
//! with the plant's `D(t)` and `d(t)` ([`crate::simulation::plant::PlantSignals`]). The
//! simulator's sampled-data runner and the C ABI's plant (`mecanum-ffi`)
//! integrate this one system by RK4 substeps.

use std::convert::Infallible;

use mecanum_control::integrate::OdeSystem;
use mecanum_control::kinematics::Heading;
use nalgebra::Vector4;

use crate::simulation::plant::{Plant, PlantSignals};
use crate::simulation::time_cache::TimeCache;
use mecanum_control::actuator::Actuator;

/// The plant and its drive with the torque command held.
pub struct DrivenPlant<'a> {
    plant: &'a Plant,
    actuator: Actuator,
    saturated: Vector4<f64>,
    signals: TimeCache<PlantSignals>,
}

impl<'a> DrivenPlant<'a> {
    /// `plant` driven through `actuator`, with zero torque held.
    pub fn new(plant: &'a Plant, actuator: Actuator) -> Self {
        DrivenPlant {
            plant,
            actuator,
            saturated: Vector4::zeros(),
            signals: TimeCache::default(),
        }
    }

    /// `D(t)` and `d(t)` at `t` (from the cache when the derivative was
    /// just taken there).
    #[inline]
    pub fn signals_at(&mut self, t: f64) -> PlantSignals {
        let plant = self.plant;
        self.signals.get(t, |t| plant.signals(t))
    }

    /// Holds the saturated command `sat(tau_j)` until the next call.
    pub fn hold(&mut self, saturated: Vector4<f64>) {
        self.saturated = saturated;
    }

    /// The command held.
    pub fn held(&self) -> &Vector4<f64> {
        &self.saturated
    }

    /// Length of the state `[plant | drive lag]`.
    pub fn dimension(&self) -> usize {
        self.plant.dimension() + self.actuator.dimension()
    }
}

impl OdeSystem for DrivenPlant<'_> {
    type Error = Infallible;

    #[inline]
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        let n = self.plant.dimension();
        let (xp, lag) = x.split_at(n);
        let (dxp, dlag) = dx.split_at_mut(n);
        let torque = self.actuator.wheel_torque(lag, &self.saturated);
        let plant = self.plant;
        let signals = self.signals.get(t, |t| plant.signals(t));
        plant.derivative_with(&signals, &Heading::new(xp[2]), xp, &torque, dxp);
        self.actuator.lag_derivative(lag, &self.saturated, dlag);
        Ok(())
    }
}
