//! Step, horizon, recording and mode of one run.

use mecanum_control::PrescribedPerformance;
use mecanum_control::error::Num;
use mecanum_control::integrate::step_time;

use crate::simulation::scenario::schema::Scenario;
use crate::simulation::sensor::SensorSettings;
use crate::simulation::time_grid::{check_detail_window, is_multiple};
use mecanum_control::actuator::Actuator;

/// The most steps a run takes unless the user asks for more
/// (`--allow-long`): about 2 to 8 minutes of FXAFC-G on one core here.
pub const MAX_STEPS: u64 = 100_000_000;

/// Wall time per step measured here on one core, s: STSMC's RK4 step is
/// about 0.6 us, FXAFC-G's about 4.5 us (`mecanum bench`).
const STEP_COST: (f64, f64) = (0.5e-6, 5e-6);

/// A duration in words: `40 s`, `12 min`, `3.5 h`, `2.1 days`.
pub fn duration_words(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else if seconds < 5400.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 2.0 * 86400.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.1e} days", seconds / 86400.0)
    }
}

/// Steps of `dt` between two trace rows recorded every `record_interval`:
/// `max(1, round(record_interval / dt))`, so a row is recorded at least every step.
///
/// ```
/// assert_eq!(mecanum_sim::simulation::runner::trace_stride(0.01, 1e-4), 100);
/// assert_eq!(mecanum_sim::simulation::runner::trace_stride(1e-5, 1e-4), 1);
/// ```
pub fn trace_stride(record_interval: f64, dt: f64) -> u64 {
    ((record_interval / dt).round() as u64).max(1)
}

/// The most worker threads a command or the Python package starts.
pub const MAX_THREADS: usize = 256;

/// Checks a number of worker threads (`None`: one per core): at least 1 and
/// at most [`MAX_THREADS`]; the error says why, without naming the option.
pub fn check_threads(threads: Option<usize>) -> Result<(), String> {
    match threads {
        Some(0) => Err("give at least one thread".into()),
        Some(n) if n > MAX_THREADS => Err(format!(
            "at most {MAX_THREADS} (this machine has {} cores; more threads only wait for them)",
            std::thread::available_parallelism().map_or(1, |n| n.get())
        )),
        _ => Ok(()),
    }
}

/// The step limit a run is held to: [`MAX_STEPS`] unless the user asked
/// for longer (`--allow-long`, Python's `allow_long=True`).
pub fn step_limit(allow_long: bool) -> u64 {
    if allow_long { u64::MAX } else { MAX_STEPS }
}

/// The trace-byte limit a command or the Python package holds a run to:
/// [`MAX_TRACE_BYTES`] unless the user asked for more (`--allow-large`,
/// Python's `allow_large=True`).
pub fn trace_byte_limit(allow_large: bool) -> u64 {
    if allow_large {
        u64::MAX
    } else {
        MAX_TRACE_BYTES
    }
}

/// Refuses integrating `span` seconds at steps of `dt` if that takes more
/// than `limit` steps, naming the step count and a time estimate.
pub fn check_step_count(span: f64, dt: f64, limit: u64) -> Result<(), String> {
    let steps = (span / dt).round();
    if steps <= limit as f64 {
        return Ok(());
    }
    Err(format!(
        "the run takes {steps:.3e} steps ({} s at dt = {} s), about {} to {} of computing on one core; at most {limit:.0e} steps run without --allow-long: raise dt or shorten the run, or pass --allow-long if you mean it",
        Num(span),
        Num(dt),
        duration_words(steps * STEP_COST.0),
        duration_words(steps * STEP_COST.1),
        limit = limit as f64
    ))
}

/// The most bytes of trace rows one command writes to its files (or the
/// Python package keeps in memory) unless the user asks for more
/// (`--allow-large`, `allow_large=True`): 2 GB.
pub const MAX_TRACE_BYTES: u64 = 2_000_000_000;

/// Bytes of one row of a trace file, at most: 43 numbers of up to about 18
/// characters (the rows of the shipped runs' traces average 780).
pub const TRACE_FILE_ROW_BYTES: u64 = 800;

/// Bytes of one trace row held in memory ([`TraceSample`](crate::simulation::trace::TraceSample)).
pub const TRACE_MEMORY_ROW_BYTES: u64 =
    std::mem::size_of::<crate::simulation::trace::TraceSample>() as u64;

/// A size in words: `780 B`, `2.4 MB`, `7.2 GB`.
pub fn size_words(bytes: f64) -> String {
    match bytes {
        b if b < 1e3 => format!("{b:.0} B"),
        b if b < 1e6 => format!("{:.1} kB", b / 1e3),
        b if b < 1e9 => format!("{:.1} MB", b / 1e6),
        b if b < 1e12 => format!("{:.1} GB", b / 1e9),
        b => format!("{:.1e} TB", b / 1e12),
    }
}

