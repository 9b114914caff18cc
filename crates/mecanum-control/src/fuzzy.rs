//! The fuzzy basis `xi(x)` of (5) and (29): Gaussian memberships on a full grid
//! over `(theta, xdot, ydot, thetadot)`, product inference, centre-average
//! defuzzification.
//!
//! ```text
//! mu_i^l(x_i) = exp(-((x_i - c_i^l) / s_i^l)^2 / 2)
//! xi^{l1 l2 l3 l4}(x) = prod_i mu_i^{li}(x_i) / sum_{l1..l4} prod_i mu_i^{li}(x_i)      (5)
//! ```
//!
//! On a full grid the denominator factorises, `sum prod = prod_i sum_l mu_i^l`,
//! so `xi` is the product of per-input normalised memberships. Each input is
//! normalised relative to its nearest centre, so `xi` is finite and sums to
//! one for every finite input, even where every membership underflows.
//!
//! The membership functions are not printed in the paper; the defaults
//! (3 sets per input, centres {-1, 0, 1}, spread 1, 81 rules) are the
//! project's (docs/model.md §5). Rules are indexed with `theta` slowest and
//! `thetadot` fastest: `k = ((l1 n2 + l2) n3 + l3) n4 + l4`.

use crate::ParameterError;
use crate::real::{Real, as_f64};

/// Number of fuzzy inputs: `(theta, xdot, ydot, thetadot)` = `(x3, x4, x5, x6)`.
pub const FUZZY_INPUTS: usize = 4;
/// Most membership sets one input may have.
pub const MAX_SETS_PER_INPUT: usize = 15;
/// Most rules the full grid may have (the adaptive state holds 3 weights per rule).
pub const MAX_RULES: usize = 10_000;
/// The narrowest set allowed, in the input's unit (rad or m/s, rad/s).
pub const MIN_SPREAD: f64 = 1e-6;
/// Bases with at most this many rules are expanded into a stack buffer
/// (2 KiB) so the per-rule loops run over contiguous memory and vectorise;
/// larger bases are walked rule by rule.
pub const EXPANDED_RULES: usize = 256;

/// The Gaussian sets of one input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MembershipSets {
    count: usize,
    centres: [f64; MAX_SETS_PER_INPUT],
    spreads: [f64; MAX_SETS_PER_INPUT],
    uniform: Option<UniformGrid>,
}

/// Equally spaced centres with one spread: the memberships relative to the
/// nearest set are `E^k exp(-k^2 q)` with one exponential `E = exp(u)`.
///
/// With spacing `D`, spread `s`, nearest centre `c_n` and `u = (x - c_n) D / s^2`,
/// `q = D^2 / (2 s^2)`: `(d_{n+k}^2 - d_n^2) / 2 = k^2 q - k u`, so
/// `mu_{n+-k} / mu_n = exp(+-k u) exp(-k^2 q)`. One exponential per input
/// instead of one per set; equal to the direct formula to 1e-13 relative (tested).
/// Used only when every `exp(-k^2 q)` is a normal number (`(n-1)^2 q < 708`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct UniformGrid {
    spacing: f64,
    /// `D / s^2`.
    rate: f64,
    /// `exp(-k^2 q)` for `k = 0..count`.
    falloff: [f64; MAX_SETS_PER_INPUT],
}

/// Where an input lies on its uniform grid: the nearest set and
/// `u = (x - c_n) D / s^2`.
#[derive(Clone, Copy, Debug)]
struct UniformStep<'a, R> {
    grid: &'a UniformGrid,
    nearest: usize,
    u: R,
}

/// Largest `|u|` the uniform-grid path takes (beyond it, `x` is far outside
/// the grid and the direct formula is used).
const UNIFORM_MAX_EXPONENT: f64 = 20.0;

impl UniformGrid {
    fn detect(centres: &[f64], spreads: &[f64]) -> Option<UniformGrid> {
        let n = centres.len();
        if n < 2 || spreads.iter().any(|s| *s != spreads[0]) {
            return None;
        }
        let spacing = (centres[n - 1] - centres[0]) / (n - 1) as f64;
        let equal = centres
            .windows(2)
            .all(|w| w[1] - w[0] > 0.0 && libm::fabs((w[1] - w[0]) - spacing) <= 1e-15 * spacing);
        if !equal || !spacing.is_finite() {
            return None;
        }
        let s2 = spreads[0] * spreads[0];
        let q = spacing * spacing / (2.0 * s2);
        let mut falloff = [0.0; MAX_SETS_PER_INPUT];
        for (k, f) in falloff.iter_mut().enumerate().take(n) {
            *f = libm::exp(-((k * k) as f64) * q);
        }
        // A subnormal falloff has lost digits (relative error up to 1e-5 at
        // 1e-319), and the products built on it would keep that error: sets
        // this narrow relative to their spacing take the direct path.
        if !(falloff[n - 1] >= f64::MIN_POSITIVE) {
            return None;
        }
        Some(UniformGrid {
            spacing,
            rate: spacing / s2,
            falloff,
        })
    }
}

