//! [`MecanumController`]: a controller handle, built from
//! [`MecanumParameters`] (both builds) or a scenario file (std), stepped
//! once per sample.

use core::cell::Cell;
use core::ffi::c_char;
use core::mem::{align_of, size_of};

use mecanum_control::real::{Precision, Real};
use mecanum_control::{
    Configurable, ControlError, Controller, Fxafc, FxafcGs, Measurement, ReferenceSample,
    RobotModel, Stsmc,
};
use nalgebra::{Vector3, Vector4};

use crate::MecanumStatus;
use crate::deployed::Deployed;
use crate::guard::guarded;
use crate::parameters::MecanumParameters;
use crate::status::write_message;

/// A reference sample: the pose to track and its first two derivatives,
/// world frame (m, m, rad; per s; per s^2), in `double`
/// ([`MecanumReference`]) or `float` ([`MecanumReferenceF32`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MecanumReferenceOf<R> {
    /// `q_d = (x, y, theta)`.
    pub pose: [R; 3],
    /// `qdot_d`.
    pub velocity: [R; 3],
    /// `qddot_d`.
    pub acceleration: [R; 3],
}

/// A reference sample in `double`, for [`mecanum_controller_step`].
pub type MecanumReference = MecanumReferenceOf<f64>;

/// A reference sample in `float`, for [`mecanum_controller_step_f32`].
pub type MecanumReferenceF32 = MecanumReferenceOf<f32>;

impl<R: Real> MecanumReferenceOf<R> {
    pub(crate) fn sample(&self) -> ReferenceSample<R> {
        ReferenceSample {
            pose: self.pose.into(),
            velocity: self.velocity.into(),
            acceleration: self.acceleration.into(),
        }
    }
}

impl MecanumReference {
    pub(crate) fn of(sample: &ReferenceSample) -> Self {
        MecanumReference {
            pose: sample.pose.into(),
            velocity: sample.velocity.into(),
            acceleration: sample.acceleration.into(),
        }
    }
}

/// What the last step computed: the command on its way to the wheels, the
/// observer's estimate and the funnel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MecanumOutput {
    /// The step's time `t_j`, s.
    pub time: f64,
    /// `taubar`, the command of the design model (18), m/s^2, m/s^2, rad/s^2.
    pub command: [f64; 3],
    /// `tau = M J+ R^T taubar` (17), before saturation, N m per wheel.
    pub torque_command: [f64; 4],
    /// `sat(tau)`: what the step returned, N m per wheel.
    pub torque: [f64; 4],
    /// `taubar_applied = R J M^-1 sat(tau)`, what the observer is fed.
    pub applied_input: [f64; 3],
    /// The observer's disturbance estimate `dhat` (33).
    pub disturbance_estimate: [f64; 3],
    /// The measured tracking error `e = q - q_d`.
    pub error: [f64; 3],
    /// True for a controller with a funnel (FXAFC-G, FXAFC-GS).
    pub has_funnel: bool,
    /// The prescribed funnel `eta_i(t)` (8) per axis (0 without a funnel).
    pub funnel_prescribed: [f64; 3],
    /// The funnel enforced `rho_i(t) >= eta_i(t)` (FXAFC-GS widens it under
    /// saturation; the prescribed one for FXAFC-G).
    pub funnel_actual: [f64; 3],
}

