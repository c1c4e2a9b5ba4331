//! Per-sample cost of the EN 12299 weighting cascade (Wd, Wd, Wb at 1 kHz)
//! against baselines measured in the same run: copying the samples, and one
//! plain `f32` direct-form-II-transposed biquad per axis.
//!
//! `cargo bench -p railmon-core --bench comfort`. Criterion times each
//! variant; the closing lines give the ratios from interleaved repeats, so
//! that machine speed and load cancel.

use criterion::{black_box, criterion_group, Criterion, Throughput};
use railmon_core::comfort::{Weighting, WeightingFilter};
use std::time::Instant;

mod common;
use common::Noise;

const FS: f64 = 1000.0;
/// One second of triaxial samples at 1 kHz.
const N: usize = 1000;

fn input() -> Vec<[f32; 3]> {
    // Deterministic broadband-ish test signal with gravity on z.
    let mut noise = Noise::new(0x1234_5678);
    (0..N)
        .map(|k| {
            let mut next = || noise.next();
            let t = k as f32 / FS as f32;
            [
                0.2 * next(),
                0.3 * (std::f32::consts::TAU * 1.3 * t).sin() + 0.1 * next(),
                9.81 + 0.5 * (std::f32::consts::TAU * 5.0 * t).sin() + 0.2 * next(),
            ]
        })
        .collect()
}

/// A plain f32 biquad, direct form II transposed (a 4th-order-free baseline).
#[derive(Clone, Copy)]
struct Biquad {
    b: [f32; 3],
    a: [f32; 2],
    z: [f32; 2],
}

impl Biquad {
    /// A 10 Hz Butterworth low-pass at 1 kHz (any stable coefficients do).
    fn new() -> Self {
        let k = (std::f64::consts::PI * 10.0 / FS).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0 as f32, (2.0 * b0) as f32, b0 as f32],
            a: [
                (2.0 * (k * k - 1.0) * norm) as f32,
                ((1.0 - k / q + k * k) * norm) as f32,
            ],
            z: [0.0; 2],
        }
    }

    #[inline]
    fn process(&mut self, x: f32) -> f32 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

fn cascade() -> [WeightingFilter; 3] {
    [
        WeightingFilter::new(Weighting::Wd, FS).unwrap(),
        WeightingFilter::new(Weighting::Wd, FS).unwrap(),
        WeightingFilter::new(Weighting::Wb, FS).unwrap(),
    ]
}

fn run_copy(data: &[[f32; 3]], out: &mut [[f32; 3]]) {
    for (o, x) in out.iter_mut().zip(data) {
        *o = black_box(*x);
    }
}

fn run_biquads(bq: &mut [Biquad; 3], data: &[[f32; 3]], out: &mut [[f32; 3]]) {
    for (o, x) in out.iter_mut().zip(data) {
        *o = [
            bq[0].process(x[0]),
            bq[1].process(x[1]),
            bq[2].process(x[2]),
        ];
    }
}

fn run_cascade(f: &mut [WeightingFilter; 3], data: &[[f32; 3]], out: &mut [[f32; 3]]) {
    for (o, x) in out.iter_mut().zip(data) {
        *o = [f[0].process(x[0]), f[1].process(x[1]), f[2].process(x[2])];
    }
}

fn bench(c: &mut Criterion) {
    let data = input();
    let mut out = vec![[0.0f32; 3]; N];
    let mut g = c.benchmark_group("comfort_weighting_3axes_1kHz");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("baseline_copy", |b| {
        b.iter(|| {
            run_copy(black_box(&data), &mut out);
            black_box(&out);
        })
    });
    let mut bq = [Biquad::new(); 3];
    g.bench_function("baseline_one_biquad_per_axis", |b| {
        b.iter(|| {
            run_biquads(&mut bq, black_box(&data), &mut out);
            black_box(&out);
        })
    });
    let mut f = cascade();
    g.bench_function("cascade_wd_wd_wb", |b| {
        b.iter(|| {
            run_cascade(&mut f, black_box(&data), &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);

/// Median of interleaved repeats, ns per triaxial sample.
fn ratios() {
    let data = input();
    let mut out = vec![[0.0f32; 3]; N];
    let mut bq = [Biquad::new(); 3];
    let mut f = cascade();
    let blocks = 200;
    let mut t = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..25 {
        let s = Instant::now();
        for _ in 0..blocks {
            run_copy(black_box(&data), &mut out);
            black_box(&out);
        }
        t[0].push(s.elapsed().as_secs_f64());
        let s = Instant::now();
        for _ in 0..blocks {
            run_biquads(&mut bq, black_box(&data), &mut out);
            black_box(&out);
        }
        t[1].push(s.elapsed().as_secs_f64());
        let s = Instant::now();
        for _ in 0..blocks {
            run_cascade(&mut f, black_box(&data), &mut out);
            black_box(&out);
        }
        t[2].push(s.elapsed().as_secs_f64());
    }
    let per_sample = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2] / (blocks * N) as f64 * 1e9
    };
    let copy = per_sample(&mut t[0]);
    let biquad = per_sample(&mut t[1]);
    let cascade = per_sample(&mut t[2]);
    println!(
        "per triaxial sample (median of 25 interleaved repeats): copy {copy:.2} ns, \
         one biquad per axis {biquad:.2} ns, Wd+Wd+Wb cascade {cascade:.2} ns"
    );
    println!(
        "ratio cascade / one biquad per axis = {:.2}; cascade / copy = {:.1}",
        cascade / biquad,
        cascade / copy
    );
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    // Criterion runs each benchmark once as a smoke test unless cargo passes
    // `--bench`; the ratio measurement is for real runs only.
    if std::env::args().any(|a| a == "--bench") {
        ratios();
    }
}
