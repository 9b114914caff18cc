//! The elementary functions this crate writes itself rather than take from
//! libm: `x^(5/3)` in `f64` and in `f32` (the law's odd power (24), (31),
//! (32), in loops that vectorise), and `sin`/`cos` in `f32` (libm's
//! `sincosf` and `cbrtf` evaluate in `f64` inside: on a Cortex-M4F, library
//! calls). Plain functions of their arguments, no state, no imports; the
//! float type's trait ([`crate::real::Real`]) and [`crate::math`] use them.

/// `x^(5/3)`, sign-preserving (the paper's `pow_odd` with `2q - 1 = 5/3`).
///
/// Computed as `|x| (|x| y)` with `y = |x|^(-1/3)` from a first guess on the
/// high 32 bits of `|x|` (negate the exponent and divide it by three, the
/// fdlibm `cbrt` trick; `hi / 3` is a 32 x 32 -> 64-bit multiply and a shift)
/// refined by four Newton steps `y <- y (4/3 - (a/3) y^3)`. No division, no
/// branch and no 64-bit integer multiply: loops over the adaptive weights
/// vectorise (SSE2 `pmuludq`). Relative error below 1e-15 against
/// `x cbrt(x)^2` for `1e-150 <= |x| <= 1e150` (tested); 0 maps to 0.
///
/// ```
/// use mecanum_control::math::pow_five_thirds;
/// assert!((pow_five_thirds(27.0) - 243.0).abs() < 1e-10);
/// assert!((pow_five_thirds(-8.0) + 32.0).abs() < 1e-12);
/// ```
#[inline(always)]
pub fn pow_five_thirds(x: f64) -> f64 {
    const FOUR_THIRDS: f64 = 4.0 / 3.0;
    let a = libm::fabs(x);
    let a3 = a * (1.0 / 3.0);
    let hi = a.to_bits() >> 32;
    // hi / 3 for hi < 2^32, exactly: (hi * ceil(2^33 / 3)) >> 33.
    let third_of_hi = (hi * 0xAAAA_AAAB) >> 33;
    let mut y = f64::from_bits((0x553E_F0FF_u64 - third_of_hi) << 32);
    // Newton for y^-3 = a: y <- y (4/3 - (a/3) y^3), five operations each.
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    (a * (a * y)).copysign(x)
}

/// `x^(5/3)`, sign-preserving, in `f32`: [`pow_five_thirds`]'s method in
/// single precision, so that on a Cortex-M4F every operation is one FPU
/// instruction. The first guess of `|x|^(-1/3)` negates the exponent bits and
/// divides them by three (`0x54A2_FA8C - bits / 3`, a 32 x 32 -> 64-bit
/// multiply and a shift), and three Newton steps `y <- y (4/3 - (a/3) y^3)`
/// refine it. Within 3 ulp of `|x|^(5/3)` for `1e-20 <= |x| <= 1e20`
/// (tested); 0 maps to 0.
///
/// ```
/// use mecanum_control::math::pow_five_thirds_f32;
/// assert!((pow_five_thirds_f32(27.0) - 243.0).abs() < 1e-4);
/// assert!((pow_five_thirds_f32(-8.0) + 32.0).abs() < 1e-5);
/// ```
#[inline(always)]
pub fn pow_five_thirds_f32(x: f32) -> f32 {
    const FOUR_THIRDS: f32 = 4.0 / 3.0;
    let a = libm::fabsf(x);
    let a3 = a * (1.0 / 3.0);
    let bits = a.to_bits() as u64;
    // bits / 3 for bits < 2^32, exactly: (bits * ceil(2^33 / 3)) >> 33.
    let third = ((bits * 0xAAAA_AAAB) >> 33) as u32;
    let mut y = f32::from_bits(0x54A2_FA8C_u32.wrapping_sub(third));
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    y *= FOUR_THIRDS - (y * y) * (a3 * y);
    (a * (a * y)).copysign(x)
}

/// `(sin x, cos x)` in `f32` with `f32` arithmetic only (libm's `sincosf`
/// evaluates its polynomials in `f64`: on a Cortex-M4F, library calls).
///
/// The argument is reduced to `r = |x| - j pi/2` in three parts of `pi/4`
/// (Cody and Waite, exact for `|x| < 8192`), and `sin r`, `cos r` are the
/// minimax polynomials of Cephes' `sinf`/`cosf` on `|r| <= pi/4`. Within
/// 2e-7 of the true values for `|x| < 8192` (tested); larger, infinite or NaN
/// arguments go to libm's `sincosf`.
///
/// ```
/// use mecanum_control::math::sincos_f32;
/// let (s, c) = sincos_f32(1.0);
/// assert!((s - 0.841_470_96).abs() < 2e-7 && (c - 0.540_302_3).abs() < 2e-7);
/// ```
#[inline]
pub fn sincos_f32(x: f32) -> (f32, f32) {
    const FOUR_OVER_PI: f32 = 1.273_239_5;
    const PI_4_PARTS: [f32; 3] = [0.785_156_25, 2.418_756_5e-4, 3.774_895e-8];
    const SIN: [f32; 3] = [-1.666_665_5e-1, 8.332_161e-3, -1.951_529_6e-4];
    const COS: [f32; 3] = [4.166_664_6e-2, -1.388_731_6e-3, 2.443_315_7e-5];
    let a = libm::fabsf(x);
    if !(a < 8192.0) {
        return libm::sincosf(x);
    }
    // The nearest even multiple j of pi/4, so that r = a - j pi/4 is in [-pi/4, pi/4].
    let mut j = (a * FOUR_OVER_PI) as u32;
    j += j & 1;
    let y = j as f32;
    let r = ((a - y * PI_4_PARTS[0]) - y * PI_4_PARTS[1]) - y * PI_4_PARTS[2];
    let z = r * r;
    let sin_r = r + r * z * (SIN[0] + z * (SIN[1] + z * SIN[2]));
    let cos_r = 1.0 - 0.5 * z + z * z * (COS[0] + z * (COS[1] + z * COS[2]));
    let (sin_a, cos_a) = match (j >> 1) & 3 {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    };
    (if x < 0.0 { -sin_a } else { sin_a }, cos_a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_five_thirds_matches_cbrt_formulation() {
        let mut x = 1e-150_f64;
        while x < 1e150 {
            for v in [x, -x, x * 1.7, x * 3.3] {
                let c = libm::cbrt(v);
                let reference = v * c * c;
                let r = pow_five_thirds(v);
                assert!(
                    ((r - reference) / reference).abs() < 1e-15,
                    "{v}: {r} vs {reference}"
                );
            }
            x *= 7.3;
        }
        assert_eq!(pow_five_thirds(0.0), 0.0);
        assert!(pow_five_thirds(f64::NAN).is_nan());
        assert_eq!(pow_five_thirds(1e-320), 0.0);
    }

    #[test]
    fn f32_sincos_is_within_2e_7_of_the_true_values() {
        let mut worst: f64 = 0.0;
        for k in -400_000..=400_000 {
            let x = k as f32 * 1.0e-3 + 0.000_123;
            let (s, c) = sincos_f32(x);
            let exact = (libm::sin(x as f64), libm::cos(x as f64));
            worst = worst
                .max((s as f64 - exact.0).abs())
                .max((c as f64 - exact.1).abs());
        }
        assert!(worst < 2e-7, "{worst}");
        assert!(sincos_f32(f32::NAN).0.is_nan());
        assert_eq!(sincos_f32(1e6), libm::sincosf(1e6));
    }
}
