//! D1 as EN 13848-1 defines it: the longitudinal level band 3–25 m, zero
//! phase, an ideal band-pass. A recording car filters a whole recorded run;
//! a board keeps the ideal band-pass's impulse response, truncated, and
//! waits for its far end.
//!
//! The ideal band-pass `LP(3 m) − LP(25 m)` decays only as `1/x`, and rail
//! spectra put most of D1's variance at its 25 m edge, so the long edge
//! needs a long kernel: against an ideal band-pass over a whole 3 km record,
//! no local filter shorter than about ±400 m reaches 1 mm on a 100 m
//! section's peak of FRA class 4 even with the rail known exactly
//! (docs/validation/d1-yardstick-table.md). Two stages keep it cheap:
//!
//! 1. `u = LP(3 m)` at the grid step, ±[`SHORT_HALF_M`], Kaiser window
//!    (β 5: little of the rail is that short, and its sidelobes must not
//!    alias into the band at the coarse step), evaluated every `ratio`-th
//!    mark only: a coarse step of at most 1 m, whose Nyquist wavelength
//!    (2 m) is below the band's short edge.
//! 2. `D1 = u − LP(25 m) u` at the coarse step, ±[`LONG_HALF`] coarse steps
//!    (800 m at 1 m), the ideal kernel under a Tukey window (a fifth of each
//!    end tapered): the bare truncation passes about 0.4 % of the very long
//!    waves, and an estimate of the rail wanders by tens of centimetres over
//!    a kilometre (its level is not observable), which the taper stops.
//! 3. The grid step's D1 between coarse marks by windowed-sinc interpolation
//!    (16 taps, Kaiser β 7), so that section peaks are taken at the grid.
//!
//! Each kernel sums to 1 and is applied to differences, `u(q) − Σ h_k
//! (u(q+k) + u(q−k) − 2u(q))`: a level or a slope passes with no error and
//! `f32` holds millimetres on a rail wandering by metres. At a stretch's
//! ends the values beyond are the point reflection of those inside
//! (`2 v(end) − v(end ∓ k)`), which keeps a slope going; the values near
//! them are flagged by the caller ([`super::IDEAL_D1_EDGE_M`]).
//! Measured against the whole-record ideal band-pass, and the kernels'
//! design, in docs/validation/track-quality.md.

/// Half-length of the short-edge stage, m.
pub const SHORT_HALF_M: f64 = 50.0;

/// Half-length of the long-edge stage, coarse steps (800 m at 1 m).
pub const LONG_HALF: usize = 800;

/// Longest coarse step, m: its Nyquist wavelength stays below 3 m.
const COARSE_MAX_M: f64 = 1.0;

/// Most grid steps in a coarse step (the grid step is at least 0.25 m).
pub(super) const RATIO_MAX: usize = 4;

/// Most taps each side of the short stage (50 m at 0.25 m).
const SHORT_MAX: usize = 200;

/// Interpolation taps each side of a coarse interval.
const INTERP_HALF: usize = 8;

/// Ring capacities (powers of two: an index is a mask). The grid values'
/// ring holds the short stage's window and a backlog of values fed but not
/// yet filtered: a bridge feeds a hole at once, [`IdealD1::step`] catches
/// up a few steps a push.
const Z_CAP: usize = 1024;
const U_CAP: usize = 2048;
const D_CAP: usize = 32;
const _: () = assert!(Z_CAP > 2 * SHORT_MAX + 1 && U_CAP > 2 * LONG_HALF + 2);

/// Most grid values fed and not yet through the short stage.
const BACKLOG_MAX: u32 = (Z_CAP - 2 * SHORT_MAX - 2) as u32;

/// Kaiser β of the short stage and of the interpolator; the long stage's
/// Tukey taper fraction.
const SHORT_BETA: f32 = 5.0;
const INTERP_BETA: f32 = 7.0;
const LONG_TAPER: f32 = 0.2;

/// Values of one stretch by index, the last `N` kept.
#[derive(Clone, Debug)]
struct Ring<const N: usize> {
    v: [f32; N],
}

impl<const N: usize> Ring<N> {
    const MASK: usize = N - 1;

    const fn new() -> Self {
        Self { v: [0.0; N] }
    }

    fn set(&mut self, i: u32, x: f32) {
        self.v[i as usize & Self::MASK] = x;
    }

    fn get(&self, i: u32) -> f32 {
        self.v[i as usize & Self::MASK]
    }

    fn at(&self, i: i64, last: u32) -> f32 {
        at(&self.v, i, last)
    }

