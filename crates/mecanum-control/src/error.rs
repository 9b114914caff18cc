//! Error types of the controller core: small `Copy` enums carrying data.

use core::fmt;

/// Which quantity a [`ParameterError`] is about, for messages.
pub type ParameterName = &'static str;

/// A parameter that fails a validity check (the checks of docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParameterError {
    /// A value that must be finite and strictly positive is not.
    NotPositive {
        /// The parameter's name (as in the scenario file).
        name: ParameterName,
        /// The value given.
        value: f64,
    },
    /// A value that must be finite and non-negative is not.
    Negative {
        /// The parameter's name.
        name: ParameterName,
        /// The value given.
        value: f64,
    },
    /// A value that must be finite is NaN or infinite.
    NotFinite {
        /// The parameter's name.
        name: ParameterName,
    },
    /// `2q - 1 = numerator / denominator` is not a ratio of odd integers > 1.
    OddPower {
        /// Numerator given.
        numerator: u32,
        /// Denominator given.
        denominator: u32,
    },
    /// A fixed-time exponent outside its range (`0 < mu < 1 < nu`).
    ExponentRange {
        /// The parameter's name.
        name: ParameterName,
        /// The value given.
        value: f64,
    },
    /// `mu2 != 2 mu1 - 1` or `nu2 != 2 nu1 - 1` (the FXESO of (33)).
    ExponentRelation {
        /// The dependent exponent's name (`mu2` or `nu2`).
        name: ParameterName,
        /// The value given.
        value: f64,
        /// The value required by the relation.
        required: f64,
    },
    /// The inertia matrix `M` is numerically singular: the wheel inertia is
    /// negligible against the body's mass or yaw inertia.
    IllConditioned {
        /// The body parameter that dwarfs the wheel inertia (`mass` or `yaw_inertia`).
        name: ParameterName,
        /// Its value.
        value: f64,
        /// `I_M` given.
        wheel_inertia: f64,
    },
    /// Valid values that still give a singular or non-finite model (too small or too large).
    Degenerate {
        /// What cannot be built, and why.
        what: ParameterName,
    },
    /// An observer error matrix `[[-g1, 1], [-g2, 0]]` is not Hurwitz.
    NotHurwitz {
        /// `"P1"`, `"P2"` or `"linear ESO"`.
        matrix: ParameterName,
        /// Names of its two gains, e.g. `("k_x", "k_d")` (field names).
        gains: (ParameterName, ParameterName),
        /// Their values.
        values: (f64, f64),
    },
    /// The funnel needs `eta0 > eta_inf > 0`.
    FunnelOrder {
        /// `eta0` given.
        eta0: f64,
        /// `eta_inf` given.
        eta_inf: f64,
    },
    /// A fuzzy input has no sets, or more than the supported maximum.
    FuzzySetCount {
        /// Input index (0 = theta, 1 = xdot, 2 = ydot, 3 = thetadot).
        input: usize,
        /// The count given.
        count: usize,
        /// The supported maximum.
        max: usize,
    },
    /// A fuzzy input's centres are not strictly increasing.
    FuzzyCentreOrder {
        /// Input index (0 = theta, 1 = xdot, 2 = ydot, 3 = thetadot).
        input: usize,
        /// 0-based index of the first centre not above its predecessor.
        index: usize,
    },
    /// A fuzzy set narrower than the narrowest supported (the fuzzy
    /// basis's `MIN_SPREAD`).
    FuzzySpread {
        /// Input index.
        input: usize,
        /// The spread given.
        value: f64,
        /// The narrowest spread supported.
        min: f64,
    },
    /// The full rule grid is larger than supported.
    FuzzyRuleCount {
        /// Rules requested.
        rules: usize,
        /// The supported maximum.
        max: usize,
    },
    /// A value that must lie strictly between two bounds does not.
    OutsideInterval {
        /// The parameter's name.
        name: ParameterName,
        /// The value given.
        value: f64,
        /// The lower bound (excluded).
        low: f64,
        /// The upper bound (excluded).
        high: f64,
    },
    /// A table that breaks a rule of the controller it configures (a part
    /// it needs but lacks, or one it does not take).
    TableRule {
        /// The part at fault (e.g. `funnel`, `saturation`).
        name: ParameterName,
        /// What the rule is, as a sentence.
        message: &'static str,
    },
    /// A caller-provided state buffer has the wrong length.
    StateLength {
        /// Length given.
        given: usize,
        /// Length required.
        required: usize,
    },
}