impl MembershipSets {
    /// Checks one input's centres: finite and strictly increasing.
    pub fn check_centres(input: usize, centres: &[f64]) -> Result<(), ParameterError> {
        for (l, c) in centres.iter().enumerate() {
            if !c.is_finite() {
                return Err(ParameterError::NotFinite {
                    name: "fuzzy centre",
                });
            }
            if l > 0 && !(*c > centres[l - 1]) {
                return Err(ParameterError::FuzzyCentreOrder { input, index: l });
            }
        }
        Ok(())
    }

    /// Checks one input's spreads: finite and at least [`MIN_SPREAD`].
    pub fn check_spreads(input: usize, spreads: &[f64]) -> Result<(), ParameterError> {
        for &s in spreads {
            crate::error::require_positive("fuzzy spread", s)?;
            if s < MIN_SPREAD {
                return Err(ParameterError::FuzzySpread {
                    input,
                    value: s,
                    min: MIN_SPREAD,
                });
            }
        }
        Ok(())
    }

    /// Sets with the given centres and spreads (same length, 1..=[`MAX_SETS_PER_INPUT`]).
    /// `input` is the input's index, used in errors.
    pub fn new(input: usize, centres: &[f64], spreads: &[f64]) -> Result<Self, ParameterError> {
        let count = centres.len();
        if count == 0 || count > MAX_SETS_PER_INPUT || spreads.len() != count {
            return Err(ParameterError::FuzzySetCount {
                input,
                count: if spreads.len() != count {
                    spreads.len().min(count)
                } else {
                    count
                },
                max: MAX_SETS_PER_INPUT,
            });
        }
        let mut sets = MembershipSets {
            count,
            centres: [0.0; MAX_SETS_PER_INPUT],
            spreads: [1.0; MAX_SETS_PER_INPUT],
            uniform: None,
        };
        Self::check_centres(input, centres)?;
        Self::check_spreads(input, spreads)?;
        sets.centres[..count].copy_from_slice(centres);
        sets.spreads[..count].copy_from_slice(spreads);
        sets.uniform = UniformGrid::detect(centres, spreads);
        Ok(sets)
    }

    /// The paper-project default: centres {-1, 0, 1}, spread 1.
    pub fn project_default() -> Self {
        Self::new(0, &[-1.0, 0.0, 1.0], &[1.0, 1.0, 1.0]).expect("valid default")
    }

    /// Number of sets.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Centres of the sets.
    pub fn centres(&self) -> &[f64] {
        &self.centres[..self.count]
    }

    /// Spreads of the sets.
    pub fn spreads(&self) -> &[f64] {
        &self.spreads[..self.count]
    }