macro_rules! define_loaded {
    ($($(#[$doc:meta])* $variant:ident = $name:literal: $ty:ty,)*) => {
        /// A deployed controller of any kind computing in `f64`: one
        /// variant per registry entry.
        #[allow(clippy::large_enum_variant)]
        pub(crate) enum LoadedDouble {
            $($(#[$doc])* $variant(Deployed<$ty>),)*
        }

        /// A deployed controller of any kind computing in `f32`: each
        /// registry entry's twin ([`Configurable::Single`]).
        #[allow(clippy::large_enum_variant)]
        pub(crate) enum LoadedSingle {
            $($(#[$doc])* $variant(Deployed<<$ty as Configurable>::Single, f32>),)*
        }

        /// Calls `$body` with the `Deployed` inside `$loaded` (a
        /// [`Loaded`], by reference) bound to `$d`, whatever its kind and
        /// precision.
        macro_rules! with_deployed {
            ($loaded:expr, $d:ident => $body:expr) => {
                match $loaded {
                    $(Loaded::Double(LoadedDouble::$variant($d)) => $body,)*
                    $(Loaded::Single(LoadedSingle::$variant($d)) => $body,)*
                }
            };
        }

        /// A built controller of any kind in `f64`, as the registry builds
        /// it, before it has memory for its state.
        #[allow(clippy::large_enum_variant)]
        pub(crate) enum UnplacedDouble {
            $($(#[$doc])* $variant($ty),)*
        }

        /// A built controller of any kind in `f32`.
        #[allow(clippy::large_enum_variant)]
        pub(crate) enum UnplacedSingle {
            $($(#[$doc])* $variant(<$ty as Configurable>::Single),)*
        }

        impl UnplacedDouble {
            /// The controller in `precision`: itself, or its `f32` twin
            /// ([`Configurable::single`]); the controller's name if it has
            /// no twin (one written for `f64` alone).
            fn in_precision(self, precision: Precision) -> Result<Unplaced, &'static str> {
                match (self, precision) {
                    (c, Precision::F64) => Ok(Unplaced::Double(c)),
                    $((UnplacedDouble::$variant(c), Precision::F32) => match c.single() {
                        Some(single) => Ok(Unplaced::Single(UnplacedSingle::$variant(single))),
                        None => Err($name),
                    },)*
                }
            }

            /// Its state dimension.
            fn dimension(&self) -> usize {
                match self {
                    $(UnplacedDouble::$variant(c) => c.state_dimension(),)*
                }
            }

            /// The controller with its state in `memory`.
            fn deployed(
                self,
                memory: Memory<f64>,
                model: RobotModel,
                actuator: mecanum_control::Actuator,
                funnel: Option<mecanum_control::PrescribedPerformance>,
            ) -> Loaded {
                match self {
                    $(UnplacedDouble::$variant(c) => Loaded::Double(LoadedDouble::$variant(
                        memory.deployed(c, model, actuator, funnel),
                    )),)*
                }
            }
        }

        impl UnplacedSingle {
            /// Its state dimension.
            fn dimension(&self) -> usize {
                match self {
                    $(UnplacedSingle::$variant(c) => c.state_dimension(),)*
                }
            }

            /// The controller with its state in `memory`.
            fn deployed(
                self,
                memory: Memory<f32>,
                model: RobotModel<f32>,
                actuator: mecanum_control::Actuator,
                funnel: Option<mecanum_control::PrescribedPerformance>,
            ) -> Loaded {
                match self {
                    $(UnplacedSingle::$variant(c) => Loaded::Single(LoadedSingle::$variant(
                        memory.deployed(c, model, actuator, funnel),
                    )),)*
                }
            }
        }

        /// A scenario's controller, unboxed.
        #[cfg(feature = "std")]
        impl From<mecanum_sim::simulation::controllers::AnyController> for UnplacedDouble {
            fn from(any: mecanum_sim::simulation::controllers::AnyController) -> UnplacedDouble {
                use mecanum_sim::simulation::controllers::AnyController;
                match any {
                    $(AnyController::$variant(c) => UnplacedDouble::$variant(*c),)*
                }
            }
        }
    };
}
mecanum_control::for_each_controller!(define_loaded);

/// A deployed controller of any kind, in the precision it computes in.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Loaded {
    /// In `f64`.
    Double(LoadedDouble),
    /// In `f32`.
    Single(LoadedSingle),
}

/// A built controller of any kind in its precision, before it has memory
/// for its state.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Unplaced {
    /// In `f64`.
    Double(UnplacedDouble),
    /// In `f32`.
    Single(UnplacedSingle),
}

impl Unplaced {
    /// The bytes of its handle's memory: the handle, then its state and
    /// Euler's scratch derivative (each `dimension` numbers of its
    /// precision), rounded up to 8.
    fn memory_bytes(&self) -> usize {
        let runs = match self {
            Unplaced::Double(c) => 2 * c.dimension() * size_of::<f64>(),
            Unplaced::Single(c) => 2 * c.dimension() * size_of::<f32>(),
        };
        8 * HEADER_WORDS + runs.next_multiple_of(8)
    }
}

/// The state storage handed to a [`Deployed`]: two runs of `dimension`
/// numbers of the controller's precision (the state and Euler's scratch
/// derivative).
pub(crate) struct Memory<R: Real> {
    state: &'static mut [R],
    derivative: &'static mut [R],
}

impl<R: Real> Memory<R> {
    fn deployed<C: Controller<R>>(
        self,
        controller: C,
        model: RobotModel<R>,
        actuator: mecanum_control::Actuator,
        funnel: Option<mecanum_control::PrescribedPerformance>,
    ) -> Deployed<C, R> {
        Deployed {
            sampled: mecanum_control::sampled::SampledController::new(
                controller,
                self.state,
                self.derivative,
            ),
            model,
            actuator,
            funnel,
        }
    }
}

/// Where a handle's memory came from, for `destroy`.
#[derive(Clone, Copy)]
enum Owner {
    /// The caller's (`mecanum_controller_init`): nothing to free.
    Caller,
    /// The heap (std): `words` 8-byte words at the handle's address.
    #[cfg(feature = "std")]
    Heap { words: usize },
}

/// A controller ready to step. Opaque: create it with
/// `mecanum_controller_new`, `mecanum_controller_from_scenario` (std) or
/// `mecanum_controller_init` (caller's memory), destroy it with
/// `mecanum_controller_destroy`.
pub struct MecanumController {
    loaded: Loaded,
    /// The scenario's reference (std), used when a step is given none.
    #[cfg(feature = "std")]
    reference: Option<mecanum_sim::simulation::path_reference::PathReference>,
    period: f64,
    /// Why the last call on the handle failed (a `Cell`: the calls that
    /// read the handle record their refusals too).
    last_error: Cell<Option<LastError>>,
    owner: Owner,
}

/// Why the last call on a handle failed, for [`mecanum_controller_last_error`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum LastError {
    /// The step failed: a measurement, the command or the state is not finite.
    Control(ControlError),
    /// An argument was refused before anything was touched.
    Argument(&'static str),
    /// The step was given no reference and the controller has none of its own.
    NoReference,
}

impl core::fmt::Display for LastError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LastError::Control(e) => write!(f, "{e}"),
            LastError::Argument(why) => f.write_str(why),
            LastError::NoReference => f.write_str(
                "no reference: give `reference`, or build the controller from a scenario, which has its own",
            ),
        }
    }
}

/// The largest applied torque a step takes, N m: far above any wheel
/// drive, and small enough that the state stays finite.
pub const MECANUM_MAX_APPLIED_TORQUE: f64 = 1e6;

/// The layout of a handle's memory: the handle in `HEADER_WORDS` 8-byte
/// words, then the state and the scratch derivative
/// ([`Unplaced::memory_bytes`]).
const HEADER_WORDS: usize = size_of::<MecanumController>().div_ceil(8);
const _: () = assert!(align_of::<MecanumController>() <= 8);

/// The memory at `base` (8-byte aligned, at least `8 HEADER_WORDS + 2
/// dimension size_of::<R>()` bytes long) split into the handle's place and
/// its state storage.
///
/// # Safety
///
/// `base` is valid for writes of that many bytes, aligned to 8, and used
/// for nothing else until the handle is destroyed.
unsafe fn split_memory<R: Real>(
    base: *mut u8,
    dimension: usize,
) -> (*mut MecanumController, Memory<R>) {
    // SAFETY: the caller promises the memory; the runs do not overlap the
    // handle (HEADER_WORDS covers it) or each other, and are aligned to
    // 8 >= align_of::<R>().
    unsafe {
        let numbers = base.add(8 * HEADER_WORDS).cast::<R>();
        let state = core::slice::from_raw_parts_mut(numbers, dimension);
        state.fill(R::zero());
        let derivative = core::slice::from_raw_parts_mut(numbers.add(dimension), dimension);
        derivative.fill(R::zero());
        (base.cast(), Memory { state, derivative })
    }
}

/// What [`build`] gives: the controller, the funnel (8) it is scored by,
/// its drives and model.
type Built = (
    Unplaced,
    Option<mecanum_control::PrescribedPerformance>,
    mecanum_control::Actuator,
    RobotModel,
);

/// Builds the controller of `p`, or the status and a message.
fn build(p: &MecanumParameters) -> Result<Built, (MecanumStatus, BuildProblem)> {
    let invalid = |m| (MecanumStatus::InvalidArgument, BuildProblem::Argument(m));
    let actuator = p.actuator().map_err(invalid)?;
    let precision = p.precision().map_err(invalid)?;
    if p.controller > crate::MECANUM_CONTROLLER_FXAFC_GS {
        return Err(invalid("controller: not a MECANUM_CONTROLLER_* code"));
    }
    let model = RobotModel::new(p.robot)
        .map_err(|e| (MecanumStatus::ParameterError, BuildProblem::Robot(e)))?;
    let parameter = |e| (MecanumStatus::ParameterError, BuildProblem::Parameter(e));
    let (controller, funnel) = match p.controller {
        crate::MECANUM_CONTROLLER_STSMC => (
            UnplacedDouble::Stsmc(
                Stsmc::from_parameters(&p.stsmc_table(), &model).map_err(parameter)?,
            ),
            None,
        ),
        kind => {
            let table = p.fxafc_table();
            let controller = match kind {
                crate::MECANUM_CONTROLLER_FXAFC_GS => UnplacedDouble::FxafcGs(
                    FxafcGs::from_parameters(&table, &model).map_err(parameter)?,
                ),
                crate::MECANUM_CONTROLLER_FXAFC => UnplacedDouble::Fxafc(
                    Fxafc::from_parameters(&table, &model).map_err(parameter)?,
                ),
                _ => UnplacedDouble::FxafcG(
                    Fxafc::from_parameters(&table, &model).map_err(parameter)?,
                ),
            };
            (controller, table.funnel)
        }
    };
    let controller = controller
        .in_precision(precision)
        .map_err(|name| (MecanumStatus::ParameterError, BuildProblem::NoSingle(name)))?;
    Ok((controller, funnel, actuator, model))
}

/// [`build`], its problem written into the caller's `message` buffer.
fn build_or_report(
    p: &MecanumParameters,
    message: *mut c_char,
    capacity: usize,
) -> Result<Built, MecanumStatus> {
    build(p).map_err(|(status, problem)| {
        write_message(message, capacity, format_args!("{problem}"));
        status
    })
}

/// `value` written to `out`, or `NotAvailable` without one.
///
/// # Safety
///
/// `out` is non-NULL and writable.
unsafe fn write_or_not_available<T>(out: *mut T, value: Option<T>) -> MecanumStatus {
    match value {
        Some(v) => {
            // SAFETY: as the caller promises.
            unsafe { out.write(v) };
            MecanumStatus::Ok
        }
        None => MecanumStatus::NotAvailable,
    }
}

/// Why [`build`] failed, for the message.
enum BuildProblem {
    Argument(&'static str),
    Robot(mecanum_control::ParameterError),
    Parameter(mecanum_control::LocatedParameterError),
    /// `f32` asked of a controller written for `f64` alone.
    NoSingle(&'static str),
}

impl core::fmt::Display for BuildProblem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            BuildProblem::Argument(m) => f.write_str(m),
            BuildProblem::Robot(e) => write!(f, "robot: {e}"),
            BuildProblem::Parameter(e) => write!(f, "{e}"),
            BuildProblem::NoSingle(name) => write!(
                f,
                "precision: controller `{name}` has no f32 version (it is written for f64 alone)"
            ),
        }
    }
}

/// Places `controller` and its state in `base` and returns the handle:
/// the one way every handle is made.
///
/// # Safety
///
/// As [`split_memory`], for [`Unplaced::memory_bytes`] bytes.
unsafe fn place(
    base: *mut u8,
    (controller, funnel, actuator, model): Built,
    period: f64,
    owner: Owner,
) -> *mut MecanumController {
    // SAFETY (both arms): forwarded from the caller.
    let (handle, loaded) = match controller {
        Unplaced::Double(c) => {
            let (handle, memory) = unsafe { split_memory(base, c.dimension()) };
            (handle, c.deployed(memory, model, actuator, funnel))
        }
        Unplaced::Single(c) => {
            let (handle, memory) = unsafe { split_memory(base, c.dimension()) };
            (handle, c.deployed(memory, model.cast(), actuator, funnel))
        }
    };
    let controller = MecanumController {
        loaded,
        #[cfg(feature = "std")]
        reference: None,
        period,
        last_error: Cell::new(None),
        owner,
    };
    // SAFETY: `handle` is aligned and large enough (HEADER_WORDS).
    unsafe { handle.write(controller) };
    handle
}

/// [`place`]s `built` in a fresh heap block (std).
#[cfg(feature = "std")]
fn place_on_heap(built: Built, period: f64) -> *mut MecanumController {
    let words = built.0.memory_bytes() / 8;
    let block = Box::into_raw(vec![0u64; words].into_boxed_slice());
    // SAFETY: a fresh block of the size the layout needs, 8-aligned (u64).
    unsafe { place(block.cast::<u8>(), built, period, Owner::Heap { words }) }
}

/// The number of bytes [`mecanum_controller_init`] needs for the
/// controller `parameters` describe, in `*bytes` (about 2.2 kB plus
/// 16 bytes per state entry in `MECANUM_PRECISION_F64`, 8 in
/// `MECANUM_PRECISION_F32`: 5.6 kB and 3.9 kB for the paper's FXAFC-G).
///
/// Returns the status of checking `parameters` (as `init` would, with the
/// message in `message`).
///
/// # Safety
///
/// `parameters` and `bytes` are NULL or valid; `message` is NULL or holds
/// `capacity` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_memory_size(
    parameters: *const MecanumParameters,
    bytes: *mut usize,
    message: *mut c_char,
    capacity: usize,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or valid, as the caller promises.
        let (Some(p), false) = (unsafe { parameters.as_ref() }, bytes.is_null()) else {
            return MecanumStatus::NullArgument;
        };
        match build_or_report(p, message, capacity) {
            Ok((controller, ..)) => {
                // SAFETY: checked non-NULL.
                unsafe { bytes.write(controller.memory_bytes()) };
                MecanumStatus::Ok
            }
            Err(status) => status,
        }
    })
}

