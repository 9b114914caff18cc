//! An example firmware for a Cortex-M4F: FXAFC-G, FXAFC-GS and STSMC from
//! `mecanum-control`, each in `f32` and in `f64`, stepped as a robot's 1 kHz
//! loop steps them ([`SampledController::step`], the C ABI's step).
//!
//! It has no main loop of its own: `run.py` loads it into an emulator
//! (unicorn, a Cortex-M4 with its FPU), calls [`mecanum_firmware_start`]
//! with a controller's number, then for each recorded sample writes
//! [`MECANUM_FIRMWARE_INPUT`], calls [`mecanum_firmware_step`] and reads
//! [`MECANUM_FIRMWARE_OUTPUT`], counting the instructions of each step. On
//! a robot the same two calls sit in the timer interrupt, with the sensors
//! read into the input and the output sent to the drives.
//!
//! The controllers are the paper's (Table 1 gains, the paper's robot, a
//! 12 N m drive limit per wheel); their state lives in static arrays.

#![no_std]
#![no_main]

use core::cell::UnsafeCell;

use mecanum_control::actuator::Actuator;
use mecanum_control::nalgebra::Vector3;
#[cfg(feature = "single")]
use mecanum_control::observer::Observer;
use mecanum_control::real::Real;
use mecanum_control::sampled::SampledController;
use mecanum_control::{
    Controller, Fxafc, FxafcGs, Measurement, ReferenceSample, RobotModel, RobotParameters, Stsmc,
};

/// The largest controller state (FXAFC-GS with 81 rules and a pose filter: 265).
const MAX_STATE: usize = 320;

/// One sample's inputs, written by the host before each step.
#[repr(C)]
pub struct StepInput {
    /// The sample's time `t_j`, s.
    pub t: f64,
    /// The time since the last sample, s.
    pub period: f64,
    /// `q_d, qdot_d, qddot_d`.
    pub reference: [f64; 9],
    /// The measured pose and velocity.
    pub measurement: [f64; 6],
}

/// One step's output, read by the host.
#[repr(C)]
pub struct StepOutput {
    /// The saturated wheel torques sent to the drives, N m (in `f64`
    /// whatever the controller computes in; an `f32` value is exact in it).
    pub torque: [f64; 4],
}

/// A static the host writes or reads between calls (the firmware is single-threaded).
#[repr(transparent)]
pub struct Shared<T>(UnsafeCell<T>);

// SAFETY: one thread of execution; the host touches it only between calls.
unsafe impl<T> Sync for Shared<T> {}

/// The inputs of the next step.
#[unsafe(no_mangle)]
#[used]
pub static MECANUM_FIRMWARE_INPUT: Shared<StepInput> = Shared(UnsafeCell::new(StepInput {
    t: 0.0,
    period: 0.0,
    reference: [0.0; 9],
    measurement: [0.0; 6],
}));

/// The outputs of the last step.
#[unsafe(no_mangle)]
#[used]
pub static MECANUM_FIRMWARE_OUTPUT: Shared<StepOutput> =
    Shared(UnsafeCell::new(StepOutput { torque: [0.0; 4] }));

/// A controller with its model of the input map (17) and its drives.
struct Deployed<C: Controller<R>, R: Real + 'static> {
    sampled: SampledController<C, &'static mut [R], R>,
    model: RobotModel<R>,
    actuator: Actuator,
}

impl<C: Controller<R>, R: Real> Deployed<C, R> {
    fn new(controller: C, model: RobotModel<R>, memory: &'static mut [R]) -> Self {
        let n = controller.state_dimension();
        let (state, scratch) = memory.split_at_mut(MAX_STATE);
        Deployed {
            sampled: SampledController::new(controller, &mut state[..n], &mut scratch[..n]),
            model,
            actuator: Actuator::ideal(12.0),
        }
    }

    /// The step of a robot's loop on `input` (the command as sent taken as
    /// received); 0, or -1 if the controller refused the sample.
    #[inline(never)]
    fn step(&mut self, input: &StepInput, output: &mut StepOutput) -> i32 {
        let v = |a: &[f64], at: usize| Vector3::new(a[at], a[at + 1], a[at + 2]);
        let reference = ReferenceSample {
            pose: v(&input.reference, 0),
            velocity: v(&input.reference, 3),
            acceleration: v(&input.reference, 6),
        }
        .cast::<R>();
        let measurement = Measurement {
            pose: v(&input.measurement, 0),
            velocity: v(&input.measurement, 3),
        }
        .cast::<R>();
        match self.sampled.step(
            input.t,
            input.period,
            &reference,
            &measurement,
            None,
            &self.model,
            &self.actuator,
        ) {
            Ok(command) => {
                output.torque = core::array::from_fn(|w| command.saturated[w].to_f64());
                0
            }
            Err(_) => -1,
        }
    }
}

