//! [`MecanumParameters`]: a controller's parameters as one plain C struct,
//! for builds without scenario files (firmware). The gains, the funnel and
//! the robot are the core's own types; the observers and the fuzzy sets
//! are the paper's (Table 1; FXESO for the FXAFC family, the linear ESO
//! with `beta = 20, 100` for STSMC; 3 sets per input, 81 rules).

use core::ffi::c_char;

use mecanum_control::actuator::{Actuator, SaturationMode};
use mecanum_control::observer::ObserverInput;
use mecanum_control::real::Precision;
use mecanum_control::{
    FxafcGains, FxafcParameters, Fxeso, LawVelocity, LinearEso, Observer, PrescribedPerformance,
    RobotParameters, StsmcGains, StsmcParameters,
};

use crate::MecanumStatus;
use crate::guard::guarded;

/// FXAFC-G: the paper's controller, with the prescribed-performance funnel.
pub const MECANUM_CONTROLLER_FXAFC_G: u32 = 0;
/// FXAFC: FXAFC-G without the funnel.
pub const MECANUM_CONTROLLER_FXAFC: u32 = 1;
/// STSMC: the observer-based super-twisting sliding-mode baseline.
pub const MECANUM_CONTROLLER_STSMC: u32 = 2;
/// FXAFC-GS: FXAFC-G that keeps a hard funnel under the torque limit (not in the paper).
pub const MECANUM_CONTROLLER_FXAFC_GS: u32 = 3;

/// The controllers' names, indexed by `MECANUM_CONTROLLER_*`: the names a
/// scenario file and the CLI use (the registry's order).
#[cfg(test)]
pub(crate) const CONTROLLER_NAMES: [&str; 4] = ["fxafc-g", "fxafc", "stsmc", "fxafc-gs"];
const CONTROLLER_NAMES_C: [&core::ffi::CStr; 4] = [c"fxafc-g", c"fxafc", c"stsmc", c"fxafc-gs"];

/// Each wheel saturated on its own, `sign(tau_i) min(|tau_i|, tau_max)` (the paper).
pub const MECANUM_SATURATION_PER_WHEEL: u32 = 0;
/// The four torques scaled together when one exceeds the limit (keeps the direction).
pub const MECANUM_SATURATION_DIRECTION_PRESERVING: u32 = 1;

/// The controller computes in `double` (the simulator's default).
pub const MECANUM_PRECISION_F64: u32 = 0;
/// The controller computes in `float`: its state, its law and the input
/// map (17) in single precision, the clock in `double`. The precision of
/// a Cortex-M4F's floating-point unit, where a `double` operation is a
/// library call (about 40 times slower); step it with
/// [`crate::mecanum_controller_step_f32`].
pub const MECANUM_PRECISION_F32: u32 = 1;

/// The parameters of one controller, for [`crate::mecanum_controller_init`]
/// and [`crate::mecanum_controller_new`]. Fill it with
/// [`mecanum_parameters_paper`] and change what differs.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MecanumParameters {
    /// Which controller: a `MECANUM_CONTROLLER_*` code.
    pub controller: u32,
    /// The robot the controller assumes (`[robot]` of a scenario).
    pub robot: RobotParameters,
    /// Per-wheel torque limit `tau_max` of the drives, N m (12 in the paper).
    pub torque_limit: f64,
    /// How the limit is applied: a `MECANUM_SATURATION_*` code.
    pub saturation: u32,
    /// What the controller computes in: a `MECANUM_PRECISION_*` code
    /// (default `MECANUM_PRECISION_F64`). It sets the handle's memory size
    /// and arithmetic, not its interface: both steps take either handle.
    pub precision: u32,
    /// The sample period `Ts` that [`crate::mecanum_controller_period`]
    /// reports, s (default 1e-3: 1 kHz). Each step advances the state by
    /// the `period` it is given, so this is advice for the caller's loop.
    pub sample_period: f64,
    /// FXAFC-G / FXAFC / FXAFC-GS gains (Table 1).
    pub fxafc_gains: FxafcGains,
    /// The funnel (8) of FXAFC-G and FXAFC-GS, the same on the three axes.
    pub funnel: PrescribedPerformance,
    /// STSMC gains (Table 1).
    pub stsmc_gains: StsmcGains,
    /// `D0`: the friction STSMC assumes per wheel, N m s/rad.
    pub stsmc_nominal_friction: [f64; 4],
}

impl MecanumParameters {
    /// The paper's parameters of controller `kind`, or `None` for an unknown code.
    pub fn paper(kind: u32) -> Option<Self> {
        let fxafc_gains = match kind {
            MECANUM_CONTROLLER_FXAFC => FxafcGains::PAPER_FXAFC,
            MECANUM_CONTROLLER_FXAFC_G | MECANUM_CONTROLLER_STSMC | MECANUM_CONTROLLER_FXAFC_GS => {
                FxafcGains::PAPER_FXAFC_G
            }
            _ => return None,
        };
        Some(MecanumParameters {
            controller: kind,
            robot: RobotParameters::default(),
            torque_limit: 12.0,
            saturation: MECANUM_SATURATION_PER_WHEEL,
            precision: MECANUM_PRECISION_F64,
            sample_period: 1e-3,
            fxafc_gains,
            funnel: PrescribedPerformance::PAPER,
            stsmc_gains: StsmcGains::PAPER,
            stsmc_nominal_friction: mecanum_control::stsmc::PAPER_NOMINAL_FRICTION,
        })
    }

