//! The closed loop behind `railmon monitor`: a reference plant (vertical10,
//! f64, exact zero-order hold) runs along a track, a sensor model reads it on
//! bogie 1, the samples (with any injected sensor faults) go through the core
//! [`Monitor`], and the truth is kept beside the estimates for scoring.
//!
//! Streaming, sample by sample, so a 50 km run needs no recording of the
//! plant: memory is the estimates (one per observer step) and the weighted
//! true floor accelerations (one per sample).

use crate::error::{Failure, InputError};
use crate::sensor_model::{specific_force, Mounting, SensorModel, SensorStream};
use crate::sim::faults::Fault;
use crate::sim::{
    default_dt, linear_system, wheel_inputs, RailInterpolation, RailProfile, TrackRail,
};
use crate::track::TrackProfile;
use railmon_core::comfort::{Weighting, WeightingFilter};
use railmon_core::event::{Event, SensorFaultKind};
use railmon_core::linalg::ColumnMajor;
use railmon_core::modal::natural_frequencies_hz;
use railmon_core::model::{vertical10, Coord, Vertical10};
use railmon_core::monitor::{Monitor, MonitorDesign};
use railmon_core::params::{Param, VehicleParams};
use railmon_core::sample::{Sample, Validity};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A sensor fault injected into the sample stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InjectedFault {
    pub kind: InjectedKind,
    pub start_s: f64,
    pub duration_s: f64,
}

/// What an injected fault does to the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InjectedKind {
    /// All axes frozen at their value at the onset.
    Stuck,
    /// Every axis at full scale, flagged saturated.
    Saturation,
    /// Samples not delivered at all.
    Missing,
    /// NaN accelerations.
    Nan,
    /// The driver reports a failed read (`validity.missing`).
    Bus,
    /// A gross bias step of 2 m/s² on z.
    Bias,
    /// Speed unknown (`validity.speed_unknown`, NaN speed).
    Speed,
}

impl InjectedKind {
    pub const NAMES: &'static str = "stuck, saturation, missing, nan, bus, bias, speed";

    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "stuck" => Self::Stuck,
            "saturation" => Self::Saturation,
            "missing" => Self::Missing,
            "nan" => Self::Nan,
            "bus" => Self::Bus,
            "bias" => Self::Bias,
            "speed" => Self::Speed,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Stuck => "stuck",
            Self::Saturation => "saturation",
            Self::Missing => "missing",
            Self::Nan => "nan",
            Self::Bus => "bus",
            Self::Bias => "bias",
            Self::Speed => "speed",
        }
    }

    /// The sensor-fault kinds the monitor may rightly report for it.
    pub fn expected(self) -> &'static [SensorFaultKind] {
        use SensorFaultKind::*;
        match self {
            Self::Stuck => &[Stuck],
            Self::Saturation => &[Saturation],
            Self::Missing => &[MissingSamples, TimeGap],
            Self::Nan => &[NotFinite],
            Self::Bus => &[BusError, MissingSamples],
            Self::Bias => &[BiasDrift],
            Self::Speed => &[SpeedUnknown],
        }
    }
}

impl InjectedFault {
    /// Parses `KIND@T` or `KIND@T+DURATION` (seconds; default 1 s).
    pub fn parse(text: &str) -> Result<Self, InputError> {
        let bad = |why: String| InputError::option("--sensor-fault", format!("'{text}': {why}"));
        let (kind, when) = text
            .split_once('@')
            .ok_or_else(|| bad("expected KIND@T[+DURATION]".into()))?;
        let kind = InjectedKind::parse(kind.trim())
            .ok_or_else(|| bad(format!("kind must be one of {}", InjectedKind::NAMES)))?;
        let (start, duration) = match when.split_once('+') {
            Some((s, d)) => (s, Some(d)),
            None => (when, None),
        };
        let num = |v: &str, what: &str| -> Result<f64, InputError> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| {
                    bad(format!(
                        "{what} '{v}' is not a non-negative number of seconds"
                    ))
                })
        };
        let start_s = num(start, "time")?;
        let duration_s = duration
            .map(|d| num(d, "duration"))
            .transpose()?
            .unwrap_or(1.0);
        if duration_s <= 0.0 {
            return Err(bad("duration must be positive".into()));
        }
        Ok(Self {
            kind,
            start_s,
            duration_s,
        })
    }

    fn active(&self, t: f64) -> bool {
        t >= self.start_s && t < self.start_s + self.duration_s
    }
}