    /// The first half of the uniform-grid path: the nearest set and the
    /// exponent `u` (docs of [`UniformGrid`]), or `None` when the grid is
    /// not uniform or `x` is far outside it (the direct formula then runs).
    #[inline]
    fn uniform_step<R: Real>(&self, x: R) -> Option<UniformStep<'_, R>> {
        let grid = self.uniform.as_ref()?;
        let n = self.count;
        let position = (x - R::of(self.centres[0])) / R::of(grid.spacing);
        if !position.is_finite() {
            return None;
        }
        // Clamped by max and min: `position` is finite here, where they equal `clamp`.
        let nearest = position
            .round()
            .max(R::zero())
            .min(R::of((n - 1) as f64))
            .to_f64() as usize;
        let u = (x - R::of(self.centres[nearest])) * R::of(grid.rate);
        // The powers exp(|u|)^k up to k = n - 1 must stay finite: in f64
        // |u| <= 20 suffices (15 sets: e^280); f32 ends at e^88.
        if !(u.fabs() <= R::of(UNIFORM_MAX_EXPONENT)
            && u.fabs() * R::of((n - 1) as f64) <= R::of(0.9 * R::LN_MAX))
        {
            return None;
        }
        Some(UniformStep { grid, nearest, u })
    }

    /// The second half: the memberships from `exponential`, which is
    /// `exp(u)` when sets lie above the nearest one, else `exp(-u)`
    /// (unused when there is one set). Three sets (the default) get a copy
    /// with the count a constant, so its loops unroll; the operations are
    /// the same.
    #[inline]
    fn uniform_memberships<R: Real>(
        &self,
        step: UniformStep<'_, R>,
        exponential: R,
        out: &mut [R; MAX_SETS_PER_INPUT],
    ) {
        match self.count {
            3 => self.uniform_memberships_of(step, exponential, out, 3),
            n => self.uniform_memberships_of(step, exponential, out, n),
        }
    }

    #[inline(always)]
    fn uniform_memberships_of<R: Real>(
        &self,
        UniformStep { grid, nearest, .. }: UniformStep<'_, R>,
        exponential: R,
        out: &mut [R; MAX_SETS_PER_INPUT],
        n: usize,
    ) {
        let (zero, one) = (R::zero(), R::one());
        let (above, below) = (n - 1 - nearest, nearest);
        let up = if above > 0 { exponential } else { zero };
        let down = match (below > 0, above > 0) {
            (false, _) => zero,
            (true, true) => one / up,
            (true, false) => exponential,
        };
        // mu_{n+-k} / mu_n = (up or down)^k exp(-k^2 q), the powers by
        // repeated multiplication. Each membership is formed in a register
        // and stored once: storing them one by one and summing them from
        // memory would stall on store-to-load forwarding.
        let mut up_power = [one; MAX_SETS_PER_INPUT];
        let mut down_power = [one; MAX_SETS_PER_INPUT];
        for k in 1..n {
            up_power[k] = up_power[k - 1] * up;
            down_power[k] = down_power[k - 1] * down;
        }
        let mut relative = [zero; MAX_SETS_PER_INPUT];
        let mut sum = zero;
        for l in 0..n {
            relative[l] = if l > nearest {
                up_power[l - nearest] * R::of(grid.falloff[l - nearest])
            } else if l < nearest {
                down_power[nearest - l] * R::of(grid.falloff[nearest - l])
            } else {
                one
            };
            sum += relative[l];
        }
        let inv = one / sum;
        for l in 0..n {
            out[l] = relative[l] * inv;
        }
    }

    /// Memberships normalised to sum to one, written into `out[..count]`,
    /// for one input alone (what [`FuzzyBasis::evaluate`] does for four
    /// inputs at once).
    #[cfg(test)]
    fn normalised(&self, x: f64, out: &mut [f64; MAX_SETS_PER_INPUT]) {
        match self.uniform_step(x) {
            Some(step) => {
                self.uniform_memberships(step, libm::exp(self.exponent_argument(&step)), out)
            }
            None => self.normalised_direct(x, out),
        }
    }

    /// The argument of the one exponential [`MembershipSets::uniform_memberships`] needs.
    #[inline]
    fn exponent_argument<R: Real>(&self, step: &UniformStep<'_, R>) -> R {
        if step.nearest + 1 < self.count {
            step.u
        } else {
            -step.u
        }
    }

    /// The direct formula, one exponential per set.
    #[inline]
    fn normalised_direct<R: Real>(&self, x: R, out: &mut [R; MAX_SETS_PER_INPUT]) {
        let n = self.count;
        let (zero, one) = (R::zero(), R::one());
        let mut dist = [zero; MAX_SETS_PER_INPUT];
        let mut nearest = R::INFINITY;
        for l in 0..n {
            let d = ((x - R::of(self.centres[l])) / R::of(self.spreads[l])).fabs();
            let d = if d.is_nan() { R::INFINITY } else { d };
            dist[l] = d;
            if d < nearest {
                nearest = d;
            }
        }
        let mut sum = zero;
        for l in 0..n {
            // exp(-(d^2 - d_min^2)/2) written so it never forms inf - inf.
            let gap = dist[l] - nearest;
            let m = if gap == zero || nearest == R::INFINITY {
                one
            } else {
                (-R::of(0.5) * gap * (dist[l] + nearest)).exp()
            };
            out[l] = m;
            sum += m;
        }
        let inv = one / sum; // sum >= 1: the nearest set contributes exactly 1
        for v in out.iter_mut().take(n) {
            *v *= inv;
        }
    }
}

/// The full-grid fuzzy basis over the four inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyBasis {
    inputs: [MembershipSets; FUZZY_INPUTS],
}

impl Default for FuzzyBasis {
    /// 3 sets per input, centres {-1, 0, 1}, spread 1: 81 rules (project default).
    fn default() -> Self {
        FuzzyBasis {
            inputs: [MembershipSets::project_default(); FUZZY_INPUTS],
        }
    }
}

impl FuzzyBasis {
    /// A basis from the four inputs' sets; refuses grids over [`MAX_RULES`].
    pub fn new(inputs: [MembershipSets; FUZZY_INPUTS]) -> Result<Self, ParameterError> {
        let rules: usize = inputs.iter().map(|s| s.count).product();
        if rules > MAX_RULES {
            return Err(ParameterError::FuzzyRuleCount {
                rules,
                max: MAX_RULES,
            });
        }
        Ok(FuzzyBasis { inputs })
    }

    /// The sets of each input.
    pub fn inputs(&self) -> &[MembershipSets; FUZZY_INPUTS] {
        &self.inputs
    }

    /// Number of rules, `prod_i n_i`.
    pub fn rule_count(&self) -> usize {
        self.inputs.iter().map(|s| s.count).product()
    }

