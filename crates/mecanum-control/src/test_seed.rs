//! The property tests' configuration: a fixed seed, so `cargo test` checks
//! the same cases on every run and a failure in CI reproduces here.
//!
//! `PROPTEST_RNG_SEED=N` and `PROPTEST_CASES=N` explore other and more cases
//! (`PROPTEST_RNG_SEED=$RANDOM PROPTEST_CASES=1000000 cargo test -p mecanum-control`).

use proptest::test_runner::{Config, RngSeed};

/// The default configuration with the project's seed unless
/// `PROPTEST_RNG_SEED` is set (cases from `PROPTEST_CASES`, default 256).
pub fn seeded() -> Config {
    let defaults = Config::default();
    let rng_seed = match defaults.rng_seed {
        RngSeed::Random => RngSeed::Fixed(20261212),
        chosen => chosen,
    };
    Config {
        rng_seed,
        ..defaults
    }
}