    /// The drives' limit and saturation, or a message naming the bad field.
    pub(crate) fn actuator(&self) -> Result<Actuator, &'static str> {
        let saturation = match self.saturation {
            MECANUM_SATURATION_PER_WHEEL => SaturationMode::PerWheel,
            MECANUM_SATURATION_DIRECTION_PRESERVING => SaturationMode::DirectionPreserving,
            _ => return Err("saturation: not a MECANUM_SATURATION_* code"),
        };
        if !(self.torque_limit > 0.0 && self.torque_limit.is_finite()) {
            return Err("torque_limit: must be finite and > 0");
        }
        if !(self.sample_period > 0.0 && self.sample_period.is_finite()) {
            return Err("sample_period: must be finite and > 0");
        }
        Ok(Actuator {
            torque_limit: self.torque_limit,
            saturation,
            time_constant: 0.0,
            null_space_friction: None,
        })
    }

    /// The precision `precision` asks for, or a message naming the field.
    pub(crate) fn precision(&self) -> Result<Precision, &'static str> {
        match self.precision {
            MECANUM_PRECISION_F64 => Ok(Precision::F64),
            MECANUM_PRECISION_F32 => Ok(Precision::F32),
            _ => Err("precision: not a MECANUM_PRECISION_* code"),
        }
    }

    /// The core's table of FXAFC-G, FXAFC or FXAFC-GS (by `controller`:
    /// the funnel for FXAFC-G and FXAFC-GS, the saturation awareness's
    /// defaults for FXAFC-GS), checked when the controller is built.
    pub(crate) fn fxafc_table(&self) -> FxafcParameters {
        let has_funnel = self.controller != MECANUM_CONTROLLER_FXAFC;
        FxafcParameters {
            gains: self.fxafc_gains,
            funnel: has_funnel.then_some(self.funnel),
            observer: Observer::FixedTime(Fxeso::default()),
            observer_input: ObserverInput::Applied,
            fuzzy: None,
            pose_filter: None,
            law_velocity: LawVelocity::default(),
            precision: self.precision().unwrap_or_default(),
            saturation: (self.controller == MECANUM_CONTROLLER_FXAFC_GS).then(Default::default),
        }
    }

    /// The core's table of STSMC, checked when the controller is built.
    pub(crate) fn stsmc_table(&self) -> StsmcParameters {
        StsmcParameters {
            gains: self.stsmc_gains,
            nominal_friction: self.stsmc_nominal_friction,
            observer: Observer::Linear(LinearEso::PAPER),
            observer_input: ObserverInput::Applied,
            pose_filter: None,
            law_velocity: LawVelocity::default(),
            precision: self.precision().unwrap_or_default(),
        }
    }
}

/// Fills `parameters` with the paper's parameters of controller `kind` (a
/// `MECANUM_CONTROLLER_*` code): Table 1, a 12 N m per-wheel limit and a
/// 1 kHz sample period.
///
/// Returns `NullArgument` if `parameters` is NULL, `InvalidArgument` for
/// an unknown `kind`.
///
/// # Safety
///
/// `parameters` is NULL or points to writable memory for one `MecanumParameters`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_parameters_paper(
    kind: u32,
    parameters: *mut MecanumParameters,
) -> MecanumStatus {
    guarded(|| {
        if parameters.is_null() {
            return MecanumStatus::NullArgument;
        }
        match MecanumParameters::paper(kind) {
            Some(p) => {
                // SAFETY: checked non-NULL; the caller promises it is writable.
                unsafe { parameters.write(p) };
                MecanumStatus::Ok
            }
            None => MecanumStatus::InvalidArgument,
        }
    })
}

/// The name of controller `kind` as a scenario file writes it
/// (`"fxafc-g"`, `"fxafc"`, `"stsmc"`, `"fxafc-gs"`), a static string; NULL
/// for an unknown code.
#[unsafe(no_mangle)]
pub extern "C" fn mecanum_controller_name(kind: u32) -> *const c_char {
    CONTROLLER_NAMES_C
        .get(kind as usize)
        .map_or(core::ptr::null(), |name| name.as_ptr())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The codes follow the registry's order, so a code is also an index
    /// into every list the simulator generates from it.
    #[test]
    fn codes_follow_the_registry() {
        macro_rules! names {
            ($($(#[$doc:meta])* $variant:ident = $name:literal: $ty:ty,)*) => {
                [$($name),*]
            };
        }
        let registry = mecanum_control::for_each_controller!(names);
        assert_eq!(registry, CONTROLLER_NAMES);
        for (kind, name) in CONTROLLER_NAMES.iter().enumerate() {
            assert_eq!(CONTROLLER_NAMES_C[kind].to_str().unwrap(), *name);
            assert!(MecanumParameters::paper(kind as u32).is_some());
        }
        assert!(MecanumParameters::paper(4).is_none());
        assert!(mecanum_controller_name(4).is_null());
    }
}
