//! libm's functions on several independent arguments at once, with libm's
//! bits.
//!
//! [`exp_lanes`], [`ln_lanes`], [`tanh_lanes`] (with libm's `expm1`) and
//! [`atanh_lanes`] (with libm's `log1p`) are libm's functions (from FreeBSD's
//! msun and musl) written without branches per lane: each lane takes
//! the path of its own argument by selection, and every arithmetic
//! operation is libm's, in libm's order.
//! The lanes are then independent straight-line code that the compiler
//! vectorises (the division, the polynomial and the scaling run for all
//! lanes at once), while each result is the same `f64` that `libm::exp`
//! returns: the accuracy is libm's (below 1 ulp), and the tests compare the
//! bits over the ranges the controllers use and beyond.
//!
//! Arguments off the lane path (for `exp`, `|x| >= 700` or NaN; for `log`,
//! anything but a positive normal finite number; for `tanh`, `|x| > 20`,
//! subnormals and NaN; for `atanh`, `|x| >= 1`, `|x| < 2^-32` and NaN) are
//! computed by libm itself, one at a time, so the lane path never needs
//! libm's special cases.

/// `|x|` below which the lane path runs (`2^k` stays normal and the
/// product `y 2^k` exact).
const LANE_LIMIT: f64 = 700.0;

/// `lane` of each argument, except that the arguments off the lane path
/// (`on_path` false) are computed by `libm_fn` itself. The lanes run
/// first, all of them, as straight-line code; the fallback loop runs only
/// when some argument needs it.
#[inline(always)]
fn on_lanes<const N: usize>(
    x: [f64; N],
    on_path: impl Fn(f64) -> bool,
    lane: impl Fn(f64) -> f64,
    libm_fn: impl Fn(f64) -> f64,
) -> [f64; N] {
    let mut out = [0.0; N];
    let mut all_on_path = true;
    for i in 0..N {
        out[i] = lane(x[i]);
        all_on_path &= on_path(x[i]);
    }
    if !all_on_path {
        for (o, &v) in out.iter_mut().zip(&x) {
            if !on_path(v) {
                *o = libm_fn(v);
            }
        }
    }
    out
}

/// The high 32 bits of `x`.
#[inline(always)]
fn high_word(x: f64) -> u32 {
    (x.to_bits() >> 32) as u32
}

// libm's constants, by their bits (as its sources give them).
const LN2HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
const INVLN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
const P1: f64 = f64::from_bits(0x3fc5_5555_5555_553e);
const P2: f64 = f64::from_bits(0xbf66_c16c_16be_bd93);
const P3: f64 = f64::from_bits(0x3f11_566a_af25_de2c);
const P4: f64 = f64::from_bits(0xbebb_bd41_c5d2_6bf1);
const P5: f64 = f64::from_bits(0x3e66_3769_72be_a4d0);

/// `libm::exp` of each lane, bit for bit.
///
/// ```
/// use mecanum_control::lane_math::exp_lanes;
/// let x = [-3.0, 0.1, 1e-30, 2.5];
/// let y = exp_lanes(x);
/// for i in 0..4 {
///     assert_eq!(y[i].to_bits(), libm::exp(x[i]).to_bits());
/// }
/// ```
#[inline]
pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    on_lanes(x, |v| libm::fabs(v) < LANE_LIMIT, exp_lane, libm::exp)
}

