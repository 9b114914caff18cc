//! A two-slot cache of values keyed by the exact time (`f64` bits).
//!
//! An RK4 step evaluates its system at `t_k`, `t_k + h/2` (twice) and
//! `t_{k+1}`, and the next step starts at `t_{k+1}` again, so two slots hold
//! every repeated time: the time-dependent inputs (reference, `D(t)`, `d(t)`)
//! are computed twice per step instead of four times. The values are the same
//! bits as recomputed ones.

/// Two `(time, value)` slots, the older one replaced first.
#[derive(Clone, Copy, Debug)]
pub struct TimeCache<T> {
    slots: [Option<(u64, T)>; 2],
    next: usize,
}

impl<T> Default for TimeCache<T> {
    fn default() -> Self {
        TimeCache {
            slots: [None, None],
            next: 0,
        }
    }
}

impl<T: Copy> TimeCache<T> {
    /// The value at `t`, computed by `compute` unless a slot holds it.
    #[inline]
    pub fn get(&mut self, t: f64, compute: impl FnOnce(f64) -> T) -> T {
        let key = t.to_bits();
        for (k, v) in self.slots.iter().flatten() {
            if *k == key {
                return *v;
            }
        }
        let value = compute(t);
        self.slots[self.next] = Some((key, value));
        self.next = 1 - self.next;
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computes_each_time_once_in_an_rk4_pattern() {
        let mut cache = TimeCache::default();
        let mut calls = 0;
        let h = 0.1;
        for k in 0..10u32 {
            let t = f64::from(k) * h;
            for stage in [t, t + 0.5 * h, t + 0.5 * h, f64::from(k + 1) * h] {
                let v = cache.get(stage, |s| {
                    calls += 1;
                    s * 2.0
                });
                assert_eq!(v, stage * 2.0);
            }
        }
        // t_0, then two new times per step.
        assert_eq!(calls, 1 + 2 * 10);
    }
}
