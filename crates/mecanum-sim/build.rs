// With the `mujoco` feature: the binaries and tests find MuJoCo's library
// where they were built against it (`MUJOCO_DYNAMIC_LINK_DIR`, e.g. the
// directory `scripts/mujoco-lib` prints), without `LD_LIBRARY_PATH`.

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    match std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        Ok(dir) if std::path::Path::new(&dir).join("libmujoco.so").exists() => {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
        _ => panic!(
            "the `mujoco` feature needs MuJoCo 3.17.0's library: run \
             `export MUJOCO_DYNAMIC_LINK_DIR=$(bash scripts/mujoco-lib)` (it installs \
             MuJoCo from PyPI into target/mujoco) and build again; docs/mujoco.md"
        ),
    }
}
