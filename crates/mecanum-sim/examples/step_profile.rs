//! Calls one controller step in a loop, for profilers:
//! `cargo run --release -p mecanum-sim --example step_profile -- fxafc-g 1000000`.

use mecanum_sim::ControllerId;
use mecanum_sim::bench::LoopFixture;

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
    let mut fixture = LoopFixture::new(kind);
    let started = std::time::Instant::now();
    let mut sink = 0.0;
    for _ in 0..n {
        sink += std::hint::black_box(fixture.controller_step())[0];
    }
    let ns = started.elapsed().as_nanos() as f64 / n as f64;
    println!("{} controller step: {ns:.1} ns ({sink:e})", kind.name());
}
