//! Fixed-step integrators: classic RK4 and forward Euler, allocation-free.
//!
//! The state is a `&mut [f64]`; scratch buffers are owned by the integrator
//! and are any `AsMut<[f64]>` (a `[f64; N]` in no_std code, a `Vec<f64>` in
//! the simulator), so one implementation serves fixed and run-time sizes.
//! Time is never accumulated: step `k` is at `t_k = t0 + k h` ([`step_time`]).

use crate::real::Real;
use crate::wide_loops::{rk4_update, stage_point};

/// A system of ODEs `xdot = f(t, x)`.
pub trait OdeSystem<R: Real = f64> {
    /// What a derivative evaluation can fail with.
    type Error;
    /// Writes `f(t, x)` into `dxdt` (same length as `x`).
    fn derivative(&mut self, t: f64, x: &[R], dxdt: &mut [R]) -> Result<(), Self::Error>;
}

/// `t_k = t0 + k h`, the time of step `k` without accumulated rounding.
#[inline]
pub fn step_time(t0: f64, h: f64, k: u64) -> f64 {
    t0 + k as f64 * h
}

/// The classic fourth-order Runge-Kutta method with its scratch buffers.
///
/// ```
/// use mecanum_control::integrate::{OdeSystem, Rk4};
/// struct Decay;
/// impl OdeSystem for Decay {
///     type Error = ();
///     fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
///         dx[0] = -x[0];
///         Ok(())
///     }
/// }
/// let mut rk4 = Rk4::new([[0.0; 1]; 5]);
/// let mut x = [1.0];
/// for k in 0..100 {
///     rk4.step(&mut Decay, k as f64 * 0.01, 0.01, &mut x).unwrap();
/// }
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-10);
/// ```
#[derive(Clone, Debug)]
pub struct Rk4<S> {
    buffers: [S; 5],
}

impl<S: AsMut<[f64]>> Rk4<S> {
    /// Wraps five scratch buffers, each at least as long as the state.
    pub fn new(buffers: [S; 5]) -> Self {
        Rk4 { buffers }
    }

    /// The buffer that holds `k1 = f(t, x)`; fill it and call [`Rk4::step_given_k1`]
    /// to reuse a derivative already computed at the start of the step.
    pub fn k1_mut(&mut self, n: usize) -> &mut [f64] {
        &mut self.buffers[0].as_mut()[..n]
    }

    /// One RK4 step of size `h` from `(t, x)`, in place.
    pub fn step<O: OdeSystem>(
        &mut self,
        system: &mut O,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<(), O::Error> {
        let n = x.len();
        system.derivative(t, x, &mut self.buffers[0].as_mut()[..n])?;
        self.step_given_k1(system, t, h, x)
    }

    /// One RK4 step whose `k1` is already in [`Rk4::k1_mut`].
    pub fn step_given_k1<O: OdeSystem>(
        &mut self,
        system: &mut O,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<(), O::Error> {
        self.step_given_k1_to(system, t, h, t + h, x)
    }

    /// As [`Rk4::step_given_k1`], with the time of the last stage given:
    /// `t_end = t_{k+1} = (k + 1) h` from [`step_time`], so the last stage of
    /// one step and the first of the next are at the same `f64` time (a
    /// system can then reuse time-dependent inputs computed for it).
    pub fn step_given_k1_to<O: OdeSystem>(
        &mut self,
        system: &mut O,
        t: f64,
        h: f64,
        t_end: f64,
        x: &mut [f64],
    ) -> Result<(), O::Error> {
        let n = x.len();
        let [k1, k2, k3, k4, tmp] = &mut self.buffers;
        let (k1, k2, k3, k4, tmp) = (
            &mut k1.as_mut()[..n],
            &mut k2.as_mut()[..n],
            &mut k3.as_mut()[..n],
            &mut k4.as_mut()[..n],
            &mut tmp.as_mut()[..n],
        );
        let half = 0.5 * h;
        stage_point(tmp, x, half, k1);
        system.derivative(t + half, tmp, k2)?;
        stage_point(tmp, x, half, k2);
        system.derivative(t + half, tmp, k3)?;
        stage_point(tmp, x, h, k3);
        system.derivative(t_end, tmp, k4)?;
        rk4_update(x, h / 6.0, k1, k2, k3, k4);
        Ok(())
    }
}

/// Forward Euler, `x <- x + h f(t, x)`, with one scratch buffer.
#[derive(Clone, Debug)]
pub struct Euler<S> {
    derivative: S,
}

impl<S> Euler<S> {
    /// Wraps a scratch buffer at least as long as the state.
    pub fn new(buffer: S) -> Self {
        Euler { derivative: buffer }
    }

    /// One Euler step of size `h` from `(t, x)`, in place.
    pub fn step<R: Real, O: OdeSystem<R>>(
        &mut self,
        system: &mut O,
        t: f64,
        h: f64,
        x: &mut [R],
    ) -> Result<(), O::Error>
    where
        S: AsMut<[R]>,
    {
        let n = x.len();
        let dx = &mut self.derivative.as_mut()[..n];
        system.derivative(t, x, dx)?;
        let h = R::of(h);
        for i in 0..n {
            x[i] += h * dx[i];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator with a time-varying forcing: smooth, known solution.
    struct Oscillator;
    impl OdeSystem for Oscillator {
        type Error = ();
        fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = x[1];
            dx[1] = -4.0 * x[0];
            Ok(())
        }
    }

    fn rk4_error(h: f64) -> f64 {
        let mut rk4 = Rk4::new([[0.0; 2]; 5]);
        let mut x = [1.0, 0.0];
        let n = (2.0 / h).round() as u64;
        for k in 0..n {
            rk4.step(&mut Oscillator, step_time(0.0, h, k), h, &mut x)
                .unwrap();
        }
        let t = step_time(0.0, h, n);
        ((x[0] - libm::cos(2.0 * t)).powi(2) + (x[1] + 2.0 * libm::sin(2.0 * t)).powi(2)).sqrt()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let e1 = rk4_error(0.02);
        let e2 = rk4_error(0.01);
        let ratio = e1 / e2;
        assert!((12.0..=20.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn euler_is_first_order() {
        let run = |h: f64| {
            let mut e = Euler::new([0.0; 2]);
            let mut x = [1.0, 0.0];
            let n = (1.0 / h).round() as u64;
            for k in 0..n {
                e.step(&mut Oscillator, step_time(0.0, h, k), h, &mut x)
                    .unwrap();
            }
            (x[0] - libm::cos(2.0)).abs()
        };
        let ratio = run(1e-3) / run(5e-4);
        assert!((1.8..=2.2).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn step_time_does_not_accumulate() {
        let h = 1e-4;
        assert_eq!(step_time(0.0, h, 1_000_000), 100.0);
    }
}