/// The controller the host started, by number (see [`mecanum_firmware_start`]).
enum Active {
    #[cfg(feature = "single")]
    FxafcG32(Deployed<Fxafc<Observer, f32>, f32>),
    #[cfg(feature = "single")]
    FxafcGs32(Deployed<FxafcGs<Observer, f32>, f32>),
    #[cfg(feature = "single")]
    Stsmc32(Deployed<Stsmc<Observer, f32>, f32>),
    #[cfg(feature = "double")]
    FxafcG64(Deployed<Fxafc, f64>),
    #[cfg(feature = "double")]
    FxafcGs64(Deployed<FxafcGs, f64>),
    #[cfg(feature = "double")]
    Stsmc64(Deployed<Stsmc, f64>),
}

static ACTIVE: Shared<Option<Active>> = Shared(UnsafeCell::new(None));
#[cfg(feature = "single")]
static MEMORY32: Shared<[f32; 2 * MAX_STATE]> = Shared(UnsafeCell::new([0.0; 2 * MAX_STATE]));
#[cfg(feature = "double")]
static MEMORY64: Shared<[f64; 2 * MAX_STATE]> = Shared(UnsafeCell::new([0.0; 2 * MAX_STATE]));

/// Starts controller `which` from a fresh state: 0 FXAFC-G, 1 FXAFC-GS,
/// 2 STSMC in `f32`; 3, 4, 5 the same in `f64`. Returns 0, or -1 for a
/// number this build does not have.
#[unsafe(no_mangle)]
pub extern "C" fn mecanum_firmware_start(which: u32) -> i32 {
    let model = RobotModel::new(RobotParameters::default()).expect("the paper's robot");
    // SAFETY: one thread; the previous controller (which borrowed the
    // memory) is dropped before the memory is borrowed again.
    let active = unsafe { &mut *ACTIVE.0.get() };
    *active = None;
    #[cfg(feature = "single")]
    let memory32 = || unsafe { (&mut *MEMORY32.0.get()).as_mut_slice() };
    #[cfg(feature = "double")]
    let memory64 = || unsafe { (&mut *MEMORY64.0.get()).as_mut_slice() };
    *active = match which {
        #[cfg(feature = "single")]
        0 => Some(Active::FxafcG32(Deployed::new(
            Fxafc::paper_fxafc_g().with_precision(),
            model.cast(),
            memory32(),
        ))),
        #[cfg(feature = "single")]
        1 => Some(Active::FxafcGs32(Deployed::new(
            FxafcGs::paper().with_precision(),
            model.cast(),
            memory32(),
        ))),
        #[cfg(feature = "single")]
        2 => Some(Active::Stsmc32(Deployed::new(
            Stsmc::paper(model).with_precision(),
            model.cast(),
            memory32(),
        ))),
        #[cfg(feature = "double")]
        3 => Some(Active::FxafcG64(Deployed::new(
            Fxafc::paper_fxafc_g(),
            model,
            memory64(),
        ))),
        #[cfg(feature = "double")]
        4 => Some(Active::FxafcGs64(Deployed::new(
            FxafcGs::paper(),
            model,
            memory64(),
        ))),
        #[cfg(feature = "double")]
        5 => Some(Active::Stsmc64(Deployed::new(
            Stsmc::paper(model),
            model,
            memory64(),
        ))),
        _ => None,
    };
    if active.is_some() { 0 } else { -1 }
}

/// One step of the started controller on [`MECANUM_FIRMWARE_INPUT`], its
/// torques into [`MECANUM_FIRMWARE_OUTPUT`]. Returns 0, -1 if the
/// controller refused the sample, -2 if none was started.
#[unsafe(no_mangle)]
pub extern "C" fn mecanum_firmware_step() -> i32 {
    // SAFETY: one thread; the host writes the input only between calls.
    let (active, input, output) = unsafe {
        (
            &mut *ACTIVE.0.get(),
            &*MECANUM_FIRMWARE_INPUT.0.get(),
            &mut *MECANUM_FIRMWARE_OUTPUT.0.get(),
        )
    };
    match active {
        #[cfg(feature = "single")]
        Some(Active::FxafcG32(d)) => d.step(input, output),
        #[cfg(feature = "single")]
        Some(Active::FxafcGs32(d)) => d.step(input, output),
        #[cfg(feature = "single")]
        Some(Active::Stsmc32(d)) => d.step(input, output),
        #[cfg(feature = "double")]
        Some(Active::FxafcG64(d)) => d.step(input, output),
        #[cfg(feature = "double")]
        Some(Active::FxafcGs64(d)) => d.step(input, output),
        #[cfg(feature = "double")]
        Some(Active::Stsmc64(d)) => d.step(input, output),
        None => -2,
    }
}

/// A panic stops the emulator on an undefined instruction (run.py reports it).
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        // SAFETY: `udf` only raises the undefined-instruction fault.
        unsafe { core::arch::asm!("udf #0") };
    }
}