/// Builds the controller `parameters` describe in the caller's `memory`
/// (`bytes` long, aligned to 8: at least what
/// [`mecanum_controller_memory_size`] gives) and writes its handle to
/// `*controller`. Allocates nothing: the firmware way.
///
/// The memory belongs to the controller until `mecanum_controller_destroy`.
///
/// # Safety
///
/// `parameters` and `controller` are NULL or valid; `memory` is NULL or
/// holds `bytes` writable bytes used for nothing else while the
/// controller lives; `message` is NULL or holds `capacity` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_init(
    parameters: *const MecanumParameters,
    memory: *mut core::ffi::c_void,
    bytes: usize,
    controller: *mut *mut MecanumController,
    message: *mut c_char,
    capacity: usize,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or valid, as the caller promises.
        let Some(p) = (unsafe { parameters.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if memory.is_null() || controller.is_null() {
            return MecanumStatus::NullArgument;
        }
        let built = match build_or_report(p, message, capacity) {
            Ok(b) => b,
            Err(status) => return status,
        };
        let needed = built.0.memory_bytes();
        if bytes < needed || memory.align_offset(8) != 0 {
            write_message(
                message,
                capacity,
                format_args!(
                    "memory: {bytes} bytes at an address aligned to {}, the controller needs {needed} aligned to 8",
                    1usize << (memory as usize).trailing_zeros().min(12)
                ),
            );
            return MecanumStatus::InvalidArgument;
        }
        // SAFETY: checked large enough and aligned; the caller gives it to us.
        let handle = unsafe { place(memory.cast(), built, p.sample_period, Owner::Caller) };
        // SAFETY: checked non-NULL.
        unsafe { controller.write(handle) };
        MecanumStatus::Ok
    })
}

