//! Calls one controller step, or one closed-loop RK4 step, in a loop, for
//! profilers:
//!
//! ```text
//! cargo run --release -p mecanum-sim --example step_profile -- fxafc-g 1000000
//! cargo run --release -p mecanum-sim --example step_profile -- fxafc-g 100000 rk4
//! ```
//!
//! Instructions per step, independent of machine load: run it under
//! `valgrind --tool=callgrind` with two counts `N1 < N2` and take
//! `(I(N2) - I(N1)) / (N2 - N1)`, which cancels the fixture's set-up.

use mecanum_sim::ControllerId;
use mecanum_sim::studies::bench::LoopFixture;

fn main() {
    let mut args = std::env::args().skip(1);
    let kind = args
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(ControllerId::FxafcG);
    let n: u64 = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let rk4_mode = args.next().is_some_and(|m| m == "rk4");
    let mut fixture = LoopFixture::new(kind);
    let started = std::time::Instant::now();
    let mut sink = 0.0;
    if rk4_mode {
        let mut rk4 = fixture.rk4();
        let start = fixture.state.clone();
        for _ in 0..n {
            sink += std::hint::black_box(fixture.closed_loop_rk4_step(&mut rk4, &start, 1e-3));
        }
    } else {
        for _ in 0..n {
            sink += std::hint::black_box(fixture.controller_step())[0];
        }
    }
    let ns = started.elapsed().as_nanos() as f64 / n as f64;
    let what = if rk4_mode {
        "closed-loop RK4 step"
    } else {
        "controller step"
    };
    println!("{} {what}: {ns:.1} ns ({sink:e})", kind.name());
}
