//! What a control law reads in place of the raw measurements, the same for
//! every controller that offers it (the FXAFC family, STSMC): the pose of a
//! complementary filter ([`PoseFilter`]) and the observer's velocity
//! ([`LawVelocity`]). Its default reads the raw measurements, as the paper
//! does, and adds no state. docs/model.md §13 derives both.

use nalgebra::Vector3;

use crate::controller::Measurement;
use crate::error::LocatedParameterError;
use crate::real::Real;
use crate::{LawVelocity, PoseFilter};

/// The measurements a law reads: a controller's `pose_filter` table and its
/// `law_velocity` key, checked once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawInputs {
    pose_filter: Option<PoseFilter>,
    velocity: LawVelocity,
}

impl LawInputs {
    /// The raw measurements (the paper's): no filter, the measured velocity.
    pub const RAW: LawInputs = LawInputs {
        pose_filter: None,
        velocity: LawVelocity::Measured,
    };

    /// The inputs of a table; a bad filter bandwidth is refused at its key.
    pub fn new(
        pose_filter: Option<PoseFilter>,
        velocity: LawVelocity,
    ) -> Result<LawInputs, LocatedParameterError> {
        if let Some(f) = &pose_filter {
            f.validate()?;
        }
        Ok(LawInputs {
            pose_filter,
            velocity,
        })
    }

    /// How many states they add to the controller's (the filter's pose: 3).
    pub fn states(&self) -> usize {
        if self.pose_filter.is_some() { 3 } else { 0 }
    }

    /// What the law sees: the filter's pose (`filter`, its three states)
    /// in place of the measured pose if there is a filter, the observer's
    /// velocity estimate (`observer_velocity`) in place of the measured one
    /// if chosen; the measurement as it is otherwise.
    #[inline]
    pub fn seen<R: Real>(
        &self,
        filter: &[R],
        observer_velocity: &[R],
        measured: &Measurement<R>,
    ) -> Measurement<R> {
        let mut seen = match self.pose_filter {
            None => *measured,
            Some(_) => PoseFilter::measurement(filter, measured),
        };
        if self.velocity == LawVelocity::Observer {
            seen.velocity = Vector3::new(
                observer_velocity[0],
                observer_velocity[1],
                observer_velocity[2],
            );
        }
        seen
    }

    /// Their initial states into `filter` (nothing without a filter).
    pub fn initialize<R: Real>(&self, measured: &Measurement<R>, filter: &mut [R]) {
        if self.pose_filter.is_some() {
            PoseFilter::initialize(measured, filter);
        }
    }

    /// Their state derivative into `rates` (nothing without a filter);
    /// `observer_velocity` is the observer's `xhat`.
    #[inline]
    pub fn derivative<R: Real>(
        &self,
        filter: &[R],
        observer_velocity: &[R],
        measured: &Measurement<R>,
        rates: &mut [R],
    ) {
        if let Some(f) = &self.pose_filter {
            f.derivative(filter, observer_velocity, measured, rates);
        }
    }

    /// The name of their state `index` (0..3) for error messages.
    pub fn state_name(&self) -> &'static str {
        "qhat (pose filter, axis)"
    }
}
