//! The trace: one recorded row of a run ([`TraceSample`], made from a
//! [`crate::simulation::step::StepSample`] every record interval) and the
//! columns a run's rows have ([`TraceColumns`]). The files layer writes it
//! as CSV or MCAP.

use serde::Serialize;

/// One recorded sample of a closed-loop run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TraceSample {
    /// Time, s.
    pub t: f64,
    /// `q = (x, y, theta)`.
    pub pose: [f64; 3],
    /// `qdot`.
    pub velocity: [f64; 3],
    /// `q_d`.
    pub reference: [f64; 3],
    /// `e = q - q_d`.
    pub error: [f64; 3],
    /// The scoring funnel `eta(t)` (FXAFC-G's), per axis.
    pub bound: [f64; 3],
    /// The funnel the controller enforced, `rho(t)`: FXAFC-GS's widened
    /// funnel; `eta(t)` for the other controllers.
    pub funnel: [f64; 3],
    /// Applied (saturated) wheel torques, N m.
    pub torque: [f64; 4],
    /// Commanded wheel torques before saturation, N m.
    pub torque_command: [f64; 4],
    /// The 3-D command `taubar`.
    pub command: [f64; 3],
    /// `taubar_applied = R J M^-1 tau_sat`.
    pub applied_input: [f64; 3],
    /// The observer's `dhat`.
    pub disturbance_estimate: [f64; 3],
    /// The true lumped disturbance `qddot - F(theta) qdot - taubar_applied`.
    pub lumped_disturbance: [f64; 3],
    /// Wheel speeds, rad/s.
    pub wheel_speeds: [f64; 4],
    /// Each wheel's traction ratio `|F_i| / (mu N_i)` ([`crate::simulation::grip`]).
    pub traction_ratio: [f64; 4],
}

impl TraceSample {
    /// CSV column names, in the order of [`TraceSample::values`].
    pub const COLUMNS: [&'static str; 47] = [
        "t",
        "x",
        "y",
        "theta",
        "xdot",
        "ydot",
        "thetadot",
        "x_ref",
        "y_ref",
        "theta_ref",
        "e1",
        "e2",
        "e3",
        "eta1",
        "eta2",
        "eta3",
        "tau1",
        "tau2",
        "tau3",
        "tau4",
        "tau_cmd1",
        "tau_cmd2",
        "tau_cmd3",
        "tau_cmd4",
        "taubar1",
        "taubar2",
        "taubar3",
        "taubar_applied1",
        "taubar_applied2",
        "taubar_applied3",
        "dhat1",
        "dhat2",
        "dhat3",
        "dtrue1",
        "dtrue2",
        "dtrue3",
        "w1",
        "w2",
        "w3",
        "w4",
        "traction1",
        "traction2",
        "traction3",
        "traction4",
        "rho1",
        "rho2",
        "rho3",
    ];

    /// Number of meaningful columns.
    pub const WIDTH: usize = 47;

    /// The columns a trace of `columns` has, in order: [`TraceSample::COLUMNS`]
    /// without the last three (`rho1`-`rho3`) for a controller without a funnel.
    pub fn columns(columns: TraceColumns) -> &'static [&'static str] {
        &Self::COLUMNS[..columns.len()]
    }

    /// The values, in the order of [`TraceSample::COLUMNS`].
    pub fn values(&self) -> [f64; Self::WIDTH] {
        let mut out = [0.0; Self::WIDTH];
        let mut i = 0;
        let mut put = |xs: &[f64]| {
            for &x in xs {
                out[i] = x;
                i += 1;
            }
        };
        put(&[self.t]);
        put(&self.pose);
        put(&self.velocity);
        put(&self.reference);
        put(&self.error);
        put(&self.bound);
        put(&self.torque);
        put(&self.torque_command);
        put(&self.command);
        put(&self.applied_input);
        put(&self.disturbance_estimate);
        put(&self.lumped_disturbance);
        put(&self.wheel_speeds);
        put(&self.traction_ratio);
        put(&self.funnel);
        out
    }
}

/// Which columns a run's trace has. The controller's own funnel `rho(t)`
/// (`rho1`-`rho3`) is written only for a controller that has a funnel
/// (FXAFC-G, FXAFC-GS); for the others it would only repeat `eta`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum TraceColumns {
    /// Every column of [`TraceSample::COLUMNS`].
    #[default]
    WithOwnFunnel,
    /// Without `rho1`-`rho3`.
    WithoutOwnFunnel,
}

impl TraceColumns {
    /// The columns for a controller that has a funnel (`true`) or not.
    pub fn for_funnel(has_funnel: bool) -> TraceColumns {
        if has_funnel {
            TraceColumns::WithOwnFunnel
        } else {
            TraceColumns::WithoutOwnFunnel
        }
    }

    /// How many columns a row has.
    pub fn len(self) -> usize {
        match self {
            TraceColumns::WithOwnFunnel => TraceSample::WIDTH,
            TraceColumns::WithoutOwnFunnel => TraceSample::WIDTH - 3,
        }
    }

    /// Never: a trace has at least the time column (for clippy's `len` rule).
    pub fn is_empty(self) -> bool {
        false
    }
}
