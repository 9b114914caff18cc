//! The simulator's build script, so that the CLI's binaries and tests also
//! find MuJoCo's library with the `mujoco` feature (a library's
//! `rustc-link-arg` reaches only its own package's targets).

include!("../mecanum-sim/build.rs");
