//! The host's side of the firmware run (`scripts/firmware`): a recorded
//! input sequence, and the torques the host's own step gives on it, for the
//! emulated Cortex-M4F firmware (`firmware/`) to be checked against.
//!
//! The sequence is a 1 kHz loop of the paper's FXAFC-G (in `f64`) on the
//! design model (18) with the paper's nominal friction `D0` scaled by 1.3,
//! tracking the lemniscate (48) from a start 0.2 m off it: the transient
//! and the tracking after it. Each of the six controllers the firmware has
//! (FXAFC-G, FXAFC-GS, STSMC in `f32`, then in `f64`, the firmware's
//! numbering) is then stepped over the same inputs, as the firmware steps
//! it ([`SampledController::step`], the command as sent taken as received).
//!
//! Writes, into the directory given (default `target/firmware`), all little-endian `f64`:
//! - `inputs.bin`: per sample `t, period, q_d (3), qdot_d (3), qddot_d (3), q (3), qdot (3)`;
//! - `expected.bin`: per controller, per sample, the four saturated torques
//!   (NaN where the controller refused the sample).
//!
//! `cargo run --release -p mecanum-control --example firmware_reference -- DIR`

use std::io::Write;

use mecanum_control::actuator::Actuator;
use mecanum_control::kinematics::Heading;
use mecanum_control::nalgebra::{Vector3, Vector4};
use mecanum_control::real::Real;
use mecanum_control::sampled::SampledController;
use mecanum_control::{
    Controller, Fxafc, FxafcGs, Lemniscate, Measurement, Reference, ReferenceSample, RobotModel,
    RobotParameters, Stsmc,
};

/// Samples in the sequence (3 s at 1 kHz).
const SAMPLES: usize = 3000;
const PERIOD: f64 = 1e-3;
/// Plant steps per sample.
const SUBSTEPS: usize = 10;

/// One recorded sample.
struct Input {
    t: f64,
    reference: ReferenceSample,
    measurement: Measurement,
}

impl Input {
    fn words(&self) -> [f64; 17] {
        let (r, m) = (&self.reference, &self.measurement);
        let mut w = [0.0; 17];
        w[0] = self.t;
        w[1] = PERIOD;
        for i in 0..3 {
            w[2 + i] = r.pose[i];
            w[5 + i] = r.velocity[i];
            w[8 + i] = r.acceleration[i];
            w[11 + i] = m.pose[i];
            w[14 + i] = m.velocity[i];
        }
        w
    }
}

/// The recorded loop: FXAFC-G in f64 on the design model with friction.
fn record(model: &RobotModel, actuator: &Actuator) -> Vec<Input> {
    let reference = Lemniscate::default();
    let friction = Vector4::from(mecanum_control::stsmc::PAPER_NOMINAL_FRICTION) * 1.3;
    let controller = Fxafc::paper_fxafc_g();
    let n = controller.state_dimension();
    let mut sampled = SampledController::new(controller, vec![0.0; n], vec![0.0; n]);
    let mut pose = reference.sample(0.0).pose + Vector3::new(0.2, -0.1, 0.05);
    let mut velocity = Vector3::zeros();
    let mut inputs = Vec::with_capacity(SAMPLES);
    for j in 0..SAMPLES {
        let t = j as f64 * PERIOD;
        let input = Input {
            t,
            reference: reference.sample(t),
            measurement: Measurement { pose, velocity },
        };
        let command = sampled
            .step(
                t,
                PERIOD,
                &input.reference,
                &input.measurement,
                None,
                model,
                actuator,
            )
            .expect("the recorded loop stays in its funnel");
        inputs.push(input);
        // The design model (18) under the held torque, by Euler substeps.
        let h = PERIOD / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let heading = Heading::new(pose.z);
            let acceleration = model.drift_at(&heading, &friction, &velocity)
                + model.applied_input_at(&heading, &command.saturated);
            pose += h * velocity;
            velocity += h * acceleration;
        }
    }
    inputs
}

/// One controller stepped over the inputs as the firmware steps it.
fn replay<C: Controller<R>, R: Real>(
    controller: C,
    model: &RobotModel<R>,
    actuator: &Actuator,
    inputs: &[Input],
) -> Vec<[f64; 4]> {
    let n = controller.state_dimension();
    let mut sampled = SampledController::new(controller, vec![R::zero(); n], vec![R::zero(); n]);
    inputs
        .iter()
        .map(|input| {
            let step = sampled.step(
                input.t,
                PERIOD,
                &input.reference.cast(),
                &input.measurement.cast(),
                None,
                model,
                actuator,
            );
            match step {
                Ok(command) => core::array::from_fn(|w| command.saturated[w].to_f64()),
                Err(_) => [f64::NAN; 4],
            }
        })
        .collect()
}

fn write(path: &std::path::Path, words: impl Iterator<Item = f64>) {
    let bytes: Vec<u8> = words.flat_map(f64::to_le_bytes).collect();
    let mut file = std::fs::File::create(path).expect("the output directory is writable");
    file.write_all(&bytes).expect("the file is written");
}

fn main() {
    let dir = std::path::PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/firmware".into()),
    );
    std::fs::create_dir_all(&dir).expect("the output directory can be made");
    // The firmware's: the paper's robot, 12 N m per wheel.
    let model = RobotModel::new(RobotParameters::default()).expect("the paper's robot");
    let actuator = Actuator::ideal(12.0);
    let inputs = record(&model, &actuator);
    let single = model.cast::<f32>();
    let torques = [
        replay(
            Fxafc::paper_fxafc_g().with_precision::<f32>(),
            &single,
            &actuator,
            &inputs,
        ),
        replay(
            FxafcGs::paper().with_precision::<f32>(),
            &single,
            &actuator,
            &inputs,
        ),
        replay(
            Stsmc::paper(model).with_precision::<f32>(),
            &single,
            &actuator,
            &inputs,
        ),
        replay(Fxafc::paper_fxafc_g(), &model, &actuator, &inputs),
        replay(FxafcGs::paper(), &model, &actuator, &inputs),
        replay(Stsmc::paper(model), &model, &actuator, &inputs),
    ];
    write(
        &dir.join("inputs.bin"),
        inputs.iter().flat_map(|i| i.words()),
    );
    write(
        &dir.join("expected.bin"),
        torques.iter().flatten().flatten().copied(),
    );
    let refused = |t: &Vec<[f64; 4]>| t.iter().filter(|w| w[0].is_nan()).count();
    println!(
        "{} samples; samples refused per controller: {:?}",
        inputs.len(),
        torques.iter().map(refused).collect::<Vec<_>>()
    );
}