impl fmt::Display for ParameterError {
    /// One message per variant, naming the value and what is allowed (the
    /// function is as long as the enum has variants).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParameterError::NotPositive { name, value } => {
                write!(f, "`{name}` must be finite and > 0, got {}", Num(value))
            }
            ParameterError::Negative { name, value } => {
                write!(f, "`{name}` must be finite and >= 0, got {}", Num(value))
            }
            ParameterError::NotFinite { name } => write!(
                f,
                "`{name}` must be a finite number (TOML's nan and inf are not allowed)"
            ),
            ParameterError::OddPower {
                numerator,
                denominator,
            } => write!(
                f,
                "2q - 1 = {numerator}/{denominator} must be a ratio of odd integers greater than 1 (e.g. 5/3)"
            ),
            ParameterError::ExponentRange { name, value } => write!(
                f,
                "`{name}` = {} is out of range: need 0 < mu1, mu2 < 1 < nu1, nu2",
                Num(value)
            ),
            ParameterError::ExponentRelation {
                name,
                value,
                required,
            } => write!(
                f,
                "`{name}` = {} breaks the FXESO relation: it must equal {} (mu2 = 2 mu1 - 1, nu2 = 2 nu1 - 1)",
                Num(value),
                Num(required)
            ),
            ParameterError::IllConditioned {
                name,
                value,
                wheel_inertia,
            } => write!(
                f,
                "the inertia matrix M = J^T diag(m, m, Iz) J + I_M I is numerically singular: `{name}` = {} dwarfs `wheel_inertia` = {} (ratio {}); keep them within about 1e12 of each other",
                Num(value),
                Num(wheel_inertia),
                Num(value / wheel_inertia)
            ),
            ParameterError::Degenerate { what } => write!(f, "{what}"),
            ParameterError::NotHurwitz {
                matrix,
                gains: (a, b),
                values: (va, vb),
            } => write!(
                f,
                "observer matrix {matrix} = [[-{a}, 1], [-{b}, 0]] is not Hurwitz with {a} = {}, {b} = {}: its eigenvalues solve s^2 + {a} s + {b} = 0 and both have negative real parts only if {a} > 0 and {b} > 0",
                Num(va),
                Num(vb)
            ),
            ParameterError::FunnelOrder { eta0, eta_inf } => write!(
                f,
                "funnel needs eta0 > eta_inf > 0, got eta0 = {}, eta_inf = {}",
                Num(eta0),
                Num(eta_inf)
            ),
            ParameterError::FuzzySetCount { input, count, max } => {
                write!(f, "fuzzy input {input} has {count} sets; allowed 1..={max}")
            }
            ParameterError::FuzzyCentreOrder { input, index } => write!(
                f,
                "fuzzy input {input}: centre {index} is not above centre {}; the centres must be strictly increasing (one set per distinct centre)",
                index.saturating_sub(1)
            ),
            ParameterError::FuzzySpread { input, value, min } => write!(
                f,
                "fuzzy input {input}: spread {} is below {}; narrower sets are steps, not Gaussians, and their memberships underflow",
                Num(value),
                Num(min)
            ),
            ParameterError::FuzzyRuleCount { rules, max } => write!(
                f,
                "fuzzy grid has {rules} rules (the product of the set counts); at most {max} are supported, since each rule adds 3 adaptive weights to the controller state and its RK4 buffers"
            ),
            ParameterError::OutsideInterval {
                name,
                value,
                low,
                high,
            } => write!(
                f,
                "`{name}` must lie strictly between {} and {}, got {}",
                Num(low),
                Num(high),
                Num(value)
            ),
            ParameterError::TableRule { message, .. } => f.write_str(message),
            ParameterError::StateLength { given, required } => {
                write!(f, "state buffer has length {given}, {required} required")
            }
        }
    }
}

impl core::error::Error for ParameterError {}

impl ParameterError {
    /// The field of the parameter type that the error is about, by its Rust
    /// (and scenario-file) name, if one field is to blame: the named value,
    /// the gain that breaks a Hurwitz condition (the first if it is not
    /// positive, else the second), `eta0` for a funnel out of order, `power`
    /// for a bad odd power. `None` for errors about a whole table.
    pub fn field(&self) -> Option<ParameterName> {
        match *self {
            ParameterError::NotPositive { name, .. }
            | ParameterError::Negative { name, .. }
            | ParameterError::NotFinite { name }
            | ParameterError::ExponentRange { name, .. }
            | ParameterError::ExponentRelation { name, .. }
            | ParameterError::OutsideInterval { name, .. }
            | ParameterError::IllConditioned { name, .. }
            | ParameterError::TableRule { name, .. } => Some(name),
            ParameterError::NotHurwitz { gains, values, .. } => {
                Some(if values.0 > 0.0 { gains.1 } else { gains.0 })
            }
            ParameterError::FunnelOrder { .. } => Some("eta0"),
            ParameterError::OddPower { .. } => Some("power"),
            ParameterError::Degenerate { .. }
            | ParameterError::FuzzySetCount { .. }
            | ParameterError::FuzzyCentreOrder { .. }
            | ParameterError::FuzzySpread { .. }
            | ParameterError::FuzzyRuleCount { .. }
            | ParameterError::StateLength { .. } => None,
        }
    }
}

