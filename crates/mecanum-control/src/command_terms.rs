//! A controller's command split into the terms of its law, so that an
//! analysis can say which term carries what (how measurement noise reaches
//! the torques, for one). The terms add up to the command, up to rounding.
//! A fixed-size list: no allocation, no_std.

use nalgebra::Vector3;

/// The most terms a command is split into.
pub const MAX_TERMS: usize = 6;

/// Up to [`MAX_TERMS`] named parts of a 3-D command `taubar` (m/s^2, rad/s^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandTerms {
    count: usize,
    names: [&'static str; MAX_TERMS],
    values: [Vector3<f64>; MAX_TERMS],
}

impl CommandTerms {
    /// The command as one term, `"command"`: for a law that is not split.
    pub fn whole(command: Vector3<f64>) -> CommandTerms {
        CommandTerms::new(&[("command", command)])
    }

    /// The terms `(name, value)`, in order; at most [`MAX_TERMS`] (more are
    /// left out).
    pub fn new(terms: &[(&'static str, Vector3<f64>)]) -> CommandTerms {
        let mut out = CommandTerms {
            count: terms.len().min(MAX_TERMS),
            names: [""; MAX_TERMS],
            values: [Vector3::zeros(); MAX_TERMS],
        };
        for (k, (name, value)) in terms.iter().take(MAX_TERMS).enumerate() {
            out.names[k] = name;
            out.values[k] = *value;
        }
        out
    }

    /// The terms, in order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, Vector3<f64>)> + '_ {
        (0..self.count).map(|k| (self.names[k], self.values[k]))
    }

    /// How many terms there are.
    pub fn len(&self) -> usize {
        self.count
    }

    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_keep_their_order_and_at_most_the_maximum() {
        let v = |x: f64| Vector3::new(x, 0.0, 0.0);
        let names = ["a", "b", "c", "d", "e", "f", "g"];
        let all: [(&'static str, Vector3<f64>); 7] =
            core::array::from_fn(|k| (names[k], v(k as f64)));
        let t = CommandTerms::new(&all);
        assert_eq!(t.len(), MAX_TERMS);
        let got: [(&str, f64); MAX_TERMS] = {
            let mut it = t.iter();
            core::array::from_fn(|_| {
                let (n, x) = it.next().unwrap();
                (n, x.x)
            })
        };
        assert_eq!(
            got,
            [
                ("a", 0.0),
                ("b", 1.0),
                ("c", 2.0),
                ("d", 3.0),
                ("e", 4.0),
                ("f", 5.0)
            ]
        );
        assert_eq!(
            CommandTerms::whole(v(2.0)).iter().next(),
            Some(("command", v(2.0)))
        );
    }
}
