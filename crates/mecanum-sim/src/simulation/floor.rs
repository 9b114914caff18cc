//! The floor the wheels touch: its friction coefficient `mu`, read by the
//! MuJoCo plant's contacts and by every plant's grip
//! ([`crate::simulation::grip`]), and the gravity that presses the robot
//! onto it.

/// Gravity, m/s^2 (also the MuJoCo model's).
pub const GRAVITY: f64 = 9.81;

/// The floor friction coefficient `mu` when a scenario names none: rubber
/// rollers on a dry lab floor (0.5 is a dusty or polished one).
pub const DEFAULT_FLOOR_FRICTION: f64 = 0.8;

/// The most a scenario's floor friction may be (no floor grips tenfold).
pub const MAX_FLOOR_FRICTION: f64 = 10.0;

/// Checks a floor friction coefficient: what is wrong with it, if anything.
pub fn check_floor_friction(mu: f64) -> Result<(), String> {
    if mu.is_finite() && mu > 0.0 && mu <= MAX_FLOOR_FRICTION {
        Ok(())
    } else {
        Err(format!(
            "must be above 0 and at most {MAX_FLOOR_FRICTION}, got {mu}"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_floor_friction_out_of_range_is_named() {
        assert!(check_floor_friction(0.8).is_ok());
        for mu in [0.0, -1.0, f64::NAN, 11.0] {
            assert!(check_floor_friction(mu).unwrap_err().contains("above 0"));
        }
    }
}
