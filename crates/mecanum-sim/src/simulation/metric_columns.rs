//! The figures of a run as table columns, each defined once: its name, its
//! header, its unit, how a table writes it, whether the sweep summary gives
//! its quantiles, and how it is read off a run's [`Metrics`].
//!
//! Every result table is built from [`METRIC_COLUMNS`]: `metrics.md`,
//! `compare.md` and the ablation table of the CLI, the terminal tables (the
//! [`MetricColumn::headline`] columns), the sweep's `runs.csv`,
//! `runs.jsonl` ([`crate::studies::sweep::RowMetrics`]) and `summary.md`, and the
//! Python package's tables. A figure added to [`Metrics`] and given an entry
//! here appears in all of them.

use std::fmt;

use crate::simulation::metrics::Metrics;

/// What a column's value is read from: a run's metrics and what the caller
/// knows besides.
#[derive(Clone, Copy, Debug)]
pub struct RunScore<'a> {
    /// The run's metrics (up to its stop, if it stopped).
    pub metrics: &'a Metrics,
    /// The time the run stopped, if it stopped early, s.
    pub stopped_at: Option<f64>,
    /// The final width `eta_inf` of the scoring funnel (m or rad).
    pub eta_inf: f64,
    /// The sample's reference torque margin, N m, where known (sweeps;
    /// [`crate::studies::feasibility::reference_torque_margin`]).
    pub reference_torque_margin: Option<f64>,
}

/// The unit of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A ratio or a pure number.
    Dimensionless,
    /// Seconds.
    Seconds,
    /// Metres on `x`, `y` and radians on `theta` (an error of the pose).
    Pose,
    /// Metres.
    Metres,
    /// Radians.
    Radians,
    /// Radians per second (a wheel speed).
    AngularSpeed,
    /// Metres per second.
    Speed,
    /// Newton metres (a wheel torque).
    Torque,
    /// Newton metres per second (a torque rate).
    TorqueRate,
    /// `N^2 m^2 s`: the time integral of a squared torque.
    TorqueSquaredTime,
    /// A share, written as a percentage.
    Share,
    /// A count of integration steps.
    Steps,
}

impl Unit {
    /// The unit as written in a header: `s`, `N m`, `m, rad`; empty for none.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Dimensionless | Unit::Steps => "",
            Unit::Seconds => "s",
            Unit::Pose => "m, rad",
            Unit::Metres => "m",
            Unit::Radians => "rad",
            Unit::AngularSpeed => "rad/s",
            Unit::Speed => "m/s",
            Unit::Torque => "N m",
            Unit::TorqueRate => "N m/s",
            Unit::TorqueSquaredTime => "N^2 m^2 s",
            Unit::Share => "%",
        }
    }
}

/// How a human-readable table writes a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Scientific notation with this many decimals: `3.261e-8`.
    Scientific(usize),
    /// Fixed notation with this many decimals, scientific when the value is
    /// huge or tiny (a diverging run must not print 300 digits).
    Fixed(usize),
    /// A share as a percentage with this many decimals: `6.18%`.
    Percent(usize),
    /// A time with 3 decimals; an absent value is `never` (a settle time).
    Time,
    /// An integer.
    Count,
}

impl Style {
    /// The value as a table cell; `-` where absent (`never` for a time).
    pub fn format(self, value: Option<f64>) -> String {
        let Some(v) = value else {
            return if self == Style::Time { "never" } else { "-" }.into();
        };
        match self {
            Style::Scientific(d) => format!("{v:.d$e}"),
            Style::Fixed(d) => fixed(v, d),
            Style::Percent(d) => format!("{:.d$}%", 100.0 * v),
            Style::Time => format!("{v:.3}"),
            Style::Count => format!("{v}"),
        }
    }
}

