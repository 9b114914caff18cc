//! The README's result tables are the program's output: `reproduce` at its
//! defaults is run and its `claims.md` and `metrics.md` tables must appear
//! in the README as they are (apart from the wall-time column).

use std::process::Command;

/// The table rows of a Markdown text that start with `header`, with the
/// last cell (wall time) dropped when `drop_last` is set.
fn table(text: &str, header: &str, drop_last: bool) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with(header))
        .unwrap_or_else(|| panic!("no table starting with {header:?}"));
    lines[start..]
        .iter()
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            if drop_last {
                l.rsplitn(3, '|').nth(2).unwrap_or(l).to_string()
            } else {
                l.to_string()
            }
        })
        .collect()
}

#[test]
fn the_readme_tables_are_what_reproduce_prints() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let out = std::env::temp_dir().join(format!("mecanum-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_mecanum"))
        .args(["reproduce", "--out"])
        .arg(&out)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let claims = std::fs::read_to_string(out.join("claims.md")).unwrap();
    let metrics = std::fs::read_to_string(out.join("metrics.md")).unwrap();
    assert_eq!(
        table(&readme, "| # | claim |", false),
        table(&claims, "| # | claim |", false),
        "README's claims table differs from `reproduce`'s claims.md: update it from a fresh run"
    );
    assert_eq!(
        table(&readme, "| scenario | controller | rmse (m, rad) |", true),
        table(&metrics, "| scenario | controller | rmse (m, rad) |", true),
        "README's metrics table differs from `reproduce`'s metrics.md: update it from a fresh run"
    );
    let _ = std::fs::remove_dir_all(&out);
}