/// Builds the controller `parameters` describe on the heap and writes its
/// handle to `*controller` (std builds).
///
/// # Safety
///
/// `parameters` and `controller` are NULL or valid; `message` is NULL or
/// holds `capacity` writable bytes.
#[cfg(feature = "std")]
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_new(
    parameters: *const MecanumParameters,
    controller: *mut *mut MecanumController,
    message: *mut c_char,
    capacity: usize,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or valid, as the caller promises.
        let Some(p) = (unsafe { parameters.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if controller.is_null() {
            return MecanumStatus::NullArgument;
        }
        let built = match build_or_report(p, message, capacity) {
            Ok(b) => b,
            Err(status) => return status,
        };
        let handle = place_on_heap(built, p.sample_period);
        // SAFETY: checked non-NULL.
        unsafe { controller.write(handle) };
        MecanumStatus::Ok
    })
}

/// Places a scenario's controller on the heap (std), in `precision`; the
/// controller's name if it has no `f32` twin.
#[cfg(feature = "std")]
pub(crate) fn from_any(
    any: mecanum_sim::simulation::controllers::AnyController,
    precision: Precision,
    model: RobotModel,
    actuator: mecanum_control::Actuator,
    funnel: Option<mecanum_control::PrescribedPerformance>,
    reference: mecanum_sim::simulation::path_reference::PathReference,
    period: f64,
) -> Result<*mut MecanumController, &'static str> {
    let controller = UnplacedDouble::from(any).in_precision(precision)?;
    let handle = place_on_heap((controller, funnel, actuator, model), period);
    // SAFETY: the handle just placed, not yet given out.
    unsafe { (*handle).reference = Some(reference) };
    Ok(handle)
}

