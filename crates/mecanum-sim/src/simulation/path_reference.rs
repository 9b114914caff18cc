//! The `[reference]` table of a scenario: one of the analytic references of
//! the core (`[reference.lemniscate]`, `.circle`, `.constant`, as
//! [`AnyReference`]) or a path of one's own through time-stamped poses,
//! interpolated by [`SplinePath`]:
//!
//! ```toml
//! [reference.table]
//! file = "my-path.csv"      # relative to the scenario file; columns t,x,y,theta
//! boundary = "rest"         # rest (default: zero velocity at the ends) | natural
//! interpolation = "cubic"   # cubic (default) | pchip (no overshoot between poses)
//!
//! [reference.waypoints]     # or the poses in the file itself
//! t = [0.0, 5.0, 10.0, 15.0]
//! x = [0.0, 1.0, 1.0, 0.0]
//! y = [0.0, 0.0, 1.0, 1.0]
//! theta = [0.0, 0.0, 1.57, 1.57]
//! ```
//!
//! A table is read when the scenario is loaded ([`PathReference::load_table`]);
//! its problems are reported at the file and row.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mecanum_control::{AnyReference, Circle, ConstantPose, Lemniscate, Reference, ReferenceSample};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::simulation::input::{MAX_FILE_BYTES, ScenarioError, quoted, read_limited};
use crate::simulation::spline::{Boundary, Interpolation, Knot, SplinePath};

/// `[reference.table]`: poses from a CSV file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseTable {
    /// The CSV file (`t,x,y,theta`, s, m, m, rad; `#` starts a comment),
    /// relative to the scenario file.
    pub file: PathBuf,
    /// End conditions of the spline (default `rest`).
    #[serde(default)]
    pub boundary: Boundary,
    /// How the path runs between the poses (default `cubic`; `pchip`
    /// does not overshoot them).
    #[serde(default)]
    pub interpolation: Interpolation,
}

/// `[reference.waypoints]`: poses written in the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoints {
    /// Times, s, strictly increasing.
    pub t: Vec<f64>,
    /// `x` at each time, m.
    pub x: Vec<f64>,
    /// `y` at each time, m.
    pub y: Vec<f64>,
    /// `theta` at each time, rad (unwrapped: no jumps of 2 pi).
    pub theta: Vec<f64>,
    /// End conditions of the spline (default `rest`).
    #[serde(default)]
    pub boundary: Boundary,
    /// How the path runs between the poses (default `cubic`; `pchip`
    /// does not overshoot them).
    #[serde(default)]
    pub interpolation: Interpolation,
}

/// The reference a scenario tracks.
#[derive(Clone, Debug)]
pub enum PathReference {
    /// One of the core's analytic references.
    Analytic(AnyReference),
    /// A CSV table of poses; `path` is `None` until [`PathReference::load_table`].
    Table {
        /// The table's settings.
        table: PoseTable,
        /// The interpolated path.
        path: Option<Arc<SplinePath>>,
    },
    /// Waypoints of the scenario file.
    Waypoints {
        /// The waypoints.
        waypoints: Waypoints,
        /// The interpolated path; `None` if the waypoints are not a path
        /// (the scenario's validation says why).
        path: Option<Arc<SplinePath>>,
    },
}

impl PartialEq for PathReference {
    /// Equal references come from equal settings (the path follows from them).
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (PathReference::Analytic(a), PathReference::Analytic(b)) => a == b,
            (PathReference::Table { table: a, .. }, PathReference::Table { table: b, .. }) => {
                a == b
            }
            (
                PathReference::Waypoints { waypoints: a, .. },
                PathReference::Waypoints { waypoints: b, .. },
            ) => a == b,
            _ => false,
        }
    }
}

impl From<AnyReference> for PathReference {
    fn from(r: AnyReference) -> Self {
        PathReference::Analytic(r)
    }
}

impl Waypoints {
    /// The knots, or which entry is wrong: `(key inside the table, message)`.
    pub fn knots(&self) -> Result<Vec<Knot>, (String, String)> {
        let n = self.t.len();
        for (key, len) in [
            ("x", self.x.len()),
            ("y", self.y.len()),
            ("theta", self.theta.len()),
        ] {
            if len != n {
                return Err((
                    key.into(),
                    format!("has {len} entries and `t` has {n}: one pose per time"),
                ));
            }
        }
        Ok((0..n)
            .map(|k| (self.t[k], [self.x[k], self.y[k], self.theta[k]]))
            .collect())
    }

    /// The spline, or `(key, message)`.
    pub fn path(&self) -> Result<SplinePath, (String, String)> {
        let knots = self.knots()?;
        SplinePath::new(&knots, self.boundary, self.interpolation).map_err(|e| match e.knot {
            Some(k) => (
                format!("{}[{k}]", e.column.unwrap_or("t")),
                format!("waypoint {k}: {e}"),
            ),
            None => ("t".into(), e.to_string()),
        })
    }
}

impl PathReference {
    /// Reads a table's CSV (relative paths from `base`), so the reference can
    /// be sampled, and keeps its absolute path; a problem is located in the
    /// CSV file.
    pub fn load_table(&mut self, base: &Path) -> Result<(), ScenarioError> {
        let PathReference::Table { table, path } = self else {
            return Ok(());
        };
        let file = if table.file.is_absolute() {
            table.file.clone()
        } else {
            base.join(&table.file)
        };
        let text = read_limited(&file, MAX_FILE_BYTES, "pose tables")?;
        *path = Some(Arc::new(parse_pose_table(
            &text,
            &file,
            table.boundary,
            table.interpolation,
        )?));
        // The table keeps the file it was read from, absolute: a scenario
        // written back (Python's `to_toml`, overrides) is self-contained,
        // read the same from any directory.
        table.file = std::path::absolute(&file).unwrap_or(file);
        Ok(())
    }

