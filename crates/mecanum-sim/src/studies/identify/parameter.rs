//! The parameters `identify` fits, by name, with their bounds and the
//! values a fit may hold fixed.

use std::fmt;
use std::str::FromStr;

use mecanum_control::RobotParameters;
use serde::{Serialize, Serializer};

use crate::simulation::friction::ViscousFriction;

/// One parameter of the dynamic model (docs/model.md §3) that a log can fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Parameter {
    /// `m`, kg (`[robot] mass`).
    Mass,
    /// `Iz`, kg m^2 (`[robot] yaw_inertia`).
    YawInertia,
    /// `I_M`, kg m^2 (`[robot] wheel_inertia`).
    WheelInertia,
    /// Wheel `i`'s (0-based) mean viscous coefficient `D_i`, N m s/rad
    /// (`[friction] base`).
    Friction(usize),
    /// Wheel `i`'s amplitude of `D_i(t)` at the base scenario's frequency and
    /// phase, N m s/rad (`[friction] amplitude`).
    FrictionAmplitude(usize),
}

/// How many parameters there are.
pub const COUNT: usize = 11;

impl Parameter {
    /// Every parameter, in the order of [`Parameter::index`].
    pub const ALL: [Parameter; COUNT] = [
        Parameter::Mass,
        Parameter::YawInertia,
        Parameter::WheelInertia,
        Parameter::Friction(0),
        Parameter::Friction(1),
        Parameter::Friction(2),
        Parameter::Friction(3),
        Parameter::FrictionAmplitude(0),
        Parameter::FrictionAmplitude(1),
        Parameter::FrictionAmplitude(2),
        Parameter::FrictionAmplitude(3),
    ];

    /// Its place in [`Parameter::ALL`] and in the regressor's columns.
    pub fn index(self) -> usize {
        match self {
            Parameter::Mass => 0,
            Parameter::YawInertia => 1,
            Parameter::WheelInertia => 2,
            Parameter::Friction(i) => 3 + i,
            Parameter::FrictionAmplitude(i) => 7 + i,
        }
    }

    /// Its name on the command line and in `identify.json`.
    pub fn name(self) -> String {
        match self {
            Parameter::Mass => "mass".into(),
            Parameter::YawInertia => "yaw_inertia".into(),
            Parameter::WheelInertia => "wheel_inertia".into(),
            Parameter::Friction(i) => format!("friction{}", i + 1),
            Parameter::FrictionAmplitude(i) => format!("friction_amplitude{}", i + 1),
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Parameter::Mass => "kg",
            Parameter::YawInertia | Parameter::WheelInertia => "kg m^2",
            Parameter::Friction(_) | Parameter::FrictionAmplitude(_) => "N m s/rad",
        }
    }

    /// Its scenario key.
    pub fn key(self) -> String {
        match self {
            Parameter::Mass => "robot.mass".into(),
            Parameter::YawInertia => "robot.yaw_inertia".into(),
            Parameter::WheelInertia => "robot.wheel_inertia".into(),
            Parameter::Friction(i) => format!("friction.base[{i}]"),
            Parameter::FrictionAmplitude(i) => format!("friction.amplitude[{i}]"),
        }
    }

    /// Its value in a scenario's robot and friction.
    pub fn value_in(self, robot: &RobotParameters, friction: &ViscousFriction) -> f64 {
        match self {
            Parameter::Mass => robot.mass,
            Parameter::YawInertia => robot.yaw_inertia,
            Parameter::WheelInertia => robot.wheel_inertia,
            Parameter::Friction(i) => friction.base[i],
            Parameter::FrictionAmplitude(i) => friction.amplitude[i],
        }
    }

    /// Whether it is a friction amplitude (fitted only with `--friction varying`).
    pub fn is_amplitude(self) -> bool {
        matches!(self, Parameter::FrictionAmplitude(_))
    }

    /// The bound every fit keeps: inertias above 0, friction at least 0
    /// (amplitudes free).
    pub fn physical_bound(self) -> Bound {
        match self {
            Parameter::Mass | Parameter::YawInertia | Parameter::WheelInertia => Bound {
                low: 0.0,
                high: f64::INFINITY,
                low_open: true,
            },
            Parameter::Friction(_) => Bound {
                low: 0.0,
                high: f64::INFINITY,
                low_open: false,
            },
            Parameter::FrictionAmplitude(_) => Bound {
                low: f64::NEG_INFINITY,
                high: f64::INFINITY,
                low_open: false,
            },
        }
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl Serialize for Parameter {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl FromStr for Parameter {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Parameter::ALL
            .into_iter()
            .find(|p| p.name() == s.trim())
            .ok_or_else(|| {
                format!(
                    "unknown parameter {s:?}; expected one of {}",
                    Parameter::ALL.map(|p| p.name()).join(", ")
                )
            })
    }
}

/// A closed (or, below, open) interval a fitted value must lie in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bound {
    /// The lower end.
    pub low: f64,
    /// The upper end.
    pub high: f64,
    /// Whether the lower end itself is excluded (an inertia is above 0).
    pub low_open: bool,
}

impl Bound {
    /// Whether `value` lies in it.
    pub fn holds(&self, value: f64) -> bool {
        let above = if self.low_open {
            value > self.low
        } else {
            value >= self.low
        };
        above && value <= self.high
    }
}

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.low_open { "(" } else { "[" };
        write!(f, "{open}{}, {}]", self.low, self.high)
    }
}