/// Fixed notation with `decimals`, or scientific when the value is huge or
/// tiny (a diverging run must not print 200-digit numbers).
///
/// ```
/// use mecanum_sim::simulation::metric_columns::fixed;
/// assert_eq!(fixed(1.31, 3), "1.310");
/// assert_eq!(fixed(2.797e6, 1), "2.797e6");
/// ```
pub fn fixed(v: f64, decimals: usize) -> String {
    if v.is_finite() && (v == 0.0 || (1e-3..1e6).contains(&v.abs())) {
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// Which runs of a controller the sweep summary takes a figure's quantiles
/// over (`p05 / p50 / p95 / max`), if any.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Summary {
    /// No quantiles.
    None,
    /// Over the successful runs; a run without the value counts as `absent`
    /// (infinite for a settle time that never came, NaN otherwise).
    Succeeded {
        /// The value of a run that has none.
        absent: f64,
    },
    /// Over the finished runs (successful or widened), those with the value.
    Finished,
}

/// One figure of a run as a table column.
#[derive(Clone, Copy)]
pub struct MetricColumn {
    /// Which figure.
    pub id: MetricId,
    /// The machine name: the CSV header and the key of a sweep row (`ss_rmse`).
    pub name: &'static str,
    /// The header of a human-readable table, without the unit (`TV rate`).
    pub header: &'static str,
    /// What it means, for the tables' legends and the docs.
    pub meaning: &'static str,
    /// Its unit.
    pub unit: Unit,
    /// How a human-readable table writes it.
    pub style: Style,
    /// Shown in the short tables a terminal prints, not only in files.
    pub headline: bool,
    /// A steady-state figure: shown as `-` for a run that stopped early,
    /// whose steady-state window is missing or cut short.
    pub steady_state: bool,
    /// Whether, and over which runs, the sweep summary gives quantiles.
    pub summary: Summary,
    /// The value of a run; `None` where not finite or not defined.
    pub value: fn(&RunScore) -> Option<f64>,
}

impl fmt::Debug for MetricColumn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

impl MetricColumn {
    /// The header with its unit: `TV rate (N m/s)`, `ss_rmse (m, rad)`.
    pub fn header_with_unit(&self) -> String {
        match self.unit.symbol() {
            "" | "%" => self.header.to_string(),
            unit => format!("{} ({unit})", self.header),
        }
    }

    /// The value as a human-readable cell; `-` for a steady-state figure of
    /// a run that stopped (`stopped`), and a steady-state figure marked `*`
    /// when its window opened before the run settled
    /// ([`crate::simulation::metrics::OverallMetrics::steady_state_in_transient`]).
    pub fn cell(&self, score: &RunScore, stopped: bool) -> String {
        if stopped && self.steady_state {
            "-".into()
        } else if self.steady_state && score.metrics.overall.steady_state_in_transient {
            format!("{}*", self.style.format((self.value)(score)))
        } else {
            self.style.format((self.value)(score))
        }
    }
}

/// `Some(v)` if finite.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The largest of a figure over the three axes.
fn max_over_axes(
    s: &RunScore,
    f: fn(&crate::simulation::metrics::AxisMetrics) -> f64,
    start: f64,
) -> f64 {
    s.metrics.axes.iter().map(f).fold(start, f64::max)
}

macro_rules! metric_columns {
    ($(
        $(#[doc = $doc:literal])*
        $id:ident = $name:literal, $header:literal, $unit:expr, $style:expr,
        headline: $headline:literal, steady: $steady:literal, summary: $summary:expr,
        $value:expr;
    )*) => {
        /// Which figure of a run (the identity of a [`MetricColumn`]).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum MetricId {
            $($(#[doc = $doc])* $id,)*
        }

        /// The names of [`METRIC_COLUMNS`], in order.
        pub const METRIC_NAMES: [&str; [$($name),*].len()] = [$($name),*];

        /// Every figure, in the order of the tables' columns.
        pub const METRIC_COLUMNS: [MetricColumn; [$($name),*].len()] = [$(
            MetricColumn {
                id: MetricId::$id,
                name: $name,
                header: $header,
                meaning: concat!($($doc),*),
                unit: $unit,
                style: $style,
                headline: $headline,
                steady_state: $steady,
                summary: $summary,
                value: $value,
            },
        )*];
    };
}

metric_columns! {
    /// RMS of the error over the whole run, the three axes together:
    /// `sqrt(mean(e1^2 + e2^2 + e3^2))` (metres and radians added).
    Rmse = "rmse", "rmse", Unit::Pose, Style::Fixed(4),
        headline: true, steady: false, summary: Summary::None,
        |s| finite(s.metrics.overall.rmse);
    /// RMS of the error over the steady-state window `t >= steady_state_from`.
    SsRmse = "ss_rmse", "ss_rmse", Unit::Pose, Style::Scientific(3),
        headline: true, steady: true, summary: Summary::Succeeded { absent: f64::NAN },
        |s| finite(s.metrics.overall.ss_rmse);
    /// Steady-state RMS error of `x`.
    SsRmseX = "ss_rmse_x", "ss_rmse x", Unit::Metres, Style::Scientific(2),
        headline: false, steady: true, summary: Summary::None,
        |s| finite(s.metrics.axes[0].ss_rmse);
    /// Steady-state RMS error of `y`.
    SsRmseY = "ss_rmse_y", "ss_rmse y", Unit::Metres, Style::Scientific(2),
        headline: false, steady: true, summary: Summary::None,
        |s| finite(s.metrics.axes[1].ss_rmse);
    /// Steady-state RMS error of `theta`.
    SsRmseTheta = "ss_rmse_theta", "ss_rmse theta", Unit::Radians, Style::Scientific(2),
        headline: false, steady: true, summary: Summary::None,
        |s| finite(s.metrics.axes[2].ss_rmse);
    /// The first time after which every axis stays within the settle
    /// threshold to the end (never: absent).
    SettleTime = "settle_time", "settle", Unit::Seconds, Style::Time,
        headline: true, steady: false, summary: Summary::Succeeded { absent: f64::INFINITY },
        |s| s.metrics.overall.settle_time;
    /// `min_t min_i (eta_i(t) - |e_i(t)|)` with the scoring funnel: negative
    /// if the error left it.
    BoundMargin = "bound_margin", "min(eta - abs e)", Unit::Pose, Style::Scientific(3),
        headline: true, steady: false, summary: Summary::None,
        |s| finite(s.metrics.axes.iter().map(|a| a.bound_margin).fold(f64::INFINITY, f64::min));
    /// `max_t max_i |e_i| / eta_i`: 1 or more if the error reached the funnel.
    MaxAbsZ = "max_abs_z", "max abs e/eta", Unit::Dimensionless, Style::Fixed(3),
        headline: false, steady: false, summary: Summary::None,
        |s| finite(max_over_axes(s, |a| a.max_abs_z, 0.0));
    /// `max_i (steady-state max |e_i|) / eta_inf`: at most 1 if the steady
    /// state stayed within the funnel's final width on every axis.
    SsMaxAbsOverEtaInf = "ss_max_abs_over_eta_inf", "ss max abs e / eta_inf", Unit::Dimensionless, Style::Scientific(2),
        headline: false, steady: true, summary: Summary::None,
        |s| finite(max_over_axes(s, |a| a.ss_max_abs, 0.0) / s.eta_inf);
    /// `max_i max_t rho_i / eta_i`: how far the controller widened its own
    /// funnel (1 = never; FXAFC-GS only).
    MaxWideningRatio = "max_widening_ratio", "max rho/eta", Unit::Dimensionless, Style::Fixed(3),
        headline: false, steady: false, summary: Summary::Finished,
        |s| finite(max_over_axes(s, |a| a.widening.max_ratio, 1.0));
    /// `max_i` of the time with `rho_i > eta_i`.
    TimeWidened = "time_widened", "time widened", Unit::Seconds, Style::Fixed(3),
        headline: false, steady: false, summary: Summary::Finished,
        |s| finite(max_over_axes(s, |a| a.widening.time_widened, 0.0));
    /// The torque margin of following the reference exactly over the
    /// steady-state window: negative if no controller can track there
    /// (sweeps only).
    ReferenceTorqueMargin = "reference_torque_margin", "reference torque margin", Unit::Torque, Style::Fixed(3),
        headline: false, steady: false, summary: Summary::None,
        |s| s.reference_torque_margin;
    /// Largest applied wheel torque `max |tau_i|`.
    MaxAbsTau = "max_abs_tau", "max abs tau", Unit::Torque, Style::Fixed(1),
        headline: false, steady: false, summary: Summary::None,
        |s| finite(s.metrics.torque.max_abs_tau);
    /// Largest commanded wheel torque before saturation.
    MaxAbsTauCmd = "max_abs_tau_cmd", "max abs tau_cmd", Unit::Torque, Style::Fixed(1),
        headline: true, steady: false, summary: Summary::Succeeded { absent: f64::NAN },
        |s| finite(s.metrics.torque.max_abs_tau_cmd);
    /// Share of the steps with any wheel at the torque limit.
    SatFraction = "sat_fraction", "saturated", Unit::Share, Style::Percent(2),
        headline: true, steady: false, summary: Summary::None,
        |s| finite(s.metrics.torque.sat_fraction);
    /// Share of the steady-state window's steps with any wheel at the limit.
    SsSatFraction = "ss_sat_fraction", "ss saturated", Unit::Share, Style::Percent(2),
        headline: false, steady: true, summary: Summary::Succeeded { absent: f64::NAN },
        |s| finite(s.metrics.torque.ss_sat_fraction);
    /// Torque variation rate over the steady-state window: `sum_wheels
    /// sum_k |tau(t_{k+1}) - tau(t_k)|` divided by the window's length.
    ChatteringTvRate = "chattering_tv_rate", "TV rate", Unit::TorqueRate, Style::Fixed(3),
        headline: true, steady: true, summary: Summary::Succeeded { absent: f64::NAN },
        |s| finite(s.metrics.torque.chattering_tv_rate);
    /// Control energy `sum_wheels sum_k tau_i^2 dt`.
    Energy = "energy", "energy", Unit::TorqueSquaredTime, Style::Scientific(3),
        headline: true, steady: false, summary: Summary::None,
        |s| finite(s.metrics.torque.energy);
    /// `max_t max_i |F_i| / (mu N_i)`: the largest floor force a wheel
    /// transmitted against the most the floor's friction gives (its static
    /// load `m g / 4` times `plant.floor_friction`; on MuJoCo its measured
    /// load). Above 1 the motion asks more than the floor gives: a real
    /// wheel slips. On the plants given by equations it is what the motion
    /// asks; on MuJoCo it is measured and cannot pass 1.
    PeakTraction = "peak_traction", "peak traction", Unit::Dimensionless, Style::Fixed(3),
        headline: true, steady: false, summary: Summary::Finished,
        |s| finite(s.metrics.grip.peak_traction_ratio);
    /// Share of the steps with a wheel at or above the floor's limit
    /// (traction ratio 0.99 or more).
    GripLimited = "grip_limited", "grip-limited", Unit::Share, Style::Percent(2),
        headline: false, steady: false, summary: Summary::None,
        |s| finite(s.metrics.grip.grip_limited_fraction);
    /// The fastest a wheel's contact slid on the floor (MuJoCo only: the
    /// other plants roll ideally).
    PeakSlipSpeed = "peak_slip_speed", "peak slip", Unit::Speed, Style::Scientific(2),
        headline: false, steady: false, summary: Summary::None,
        |s| s.metrics.grip.peak_slip_speed.and_then(finite);
    /// Integration steps taken.
    Steps = "steps", "steps", Unit::Steps, Style::Count,
        headline: false, steady: false, summary: Summary::None,
        |s| Some(s.metrics.steps as f64);
    /// The time the run stopped, if it stopped early.
    StoppedAt = "stopped_at", "stopped at", Unit::Seconds, Style::Fixed(3),
        headline: false, steady: false, summary: Summary::None,
        |s| s.stopped_at;
}

impl MetricId {
    /// The column named `name` (`ss_rmse`), if any.
    pub fn from_name(name: &str) -> Option<MetricId> {
        METRIC_COLUMNS.iter().find(|c| c.name == name).map(|c| c.id)
    }

    /// Its column.
    pub fn column(self) -> &'static MetricColumn {
        &METRIC_COLUMNS[self as usize]
    }

    /// Its machine name (`ss_rmse`).
    pub fn name(self) -> &'static str {
        self.column().name
    }
}

/// The headline columns: what a terminal's short tables show.
pub fn headline_columns() -> impl Iterator<Item = &'static MetricColumn> {
    METRIC_COLUMNS.iter().filter(|c| c.headline)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_in_the_order_of_their_ids_with_unique_names() {
        for (i, c) in METRIC_COLUMNS.iter().enumerate() {
            assert_eq!(c.id as usize, i, "{}", c.name);
            assert_eq!(c.id.column().name, c.name);
            assert!(!c.meaning.is_empty(), "{} has no meaning", c.name);
        }
        let mut names: Vec<_> = METRIC_COLUMNS.iter().map(|c| c.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), METRIC_COLUMNS.len());
    }

    #[test]
    fn cells_follow_their_style_and_the_stop() {
        let mut metrics = Metrics::default();
        metrics.torque.sat_fraction = 0.0618;
        metrics.torque.chattering_tv_rate = 1.31;
        let score = RunScore {
            metrics: &metrics,
            stopped_at: None,
            eta_inf: 0.01,
            reference_torque_margin: None,
        };
        assert_eq!(MetricId::SatFraction.column().cell(&score, false), "6.18%");
        assert_eq!(
            MetricId::ChatteringTvRate.column().cell(&score, false),
            "1.310"
        );
        assert_eq!(MetricId::ChatteringTvRate.column().cell(&score, true), "-");
        assert_eq!(MetricId::SettleTime.column().cell(&score, false), "never");
        assert_eq!(
            MetricId::ReferenceTorqueMargin.column().cell(&score, false),
            "-"
        );
        assert_eq!(
            MetricId::ChatteringTvRate.column().header_with_unit(),
            "TV rate (N m/s)"
        );
        // A steady state measured in the transient is marked, and only the
        // steady-state figures are.
        let mut transient = metrics;
        transient.overall.steady_state_in_transient = true;
        let score = RunScore {
            metrics: &transient,
            ..score
        };
        assert_eq!(
            MetricId::ChatteringTvRate.column().cell(&score, false),
            "1.310*"
        );
        assert_eq!(MetricId::SatFraction.column().cell(&score, false), "6.18%");
    }
}