    /// The poses a path passes through (its waypoints or table rows); none
    /// for an analytic reference.
    pub fn waypoints(&self) -> Vec<[f64; 3]> {
        match self {
            PathReference::Analytic(_) => Vec::new(),
            PathReference::Table { path, .. } | PathReference::Waypoints { path, .. } => {
                path.as_ref().map(|p| p.knot_poses()).unwrap_or_default()
            }
        }
    }

    /// The time span the reference is defined on, if it is a path.
    pub fn span(&self) -> Option<(f64, f64)> {
        match self {
            PathReference::Analytic(_) => None,
            PathReference::Table { path, .. } | PathReference::Waypoints { path, .. } => {
                path.as_ref().map(|p| p.span())
            }
        }
    }
}

/// Parses `t,x,y,theta` rows (any column order, extra columns ignored).
fn parse_pose_table(
    text: &str,
    file: &Path,
    boundary: Boundary,
    interpolation: Interpolation,
) -> Result<SplinePath, ScenarioError> {
    let name = file.display().to_string();
    let at = |message: String, span: Option<std::ops::Range<usize>>| {
        ScenarioError::at(&name, text, "", message, span)
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| at(format!("cannot read the header: {e}"), None))?
        .clone();
    if let Some(name) = crate::simulation::input::repeated_column(headers.iter()) {
        return Err(at(
            format!("the header names the column `{name}` twice; name each column once"),
            None,
        ));
    }
    let mut index = [0usize; 4];
    for (slot, column) in index.iter_mut().zip(["t", "x", "y", "theta"]) {
        *slot = headers.iter().position(|h| h == column).ok_or_else(|| {
            at(
                format!(
                    "the header has no `{column}` column; a pose table has the columns t,x,y,theta"
                ),
                None,
            )
        })?;
    }
    let mut knots = Vec::new();
    let mut spans = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| at(e.to_string(), None))?;
        let start = record.position().map(|p| p.byte() as usize).unwrap_or(0);
        let end = text[start..].find('\n').map_or(text.len(), |n| start + n);
        let row = |message: String| at(message, Some(start..end.max(start + 1)));
        let mut v = [0.0; 4];
        for (k, &col) in index.iter().enumerate() {
            let cell = record.get(col).unwrap_or("");
            v[k] = cell
                .parse()
                .map_err(|_| row(format!("{} is not a number", quoted(cell))))?;
        }
        knots.push((v[0], [v[1], v[2], v[3]]));
        spans.push(start..end.max(start + 1));
    }
    SplinePath::new(&knots, boundary, interpolation).map_err(|e| match e.knot {
        Some(k) => at(format!("row {}: {e}", k + 1), spans.get(k).cloned()),
        None => at(e.to_string(), None),
    })
}

impl Reference for PathReference {
    #[inline]
    fn sample(&self, t: f64) -> ReferenceSample {
        match self {
            PathReference::Analytic(r) => r.sample(t),
            PathReference::Table { path: Some(p), .. }
            | PathReference::Waypoints { path: Some(p), .. } => p.sample(t),
            // Scenarios are validated before they run: a path is always there.
            PathReference::Table { path: None, .. }
            | PathReference::Waypoints { path: None, .. } => {
                unreachable!("a pose table is read (and waypoints checked) when the scenario loads")
            }
        }
    }
}

const KINDS: &[&str] = &["lemniscate", "circle", "constant", "table", "waypoints"];

impl<'de> Deserialize<'de> for PathReference {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Kind;
        impl<'de> Visitor<'de> for Kind {
            type Value = PathReference;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("one reference table: lemniscate, circle, constant, table or waypoints")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PathReference, A::Error> {
                let Some(kind) = map.next_key::<String>()? else {
                    return Err(de::Error::custom(
                        "name the reference: [reference.lemniscate], .circle, .constant, .table or .waypoints",
                    ));
                };
                let reference = match kind.as_str() {
                    "lemniscate" => {
                        AnyReference::Lemniscate(map.next_value::<Lemniscate>()?).into()
                    }
                    "circle" => AnyReference::Circle(map.next_value::<Circle>()?).into(),
                    "constant" => AnyReference::Constant(map.next_value::<ConstantPose>()?).into(),
                    "table" => PathReference::Table {
                        table: map.next_value()?,
                        path: None,
                    },
                    "waypoints" => {
                        let waypoints: Waypoints = map.next_value()?;
                        let path = waypoints.path().ok().map(Arc::new);
                        PathReference::Waypoints { waypoints, path }
                    }
                    other => return Err(de::Error::unknown_variant(other, KINDS)),
                };
                if let Some(extra) = map.next_key::<String>()? {
                    return Err(de::Error::custom(format_args!(
                        "one reference only: `{kind}` and `{extra}` are both given"
                    )));
                }
                Ok(reference)
            }
        }
        d.deserialize_map(Kind)
    }
}

impl Serialize for PathReference {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            PathReference::Analytic(r) => r.serialize(s),
            PathReference::Table { table, .. } => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("table", table)?;
                m.end()
            }
            PathReference::Waypoints { waypoints, .. } => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("waypoints", waypoints)?;
                m.end()
            }
        }
    }
}