    fn differences(&self, q: u32, last: u32, c: &[f32]) -> f32 {
        differences(&self.v, q, last, c)
    }
}

/// Value `i` of a stretch whose last value is `last`, kept in the ring `v`
/// (a power of two long), point-reflected at both ends (and clamped where
/// a short stretch runs out). One copy for every ring (flash).
#[inline(never)]
fn at(v: &[f32], i: i64, last: u32) -> f32 {
    let mask = v.len() - 1;
    let get = |i: u32| v[i as usize & mask];
    let last_i = i64::from(last);
    if i < 0 {
        let m = (-i).min(last_i) as u32;
        2.0 * get(0) - get(m)
    } else if i > last_i {
        let m = (2 * last_i - i).max(0) as u32;
        2.0 * get(last) - get(m)
    } else {
        get(i as u32)
    }
}

/// `Σ_{k≥1} c_k (v(q+k) + v(q−k) − 2 v(q))` over the ring `v` of a stretch
/// whose last value is `last`.
#[inline(never)]
fn differences(v: &[f32], q: u32, last: u32, c: &[f32]) -> f32 {
    let mask = v.len() - 1;
    let centre = 2.0 * v[q as usize & mask];
    let n = c.len() as u32 - 1;
    let mut acc = 0.0;
    if q >= n && q + n <= last {
        // Inside the stretch (nearly always): no reflection.
        let q = q as usize;
        for (k, &ck) in c.iter().enumerate().skip(1) {
            acc += ck * (v[(q + k) & mask] + v[(q - k) & mask] - centre);
        }
        return acc;
    }
    let q = i64::from(q);
    for (k, &ck) in c.iter().enumerate().skip(1) {
        let k = k as i64;
        acc += ck * (at(v, q + k, last) + at(v, q - k, last) - centre);
    }
    acc
}

/// Outputs of one [`IdealD1::step`]: stretch index and D1, m.
pub(super) type Outputs = heapless::Vec<(u32, f32), RATIO_MAX>;

/// The streaming D1 of one stretch at a time (see the module docs).
#[derive(Clone, Debug)]
pub(super) struct IdealD1 {
    ratio: u32,
    /// `short[k]`, `k ≤ n1`, of the short stage (`short[0]` implied).
    short: [f32; SHORT_MAX + 1],
    n1: usize,
    long: [f32; LONG_HALF + 1],
    /// Interpolation weights per phase `j / ratio`, taps `−7..=8`.
    interp: [[f32; 2 * INTERP_HALF]; RATIO_MAX - 1],
    z: Ring<Z_CAP>,
    u: Ring<U_CAP>,
    d: Ring<D_CAP>,
    /// Grid step, m; whether the kernels are made ([`Self::prepare`]).
    step_m: f32,
    ready: bool,
    /// Values fed into the stretch; stage progress (next coarse index).
    fed: u32,
    q1: u32,
    q2: u32,
    q3: u32,
    ended: bool,
}

/// Ratio of grid steps in a coarse step for grid step `step_m`.
pub(super) fn ratio(step_m: f64) -> u32 {
    (libm::floor(COARSE_MAX_M / step_m + 1e-9) as u32).clamp(1, RATIO_MAX as u32)
}

/// Short-stage taps each side at `step_m`.
pub(super) fn short_taps(step_m: f64) -> usize {
    libm::round(SHORT_HALF_M / step_m) as usize
}

impl IdealD1 {
    /// Whether grid step `step_m` fits the stages' buffers.
    pub(super) fn fits(step_m: f64) -> bool {
        short_taps(step_m) <= SHORT_MAX
    }

    /// The stages for grid step `step_m` (which [`Self::fits`]), at rest:
    /// a plain value (a board builds it in place), its kernels made by
    /// [`Self::prepare`].
    pub(super) fn new(step_m: f64) -> Self {
        Self {
            ratio: ratio(step_m),
            short: [0.0; SHORT_MAX + 1],
            n1: short_taps(step_m).min(SHORT_MAX),
            long: [0.0; LONG_HALF + 1],
            interp: [[0.0; 2 * INTERP_HALF]; RATIO_MAX - 1],
            z: Ring::new(),
            u: Ring::new(),
            d: Ring::new(),
            step_m: step_m as f32,
            ready: false,
            fed: 0,
            q1: 0,
            q2: 0,
            q3: 0,
            ended: false,
        }
    }