/// Refuses recording `bytes` of trace rows (`rows` rows in all) if that is
/// more than `limit`, naming the size, how to shrink it and the switch
/// `allow` that accepts it. `where_` says where the rows go (`written to
/// trace files`, `kept in memory`).
pub fn check_trace_size(
    rows: f64,
    bytes: f64,
    where_: &str,
    limit: u64,
    allow: &str,
) -> Result<(), String> {
    if bytes <= limit as f64 {
        return Ok(());
    }
    Err(format!(
        "the trace takes {rows:.3e} rows, about {} {where_}; at most {} are recorded without {allow}: raise simulation.record_interval or shorten the run, or pass {allow} if you mean it",
        size_words(bytes),
        size_words(limit as f64),
    ))
}

/// Step, horizon and recording of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Step, s.
    pub dt: f64,
    /// Horizon, s.
    pub t_end: f64,
    /// Interval between trace rows, s.
    pub record_interval: f64,
    /// Start of the steady-state window, s.
    pub steady_state_from: f64,
    /// `settle_time` threshold.
    pub settle_threshold: f64,
    /// Window recorded at every step.
    pub detail_window: Option<[f64; 2]>,
    /// Torque limit, saturation mode and lag of the wheel drives.
    pub actuator: Actuator,
    /// The funnel every controller is scored against.
    pub scoring_funnel: PrescribedPerformance,
    /// Sampled-data mode: controller period and sensor; `None` = continuous.
    pub sampling: Option<Sampling>,
    /// Most trace rows kept in the response (beyond it every other row is
    /// dropped, repeatedly, so the whole run stays covered); the trace sink
    /// gets every row. `usize::MAX` keeps all (the default), 0 none.
    pub memory_rows: usize,
}

/// The sampled-data mode of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// Controller sample period `Ts`, s (a whole multiple of `dt`).
    pub period: f64,
    /// What the controller measures.
    pub sensor: SensorSettings,
}

impl Sampling {
    /// Plant substeps per controller sample, `round(Ts / dt)`.
    pub fn substeps(&self, dt: f64) -> u64 {
        ((self.period / dt).round() as u64).max(1)
    }
}

impl RunSettings {
    /// The settings a scenario file gives.
    pub fn from_scenario(s: &Scenario) -> Self {
        RunSettings {
            dt: s.simulation.dt,
            t_end: s.simulation.t_end,
            record_interval: s.simulation.record_interval,
            steady_state_from: s.simulation.steady_state_from,
            settle_threshold: s.simulation.settle_threshold,
            detail_window: s.simulation.detail_window,
            actuator: s.actuator,
            scoring_funnel: s.scoring_funnel(),
            sampling: s.sampling.map(|sampling| Sampling {
                period: sampling.period(),
                sensor: s.sensor.unwrap_or_default(),
            }),
            memory_rows: usize::MAX,
        }
    }

    /// Checks that the step fits: `dt <= t_end`, the horizon a whole number
    /// of steps and, in sampled mode, the sample period a whole number of
    /// steps and the horizon a whole number of periods. Returns what is wrong.
    pub fn check_steps(&self) -> Result<(), String> {
        if self.dt > self.t_end {
            return Err(format!(
                "step {} s is larger than the horizon {} s",
                self.dt, self.t_end
            ));
        }
        if !is_multiple(self.t_end, self.dt) {
            return Err(format!(
                "the horizon {} s is not a whole number of steps of {} s",
                self.t_end, self.dt
            ));
        }
        self.check_detail_window()?;
        if let Some(sampling) = &self.sampling {
            if !is_multiple(sampling.period, self.dt) {
                return Err(format!(
                    "the controller sample period {} s is not a whole multiple of the step {} s",
                    sampling.period, self.dt
                ));
            }
            if !is_multiple(self.t_end, sampling.period) {
                return Err(format!(
                    "the horizon {} s is not a whole number of controller sample periods ({} s)",
                    self.t_end, sampling.period
                ));
            }
        }
        Ok(())
    }

    /// Refuses a run of more than `limit` steps (an absurd horizon or step),
    /// naming the step count and a time estimate.
    pub fn check_step_count(&self, limit: u64) -> Result<(), String> {
        check_step_count(self.t_end, self.dt, limit)
    }

    /// Trace rows the run records, `floor(steps / stride) + 1` (the first
    /// row is at `t = 0`).
    pub fn trace_rows(&self) -> u64 {
        self.steps() / self.trace_stride() + 1
    }

    /// Refuses a detail window of more than
    /// [`crate::simulation::time_grid::MAX_DETAIL_STEPS`] steps.
    pub fn check_detail_window(&self) -> Result<(), String> {
        check_detail_window(self.detail_window, self.dt)
    }

    /// Steps between two trace rows, `max(1, round(record_interval / dt))`
    /// ([`trace_stride`]).
    pub fn trace_stride(&self) -> u64 {
        trace_stride(self.record_interval, self.dt)
    }

    /// Number of steps, `round(t_end / dt)`.
    pub fn steps(&self) -> u64 {
        (self.t_end / self.dt).round() as u64
    }

    /// The controller's sample period as the sampled-data runner steps it,
    /// `Ts = round(Ts / dt) dt`; `dt` without `[sampling]`.
    pub fn controller_period(&self) -> f64 {
        match &self.sampling {
            Some(sampling) => self.time(sampling.substeps(self.dt)),
            None => self.dt,
        }
    }

    /// The time of step `k`, `t_k = k dt` (computed, never accumulated).
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        step_time(0.0, self.dt, k)
    }
}