/// Destroys a controller (NULL is ignored): frees its memory if the library
/// allocated it; memory given to `mecanum_controller_init` is the caller's again.
///
/// # Safety
///
/// `controller` is NULL or a live handle, not used again afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_destroy(controller: *mut MecanumController) {
    let _ = guarded(|| {
        if controller.is_null() {
            return MecanumStatus::Ok;
        }
        // SAFETY: a live handle, as the caller promises; read out and dropped once.
        let handle = unsafe { controller.read() };
        let owner = handle.owner;
        drop(handle);
        #[cfg(feature = "std")]
        if let Owner::Heap { words } = owner {
            // SAFETY: the block `heap_memory` leaked, of `words` words.
            drop(unsafe {
                Box::from_raw(core::ptr::slice_from_raw_parts_mut(
                    controller.cast::<u64>(),
                    words,
                ))
            });
        }
        #[cfg(not(feature = "std"))]
        let _ = owner;
        MecanumStatus::Ok
    });
}

/// Forgets the controller's past: the next step initialises its state
/// (observer at the measurement, zero fuzzy weights), as at creation.
///
/// # Safety
///
/// `controller` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_reset(
    controller: *mut MecanumController,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live, as the caller promises.
        let Some(c) = (unsafe { controller.as_mut() }) else {
            return MecanumStatus::NullArgument;
        };
        with_deployed!(&mut c.loaded, d => d.reset());
        c.last_error.set(None);
        MecanumStatus::Ok
    })
}

