//! Runtime CPU dispatch for the few loops over many values: the weight
//! rates (32) and the RK4 stage updates. (The fuzzy dot products (5) have
//! their own AVX2 copy in `fuzzy.rs`, written with intrinsics.)
//!
//! A loop written once as a plain function `f` gets, with the `std` feature on
//! x86_64, copies compiled for AVX-512 and AVX2; [`multiversion!`] defines a
//! function that picks the widest copy the CPU has (detected at run time, a
//! cached flag test per call) and otherwise runs `f` as the baseline build
//! compiles it (SSE2; the only path in no_std).
//!
//! The copies compute the same operations in the same order, element by
//! element: the compiler does not fuse multiply-adds or reassociate, so
//! every copy gives the same bits (tested per loop). AVX-512 copies are
//! compiled to use 512-bit registers: LLVM's default tuning for server CPUs
//! prefers 256-bit vectors (`prefer-256-bit`), which halves their width.

/// `multiversion!(fn name(args) = body_fn)`: `name` calls the widest of
/// `body_fn`'s copies the CPU supports. `body_fn` must be `#[inline(always)]`.
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) = $body:path) => {
        $(#[$meta])*
        #[inline(always)]
        $vis fn $name($($arg: $ty),*) {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            {
                #[target_feature(enable = "avx512f,avx512dq")]
                unsafe fn wide512($($arg: $ty),*) {
                    $body($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                unsafe fn wide256($($arg: $ty),*) {
                    $body($($arg),*)
                }
                if $crate::wide_loops::has_avx512() {
                    // SAFETY: the CPU has the features the copy was compiled for.
                    return unsafe { wide512($($arg),*) };
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: as above.
                    return unsafe { wide256($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
pub(crate) use multiversion;

/// Whether the AVX-512 copies may run (foundation and doubleword/quadword).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
pub(crate) fn has_avx512() -> bool {
    std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512dq")
}

/// `out = x + a k`, element by element (an RK4 stage point).
#[inline(always)]
fn stage_point_plain(out: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    let n = out.len();
    let (x, k) = (&x[..n], &k[..n]);
    for i in 0..n {
        out[i] = x[i] + a * k[i];
    }
}

multiversion!(
    /// `out = x + a k`, element by element (an RK4 stage point), in the
    /// widest vectors the CPU has.
    pub(crate) fn stage_point(out: &mut [f64], x: &[f64], a: f64, k: &[f64]) = stage_point_plain
);

/// `x += s (k1 + 2 (k2 + k3) + k4)`, element by element (the RK4 update).
#[inline(always)]
fn rk4_update_plain(x: &mut [f64], s: f64, k1: &[f64], k2: &[f64], k3: &[f64], k4: &[f64]) {
    let n = x.len();
    let (k1, k2, k3, k4) = (&k1[..n], &k2[..n], &k3[..n], &k4[..n]);
    for i in 0..n {
        x[i] += s * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

multiversion!(
    /// `x += s (k1 + 2 (k2 + k3) + k4)`, element by element (the RK4
    /// update), in the widest vectors the CPU has.
    pub(crate) fn rk4_update(
        x: &mut [f64],
        s: f64,
        k1: &[f64],
        k2: &[f64],
        k3: &[f64],
        k4: &[f64],
    ) = rk4_update_plain
);

#[cfg(test)]
mod tests {
    use super::*;

    fn values(n: usize, seed: f64) -> [f64; 300] {
        let mut v = [0.0; 300];
        for (k, x) in v.iter_mut().enumerate().take(n) {
            *x = libm::sin(k as f64 * seed) * 10f64.powi((k % 9) as i32 - 4);
        }
        v
    }

    #[test]
    fn dispatched_rk4_loops_are_bit_identical_to_the_plain_loops() {
        for n in [0, 1, 7, 81, 261, 300] {
            let (x, k1, k2, k3, k4) = (
                values(n, 0.3),
                values(n, 0.7),
                values(n, 1.1),
                values(n, 1.3),
                values(n, 1.9),
            );
            let (mut fast, mut plain) = ([0.0; 300], [0.0; 300]);
            stage_point(&mut fast[..n], &x, 0.5e-3, &k1);
            stage_point_plain(&mut plain[..n], &x, 0.5e-3, &k1);
            assert!(
                fast.iter()
                    .zip(&plain)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            let (mut fast, mut plain) = (x, x);
            rk4_update(&mut fast[..n], 1e-3 / 6.0, &k1, &k2, &k3, &k4);
            rk4_update_plain(&mut plain[..n], 1e-3 / 6.0, &k1, &k2, &k3, &k4);
            assert!(
                fast.iter()
                    .zip(&plain)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
    }
}