/// libm's `exp` for `|x| < 700`, one lane; straight-line code with selections.
#[inline(always)]
fn exp_lane(x: f64) -> f64 {
    let hx = high_word(x) & 0x7fff_ffff;
    let negative = x.to_bits() >> 63 == 1;
    // Argument reduction, as libm: |x| > 0.5 ln2 reduces by k ln2
    // (k from rounding for |x| >= 1.5 ln2, else +-1); 2^-28 < |x| <=
    // 0.5 ln2 keeps x (k = 0); smaller |x| returns 1 + x.
    let reduce = hx > 0x3fd6_2e42;
    let rounded = (INVLN2 * x + if negative { -0.5 } else { 0.5 }) as i32;
    let k_reduced = if hx >= 0x3ff0_a2b2 {
        rounded
    } else if negative {
        -1
    } else {
        1
    };
    let k = if reduce { k_reduced } else { 0 };
    let kf = k as f64;
    let hi = if reduce { x - kf * LN2HI } else { x };
    let lo = if reduce { kf * LN2LO } else { 0.0 };
    let r = if reduce { hi - lo } else { x };
    let rr = r * r;
    let c = r - rr * (P1 + rr * (P2 + rr * (P3 + rr * (P4 + rr * P5))));
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    // 2^k for |k| <= 1010, exactly.
    let scale = f64::from_bits(((0x3ff + k as i64) as u64) << 52);
    let scaled = if k == 0 { y } else { y * scale };
    if hx > 0x3e30_0000 { scaled } else { 1.0 + x }
}

const LG1: f64 = f64::from_bits(0x3fe5_5555_5555_5593);
const LG2: f64 = f64::from_bits(0x3fd9_9999_9997_fa04);
const LG3: f64 = f64::from_bits(0x3fd2_4924_9422_9359);
const LG4: f64 = f64::from_bits(0x3fcc_71c5_1d8e_78af);
const LG5: f64 = f64::from_bits(0x3fc7_4664_96cb_03de);
const LG6: f64 = f64::from_bits(0x3fc3_9a09_d078_c69f);
const LG7: f64 = f64::from_bits(0x3fc2_f112_df3e_5244);

/// `libm::log` (the natural logarithm) of each lane, bit for bit.
///
/// ```
/// use mecanum_control::lane_math::ln_lanes;
/// let x = [0.3, 1.0, 7.5e-9, 123.0];
/// let y = ln_lanes(x);
/// for i in 0..4 {
///     assert_eq!(y[i].to_bits(), libm::log(x[i]).to_bits());
/// }
/// ```
#[inline]
pub fn ln_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    // Positive, normal and finite: high word in [0x00100000, 0x7ff00000).
    let on_path = |v: f64| (0x0010_0000..0x7ff0_0000).contains(&high_word(v));
    on_lanes(x, on_path, ln_lane, libm::log)
}