/// One control step at time `t` (s): the crate's sampled-data step, in
/// `double`.
///
/// * `period`: the time since the last step, s, over which the
///   controller's state is advanced (ignored at the first step);
/// * `pose`, `velocity`: the measured `q = (x, y, theta)` and
///   `qdot`, world frame (3 doubles each);
/// * `applied_torque`: the torque each wheel received since the last step,
///   N m (4 doubles), or NULL for the torque the last step returned;
/// * `reference`: the reference at `t`, or NULL for the scenario's
///   (controllers from a scenario only);
/// * `torque`: receives the four wheel torques to send, N m, saturated at
///   the limit (wheel order 1..4 as in `docs/model.md` §2).
///
/// A handle in `MECANUM_PRECISION_F32` takes it too: the values are
/// rounded to `float` on the way in, as a C cast rounds them, and the
/// torques are exact on the way out.
///
/// Returns `ControlError` when a measurement, the command or the state is
/// not finite, and `InvalidArgument` for a `t` that is not finite, a
/// negative `period`, or an `applied_torque` that is not finite or exceeds
/// [`MECANUM_MAX_APPLIED_TORQUE`] (refused before the state is touched);
/// [`mecanum_controller_last_error`] says why. `torque` is then left
/// unchanged. Allocates nothing.
///
/// # Safety
///
/// `controller` is NULL or a live handle; the arrays are NULL or hold the
/// stated number of doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_step(
    controller: *mut MecanumController,
    t: f64,
    period: f64,
    pose: *const f64,
    velocity: *const f64,
    applied_torque: *const f64,
    reference: *const MecanumReference,
    torque: *mut f64,
) -> MecanumStatus {
    // SAFETY: as the caller promises.
    unsafe {
        step_in(
            controller,
            t,
            period,
            pose,
            velocity,
            applied_torque,
            reference,
            torque,
        )
    }
}

/// [`mecanum_controller_step`] in `float`: the same step and statuses,
/// with the measurements, the applied torque, the reference and the
/// torques in single precision, and the clock (`t`, `period`) in `double`.
///
/// On a handle in `MECANUM_PRECISION_F32` (a Cortex-M4F's firmware) it
/// converts nothing and does no `double` arithmetic but the clock's; a
/// handle in `MECANUM_PRECISION_F64` takes it too, the values widened
/// exactly.
///
/// # Safety
///
/// `controller` is NULL or a live handle; the arrays are NULL or hold the
/// stated number of floats (3, 3, 4, and 4 for `torque`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_step_f32(
    controller: *mut MecanumController,
    t: f64,
    period: f64,
    pose: *const f32,
    velocity: *const f32,
    applied_torque: *const f32,
    reference: *const MecanumReferenceF32,
    torque: *mut f32,
) -> MecanumStatus {
    // SAFETY: as the caller promises.
    unsafe {
        step_in(
            controller,
            t,
            period,
            pose,
            velocity,
            applied_torque,
            reference,
            torque,
        )
    }
}