/// A mass, inertia, stiffness or damping: what `--mismatch` perturbs (the
/// geometry stays).
pub fn is_physical(p: Param) -> bool {
    let key = p.key();
    ["mass", "inertia", "stiffness", "damping"]
        .iter()
        .any(|w| key.contains(w))
}

/// The plant's parameters against the monitor's: every mass, inertia,
/// stiffness and damping scaled by a factor drawn uniformly in
/// `1 ± pct/100`, reproducibly from `seed`. Geometry stays exact.
pub fn mismatched(params: &VehicleParams, pct: f64, seed: u64) -> VehicleParams {
    let mut out = *params;
    if pct <= 0.0 {
        return out;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6d69_736d_6174_6368);
    for p in Param::ALL {
        if let (true, Some(v)) = (is_physical(p), params.get(p)) {
            let f = 1.0 + rng.gen_range(-pct..=pct) / 100.0;
            out.set(p, Some(v * f));
        }
    }
    out
}

/// One observer step's estimate and the truth at the same instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub time_s: f64,
    /// Monitor distance, m (0 at the first sample).
    pub distance_m: f64,
    pub speed_m_s: f32,
    pub rail_est_m: f32,
    pub rail_true_m: f64,
    pub settled: bool,
    /// The step had a measurement (not a prediction through a blind stretch);
    /// the monitor's track analysis takes only these.
    pub measured: bool,
    /// The first estimate after the observers restarted (the rail level
    /// jumps): the monitor's track analysis starts a new stretch here.
    pub fresh: bool,
}

/// What a closed-loop run produced.
pub struct RunOutput {
    pub points: Vec<Point>,
    pub events: Vec<Event>,
    /// Track coordinate of wheelset 1 at the first sample, m.
    pub start_m: f64,
    pub sample_rate_hz: f64,
    /// True Wb- and Wk-weighted floor accelerations (front, centre, rear)
    /// at each sample, m/s².
    pub true_wb: [Vec<f32>; 3],
    pub true_wk: [Vec<f32>; 3],
    pub samples: usize,
    pub counters: railmon_core::monitor::Counters,
    pub plant_dt_s: f64,
    /// Mean log-likelihood margin of each hypothesis over the healthy one
    /// (`L_h − L_0` of the forgotten sums, sampled every 10 m once
    /// three forgetting windows have run, so the sums are in their steady
    /// state `≈ r_h · window` with `r_h` the evidence rate per metre), and
    /// the number of samples; `None` for a run too short.
    pub suspension_margins: Option<([f32; railmon_core::suspension::HYPOTHESES], usize)>,
    /// The largest margin each hypothesis reached over the healthy one on a
    /// settled estimate, nats (what a decision threshold is set against).
    pub suspension_peaks: [f32; railmon_core::suspension::HYPOTHESES],
    /// Each hypothesis's margin once the comparison had scored 500 m
    /// (`None` for a shorter run), nats.
    pub suspension_at_500_m: Option<[f32; railmon_core::suspension::HYPOTHESES]>,
    /// Run the comparison scored, m.
    pub suspension_scored_m: f32,
}

/// The plant at rest on the rail under its wheels, `A x = −B u` with the
/// inputs' rates set to zero: where the run starts. Started at `x = 0` on a
/// rail that is not at 0, the plant fell onto it, clipped the sensor for
/// 40 ms and biased the monitor's bias warm-up (on ±4 g, FRA 6 at 70 km/h:
/// +14 mm/s² on z, which the rail estimate's level absorbed, drifting 0.9 m,
/// and a false damper-1 finding). A plant with no static equilibrium of its
/// own (a broken spring leaves a bogie free to pitch about the other one:
/// `A` is singular) starts at `x = 0` as before.
fn resting_state<const S: usize, const U: usize>(
    ss: &railmon_core::statespace::StateSpace<S, U>,
    inputs: &[f64; U],
) -> [f64; S] {
    let mut u = *inputs;
    for r in &mut u[U / 2..] {
        *r = 0.0;
    }
    let rhs: [f64; S] = core::array::from_fn(|i| -(0..U).map(|j| ss.b[i][j] * u[j]).sum::<f64>());
    match railmon_core::linalg::Lu::new(&ss.a) {
        Ok(lu) => lu.solve(&rhs),
        Err(_) => [0.0; S],
    }
}