    /// Evaluates the per-input normalised memberships at `x = (theta, xdot, ydot, thetadot)`.
    #[inline]
    pub fn evaluate<R: Real>(&self, x: &[R; FUZZY_INPUTS]) -> BasisValues<R> {
        let mut values = BasisValues {
            counts: [0; FUZZY_INPUTS],
            memberships: [[R::zero(); MAX_SETS_PER_INPUT]; FUZZY_INPUTS],
        };
        // The uniform-grid inputs' exponentials in one call on four lanes
        // (libm's bits, crate::lane_math), then each input's memberships.
        let steps: [Option<UniformStep<'_, R>>; FUZZY_INPUTS] =
            core::array::from_fn(|i| self.inputs[i].uniform_step(x[i]));
        let arguments: [R; FUZZY_INPUTS] = core::array::from_fn(|i| {
            steps[i]
                .as_ref()
                .map_or(R::zero(), |step| self.inputs[i].exponent_argument(step))
        });
        let exponentials = R::exp_lanes(arguments);
        for i in 0..FUZZY_INPUTS {
            let sets = &self.inputs[i];
            values.counts[i] = sets.count;
            match steps[i] {
                Some(step) => {
                    sets.uniform_memberships(step, exponentials[i], &mut values.memberships[i])
                }
                None => sets.normalised_direct(x[i], &mut values.memberships[i]),
            }
        }
        values
    }
}

/// `xi(x)` in factored form: per-input normalised memberships.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasisValues<R = f64> {
    counts: [usize; FUZZY_INPUTS],
    memberships: [[R; MAX_SETS_PER_INPUT]; FUZZY_INPUTS],
}

impl<R: Real> BasisValues<R> {
    /// Number of rules.
    pub fn len(&self) -> usize {
        self.counts.iter().product()
    }

    /// Always false: a basis has at least one rule.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Calls `f(k, xi_k)` for every rule `k` in index order.
    #[inline]
    pub fn for_each(&self, mut f: impl FnMut(usize, R)) {
        let [n1, n2, n3, n4] = self.counts;
        let m = &self.memberships;
        let mut k = 0;
        for a in 0..n1 {
            for b in 0..n2 {
                let pab = m[0][a] * m[1][b];
                for c in 0..n3 {
                    let pabc = pab * m[2][c];
                    for d in 0..n4 {
                        f(k, pabc * m[3][d]);
                        k += 1;
                    }
                }
            }
        }
    }

    /// Writes `xi` into `out[..len]`, in the order and with the products of
    /// [`BasisValues::for_each`] (bit for bit). The last input's count is a
    /// compile-time constant for 1 to 5 sets, so the innermost loop unrolls
    /// into straight multiplies and stores.
    #[inline]
    pub fn write_to(&self, out: &mut [R]) {
        match self.counts[3] {
            1 => self.write_with_last::<1>(out),
            2 => self.write_with_last::<2>(out),
            3 => self.write_with_last::<3>(out),
            4 => self.write_with_last::<4>(out),
            5 => self.write_with_last::<5>(out),
            _ => self.for_each(|k, v| out[k] = v),
        }
    }

    /// [`BasisValues::write_to`] for a last input of `N` sets.
    #[inline(always)]
    fn write_with_last<const N: usize>(&self, out: &mut [R]) {
        let [n1, n2, n3, _] = self.counts;
        let m = &self.memberships;
        let last: [R; N] = core::array::from_fn(|d| m[3][d]);
        let mut blocks = out[..n1 * n2 * n3 * N].chunks_exact_mut(N);
        for &ma in &m[0][..n1] {
            for &mb in &m[1][..n2] {
                let pab = ma * mb;
                for (&mc, block) in m[2][..n3].iter().zip(&mut blocks) {
                    let pabc = pab * mc;
                    for d in 0..N {
                        block[d] = pabc * last[d];
                    }
                }
            }
        }
    }

    /// Calls `f` with `xi` expanded into a stack buffer of the smallest of
    /// 32, 128 or [`EXPANDED_RULES`] entries that holds it (so an 81-rule
    /// basis does not clear 2 KiB per call). `None` above [`EXPANDED_RULES`].
    #[inline]
    pub fn with_expanded<T>(&self, f: impl FnOnce(&[R]) -> T) -> Option<T> {
        fn expanded<const N: usize, R: Real, T>(
            b: &BasisValues<R>,
            n: usize,
            f: impl FnOnce(&[R]) -> T,
        ) -> T {
            let mut xi = [R::zero(); N];
            b.write_to(&mut xi[..n]);
            f(&xi[..n])
        }
        let n = self.len();
        Some(match n {
            0..=32 => expanded::<32, R, T>(self, n, f),
            33..=128 => expanded::<128, R, T>(self, n, f),
            129..=EXPANDED_RULES => expanded::<EXPANDED_RULES, R, T>(self, n, f),
            _ => return None,
        })
    }

