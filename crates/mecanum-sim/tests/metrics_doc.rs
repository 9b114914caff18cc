//! `docs/metrics.md` documents every column of the result tables: each
//! column's machine name and header appear in one of its table rows, with
//! its unit.

use mecanum_sim::simulation::metric_columns::METRIC_COLUMNS;

#[test]
fn every_metric_column_is_documented_with_its_header_and_unit() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/metrics.md"
    ))
    .unwrap();
    let rows: Vec<&str> = doc.lines().filter(|l| l.starts_with("| `")).collect();
    let mut missing = Vec::new();
    for c in &METRIC_COLUMNS {
        let name = format!("`{}`", c.name);
        let Some(row) = rows.iter().find(|r| r.contains(&name)) else {
            missing.push(format!("{}: no row names it", c.name));
            continue;
        };
        let header = format!("({})", c.header);
        let unit = c.unit.symbol();
        if !row.contains(&header) || (!unit.is_empty() && !row.contains(&format!("| {unit} |"))) {
            missing.push(format!(
                "{}: its row lacks the header {:?} or the unit {unit:?}: {row}",
                c.name, c.header
            ));
        }
    }
    assert!(
        missing.is_empty(),
        "document these in docs/metrics.md:\n{}",
        missing.join("\n")
    );
}