/// The scenario of a run.
pub struct Scenario<'a> {
    pub design: &'a MonitorDesign,
    /// Parameters of the plant (perhaps mismatched).
    pub plant_params: VehicleParams,
    pub faults: &'a [Fault],
    pub track: &'a TrackProfile,
    pub speed_m_s: f64,
    /// Wheelset 1's run, m.
    pub distance_m: f64,
    pub sensor: SensorModel,
    pub mounting: Mounting,
    pub sensor_faults: &'a [InjectedFault],
    /// How the plant's rail runs between the track's points.
    pub rail: RailInterpolation,
    pub seed: u64,
}

fn plant_model(s: &Scenario) -> Result<Vertical10, Failure> {
    let mut m = vertical10(&s.plant_params).map_err(|e| Failure::Other(format!("plant: {e}")))?;
    for f in s.faults {
        f.apply(&mut m)?;
    }
    Ok(m)
}

/// Runs the loop.
pub fn run(s: &Scenario, mut on_progress: impl FnMut(f64)) -> Result<RunOutput, Failure> {
    const N: usize = 10;
    const W: usize = 4;
    const S: usize = 20;
    const U: usize = 8;
    let fs = s.design.config.sample_rate_hz;
    let period = 1.0 / fs;
    let plant = plant_model(s)?;
    let f_max = natural_frequencies_hz(&plant)
        .map_err(|e| Failure::Other(format!("plant modal analysis: {e}")))?
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let sub = (period / default_dt(f_max)).ceil().max(1.0) as usize;
    let dt = period / sub as f64;
    let (ss, d) = linear_system::<N, W, S, U>(&plant, dt)?;
    let (ad, bd) = (ColumnMajor::new(&d.ad), ColumnMajor::new(&d.bd));
    let acc_a: [[f64; S]; N] = core::array::from_fn(|i| ss.a[N + i]);
    let acc_b: [[f64; U]; N] = core::array::from_fn(|i| ss.b[N + i]);
    let (acc_a, acc_b) = (ColumnMajor::new(&acc_a), ColumnMajor::new(&acc_b));
    let idx = |c| {
        plant
            .index_of(c)
            .ok_or_else(|| Failure::Other("plant lacks a coordinate".into()))
    };
    let (cz, cp, bz, bp) = (
        idx(Coord::CarbodyZ)?,
        idx(Coord::CarbodyPitch)?,
        idx(Coord::BogieZ(1))?,
        idx(Coord::BogiePitch(1))?,
    );
    let floor_x = [
        0.5 * (plant.wheel_x[0] + plant.wheel_x[1]),
        0.0,
        0.5 * (plant.wheel_x[2] + plant.wheel_x[3]),
    ];
    let rail = TrackRail::interpolated(s.track, s.rail);
    let start_m = rail.extent_m().0;
    let v = s.speed_m_s;
    let steps = (s.distance_m / v / period).ceil() as usize;
    if steps == 0 || steps > 200_000_000 {
        return Err(InputError::option("--distance", "the run must be 1 to 2e8 samples").into());
    }
    let mut monitor = Monitor::new(s.design).map_err(|e| Failure::Other(e.to_string()))?;
    let mut sensor = SensorStream::new(s.sensor, s.seed);
    let full_scale = sensor.full_scale_m_s2().min(8.0 * railmon_core::GRAVITY) as f32;
    let weigh = |w| WeightingFilter::new(w, fs).map_err(|e| Failure::Other(format!("{e:?}")));
    let mut wb = [
        weigh(Weighting::Wb)?,
        weigh(Weighting::Wb)?,
        weigh(Weighting::Wb)?,
    ];
    let mut wk = [
        weigh(Weighting::Wk)?,
        weigh(Weighting::Wk)?,
        weigh(Weighting::Wk)?,
    ];
    let mut true_wb: [Vec<f32>; 3] = core::array::from_fn(|_| Vec::with_capacity(steps + 1));
    let mut true_wk: [Vec<f32>; 3] = core::array::from_fn(|_| Vec::with_capacity(steps + 1));
    let mut points = Vec::with_capacity(steps / s.design.decimation as usize + 2);
    let mut events = Vec::new();
    let mut x = resting_state(
        &ss,
        &wheel_inputs::<W, U>(&plant.wheel_x, &rail, start_m, v),
    );
    let mut stuck: Option<[f32; 3]> = None;
    let window_m = f64::from(s.design.config.suspension.window_m);
    let mut margin_sum = [0.0f64; railmon_core::suspension::HYPOTHESES];
    let mut margin_n = 0usize;
    let mut next_margin_m = 3.0 * window_m;
    let mut peaks = [f32::NEG_INFINITY; railmon_core::suspension::HYPOTHESES];
    let mut at_500_m = None;
    let progress_every = (steps / 100).max(1);
    for k in 0..=steps {
        let t = k as f64 * period;
        let pos = start_m + v * t;
        let u = wheel_inputs::<W, U>(&plant.wheel_x, &rail, pos, v);
        let mut acc = [0.0; N];
        acc_a.mul_add(&x, &mut acc);
        acc_b.mul_add(&u, &mut acc);
        for p in 0..3 {
            let a = (acc[cz] + floor_x[p] * acc[cp]) as f32;
            true_wb[p].push(wb[p].process(a));
            true_wk[p].push(wk[p].process(a));
        }
        let f = specific_force(&s.mounting, acc[bz], 0.0, x[bp], acc[bp]);
        let (accel, saturated) = sensor.read(f);
        let mut sample = Sample {
            time_s: t,
            accel_m_s2: accel,
            speed_m_s: v as f32,
            validity: Validity {
                saturated,
                ..Validity::OK
            },
        };
        let mut deliver = true;
        let mut any_stuck = false;
        for fault in s.sensor_faults.iter().filter(|f| f.active(t)) {
            match fault.kind {
                InjectedKind::Stuck => {
                    any_stuck = true;
                    sample.accel_m_s2 = *stuck.get_or_insert(sample.accel_m_s2);
                }
                InjectedKind::Saturation => {
                    sample.accel_m_s2 = [full_scale; 3];
                    sample.validity.saturated = true;
                }
                InjectedKind::Missing => deliver = false,
                InjectedKind::Nan => sample.accel_m_s2 = [f32::NAN; 3],
                InjectedKind::Bus => {
                    sample.accel_m_s2 = [0.0; 3];
                    sample.validity.missing = true;
                }
                InjectedKind::Bias => sample.accel_m_s2[2] += 2.0,
                InjectedKind::Speed => {
                    sample.speed_m_s = f32::NAN;
                    sample.validity.speed_unknown = true;
                }
            }
        }
        if !any_stuck {
            stuck = None;
        }
        if deliver {
            let out = monitor.push(&sample);
            if out.estimated {
                let e = monitor.estimate();
                if e.settled {
                    for (p, m) in peaks.iter_mut().zip(monitor.suspension_margins()) {
                        *p = p.max(m);
                    }
                }
                if at_500_m.is_none() && monitor.suspension_scored_m() >= 500.0 {
                    at_500_m = Some(monitor.suspension_margins());
                }
                if e.settled && e.distance_m >= next_margin_m {
                    next_margin_m = e.distance_m + 10.0;
                    let l = monitor.suspension_margins();
                    for (m, lh) in margin_sum.iter_mut().zip(l) {
                        *m += f64::from(lh);
                    }
                    margin_n += 1;
                }
                points.push(Point {
                    time_s: e.time_s,
                    distance_m: e.distance_m,
                    speed_m_s: e.speed_m_s,
                    rail_est_m: e.rail_m,
                    rail_true_m: rail.height_m(start_m + e.distance_m),
                    settled: e.settled,
                    measured: e.innovation.is_some(),
                    fresh: e.fresh,
                });
            }
            while let Some(ev) = monitor.pop_event() {
                events.push(ev);
            }
        } else {
            // The board's sampling timer fires and finds no sample.
            monitor.poll(t);
            while let Some(ev) = monitor.pop_event() {
                events.push(ev);
            }
        }
        // The plant's own steps to the next sample, inputs held over each.
        for j in 0..sub {
            let u = if j == 0 {
                u
            } else {
                wheel_inputs::<W, U>(&plant.wheel_x, &rail, pos + v * j as f64 * dt, v)
            };
            let mut next = [0.0; S];
            ad.mul_add(&x, &mut next);
            bd.mul_add(&u, &mut next);
            x = next;
        }
        if k % progress_every == 0 {
            on_progress(k as f64 / steps as f64);
        }
    }
    Ok(RunOutput {
        points,
        events,
        start_m,
        sample_rate_hz: fs,
        true_wb,
        true_wk,
        samples: steps + 1,
        counters: monitor.counters(),
        plant_dt_s: dt,
        suspension_margins: (margin_n > 0)
            .then(|| (margin_sum.map(|m| (m / margin_n as f64) as f32), margin_n)),
        suspension_peaks: peaks,
        suspension_at_500_m: at_500_m,
        suspension_scored_m: monitor.suspension_scored_m(),
    })
}