impl ParameterError {
    /// This error, found in the part `section` of a controller's parameter
    /// table (`gains`, `funnel`, `observer.fxeso`; `""` for the table itself).
    pub fn within(self, section: ParameterName) -> LocatedParameterError {
        LocatedParameterError {
            section,
            error: self,
        }
    }
}

/// A [`ParameterError`] and where in a controller's parameter table it was
/// found: what a controller's constructor returns, so a scenario file's
/// error names the key (`observer.fxeso.k_d`) without a second check.
///
/// ```
/// use mecanum_control::ParameterError;
/// let e = ParameterError::NotPositive { name: "k_d", value: -1.0 }.within("observer.fxeso");
/// assert_eq!(e.key().to_string(), "observer.fxeso.k_d");
/// assert_eq!(ParameterError::Degenerate { what: "M" }.within("").key().to_string(), "");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocatedParameterError {
    /// The part of the table (`gains`, `observer.fxeso`, ...; `""` for the table itself).
    pub section: ParameterName,
    /// What is wrong.
    pub error: ParameterError,
}

impl LocatedParameterError {
    /// The key path of the value at fault inside the table: `section.field`,
    /// the section alone when no one field is to blame.
    pub fn key(&self) -> KeyPath {
        KeyPath {
            section: self.section,
            field: self.error.field(),
        }
    }
}

impl From<ParameterError> for LocatedParameterError {
    /// An error about the table itself (section `""`).
    fn from(error: ParameterError) -> Self {
        error.within("")
    }
}

impl fmt::Display for LocatedParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let key = self.key();
        if key.is_empty() {
            write!(f, "{}", self.error)
        } else {
            write!(f, "{key}: {}", self.error)
        }
    }
}

impl core::error::Error for LocatedParameterError {}

/// A key path `section.field` inside a parameter table (see [`LocatedParameterError::key`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyPath {
    section: ParameterName,
    field: Option<ParameterName>,
}

impl KeyPath {
    /// True for the table itself (no section, no field).
    pub fn is_empty(&self) -> bool {
        self.section.is_empty() && self.field.is_none()
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.section, self.field) {
            ("", Some(field)) => f.write_str(field),
            (section, Some(field)) => write!(f, "{section}.{field}"),
            (section, None) => f.write_str(section),
        }
    }
}

/// A number in a message: as written when moderate, in scientific notation
/// when huge or tiny, so a diverged value (`1e300`) does not print 300 digits.
///
/// ```
/// use mecanum_control::error::Num;
/// assert_eq!(Num(0.2).to_string(), "0.2");
/// assert_eq!(Num(1e20).to_string(), "1e20");
/// assert_eq!(Num(-3e-9).to_string(), "-3e-9");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 || (1e-4..1e9).contains(&libm::fabs(v)) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// Axis names, indexed 0..3.
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "theta"];

/// A failure while evaluating a controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlError {
    /// The transformed error left `(-1, 1)`: `|e_i| >= eta_i` (the funnel of (8)
    /// is violated), so (20) is undefined.
    FunnelViolated {
        /// Axis index (0 = x, 1 = y, 2 = theta).
        axis: usize,
        /// `z_i = e_i / eta_i` at the failure.
        z: f64,
    },
    /// An input (measurement, reference or state) is NaN or infinite.
    NonFinite {
        /// What was non-finite.
        what: &'static str,
    },
    /// A controller of one's own failed in a way of its own (e.g. a Python
    /// callback raised); the caller keeps the details.
    Failed {
        /// What failed.
        what: &'static str,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ControlError::FunnelViolated { axis, z } => {
                write!(
                    f,
                    "tracking error on axis {} left its prescribed bound (|z| = ",
                    AXIS_NAMES[axis]
                )?;
                // Scientific for a far-off |z| (a diverged run), six decimals otherwise.
                if libm::fabs(z) < 1e6 {
                    write!(f, "{:.6} >= 1)", libm::fabs(z))
                } else {
                    write!(f, "{:.6e} >= 1)", libm::fabs(z))
                }
            }
            ControlError::NonFinite { what } => write!(f, "{what} is not finite"),
            ControlError::Failed { what } => write!(f, "{what} failed"),
        }
    }
}

impl core::error::Error for ControlError {}

/// Checks that `value` is finite and `> 0`.
pub fn require_positive(name: ParameterName, value: f64) -> Result<(), ParameterError> {
    if !value.is_finite() {
        Err(ParameterError::NotFinite { name })
    } else if value <= 0.0 {
        Err(ParameterError::NotPositive { name, value })
    } else {
        Ok(())
    }
}

/// Checks that `value` is finite and `>= 0`.
pub fn require_non_negative(name: ParameterName, value: f64) -> Result<(), ParameterError> {
    if !value.is_finite() {
        Err(ParameterError::NotFinite { name })
    } else if value < 0.0 {
        Err(ParameterError::Negative { name, value })
    } else {
        Ok(())
    }
}