/// libm's `log` for a positive normal finite `x`, one lane.
#[inline(always)]
fn ln_lane(x: f64) -> f64 {
    let ui = x.to_bits();
    // Reduce x into [sqrt(2)/2, sqrt(2)] times 2^k, as libm.
    let shifted = high_word(x).wrapping_add(0x3ff0_0000 - 0x3fe6_a09e);
    let k = ((shifted >> 20) as i32) - 0x3ff;
    let reduced_hx = (shifted & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits(((reduced_hx as u64) << 32) | (ui & 0xffff_ffff));
    // libm returns +0 for exactly 1.
    if ui == 0x3ff0_0000_0000_0000 {
        0.0
    } else {
        log_reduced(m - 1.0, k, 0.0)
    }
}

/// The common end of libm's `log` and `log1p`: `log(1 + f) + k ln 2`, with
/// `c` the correction term of `log1p` (0 for `log`, where `dk LN2LO + 0`
/// is `dk LN2LO` bit for bit: `dk` is an integer, never `-0`).
#[inline(always)]
fn log_reduced(f: f64, k: i32, c: f64) -> f64 {
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    let dk = k as f64;
    s * (hfsq + r) + (dk * LN2LO + c) - hfsq + f + dk * LN2HI
}

const Q1: f64 = f64::from_bits(0xbfa1_1111_1111_10f4);
const Q2: f64 = f64::from_bits(0x3f5a_01a0_19fe_5585);
const Q3: f64 = f64::from_bits(0xbf14_ce19_9eaa_dbb7);
const Q4: f64 = f64::from_bits(0x3ed0_cfca_86e6_5239);
const Q5: f64 = f64::from_bits(0xbe8a_fdb7_6e09_c32d);

/// libm's `expm1` for `2^-54 <= |x| <= 40` (the arguments `tanh` gives it),
/// one lane; straight-line code with selections.
#[inline(always)]
fn expm1_lane(x: f64) -> f64 {
    let hx = high_word(x) & 0x7fff_ffff;
    let negative = x.to_bits() >> 63 == 1;
    // Argument reduction: |x| > 0.5 ln2 reduces by k ln2.
    let reduce = hx > 0x3fd6_2e42;
    let near = hx < 0x3ff0_a2b2; // and |x| < 1.5 ln2: k = +-1
    let rounded = (INVLN2 * x + if negative { -0.5 } else { 0.5 }) as i32;
    let k = match (reduce, near, negative) {
        (false, _, _) => 0,
        (true, true, false) => 1,
        (true, true, true) => -1,
        (true, false, _) => rounded,
    };
    let t = k as f64;
    let (hi, lo) = match (near, negative) {
        (true, false) => (x - LN2HI, LN2LO),
        (true, true) => (x + LN2HI, -LN2LO),
        (false, _) => (x - t * LN2HI, t * LN2LO),
    };
    let reduced = hi - lo;
    let c_reduced = (hi - reduced) - lo;
    let (x, c) = if reduce {
        (reduced, c_reduced)
    } else {
        (x, 0.0)
    };
    let hfx = 0.5 * x;
    let hxs = x * hfx;
    let r1 = 1.0 + hxs * (Q1 + hxs * (Q2 + hxs * (Q3 + hxs * (Q4 + hxs * Q5))));
    let t3 = 3.0 - r1 * hfx;
    let e0 = hxs * ((r1 - t3) / (6.0 - x * t3));
    let unreduced = x - (x * e0 - hxs);
    let e = x * (e0 - c) - c - hxs;
    let k_minus_one = 0.5 * (x - e) - 0.5;
    let k_one = if x < -0.25 {
        -2.0 * (e - (x + 0.5))
    } else {
        1.0 + 2.0 * (x - e)
    };
    // 2 <= k <= 57 here (|x| <= 40): 2^k and 2^-k are normal.
    let kk = k.clamp(-60, 60) as i64;
    let twopk = f64::from_bits(((0x3ff + kk) as u64) << 52);
    let twomk = f64::from_bits(((0x3ff - kk) as u64) << 52);
    let wide = if !(0..=56).contains(&k) {
        (x - e + 1.0) * twopk - 1.0
    } else if k < 20 {
        (x - e + (1.0 - twomk)) * twopk
    } else {
        (x - (e + twomk) + 1.0) * twopk
    };
    match k {
        0 => unreduced,
        -1 => k_minus_one,
        1 => k_one,
        _ => wide,
    }
}

/// `libm::tanh` of each lane, bit for bit.
///
/// ```
/// use mecanum_control::lane_math::tanh_lanes;
/// let x = [-0.3, 0.05, 1.7, 25.0];
/// let y = tanh_lanes(x);
/// for i in 0..4 {
///     assert_eq!(y[i].to_bits(), libm::tanh(x[i]).to_bits());
/// }
/// ```
#[inline]
pub fn tanh_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    // |x| > 20, NaN and subnormal |x| take libm itself.
    let on_path = |v: f64| (0x0010_0000..=0x4034_0000).contains(&high_word(libm::fabs(v)));
    on_lanes(x, on_path, tanh_lane, libm::tanh)
}

/// libm's `tanh` for normal `|x| <= 20`, one lane.
#[inline(always)]
fn tanh_lane(x: f64) -> f64 {
    let a = libm::fabs(x);
    let w = high_word(a);
    let large = w > 0x3fe1_93ea; // |x| > log(3)/2
    let middle = w > 0x3fd0_58ae; // |x| > log(5/3)/2
    let t = expm1_lane(if middle { 2.0 * a } else { -2.0 * a });
    let value = if large {
        1.0 - 2.0 / (t + 2.0)
    } else if middle {
        t / (t + 2.0)
    } else {
        -t / (t + 2.0)
    };
    if x.to_bits() >> 63 == 1 {
        -value
    } else {
        value
    }
}