/// The two steps, from the caller's arrays of `V`.
///
/// # Safety
///
/// As [`mecanum_controller_step`], for arrays of `V`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn step_in<V: Real>(
    controller: *mut MecanumController,
    t: f64,
    period: f64,
    pose: *const V,
    velocity: *const V,
    applied_torque: *const V,
    reference: *const MecanumReferenceOf<V>,
    torque: *mut V,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live, as the caller promises.
        let Some(c) = (unsafe { controller.as_mut() }) else {
            return MecanumStatus::NullArgument;
        };
        if pose.is_null() || velocity.is_null() || torque.is_null() {
            return MecanumStatus::NullArgument;
        }
        // `x * 0 == 0` is false for NaN and infinities: the finiteness
        // checks of `t` and `period` without branches (callgrind: 30 of
        // STSMC's 1000 instructions with `is_finite`).
        let finite = (t * 0.0 == 0.0) & (period * 0.0 == 0.0) & (period >= 0.0);
        if !finite {
            c.last_error
                .set(Some(LastError::Argument(if t * 0.0 != 0.0 {
                    "`t` is not a finite time"
                } else {
                    "`period` must be a finite number of seconds >= 0"
                })));
            return MecanumStatus::InvalidArgument;
        }
        // SAFETY: 4 readable numbers, as the caller promises.
        let applied = unsafe { applied_torque.cast::<[V; 4]>().as_ref() };
        // SAFETY: NULL or valid.
        let reference = unsafe { reference.as_ref() };
        // SAFETY: 3 readable numbers each, as the caller promises.
        let (pose, velocity) = unsafe { (&*pose.cast::<[V; 3]>(), &*velocity.cast::<[V; 3]>()) };
        match rust_step(c, t, period, pose, velocity, applied, reference) {
            Ok(command) => {
                // SAFETY: 4 writable numbers, as the caller promises.
                unsafe { torque.cast::<[V; 4]>().write(command) };
                MecanumStatus::Ok
            }
            Err(StepError::NoReference) => MecanumStatus::NotAvailable,
            Err(StepError::Control(_)) => MecanumStatus::ControlError,
            Err(StepError::Argument) => MecanumStatus::InvalidArgument,
        }
    })
}

impl MecanumController {
    /// The scenario's reference at `t`, if the controller came from one.
    fn own_reference(&self, t: f64) -> Option<ReferenceSample> {
        #[cfg(feature = "std")]
        {
            use mecanum_control::Reference;
            self.reference.as_ref().map(|r| r.sample(t))
        }
        #[cfg(not(feature = "std"))]
        {
            let _ = t;
            None
        }
    }
}

/// Writes what the last step computed to `*output`; `NotAvailable` before
/// the first step (or after a reset or a failed step's reset).
///
/// # Safety
///
/// `controller` is NULL or a live handle; `output` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_output(
    controller: *const MecanumController,
    output: *mut MecanumOutput,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live, as the caller promises.
        let Some(c) = (unsafe { controller.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if output.is_null() {
            return MecanumStatus::NullArgument;
        }
        // SAFETY: checked non-NULL, writable as promised.
        unsafe { write_or_not_available(output, with_deployed!(&c.loaded, d => d.output())) }
    })
}

/// The reference of the controller's scenario at `t`, in `*reference`;
/// `NotAvailable` for a controller built from parameters.
///
/// # Safety
///
/// `controller` is NULL or a live handle; `reference` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_reference(
    controller: *const MecanumController,
    t: f64,
    reference: *mut MecanumReference,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live, as the caller promises.
        let Some(c) = (unsafe { controller.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        if reference.is_null() {
            return MecanumStatus::NullArgument;
        }
        if !t.is_finite() {
            c.last_error
                .set(Some(LastError::Argument("`t` is not a finite time")));
            return MecanumStatus::InvalidArgument;
        }
        let sample = c.own_reference(t).map(|r| MecanumReference::of(&r));
        // SAFETY: checked non-NULL, writable as promised.
        unsafe { write_or_not_available(reference, sample) }
    })
}

/// The sample period `Ts` the controller was configured for, s: the
/// scenario's `[sampling]` period (or its `simulation.dt` without one), or
/// `MecanumParameters::sample_period`. NaN for a NULL handle.
///
/// # Safety
///
/// `controller` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_period(controller: *const MecanumController) -> f64 {
    // SAFETY: NULL or live, as the caller promises.
    unsafe { controller.as_ref() }.map_or(f64::NAN, |c| c.period)
}

