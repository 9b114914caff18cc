//! `mecanum-bindgen INPUT.wasm OUT_DIR`: the JavaScript bridge of a
//! WebAssembly module built with wasm-bindgen, for `<script type="module">`
//! (what `wasm-bindgen --target web --out-dir OUT_DIR INPUT.wasm` writes,
//! TypeScript declarations included). `mecanum-bindgen --version` prints
//! the wasm-bindgen version it generates for.

use std::path::PathBuf;
use std::process::ExitCode;

use wasm_bindgen_cli_support::Bindgen;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [flag] if flag == "--version" => {
            println!("mecanum-bindgen {}", env!("CARGO_PKG_VERSION"));
            ExitCode::SUCCESS
        }
        [input, out_dir] => match generate(PathBuf::from(input), PathBuf::from(out_dir)) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("mecanum-bindgen: {input}: {e:#}");
                ExitCode::FAILURE
            }
        },
        _ => {
            eprintln!("usage: mecanum-bindgen INPUT.wasm OUT_DIR (or --version)");
            ExitCode::from(2)
        }
    }
}

/// `wasm-bindgen --target web`'s settings: the CLI's defaults where they
/// differ from the library's (TypeScript declarations on; the default
/// module path `new URL("..._bg.wasm", import.meta.url)` kept, which the
/// page's bundler follows).
fn generate(input: PathBuf, out_dir: PathBuf) -> Result<(), anyhow::Error> {
    let mut bindgen = Bindgen::new();
    bindgen.web(true)?;
    bindgen
        .input_path(input)
        .typescript(true)
        .omit_default_module_path(false)
        .generate(out_dir)
}
