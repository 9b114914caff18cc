//! Markdown tables: headers and rows of cells, with the metric columns of
//! [`crate::simulation::metric_columns`] as the common part of every result table.

use crate::simulation::metric_columns::{METRIC_COLUMNS, MetricColumn, RunScore, headline_columns};

/// Which metric columns a table shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detail {
    /// The headline columns ([`MetricColumn::headline`]): what a terminal shows.
    Headline,
    /// Every column: what result files show.
    Full,
}

impl Detail {
    /// The metric columns of this detail, in order.
    pub fn columns(self) -> Vec<&'static MetricColumn> {
        match self {
            Detail::Headline => headline_columns().collect(),
            Detail::Full => METRIC_COLUMNS.iter().collect(),
        }
    }
}

/// A Markdown table under construction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    headers: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these leading headers.
    pub fn new<S: Into<String>>(headers: impl IntoIterator<Item = S>) -> Self {
        Table {
            headers: headers.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds headers after the present ones.
    pub fn headers<S: Into<String>>(mut self, headers: impl IntoIterator<Item = S>) -> Self {
        self.headers.extend(headers.into_iter().map(Into::into));
        self
    }

    /// Adds the headers of `columns`, each with its unit.
    pub fn metric_headers(self, columns: &[&MetricColumn]) -> Self {
        self.headers(columns.iter().map(|c| c.header_with_unit()))
    }

    /// Adds a row (one cell per header).
    pub fn row(&mut self, cells: Vec<String>) {
        debug_assert_eq!(cells.len(), self.headers.len(), "{:?}", self.headers);
        self.rows.push(cells);
    }

    /// The table as Markdown; a `|` inside a cell is escaped.
    pub fn markdown(&self) -> String {
        let line = |cells: &[String]| {
            let mut out = String::from("|");
            for c in cells {
                out.push(' ');
                out.push_str(&c.replace('|', "\\|"));
                out.push_str(" |");
            }
            out.push('\n');
            out
        };
        let mut out = line(&self.headers);
        out.push_str(&"|---".repeat(self.headers.len()));
        out.push_str("|\n");
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

/// The cells of `columns` for one run; steady-state figures of a run that
/// `stopped` are `-`.
pub fn metric_cells(columns: &[&MetricColumn], score: &RunScore, stopped: bool) -> Vec<String> {
    columns.iter().map(|c| c.cell(score, stopped)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_escapes_bars_and_has_one_rule_cell_per_header() {
        let mut t = Table::new(["a", "b"]);
        t.row(vec!["x|y".into(), "2".into()]);
        assert_eq!(t.markdown(), "| a | b |\n|---|---|\n| x\\|y | 2 |\n");
    }

    #[test]
    fn headline_columns_are_a_subset_in_the_same_order() {
        let full = Detail::Full.columns();
        let headline = Detail::Headline.columns();
        assert!(headline.len() < full.len());
        let positions: Vec<usize> = headline
            .iter()
            .map(|h| full.iter().position(|c| c.id == h.id).unwrap())
            .collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]));
    }
}
