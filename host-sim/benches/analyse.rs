//! Speed of `railmon analyse` (issue "Measured rides in": at least 100×
//! real time on one core).
//!
//! A 60 s ride at 1 kHz (40 km/h, the sensor noise and a few rail waves on
//! z) is written once; `analyse/60s_ride_1khz` reads it and runs the core
//! monitor on every row, `read_only/60s_ride_1khz` only reads it (the
//! baseline, measured in the same run). Real time over the analysis time is
//! 60 s divided by the `analyse` figure.
//!
//! `cargo bench -p railmon-sim --bench analyse` runs it; `cargo test -p
//! railmon-sim --benches` runs each once with a 5 s ride.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use railmon_sim::ride::analyse::{analyse, VehicleOption};
use railmon_sim::ride::ride_csv::RideReader;
use std::f64::consts::PI;
use std::io::Write;
use std::time::Duration;

const HZ: f64 = 1000.0;

fn write_ride(path: &std::path::Path, seconds: f64) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "# sample_rate_hz: {HZ}\n# vehicle: aalrt").unwrap();
    writeln!(f, "time_s,ax_m_s2,ay_m_s2,az_m_s2,speed_km_h").unwrap();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 0.02 - 0.01
    };
    let v = 40.0 / 3.6;
    for i in 0..(seconds * HZ) as usize {
        let t = i as f64 / HZ;
        let x = v * t;
        let z = 9.80665
            + [(0.3, 7.0), (0.2, 3.1), (0.5, 19.0)]
                .iter()
                .map(|&(a, l)| a * (2.0 * PI * x / l).sin())
                .sum::<f64>()
            + noise();
        writeln!(f, "{t},{},{},{z},40", 0.01 + noise(), noise()).unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let full = std::env::args().any(|a| a == "--bench");
    let seconds = if full { 60.0 } else { 5.0 };
    let dir = tempfile::tempdir().unwrap();
    let ride = dir.path().join("ride.csv");
    write_ride(&ride, seconds);
    let rows = (seconds * HZ) as u64;
    let mut g = c.benchmark_group(format!("{seconds}s_ride_1khz"));
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(rows));
    g.bench_function("read_only", |b| {
        b.iter(|| {
            let mut r = RideReader::open(&ride).unwrap();
            let mut n = 0u64;
            while r.next_row().unwrap().is_some() {
                n += 1;
            }
            assert_eq!(n, rows);
        })
    });
    g.bench_function("analyse", |b| {
        b.iter(|| {
            let a = analyse(&ride, &VehicleOption::default(), false).unwrap();
            assert_eq!(a.samples as u64, rows);
            a
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
