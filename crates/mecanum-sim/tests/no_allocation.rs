//! A counting allocator proves that a controller step (output + state
//! derivative) and a whole closed-loop evaluation allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mecanum_control::{Controller, Fxafc, Measurement, Reference, Stsmc};
use mecanum_sim::simulation::closed_loop::ClosedLoop;
use nalgebra::Vector3;

struct Counting;
thread_local! {
    // Per thread, so tests running in parallel do not count each other.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    (r, ALLOCATIONS.with(Cell::get) - before)
}

fn step<C: Controller>(c: &C, state: &mut [f64], dstate: &mut [f64]) -> usize {
    let r = mecanum_control::Lemniscate::default().sample(1.0);
    let m = Measurement {
        pose: Vector3::new(4.0, 0.3, 0.1),
        velocity: Vector3::new(0.1, 0.4, 0.2),
    };
    c.initialize(0.0, &r, &m, state).unwrap();
    let ((), n) = count(|| {
        for _ in 0..100 {
            let ev = c.evaluate(1.0, state, &r, &m).unwrap();
            c.state_derivative(1.0, state, &ev, &m, &Vector3::new(0.5, -0.2, 0.1), dstate);
            for (x, dx) in state.iter_mut().zip(dstate.iter()) {
                *x += 1e-4 * dx;
            }
        }
    });
    n
}

#[test]
fn controller_steps_allocate_nothing() {
    let g = Fxafc::paper_fxafc_g();
    let mut s = vec![0.0; g.state_dimension()];
    let mut ds = vec![0.0; g.state_dimension()];
    assert_eq!(step(&g, &mut s, &mut ds), 0, "FXAFC-G step allocated");
    let model = mecanum_control::RobotModel::new(Default::default()).unwrap();
    let st = Stsmc::paper(model);
    let (mut s, mut ds) = ([0.0; 9], [0.0; 9]);
    assert_eq!(step(&st, &mut s, &mut ds), 0, "STSMC step allocated");
    // FXAFC-GS with the applied input clipped, so every part of it works.
    let gs = mecanum_control::FxafcGs::paper();
    let mut s = vec![0.0; gs.state_dimension()];
    let mut ds = vec![0.0; gs.state_dimension()];
    assert_eq!(step(&gs, &mut s, &mut ds), 0, "FXAFC-GS step allocated");
}

#[test]
fn closed_loop_evaluation_allocates_nothing() {
    let scenario = mecanum_sim::studies::bench::beyond_disturbed();
    // The scenario configures every controller of the registry (checked by
    // `bench::tests::the_fixture_scenario_configures_every_controller`).
    let plant = scenario.plant();
    let model = scenario.robot_model();
    // Every controller the scenario configures, as the runner dispatches it.
    for id in scenario.controller_ids() {
        let c = scenario.build_controller(id).unwrap();
        let mut sys = ClosedLoop::new(
            &plant,
            &c,
            &scenario.reference,
            &model,
            mecanum_sim::actuator::Actuator::ideal(12.0),
        );
        let n = sys.dimension();
        let mut x = vec![0.0; n];
        let mut dx = vec![0.0; n];
        sys.initialize(0.0, &Vector3::zeros(), &Vector3::zeros(), &mut x)
            .unwrap();
        let (_, allocations) = count(|| {
            for k in 0..100 {
                sys.evaluate(k as f64 * 1e-3, &x, &mut dx).unwrap();
            }
        });
        assert_eq!(allocations, 0, "{id}");
    }
}