/// libm's `log1p` for the arguments `atanh` gives it on its lane path
/// (positive, finite, at least `2^-31`), one lane.
#[inline(always)]
fn log1p_lane(x: f64) -> f64 {
    let hx = high_word(x);
    // sqrt(2)/2- <= 1 + x < sqrt(2)+ keeps x (k = 0); otherwise reduce 1 + x.
    let keep = (hx < 0x3fda_827a || hx >> 31 > 0) && hx <= 0xbfd2_bec4;
    let u = 1.0 + x;
    let ui = u.to_bits();
    let hu = ((ui >> 32) as u32).wrapping_add(0x3ff0_0000 - 0x3fe6_a09e);
    let k_reduced = (hu >> 20) as i32 - 0x3ff;
    let c_reduced = if k_reduced < 54 {
        let c = if k_reduced >= 2 {
            1.0 - (u - x)
        } else {
            x - (u - 1.0)
        };
        c / u
    } else {
        0.0
    };
    let reduced_hu = (hu & 0x000f_ffff) + 0x3fe6_a09e;
    let f_reduced = f64::from_bits(((reduced_hu as u64) << 32) | (ui & 0xffff_ffff)) - 1.0;
    let (k, c, f) = if keep {
        (0, 0.0, x)
    } else {
        (k_reduced, c_reduced, f_reduced)
    };
    log_reduced(f, k, c)
}

/// `libm::atanh` of each lane, bit for bit.
///
/// ```
/// use mecanum_control::lane_math::atanh_lanes;
/// let x = [-0.9, 0.2, 0.6, 1e-5];
/// let y = atanh_lanes(x);
/// for i in 0..4 {
///     assert_eq!(y[i].to_bits(), libm::atanh(x[i]).to_bits());
/// }
/// ```
#[inline]
pub fn atanh_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    // |x| >= 1, |x| < 2^-32 and NaN take libm itself.
    let on_path = |v: f64| {
        let y = libm::fabs(v);
        y < 1.0 && biased_exponent(y) >= 0x3ff - 32
    };
    on_lanes(x, on_path, atanh_lane, libm::atanh)
}

/// The biased exponent field of `x`.
#[inline(always)]
fn biased_exponent(x: f64) -> usize {
    ((x.to_bits() >> 52) as usize) & 0x7ff
}

