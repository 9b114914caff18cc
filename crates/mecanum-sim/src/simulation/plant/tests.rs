//! Plant tests: energy, an exact linear solution, and the model-to-model comparisons.

use super::*;
use mecanum_control::RobotParameters;
use mecanum_control::integrate::{OdeSystem, Rk4, step_time};
use nalgebra::{Matrix4, SymmetricEigen};

struct OpenLoop<'a> {
    plant: &'a Plant,
    torque: Vector4<f64>,
}

impl OdeSystem for OpenLoop<'_> {
    type Error = ();
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
        self.plant.derivative(t, x, &self.torque, dx);
        Ok(())
    }
}

fn plant(kind: PlantKind, friction: [f64; 4]) -> Plant {
    Plant {
        kind,
        model: RobotModel::new(RobotParameters::default()).unwrap(),
        friction: ViscousFriction::constant(friction),
        disturbance: WheelDisturbance::none(),
        floor_friction: crate::simulation::floor::DEFAULT_FLOOR_FRICTION,
        mujoco: Default::default(),
    }
}

/// Integrates and returns the states at every step.
fn run(p: &Plant, x0: &[f64], torque: Vector4<f64>, h: f64, steps: u64) -> Vec<Vec<f64>> {
    let n = p.dimension();
    let mut rk4 = Rk4::new([
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    ]);
    let mut sys = OpenLoop { plant: p, torque };
    let mut x = x0.to_vec();
    let mut out = vec![x.clone()];
    for k in 0..steps {
        rk4.step(&mut sys, step_time(0.0, h, k), h, &mut x).unwrap();
        out.push(x.clone());
    }
    out
}

fn spinning_start(p: &Plant) -> Vec<f64> {
    let mut x = vec![0.0; p.dimension()];
    p.initial_state(
        &Vector3::new(0.0, 0.0, 0.3),
        &Vector3::new(0.8, -0.4, 1.5),
        &mut x,
    );
    x
}

#[test]
fn kinetic_energy_never_increases_without_input() {
    for kind in [PlantKind::WheelSpace, PlantKind::RigidBody] {
        let p = plant(kind, [0.3, 0.4, 0.35, 0.45]);
        let states = run(&p, &spinning_start(&p), Vector4::zeros(), 1e-3, 5000);
        let mut last = f64::INFINITY;
        for x in &states {
            let e = p.kinetic_energy(x);
            assert!(
                e <= last * (1.0 + 1e-12),
                "{kind:?}: energy rose to {e} from {last}"
            );
            last = e;
        }
        assert!(
            last < 0.9 * p.kinetic_energy(&states[0]),
            "{kind:?}: friction must dissipate"
        );
    }
}

#[test]
fn kinetic_energy_is_conserved_without_friction() {
    for kind in [PlantKind::WheelSpace, PlantKind::RigidBody] {
        let p = plant(kind, [0.0; 4]);
        let states = run(&p, &spinning_start(&p), Vector4::zeros(), 1e-3, 10_000);
        let e0 = p.kinetic_energy(&states[0]);
        for x in &states {
            assert!((p.kinetic_energy(x) - e0).abs() < 1e-9 * e0, "{kind:?}");
        }
    }
}

#[test]
fn wheel_space_matches_exact_linear_solution() {
    // M wdot = tau - D w with constant D, tau: w(t) = w_ss + V exp(-L t) V^-1 (w0 - w_ss),
    // from the eigen-decomposition of the symmetric D^{1/2} M^-1 D^{1/2}.
    let d = [0.3, 0.4, 0.35, 0.45];
    let p = plant(PlantKind::WheelSpace, d);
    let tau = Vector4::new(1.0, -2.0, 0.5, 3.0);
    let w0 = Vector4::new(2.0, -1.0, 0.0, 4.0);
    let mut x0 = vec![0.0; 7];
    x0[3..7].copy_from_slice(w0.as_slice());
    let h = 1e-3;
    let states = run(&p, &x0, tau, h, 10_000);
    let dm = Vector4::from(d);
    let sqrt_d = Matrix4::from_diagonal(&dm.map(f64::sqrt));
    let inv_sqrt_d = Matrix4::from_diagonal(&dm.map(|v| 1.0 / v.sqrt()));
    let sym = sqrt_d * p.model.inertia_inverse * sqrt_d;
    let eig = SymmetricEigen::new(sym);
    let w_ss = tau.component_div(&dm);
    let t = 10.0;
    let decay = Matrix4::from_diagonal(&eig.eigenvalues.map(|l| (-l * t).exp()));
    // M^-1 D = D^{-1/2} S D^{1/2}, so exp(-M^-1 D t) = D^{-1/2} V exp(-L t) V^T D^{1/2}.
    let w_exact = w_ss
        + inv_sqrt_d
            * eig.eigenvectors
            * decay
            * eig.eigenvectors.transpose()
            * sqrt_d
            * (w0 - w_ss);
    let w_rk4 = Vector4::from_column_slice(&states.last().unwrap()[3..7]);
    let err = (w_rk4 - w_exact).amax();
    assert!(err < 1e-9, "RK4 vs exact: {err:e}");
}