    /// Makes the kernels, once (2.3·10⁵ instructions on a board, at its
    /// first value: in `f32` with [`crate::fmath::sin_cos`], whose 1e-7
    /// leaves the taps far finer than the truncation).
    #[cold]
    #[inline(never)]
    pub(super) fn prepare(&mut self) {
        if self.ready {
            return;
        }
        let n1 = self.n1;
        let coarse = self.ratio as f32 * self.step_m;
        low_pass(&mut self.short[..=n1], self.step_m / 3.0, |k| {
            kaiser(SHORT_BETA, k as f32 / n1 as f32)
        });
        low_pass(&mut self.long, coarse / 25.0, |k| {
            tukey(k as f32 / LONG_HALF as f32)
        });
        for j in 1..self.ratio as usize {
            let w = &mut self.interp[j - 1];
            let phase = j as f32 / self.ratio as f32;
            let mut total = 0.0;
            for (m, wm) in w.iter_mut().enumerate() {
                let t = m as f32 - (INTERP_HALF as f32 - 1.0) - phase;
                *wm = sinc(t) * kaiser(INTERP_BETA, t / (INTERP_HALF as f32 + 0.5));
                total += *wm;
            }
            for wm in w.iter_mut() {
                *wm /= total;
            }
        }
        self.ready = true;
    }

    /// Values fed into the current stretch.
    pub(super) fn fed(&self) -> u32 {
        self.fed
    }

    /// Index of the last value fed (0 before any).
    pub(super) fn last(&self) -> u32 {
        self.fed.saturating_sub(1)
    }

    /// Whether the current stretch ended and all its D1 is out.
    pub(super) fn idle(&self) -> bool {
        self.fed == 0 || (self.ended && self.q3 > self.last() / self.ratio)
    }

    /// Whether the stretch ended and its last values are still to come.
    pub(super) fn flushing(&self) -> bool {
        self.ended && !self.idle()
    }

    /// Whether the current stretch ended (its last values may all be out).
    pub(super) fn ended(&self) -> bool {
        self.ended
    }

    /// Value `i` of the current stretch as fed (the newest [`Z_CAP`]).
    pub(super) fn value(&self, i: u32) -> f32 {
        self.z.get(i)
    }

    /// Forgets the stretch.
    pub(super) fn clear(&mut self) {
        self.fed = 0;
        self.q1 = 0;
        self.q2 = 0;
        self.q3 = 0;
        self.ended = false;
    }

    /// Appends the next value of the stretch (a new one if idle); the
    /// filtering is [`Self::step`]'s. The caller steps first while
    /// [`Self::full`].
    pub(super) fn feed(&mut self, x: f32) {
        self.prepare();
        if self.idle() {
            self.clear();
        }
        self.z.set(self.fed, x);
        self.fed = self.fed.saturating_add(1);
    }

    /// Whether the backlog of values fed and not filtered fills the ring.
    pub(super) fn full(&self) -> bool {
        !self.idle() && self.fed.saturating_sub(self.q1 * self.ratio) > BACKLOG_MAX
    }

    /// Whether a [`Self::step`] would do something.
    pub(super) fn busy(&self) -> bool {
        if self.fed == 0 {
            return false;
        }
        let q_last = self.last() / self.ratio;
        let short = self.q1 <= q_last
            && (self.q1 * self.ratio + self.n1 as u32 <= self.last() || self.ended);
        let long = self.q2 < self.q1 && (self.q2 + (LONG_HALF as u32) < self.q1 || self.ended);
        let interp = self.q3 + (INTERP_HALF as u32) < self.q2 || (self.ended && self.q3 <= q_last);
        short || long || interp
    }

    /// No more values: the rest comes out of [`Self::step`], reflected.
    pub(super) fn end(&mut self) {
        if self.fed > 0 {
            self.ended = true;
        }
    }