    /// `(theta_4^T xi, theta_5^T xi, theta_6^T xi)` in one pass over the rules. Paper: Eq. (5).
    ///
    /// For bases of at most [`EXPANDED_RULES`] rules the sums are taken over
    /// the expanded `xi` with four partial sums per axis (vectorisable); the
    /// result equals the rule-by-rule sum to rounding (tested to 1e-14 of
    /// `sum |theta| xi`).
    #[inline]
    pub fn dot3(&self, w4: &[R], w5: &[R], w6: &[R]) -> [R; 3] {
        let n = self.len();
        let (w4, w5, w6) = (&w4[..n], &w5[..n], &w6[..n]);
        let expanded = self.with_expanded(|xi| {
            let mut dots = [R::zero(); 3];
            dot3_expanded_in(xi, w4, w5, w6, &mut dots);
            dots
        });
        if let Some(dots) = expanded {
            return dots;
        }
        let mut s = [R::zero(); 3];
        self.for_each(|k, v| {
            s[0] += w4[k] * v;
            s[1] += w5[k] * v;
            s[2] += w6[k] * v;
        });
        s
    }

    /// `theta^T xi` for a weight vector of length [`BasisValues::len`]. Paper: Eq. (5).
    #[inline]
    pub fn dot(&self, theta: &[R]) -> R {
        let mut s = R::zero();
        self.for_each(|k, v| s += theta[k] * v);
        s
    }
}

/// The three sums in `R`: [`dot3_expanded`] (the wide copy) for `f64`,
/// the plain loop for `f32`.
#[inline(always)]
fn dot3_expanded_in<R: Real>(xi: &[R], w4: &[R], w5: &[R], w6: &[R], out: &mut [R; 3]) {
    if let (Some(xi), Some(w4), Some(w5), Some(w6)) =
        (as_f64(xi), as_f64(w4), as_f64(w5), as_f64(w6))
    {
        let mut wide = [0.0; 3];
        dot3_expanded(xi, w4, w5, w6, &mut wide);
        *out = wide.map(R::of); // R is f64: the same values
        return;
    }
    dot3_expanded_plain(xi, w4, w5, w6, out)
}

/// `dot_expanded` for the three axes, in one pass: the three axes' sums
/// are independent chains, so one loop overlaps their additions (each
/// axis's sum is formed in the same order as `dot_expanded`'s).
#[inline(always)]
fn dot3_expanded_plain<R: Real>(xi: &[R], w4: &[R], w5: &[R], w6: &[R], out: &mut [R; 3]) {
    let n = xi.len();
    let (w4, w5, w6) = (&w4[..n], &w5[..n], &w6[..n]);
    // One accumulator of 4 lanes per axis; each chunk of xi is loaded once.
    let zero = [R::zero(); 4];
    let (mut a4, mut a5, mut a6) = (zero, zero, zero);
    let chunks = xi
        .chunks_exact(4)
        .zip(w4.chunks_exact(4))
        .zip(w5.chunks_exact(4).zip(w6.chunks_exact(4)));
    for ((x, p4), (p5, p6)) in chunks {
        for l in 0..4 {
            a4[l] += p4[l] * x[l];
            a5[l] += p5[l] * x[l];
            a6[l] += p6[l] * x[l];
        }
    }
    dot3_finish([a4, a5, a6], xi, w4, w5, w6, out);
}

/// The end of both copies of the three sums: the rules after the last
/// whole chunk of 4, then `(a0 + a1) + (a2 + a3) + rest` per axis.
#[inline(always)]
fn dot3_finish<R: Real>(
    lanes: [[R; 4]; 3],
    xi: &[R],
    w4: &[R],
    w5: &[R],
    w6: &[R],
    out: &mut [R; 3],
) {
    let n = xi.len();
    let mut rest = [R::zero(); 3];
    for k in n - n % 4..n {
        rest[0] += w4[k] * xi[k];
        rest[1] += w5[k] * xi[k];
        rest[2] += w6[k] * xi[k];
    }
    for (j, a) in lanes.iter().enumerate() {
        out[j] = (a[0] + a[1]) + (a[2] + a[3]) + rest[j];
    }
}

/// The three axes' sums: with the `std` feature on an x86_64 CPU with AVX2,
/// each axis's four partial sums are the lanes of one 256-bit register
/// (written with intrinsics: the compiler pairs the axes in 128-bit
/// registers instead). The lanes add the same products in the same order,
/// so the bits are those of [`dot3_expanded_plain`] (tested).
#[inline(always)]
fn dot3_expanded(xi: &[f64], w4: &[f64], w5: &[f64], w6: &[f64], out: &mut [f64; 3]) {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        return unsafe { dot3_expanded_avx2(xi, w4, w5, w6, out) };
    }
    dot3_expanded_plain(xi, w4, w5, w6, out)
}