#[test]
fn rigid_body_and_wheel_space_agree_without_rotation() {
    // Uniform friction and a purely translational torque keep the wheel-space
    // state on the range of J+ and theta at 0: the two models coincide.
    let pw = plant(PlantKind::WheelSpace, [0.4; 4]);
    let pr = plant(PlantKind::RigidBody, [0.4; 4]);
    let tau = pw.model.kinematics.pseudo_inverse * Vector3::new(1.0, 0.5, 0.0);
    let sw = run(&pw, &[0.0; 7], tau, 1e-3, 5000);
    let sr = run(&pr, &[0.0; 6], tau, 1e-3, 5000);
    for (a, b) in sw.iter().zip(&sr) {
        let (ma, mb) = (pw.measure(a), pr.measure(b));
        assert!((ma.pose - mb.pose).norm() < 1e-10);
        assert!((ma.velocity - mb.velocity).norm() < 1e-10);
    }
    assert!(pw.measure(sw.last().unwrap()).pose.x.abs() > 0.01);
}

#[test]
fn rigid_body_and_wheel_space_differ_when_turning() {
    // Without friction or torque, the rigid body keeps its world velocity (a
    // straight line) while (15), written in the body frame without the
    // omega x (m v) term, keeps its body velocity: a circle of radius v/omega.
    let pw = plant(PlantKind::WheelSpace, [0.0; 4]);
    let pr = plant(PlantKind::RigidBody, [0.0; 4]);
    let (v, omega) = (1.0, 0.5);
    let mut xw = vec![0.0; 7];
    let mut xr = vec![0.0; 6];
    pw.initial_state(&Vector3::zeros(), &Vector3::new(v, 0.0, omega), &mut xw);
    pr.initial_state(&Vector3::zeros(), &Vector3::new(v, 0.0, omega), &mut xr);
    let t = core::f64::consts::PI / omega; // half a turn
    let steps = 10_000;
    let h = t / steps as f64;
    let end_w = pw.measure(run(&pw, &xw, Vector4::zeros(), h, steps).last().unwrap());
    let end_r = pr.measure(run(&pr, &xr, Vector4::zeros(), h, steps).last().unwrap());
    assert!(
        (end_r.pose - Vector3::new(v * t, 0.0, omega * t)).norm() < 1e-8,
        "{:?}",
        end_r.pose
    );
    let radius = v / omega;
    assert!(
        (end_w.pose - Vector3::new(0.0, 2.0 * radius, omega * t)).norm() < 1e-8,
        "{:?}",
        end_w.pose
    );
}

#[test]
fn design_plant_equals_rigid_body_plant() {
    let pr = Plant {
        friction: ViscousFriction::paper(),
        disturbance: WheelDisturbance::paper(),
        ..plant(PlantKind::RigidBody, [0.0; 4])
    };
    let pd = Plant {
        kind: PlantKind::Design,
        ..pr.clone()
    };
    let x = [0.3, -0.2, 1.1, 0.5, -0.7, 0.9];
    let tau = Vector4::new(3.0, -1.0, 7.0, 2.0);
    let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
    for t in [0.0, 2.5, 9.0] {
        pr.derivative(t, &x, &tau, &mut a);
        pd.derivative(t, &x, &tau, &mut b);
        for i in 0..6 {
            assert!((a[i] - b[i]).abs() < 1e-13, "{i}: {} vs {}", a[i], b[i]);
        }
    }
}

#[test]
fn wheel_space_world_acceleration_matches_finite_difference() {
    let p = Plant {
        friction: ViscousFriction::paper(),
        ..plant(PlantKind::WheelSpace, [0.0; 4])
    };
    let x0 = spinning_start(&p);
    let tau = Vector4::new(3.0, -1.0, 7.0, 2.0);
    let h = 1e-5;
    let states = run(&p, &x0, tau, h, 2);
    let mut dx = [0.0; 7];
    p.derivative(h, &states[1], &tau, &mut dx);
    let acc = p.world_acceleration(&states[1], &dx);
    let fd = (p.measure(&states[2]).velocity - p.measure(&states[0]).velocity) / (2.0 * h);
    assert!((acc - fd).norm() < 1e-6, "{acc} vs {fd}");
}