    /// One unit of work: the interpolated outputs of one coarse interval if
    /// ready, then one long-stage and one short-stage value if ready
    /// (in that order, so that no stage overruns the ring it reads).
    pub(super) fn step(&mut self) -> Outputs {
        let mut out = Outputs::new();
        if self.fed == 0 {
            return out;
        }
        let last = self.last();
        let r = self.ratio;
        let q_last = last / r;
        let half = INTERP_HALF as u32;
        // Stage 3: fine outputs of interval q3 once d(q3 + 8) is known.
        let long_done = self.ended && self.q2 > q_last;
        if self.q3 <= q_last && (self.q3 + half < self.q2 || long_done) {
            let d_last = self.q2 - 1;
            let q = self.q3;
            for j in 0..r {
                let i = q * r + j;
                if i > last {
                    break;
                }
                let v = if j == 0 {
                    self.d.get(q)
                } else {
                    let w = &self.interp[j as usize - 1];
                    let mut acc = 0.0;
                    for (m, &wm) in w.iter().enumerate() {
                        let at = i64::from(q) + m as i64 - (half as i64 - 1);
                        acc += wm * self.d.at(at, d_last);
                    }
                    acc
                };
                // (Capacity is the largest ratio.)
                let _ = out.push((i, v));
            }
            self.q3 += 1;
        }
        // Stage 2: D1 at coarse q2 once u(q2 + LONG_HALF) is known.
        let short_done = self.ended && self.q1 > q_last;
        if self.q2 <= q_last
            && self.q2 < self.q1
            && (self.q2 + (LONG_HALF as u32) < self.q1 || short_done)
        {
            let q = self.q2;
            let d1 = -self.u.differences(q, self.q1 - 1, &self.long);
            self.d.set(q, if d1.is_finite() { d1 } else { 0.0 });
            self.q2 += 1;
        }
        // Stage 1: u at fine q1·r once z(q1·r + n1) is in.
        let p = self.q1 * r;
        if self.q1 <= q_last && (p + self.n1 as u32 <= last || self.ended) {
            let n1 = self.n1;
            let u = self.z.get(p) + self.z.differences(p, last, &self.short[..=n1]);
            self.u.set(self.q1, u);
            self.q1 += 1;
        }
        out
    }
}

/// Fills `h[k]` (`k ≥ 0`, one side) with the ideal low-pass at `fc` cycles
/// per sample under the window `w(k)`, scaled so that the whole kernel
/// (`h[0] + 2 Σ h[k]`) sums to 1.
fn low_pass(h: &mut [f32], fc: f32, w: impl Fn(usize) -> f32) {
    let mut total = 0.0f64;
    for (k, t) in h.iter_mut().enumerate() {
        *t = 2.0 * fc * sinc(2.0 * fc * k as f32) * w(k);
        total += f64::from(*t) * if k == 0 { 1.0 } else { 2.0 };
    }
    let scale = (1.0 / total) as f32;
    for t in h.iter_mut() {
        *t *= scale;
    }
}

/// `sin(πx)/(πx)`.
fn sinc(x: f32) -> f32 {
    if libm::fabsf(x) < 1e-9 {
        1.0
    } else {
        let a = core::f32::consts::PI * x;
        crate::fmath::sin_cos(a).0 / a
    }
}

/// Kaiser window at `x ∈ [−1, 1]` of its half-length.
fn kaiser(beta: f32, x: f32) -> f32 {
    let r = (1.0 - x * x).max(0.0);
    bessel_i0(beta * libm::sqrtf(r)) / bessel_i0(beta)
}

/// Tukey window at `x ∈ [0, 1]` of its half-length: flat to `1 − α`,
/// then a half cosine to 0.
fn tukey(x: f32) -> f32 {
    let flat = 1.0 - LONG_TAPER;
    if x <= flat {
        1.0
    } else {
        let (_, c) = crate::fmath::sin_cos(core::f32::consts::PI * (x - flat) / LONG_TAPER);
        0.5 * (1.0 + c)
    }
}

/// Modified Bessel function of the first kind, order 0 (its power series).
fn bessel_i0(x: f32) -> f32 {
    let q = x * x / 4.0;
    let (mut term, mut sum) = (1.0f32, 1.0f32);
    for k in 1..48 {
        term *= q / (k * k) as f32;
        sum += term;
        if term < 1e-8 * sum {
            break;
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_i0_has_its_published_values() {
        // Abramowitz & Stegun, table 9.8: I0(1) = 1.266065878, I0(5) = 27.23987182.
        assert!((f64::from(bessel_i0(1.0)) - 1.266_065_878).abs() < 1e-6);
        assert!((f64::from(bessel_i0(5.0)) / 27.239_871_82 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn every_kernel_sums_to_one() {
        let mut f = IdealD1::new(0.25);
        f.prepare();
        let sum = |h: &[f32]| h[0] as f64 + 2.0 * h[1..].iter().map(|&x| x as f64).sum::<f64>();
        assert!((sum(&f.short[..=f.n1]) - 1.0).abs() < 1e-6);
        assert!((sum(&f.long) - 1.0).abs() < 1e-6);
        for w in &f.interp {
            assert!((w.iter().map(|&x| x as f64).sum::<f64>() - 1.0).abs() < 1e-6);
        }
    }
}