/// What is known of a parameter before the log: a Gaussian of this mean
/// and 95 % half-width (`1.96 sigma`, the way `identify` reports its
/// intervals), which the fit combines with what the log says.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Prior {
    /// The mean.
    pub mean: f64,
    /// The 95 % half-width, > 0.
    pub half_width: f64,
}

impl Prior {
    /// `sigma^2`.
    pub fn variance(&self) -> f64 {
        (self.half_width / 1.96).powi(2)
    }
}

impl fmt::Display for Prior {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} +- {}", self.mean, self.half_width)
    }
}

/// `name=mean+-half_width` (the 95 % half-width), as `--prior` takes it.
pub fn parse_prior(text: &str) -> Result<(Parameter, Prior), String> {
    let shape = || {
        format!(
            "--prior {text:?}: expected name=mean+-half_width (95 %), for example wheel_inertia=0.2+-0.02"
        )
    };
    let (name, value) = text.split_once('=').ok_or_else(shape)?;
    let parameter: Parameter = name.parse()?;
    let (mean, half_width) = value.split_once("+-").ok_or_else(shape)?;
    let mean = finite(mean).map_err(|e| format!("--prior {text}: {e}"))?;
    let half_width = finite(half_width).map_err(|e| format!("--prior {text}: {e}"))?;
    if half_width <= 0.0 {
        return Err(format!(
            "--prior {text}: the half-width must be > 0 (--fix holds a parameter exactly)"
        ));
    }
    Ok((parameter, Prior { mean, half_width }))
}

/// `name=value` (or `name` alone: the base scenario's value), as `--fix` takes it.
pub fn parse_fixed(text: &str) -> Result<(Parameter, Option<f64>), String> {
    match text.split_once('=') {
        None => Ok((text.parse()?, None)),
        Some((name, value)) => {
            let parameter: Parameter = name.parse()?;
            let value = finite(value).map_err(|e| format!("--fix {text}: {e}"))?;
            Ok((parameter, Some(value)))
        }
    }
}

/// `name=low..high` (either end may be left out), as `--bound` takes it.
pub fn parse_bound(text: &str) -> Result<(Parameter, Bound), String> {
    let shape = || format!("--bound {text:?}: expected name=low..high, for example mass=6..10");
    let (name, range) = text.split_once('=').ok_or_else(shape)?;
    let parameter: Parameter = name.parse()?;
    let (low, high) = range.split_once("..").ok_or_else(shape)?;
    let end = |s: &str, none: f64| {
        if s.trim().is_empty() {
            Ok(none)
        } else {
            finite(s).map_err(|e| format!("--bound {text}: {e}"))
        }
    };
    let bound = Bound {
        low: end(low, f64::NEG_INFINITY)?,
        high: end(high, f64::INFINITY)?,
        low_open: false,
    };
    if bound.low > bound.high {
        return Err(format!(
            "--bound {text}: the lower end {} is above the upper end {}",
            bound.low, bound.high
        ));
    }
    Ok((parameter, bound))
}

fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{:?} is not a finite number", text.trim())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_read_back_and_index_the_columns() {
        for (i, p) in Parameter::ALL.into_iter().enumerate() {
            assert_eq!(p.index(), i);
            assert_eq!(p.name().parse::<Parameter>().unwrap(), p);
        }
        assert!(
            "masss"
                .parse::<Parameter>()
                .unwrap_err()
                .contains("mass, yaw_inertia")
        );
    }

    #[test]
    fn fixes_and_bounds_parse_and_refuse_what_is_wrong() {
        assert_eq!(
            parse_fixed("wheel_inertia=0.2").unwrap(),
            (Parameter::WheelInertia, Some(0.2))
        );
        assert_eq!(parse_fixed("mass").unwrap(), (Parameter::Mass, None));
        assert!(
            parse_fixed("mass=nan")
                .unwrap_err()
                .contains("not a finite number")
        );
        let (p, b) = parse_bound("friction2=0.1..").unwrap();
        assert_eq!(p, Parameter::Friction(1));
        assert!(b.holds(5.0) && !b.holds(0.05));
        assert!(
            parse_bound("mass=9..6")
                .unwrap_err()
                .contains("above the upper end")
        );
        assert!(parse_bound("mass").unwrap_err().contains("name=low..high"));
        let (p, prior) = parse_prior("wheel_inertia=0.2+-0.02").unwrap();
        assert_eq!(p, Parameter::WheelInertia);
        assert_eq!(
            prior,
            Prior {
                mean: 0.2,
                half_width: 0.02
            }
        );
        assert!((prior.variance().sqrt() * 1.96 - 0.02).abs() < 1e-15);
        assert!(
            parse_prior("mass=8")
                .unwrap_err()
                .contains("mean+-half_width")
        );
        assert!(
            parse_prior("mass=8+-0")
                .unwrap_err()
                .contains("must be > 0")
        );
        assert!(
            parse_prior("mass=8+-x")
                .unwrap_err()
                .contains("not a finite")
        );
        assert!(!Parameter::Mass.physical_bound().holds(0.0));
        assert!(Parameter::Friction(0).physical_bound().holds(0.0));
    }
}