/// [`dot3_expanded_plain`] with one 256-bit accumulator per axis.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
unsafe fn dot3_expanded_avx2(xi: &[f64], w4: &[f64], w5: &[f64], w6: &[f64], out: &mut [f64; 3]) {
    use core::arch::x86_64::{
        _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm256_storeu_pd,
    };
    let n = xi.len();
    let (w4, w5, w6) = (&w4[..n], &w5[..n], &w6[..n]);
    let whole = n - n % 4;
    let (mut a4, mut a5, mut a6) = (
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
    );
    let mut c = 0;
    while c < whole {
        // SAFETY: c + 4 <= whole <= n, the length of every slice.
        unsafe {
            let x = _mm256_loadu_pd(xi.as_ptr().add(c));
            a4 = _mm256_add_pd(a4, _mm256_mul_pd(_mm256_loadu_pd(w4.as_ptr().add(c)), x));
            a5 = _mm256_add_pd(a5, _mm256_mul_pd(_mm256_loadu_pd(w5.as_ptr().add(c)), x));
            a6 = _mm256_add_pd(a6, _mm256_mul_pd(_mm256_loadu_pd(w6.as_ptr().add(c)), x));
        }
        c += 4;
    }
    let mut lanes = [[0.0; 4]; 3];
    for (lane, a) in lanes.iter_mut().zip([a4, a5, a6]) {
        // SAFETY: four f64 fit in the array.
        unsafe { _mm256_storeu_pd(lane.as_mut_ptr(), a) };
    }
    dot3_finish(lanes, xi, w4, w5, w6, out);
}