/// What the controller computes in: `MECANUM_PRECISION_F64` or
/// `MECANUM_PRECISION_F32` (its parameters' `precision`, or its scenario
/// table's); `UINT32_MAX` for a NULL handle.
///
/// # Safety
///
/// `controller` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_precision(controller: *const MecanumController) -> u32 {
    // SAFETY: NULL or live, as the caller promises.
    unsafe { controller.as_ref() }.map_or(u32::MAX, |c| match c.loaded {
        Loaded::Double(_) => crate::MECANUM_PRECISION_F64,
        Loaded::Single(_) => crate::MECANUM_PRECISION_F32,
    })
}

/// The length of the controller's state vector (observer, fuzzy weights,
/// filters); 0 for a NULL handle.
///
/// # Safety
///
/// `controller` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_state_dimension(
    controller: *const MecanumController,
) -> usize {
    // SAFETY: NULL or live, as the caller promises.
    unsafe { controller.as_ref() }.map_or(
        0,
        |c| with_deployed!(&c.loaded, d => d.sampled.state().len()),
    )
}

/// Writes why the last call on the handle failed into `message`
/// (NUL-terminated, truncated to `capacity`) and returns that call's
/// status (`ControlError`, `InvalidArgument` or `NotAvailable`); `Ok` and
/// an empty message if it did not fail.
///
/// # Safety
///
/// `controller` is NULL or a live handle; `message` is NULL or holds
/// `capacity` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mecanum_controller_last_error(
    controller: *const MecanumController,
    message: *mut c_char,
    capacity: usize,
) -> MecanumStatus {
    guarded(|| {
        // SAFETY: NULL or live, as the caller promises.
        let Some(c) = (unsafe { controller.as_ref() }) else {
            return MecanumStatus::NullArgument;
        };
        match c.last_error.get() {
            Some(e) => {
                write_message(message, capacity, format_args!("{e}"));
                match e {
                    LastError::Control(_) => MecanumStatus::ControlError,
                    LastError::Argument(_) => MecanumStatus::InvalidArgument,
                    LastError::NoReference => MecanumStatus::NotAvailable,
                }
            }
            None => {
                write_message(message, capacity, format_args!(""));
                MecanumStatus::Ok
            }
        }
    })
}

/// Why [`rust_step`] gave no torque.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// No reference given, and the controller has none of its own.
    NoReference,
    /// The step failed (kept as the controller's last error).
    Control(ControlError),
    /// An argument was refused, the state untouched (kept as the last error).
    Argument,
}

/// The Rust call that [`mecanum_controller_step`] and
/// [`mecanum_controller_step_f32`] wrap (the step-cost benchmark,
/// `examples/step_cost.rs`, compares the two): the sampled-data step on a
/// handle from the caller's arrays of `V`, keeping the reason of a
/// failure for [`mecanum_controller_last_error`].
#[doc(hidden)]
#[inline(never)]
pub fn rust_step<V: Real>(
    controller: &mut MecanumController,
    t: f64,
    period: f64,
    pose: &[V; 3],
    velocity: &[V; 3],
    applied_torque: Option<&[V; 4]>,
    reference: Option<&MecanumReferenceOf<V>>,
) -> Result<[V; 4], StepError> {
    let refuse = |c: &MecanumController, error: LastError, step: StepError| {
        c.last_error.set(Some(error));
        Err(step)
    };
    let sample = match reference.map(|r| r.sample()) {
        Some(r) => r,
        None => match controller.own_reference(t) {
            Some(r) => r.cast(),
            None => return refuse(controller, LastError::NoReference, StepError::NoReference),
        },
    };
    // Checked before the state is advanced with it: a torque that is not
    // finite, or so large that the state overflows, leaves the state as it was.
    if let Some(tau) = applied_torque {
        let limit = V::of(MECANUM_MAX_APPLIED_TORQUE);
        if !tau.iter().all(|v| v.fabs() <= limit) {
            return refuse(
                controller,
                LastError::Argument(
                    "`applied_torque` is not finite or exceeds 1e6 N m; the state is untouched",
                ),
                StepError::Argument,
            );
        }
    }
    let measurement = Measurement {
        pose: Vector3::from(*pose),
        velocity: Vector3::from(*velocity),
    };
    let applied = applied_torque.map(|tau| Vector4::from(*tau));
    let c = controller;
    match with_deployed!(&mut c.loaded, d => d.step(t, period, &measurement, applied.as_ref(), &sample))
    {
        Ok(torque) => {
            c.last_error.set(None);
            Ok(torque.into())
        }
        Err(e) => {
            c.last_error.set(Some(LastError::Control(e)));
            Err(StepError::Control(e))
        }
    }
}
