//! FXAFC-G from `mecanum-control` in a loop of your own, on a plant of your own.
//!
//! The plant here is the design model (18) without friction or disturbance,
//! `qddot = taubar`, stepped by forward Euler at 1 kHz: replace it with your
//! robot's interface (read the pose and velocity, send the wheel torques).
//! The controller's state is a plain `Vec<f64>` you own.
//!
//! `cargo run --release -p mecanum-control --example own_loop`

use mecanum_control::nalgebra::Vector3;
use mecanum_control::{ControlEvaluation, Controller, Fxafc, Lemniscate, Measurement, Reference};

fn main() {
    let controller = Fxafc::paper_fxafc_g();
    let reference = Lemniscate::default(); // (48)
    let dt = 1e-3;
    let mut pose = Vector3::zeros();
    let mut velocity = Vector3::zeros();
    let mut state = vec![0.0; controller.state_dimension()];
    let mut rates = vec![0.0; controller.state_dimension()];
    let measure = |pose, velocity| Measurement { pose, velocity };
    controller
        .initialize(
            0.0,
            &reference.sample(0.0),
            &measure(pose, velocity),
            &mut state,
        )
        .expect("the start is inside the funnel");
    for k in 0..10_000 {
        let t = k as f64 * dt;
        let (r, m) = (reference.sample(t), measure(pose, velocity));
        let evaluation = controller
            .evaluate(t, &state, &r, &m)
            .expect("inside the funnel");
        let taubar = evaluation.command();
        // A drive limit of your own would go here; the observer is then fed what was applied.
        controller.state_derivative(t, &state, &evaluation, &m, &taubar, &mut rates);
        for (x, d) in state.iter_mut().zip(&rates) {
            *x += dt * d;
        }
        velocity += dt * taubar; // the plant: qddot = taubar
        pose += dt * velocity;
        if k % 2000 == 0 {
            let e = pose - r.pose;
            println!(
                "t = {t:4.1} s  |e| = ({:.2e}, {:.2e}, {:.2e})",
                e.x.abs(),
                e.y.abs(),
                e.z.abs()
            );
        }
    }
    let e = pose - reference.sample(10.0).pose;
    println!("after 10 s: |e| = {:.3e} m", e.norm());
    assert!(e.norm() < 0.05, "FXAFC-G should track within 10 s");
}