/// `sum_k w_k xi_k` with four interleaved partial sums.
#[cfg(test)]
fn dot_expanded(xi: &[f64], w: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xi_chunks, w_chunks) = (xi.chunks_exact(4), w.chunks_exact(4));
    let (xi_rest, w_rest) = (xi_chunks.remainder(), w_chunks.remainder());
    for (x, w) in xi_chunks.zip(w_chunks) {
        for l in 0..4 {
            acc[l] += w[l] * x[l];
        }
    }
    let mut rest = 0.0;
    for (x, w) in xi_rest.iter().zip(w_rest) {
        rest += w * x;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(crate::test_seed::seeded())]

        #[test]
        fn uniform_grid_path_equals_the_direct_formula(
            x in -50.0f64..50.0,
            count in 2usize..=15,
            offset in 0u32..6,
            spacing_exponent in -3i32..=1,
            spread in 0.05f64..3.0,
        ) {
            // Dyadic spacings and offsets: the centres are exact, so the grid is uniform.
            let spacing = libm::pow(2.0, f64::from(spacing_exponent));
            let first = -f64::from(offset) * spacing;
            let mut centres = [0.0; MAX_SETS_PER_INPUT];
            for (l, c) in centres.iter_mut().enumerate() {
                *c = first + l as f64 * spacing;
            }
            let spreads = [spread; MAX_SETS_PER_INPUT];
            let sets = MembershipSets::new(0, &centres[..count], &spreads[..count]).unwrap();
            // Detected unless the far sets' falloff exp(-k^2 q) is subnormal.
            let q = spacing * spacing / (2.0 * spread * spread);
            if (((count - 1) * (count - 1)) as f64) * q < 700.0 {
                prop_assert!(sets.uniform.is_some());
            }
            // Reference: exp(-((x-c_l)^2 - (x-c_n)^2) / (2 s^2)) with the
            // difference of squares factored, (c_n - c_l)(2x - c_l - c_n),
            // which does not cancel far from the grid (the direct path does).
            let nearest = (0..count)
                .min_by(|a, b| (x - centres[*a]).abs().total_cmp(&(x - centres[*b]).abs()))
                .unwrap();
            let cn = centres[nearest];
            // Far outside the grid both calls take the direct path: nothing
            // to compare (not a reject, which would cap the case count).
            if ((x - cn) * spacing / (spread * spread)).abs() > UNIFORM_MAX_EXPONENT {
                return Ok(());
            }
            let mut direct = [0.0; MAX_SETS_PER_INPUT];
            let mut sum = 0.0;
            for l in 0..count {
                let cl = centres[l];
                direct[l] = libm::exp(-(cn - cl) * (2.0 * x - cl - cn) / (2.0 * spread * spread));
                sum += direct[l];
            }
            for v in direct.iter_mut().take(count) {
                *v /= sum;
            }
            let mut fast = [0.0; MAX_SETS_PER_INPUT];
            sets.normalised(x, &mut fast);
            // Both are exp(a) with |a| large for far sets: rounding of a gives
            // each a relative error ~ |a| eps, so the tolerance grows with
            // |ln mu|; the rounded centres differ from an exact grid by
            // ~ulp(c), which the 1e-13 covers.
            for l in 0..count {
                let d = direct[l];
                let tolerance = if d > 1e-300 { (1e-13 + 4e-15 * libm::fabs(libm::log(d))) * d } else { 1e-300 };
                prop_assert!(
                    (fast[l] - d).abs() <= tolerance,
                    "l = {l}: {} vs {}", fast[l], d
                );
            }
        }
    }

    proptest! {
        #![proptest_config(crate::test_seed::seeded())]

        #[test]
        fn expanded_dot3_equals_the_rule_by_rule_sum(
            x in proptest::array::uniform4(-3.0f64..3.0),
            seed in 0u64..1000,
        ) {
            let basis = FuzzyBasis::default();
            let values = basis.evaluate(&x);
            let n = values.len();
            let mut w = [[0.0; 81]; 3];
            for (j, axis) in w.iter_mut().enumerate() {
                for (k, v) in axis.iter_mut().enumerate() {
                    // Mixed signs and magnitudes.
                    let h = (seed.wrapping_mul(2654435761).wrapping_add((j * 81 + k) as u64 * 40503)) % 20011;
                    *v = (h as f64 - 10005.0) * 1e-2;
                }
            }
            let fast = values.dot3(&w[0], &w[1], &w[2]);
            for j in 0..3 {
                let (mut plain, mut scale) = (0.0, 0.0);
                values.for_each(|k, xi| {
                    plain += w[j][k] * xi;
                    scale += (w[j][k] * xi).abs();
                });
                prop_assert!(n == 81);
                prop_assert!((fast[j] - plain).abs() <= 1e-14 * scale, "{} vs {}", fast[j], plain);
            }
        }
    }

    #[test]
    fn expansion_is_bit_identical_to_the_rule_by_rule_products() {
        // Grids of every shape class: single-set inputs, uneven counts, the default.
        let shapes: [[usize; 4]; 4] = [[3, 3, 3, 3], [1, 4, 2, 5], [5, 1, 1, 2], [6, 6, 7, 1]];
        for shape in shapes {
            let inputs: [MembershipSets; 4] = core::array::from_fn(|i| {
                let n = shape[i];
                let centres: [f64; MAX_SETS_PER_INPUT] = core::array::from_fn(|l| l as f64 - 1.3);
                let spreads = [0.7 + 0.1 * i as f64; MAX_SETS_PER_INPUT];
                MembershipSets::new(i, &centres[..n], &spreads[..n]).unwrap()
            });
            let basis = FuzzyBasis::new(inputs).unwrap();
            for x in [[0.3, -0.2, 1.7, -2.9], [-1.1, 0.0, 0.45, 3.3]] {
                let values = basis.evaluate(&x);
                let n = values.len();
                let mut expanded = [f64::NAN; 256];
                values.write_to(&mut expanded[..n]);
                let mut visited = 0;
                values.for_each(|k, xi| {
                    assert_eq!(expanded[k].to_bits(), xi.to_bits(), "{shape:?} rule {k}");
                    visited += 1;
                });
                assert_eq!(visited, n);
                let same = values.with_expanded(|xi| xi == &expanded[..n]);
                assert_eq!(same, Some(true));
            }
        }
    }

    #[test]
    fn dispatched_dot3_is_bit_identical_to_the_plain_sums() {
        for n in [1, 5, 81, 250] {
            let v = |seed: f64| -> [f64; 256] {
                core::array::from_fn(|k| {
                    libm::sin(k as f64 * seed) * 10f64.powi((k % 7) as i32 - 3)
                })
            };
            let (xi, w4, w5, w6) = (v(0.3), v(0.7), v(1.1), v(1.7));
            let (mut fast, mut plain) = ([0.0; 3], [0.0; 3]);
            dot3_expanded(&xi[..n], &w4[..n], &w5[..n], &w6[..n], &mut fast);
            dot3_expanded_plain(&xi[..n], &w4[..n], &w5[..n], &w6[..n], &mut plain);
            assert_eq!(fast.map(f64::to_bits), plain.map(f64::to_bits), "{n}");
            let one_at_a_time = [w4, w5, w6].map(|w| dot_expanded(&xi[..n], &w[..n]).to_bits());
            assert_eq!(plain.map(f64::to_bits), one_at_a_time, "{n}");
        }
    }

    #[test]
    fn four_inputs_at_once_equal_each_input_alone_bit_for_bit() {
        let uneven = MembershipSets::new(1, &[-1.0, 0.0, 2.0], &[1.0, 1.0, 1.0]).unwrap();
        let one = MembershipSets::new(2, &[0.5], &[0.3]).unwrap();
        let five = MembershipSets::new(3, &[-2.0, -1.0, 0.0, 1.0, 2.0], &[0.4; 5]).unwrap();
        let basis =
            FuzzyBasis::new([MembershipSets::project_default(), uneven, one, five]).unwrap();
        for k in 0..2000 {
            let t = k as f64 * 0.0137;
            // Inside, at the edges of and far outside every grid.
            let x = [
                libm::sin(t) * 3.0,
                libm::cos(1.3 * t) * 4.0,
                t - 10.0,
                libm::sin(0.7 * t) * 30.0,
            ];
            let values = basis.evaluate(&x);
            for (i, sets) in basis.inputs().iter().enumerate() {
                let mut alone = [0.0; MAX_SETS_PER_INPUT];
                sets.normalised(x[i], &mut alone);
                let n = sets.count();
                for l in 0..n {
                    assert_eq!(
                        values.memberships[i][l].to_bits(),
                        alone[l].to_bits(),
                        "x = {x:?}, input {i}, set {l}"
                    );
                }
            }
        }
    }

    #[test]
    fn default_sets_take_the_uniform_path() {
        let sets = MembershipSets::project_default();
        assert!(sets.uniform.is_some());
        let uneven = MembershipSets::new(0, &[-1.0, 0.0, 2.0], &[1.0, 1.0, 1.0]).unwrap();
        assert!(uneven.uniform.is_none());
        let mixed = MembershipSets::new(0, &[-1.0, 0.0, 1.0], &[1.0, 0.5, 1.0]).unwrap();
        assert!(mixed.uniform.is_none());
    }

    fn sum(values: &BasisValues) -> (f64, bool) {
        let mut s = 0.0;
        let mut finite = true;
        values.for_each(|_, v| {
            s += v;
            finite &= v.is_finite() && (0.0..=1.0).contains(&v);
        });
        (s, finite)
    }

    #[test]
    fn default_has_81_rules_and_sums_to_one() {
        let b = FuzzyBasis::default();
        assert_eq!(b.rule_count(), 81);
        let v = b.evaluate(&[0.3, -0.2, 1.5, 0.0]);
        assert_eq!(v.len(), 81);
        let (s, finite) = sum(&v);
        assert!(finite);
        assert!((s - 1.0).abs() < 1e-14);
    }

    #[test]
    fn matches_the_direct_formula() {
        let b = FuzzyBasis::default();
        let x = [0.7, -1.3, 0.2, 2.0];
        let v = b.evaluate(&x);
        let mu = |xi: f64, c: f64| libm::exp(-0.5 * (xi - c) * (xi - c));
        let c = [-1.0, 0.0, 1.0];
        let mut direct = [0.0; 81];
        let mut total = 0.0;
        for a in 0..3 {
            for bb in 0..3 {
                for cc in 0..3 {
                    for d in 0..3 {
                        let k = ((a * 3 + bb) * 3 + cc) * 3 + d;
                        direct[k] =
                            mu(x[0], c[a]) * mu(x[1], c[bb]) * mu(x[2], c[cc]) * mu(x[3], c[d]);
                        total += direct[k];
                    }
                }
            }
        }
        v.for_each(|k, val| assert!((val - direct[k] / total).abs() < 1e-15, "rule {k}"));
    }

    #[test]
    fn extreme_inputs_stay_finite() {
        let b = FuzzyBasis::default();
        for x in [1e300, -1e300, f64::MAX, -f64::MAX, 40.0, -38.5] {
            let v = b.evaluate(&[x, -x, x, 0.0]);
            let (s, finite) = sum(&v);
            assert!(finite, "{x}");
            assert!((s - 1.0).abs() < 1e-14, "{x}: {s}");
        }
        // Far out on the right, the rightmost set takes everything (at 1e300 the
        // three centres are indistinguishable in f64 and share equally).
        let v = b.evaluate(&[1e6, 1e6, 1e6, 1e6]);
        let mut w = [0.0; 81];
        v.write_to(&mut w);
        assert_eq!(w[80], 1.0);
    }

    #[test]
    fn refuses_absurd_grids() {
        let centres: [f64; 12] = core::array::from_fn(|l| l as f64);
        let sets = MembershipSets::new(0, &centres, &[1.0; 12]).unwrap();
        assert!(matches!(
            FuzzyBasis::new([sets; 4]),
            Err(ParameterError::FuzzyRuleCount { rules: 20736, .. })
        ));
        assert!(MembershipSets::new(1, &[], &[]).is_err());
        assert!(MembershipSets::new(1, &[0.0], &[0.0]).is_err());
        assert!(MembershipSets::new(1, &[0.0], &[-1.0]).is_err());
        // Centres out of order or repeated, and sets narrower than MIN_SPREAD.
        assert_eq!(
            MembershipSets::new(2, &[0.0, 1.0, 1.0], &[1.0; 3]),
            Err(ParameterError::FuzzyCentreOrder { input: 2, index: 2 })
        );
        assert!(MembershipSets::new(2, &[1.0, 0.0], &[1.0; 2]).is_err());
        assert_eq!(
            MembershipSets::new(3, &[0.0], &[1e-300]),
            Err(ParameterError::FuzzySpread {
                input: 3,
                value: 1e-300,
                min: MIN_SPREAD
            })
        );
        assert!(MembershipSets::new(3, &[0.0], &[MIN_SPREAD]).is_ok());
    }

    proptest! {
        #![proptest_config(crate::test_seed::seeded())]

        #[test]
        fn partition_of_unity(x in prop::array::uniform4(-1e6..1e6f64)) {
            let v = FuzzyBasis::default().evaluate(&x);
            let (s, finite) = sum(&v);
            prop_assert!(finite);
            prop_assert!((s - 1.0).abs() < 1e-13);
        }
    }
}