/// libm's `atanh` for `2^-32 <= |x| < 1`, one lane.
#[inline(always)]
fn atanh_lane(x: f64) -> f64 {
    let y = libm::fabs(x);
    let argument = if biased_exponent(y) < 0x3ff - 1 {
        2.0 * y + 2.0 * y * y / (1.0 - y) // |x| < 0.5
    } else {
        2.0 * (y / (1.0 - y))
    };
    let value = 0.5 * log1p_lane(argument);
    if x.to_bits() >> 63 == 1 {
        -value
    } else {
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Asserts that `lanes` gives `libm_f`'s bits (or NaN for NaN) on `args`.
    fn assert_libm_bits(
        lanes: fn([f64; 4]) -> [f64; 4],
        libm_f: fn(f64) -> f64,
        name: &str,
        args: [f64; 4],
    ) {
        for (got, arg) in lanes(args).iter().zip(args) {
            let want = libm_f(arg);
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{name}({arg:e}): lanes {got:e}, libm {want:e}"
            );
        }
    }

    fn check(x: f64) {
        assert_libm_bits(exp_lanes, libm::exp, "exp", [x, -x, 0.5 * x, x + 1e-3]);
    }

    #[test]
    fn equals_libm_bit_for_bit_over_the_whole_range() {
        // Every path: tiny (1 + x), |x| <= 0.5 ln2, +-1 reduction, rounding
        // reduction, the libm fallback beyond 700, the special values.
        let mut x = 1e-300;
        while x < 800.0 {
            check(x);
            x *= 1.0007;
        }
        // The path boundaries to the last bit.
        for boundary in [
            f64::from_bits(0x3fd6_2e42_0000_0000),
            f64::from_bits(0x3ff0_a2b2_0000_0000),
            f64::from_bits(0x3e30_0000_0000_0000),
            LANE_LIMIT,
            0.5 * core::f64::consts::LN_2,
            1.5 * core::f64::consts::LN_2,
        ] {
            for d in -3i64..=3 {
                check(f64::from_bits((boundary.to_bits() as i64 + d) as u64));
            }
        }
        for special in [0.0, -0.0, f64::INFINITY, f64::NAN, 709.9, -745.2, 1e308] {
            check(special);
        }
    }

    fn check_ln(x: f64) {
        assert_libm_bits(
            ln_lanes,
            libm::log,
            "log",
            [x, 1.0 / x, x * 1.000_000_1, -x],
        );
    }

    #[test]
    fn ln_equals_libm_bit_for_bit_over_the_whole_range() {
        // Normal numbers of every exponent, around 1 (where the reduction
        // switches at sqrt(2)/2), subnormals, zero, negatives, infinity, NaN
        // (the last ones through the libm fallback).
        let mut x = 1e-320;
        while x < 1e308 {
            check_ln(x);
            x *= 1.0011;
        }
        for i in -100_000..=100_000 {
            check_ln(1.0 + i as f64 * 3e-6);
        }
        for special in [
            0.0,
            -0.0,
            1.0,
            f64::INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            check_ln(special);
        }
        let sqrt_half = core::f64::consts::FRAC_1_SQRT_2;
        for d in -3i64..=3 {
            check_ln(f64::from_bits((sqrt_half.to_bits() as i64 + d) as u64));
        }
    }

    fn check_with(lanes: fn([f64; 4]) -> [f64; 4], libm_f: fn(f64) -> f64, name: &str, x: f64) {
        assert_libm_bits(
            lanes,
            libm_f,
            name,
            [x, -x, x * 0.999_999_9, x * 1.000_000_3],
        );
    }

    #[test]
    fn tanh_and_atanh_equal_libm_bit_for_bit_over_the_whole_range() {
        // Every path of tanh (|x| up to 20 and beyond through libm, the
        // three expm1 reductions) and of atanh (|x| < 0.5, up to 1, beyond).
        let mut x = 1e-310;
        while x < 50.0 {
            check_with(tanh_lanes, libm::tanh, "tanh", x);
            check_with(atanh_lanes, libm::atanh, "atanh", x.min(2.0));
            x *= 1.000_7;
        }
        for i in 0..=200_000 {
            let x = i as f64 * 5e-6; // [0, 1]: dense where the transforms live
            check_with(tanh_lanes, libm::tanh, "tanh", x);
            check_with(atanh_lanes, libm::atanh, "atanh", x);
            check_with(atanh_lanes, libm::atanh, "atanh", 1.0 - x * 1e-5);
        }
        let boundaries = [
            f64::from_bits(0x3fe1_93ea_0000_0000),
            f64::from_bits(0x3fd0_58ae_0000_0000),
            f64::from_bits(0x4034_0000_0000_0000),
            f64::from_bits(0x3fd6_2e42_0000_0000),
            f64::from_bits(0x3ff0_a2b2_0000_0000),
            0.5,
            1.0,
            f64::from_bits((0x3ff_u64 - 32) << 52),
        ];
        for b in boundaries {
            for d in -3i64..=3 {
                let x = f64::from_bits((b.to_bits() as i64 + d) as u64);
                check_with(tanh_lanes, libm::tanh, "tanh", x);
                check_with(atanh_lanes, libm::atanh, "atanh", x);
            }
        }
        for special in [0.0, -0.0, f64::INFINITY, f64::NAN, 1e300, 5e-324] {
            check_with(tanh_lanes, libm::tanh, "tanh", special);
            check_with(atanh_lanes, libm::atanh, "atanh", special);
        }
    }

    #[test]
    fn equals_libm_on_a_dense_grid_where_the_controllers_evaluate_it() {
        // Memberships use |u| <= 20; the observer's powers log-scale arguments.
        for i in -400_000..=400_000 {
            check(i as f64 * 5e-5 + 1.234_567e-7);
        }
    }
}
