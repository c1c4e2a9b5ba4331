//! The closed loop behind `railmon monitor`: a reference plant (vertical10,
//! f64, exact zero-order hold) runs along a track, a sensor model reads it on
//! bogie 1, the samples (with any injected sensor faults) go through the core
//! [`Monitor`], and the truth is kept beside the estimates for scoring.
//!
//! Streaming, sample by sample, so a 50 km run needs no recording of the
//! plant: memory is the estimates (one per observer step) and the weighted
//! true floor accelerations (one per sample).

use crate::error::{Failure, InputError};
use crate::plant::drive::{Drive, Stops};
use crate::plant::faults::Fault;
use crate::plant::{
    default_dt, linear_system, resting_state, wheel_inputs, RailInterpolation, RailProfile,
    TrackRail,
};
use crate::sensor::faults::{InjectedFault, Injector};
use crate::sensor::model::{specific_force, Mounting, SensorModel, SensorStream};
use crate::track::TrackProfile;
use railmon_core::comfort::{Weighting, WeightingFilter};
use railmon_core::dynamics::modal::natural_frequencies_hz;
use railmon_core::linalg::ColumnMajor;
use railmon_core::messages::event::Event;
use railmon_core::messages::sample::Sample;
use railmon_core::monitor::{Monitor, MonitorDesign};
use railmon_core::vehicle::model::{vertical10, Coord, Vertical10};
use railmon_core::vehicle::params::VehicleParams;

/// One observer step's estimate and the truth at the same instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub time_s: f64,
    /// Monitor distance, m (0 at the first sample).
    pub distance_m: f64,
    pub speed_m_s: f32,
    pub rail_est_m: f32,
    /// The plant's rail under wheelset 1; `None` on a measured ride.
    pub rail_true_m: Option<f64>,
    pub settled: bool,
    /// The step had a measurement (not a prediction through a blind stretch).
    pub measured: bool,
    /// The step's rail went to the monitor's track analysis: measured and
    /// fast enough (`Estimate::tracked`); a measured one too slow only
    /// advances its distance.
    pub tracked: bool,
    /// The first estimate after the observers restarted (the rail level
    /// jumps): the monitor's track analysis starts a new stretch here.
    pub fresh: bool,
}

impl Point {
    /// The monitor's estimate `e`, with the truth if there is one.
    pub fn new(e: &railmon_core::monitor::Estimate, rail_true_m: Option<f64>) -> Self {
        Self {
            time_s: e.time_s,
            distance_m: e.distance_m,
            speed_m_s: e.speed_m_s,
            rail_est_m: e.rail_m,
            rail_true_m,
            settled: e.settled,
            measured: e.innovation.is_some(),
            tracked: e.tracked,
            fresh: e.fresh,
        }
    }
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
    pub suspension_margins: Option<([f32; railmon_core::health::suspension::HYPOTHESES], usize)>,
    /// The largest margin each hypothesis reached over the healthy one on a
    /// settled estimate, nats (what a decision threshold is set against).
    pub suspension_peaks: [f32; railmon_core::health::suspension::HYPOTHESES],
    /// Each hypothesis's margin once the comparison had scored 500 m
    /// (`None` for a shorter run), nats.
    pub suspension_at_500_m: Option<[f32; railmon_core::health::suspension::HYPOTHESES]>,
    /// Run the comparison scored, m.
    pub suspension_scored_m: f32,
    /// The train's motion every half second: what the monitor counted and
    /// the truth.
    pub motion: Vec<Motion>,
}

/// The train's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub time_s: f64,
    /// The monitor's odometry, m.
    pub odometry_m: f64,
    /// Wheelset 1's true run, m.
    pub true_run_m: f64,
    /// The speed the monitor was given, m/s.
    pub speed_m_s: f32,
}

/// The scenario of a run.
pub struct Scenario<'a> {
    pub design: &'a MonitorDesign,
    /// Parameters of the plant (perhaps mismatched).
    pub plant_params: VehicleParams,
    pub faults: &'a [Fault],
    pub track: &'a TrackProfile,
    /// The cruising speed.
    pub speed_m_s: f64,
    /// Stops on the way, if any.
    pub stops: Option<Stops>,
    /// Where the stops are (m run), if not every `every_m`: a line's
    /// stations.
    pub stop_at_m: &'a [f64],
    /// The speed the monitor is given over the true one (a worn wheel's
    /// odometer reads fast): 1 for none.
    pub speed_scale: f64,
    /// Wheelset 1's run, m.
    pub distance_m: f64,
    /// The option that set it, for messages.
    pub length_option: &'static str,
    pub sensor: SensorModel,
    pub mounting: Mounting,
    pub sensor_faults: &'a [InjectedFault],
    /// How the plant's rail runs between the track's points.
    pub rail: RailInterpolation,
    pub seed: u64,
    /// The plant with nonlinear Hertz contact ([`crate::plant::hertz`]),
    /// integrated by RK4 at its stated accuracy, instead of the linear one.
    pub hertz: bool,
}

/// Mixed into the run's seed for the carbody head's noise.
const CARBODY_HEAD_SEED: u64 = 0xca7b_0d1e;

fn plant_model(s: &Scenario) -> Result<Vertical10, Failure> {
    let mut m = vertical10(&s.plant_params).map_err(|e| Failure::Other(format!("plant: {e}")))?;
    for f in s.faults {
        f.apply(&mut m)?;
    }
    Ok(m)
}

/// Runs the loop; `on_sample` sees every sample delivered to the monitor,
/// as the monitor gets it.
pub fn run(
    s: &Scenario,
    mut on_progress: impl FnMut(f64),
    mut on_sample: impl FnMut(&Sample),
) -> Result<RunOutput, Failure> {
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
    // The nonlinear plant, and its RK4 substeps per sample.
    let hertz = s
        .hertz
        .then(|| crate::plant::hertz::HertzPlant::new(&plant))
        .transpose()?;
    let hertz_sub = hertz
        .as_ref()
        .map_or(1, |h| h.substeps(period, crate::plant::hertz::H_OMEGA));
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
    let mut drive = Drive::new(s.speed_m_s, s.stops).with_schedule(s.stop_at_m.to_vec());
    let mut motion = Vec::new();
    if let Some(stops) = s.stops {
        // Stops closer than starting plus braking never reach the cruise.
        let need = 2.0 * drive.braking_m(stops.accel_m_s2);
        let closest = s
            .stop_at_m
            .windows(2)
            .map(|w| w[1] - w[0])
            .chain(s.stop_at_m.first().copied())
            .fold(stops.every_m, f64::min);
        if closest < need {
            return Err(InputError::option(
                "--stops",
                format!(
                    "{} m between stops is too short to reach {:.0} km/h and brake again at {} m/s² ({need:.0} m)",
                    closest,
                    s.speed_m_s * 3.6,
                    stops.accel_m_s2
                ),
            )
            .into());
        }
    }
    let steps = (drive.duration_bound_s(s.distance_m) / period).ceil() as usize;
    if steps == 0 || steps > 200_000_000 {
        return Err(InputError::option(s.length_option, "the run must be 1 to 2e8 samples").into());
    }
    // The truth's weighted series (six f32 a step) and the monitor's points.
    let points_kept = steps / s.design.decimation as usize + 2;
    crate::limits::check_memory(
        s.length_option,
        (6 * core::mem::size_of::<f32>() * (steps + 1)) as f64
            + (points_kept * core::mem::size_of::<Point>()) as f64,
        "truth and estimates",
    )?;
    let mut monitor = Monitor::new(s.design).map_err(|e| Failure::Other(e.to_string()))?;
    let mut sensor = SensorStream::new(s.sensor, s.seed);
    // A carbody-floor head, if the set has one: the same part, its own
    // noise, on the floor above bogie 1's centre (floor_x[0]).
    let mut carbody_head = s
        .design
        .config
        .sensor_set
        .has_carbody_head()
        .then(|| SensorStream::new(s.sensor, s.seed ^ CARBODY_HEAD_SEED));
    let full_scale = sensor
        .full_scale_m_s2()
        .min(8.0 * railmon_core::units::GRAVITY) as f32;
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
    let mut points = Vec::with_capacity(points_kept);
    let mut events = Vec::new();
    let start_inputs = wheel_inputs::<W, U>(&plant.wheel_x, &rail, start_m, s.speed_m_s);
    let mut x = resting_state::<N, W, S>(&plant, &start_inputs);
    let mut samples = 0;
    let mut injector = Injector::new(s.sensor_faults, full_scale);
    let window_m = f64::from(s.design.config.suspension.window_m);
    let mut margin_sum = [0.0f64; railmon_core::health::suspension::HYPOTHESES];
    let mut margin_n = 0usize;
    let mut next_margin_m = 3.0 * window_m;
    let mut peaks = [f32::NEG_INFINITY; railmon_core::health::suspension::HYPOTHESES];
    let mut at_500_m = None;
    let progress_every = (steps / 100).max(1);
    for k in 0..=steps {
        if s.stops.is_some() && drive.run_m > s.distance_m {
            break;
        }
        samples += 1;
        let t = k as f64 * period;
        let (pos, v) = (start_m + drive.run_m, drive.speed_m_s);
        let a_train = drive.step(k, period);
        let u = wheel_inputs::<W, U>(&plant.wheel_x, &rail, pos, v);
        let mut acc = [0.0; N];
        match &hertz {
            Some(h) => acc.copy_from_slice(&h.derivative(&x, &u)[N..]),
            None => {
                acc_a.mul_add(&x, &mut acc);
                acc_b.mul_add(&u, &mut acc);
            }
        }
        for p in 0..3 {
            let a = (acc[cz] + floor_x[p] * acc[cp]) as f32;
            true_wb[p].push(wb[p].process(a));
            true_wk[p].push(wk[p].process(a));
        }
        // The forward axis also reads the train's own acceleration.
        let f = specific_force(&s.mounting, acc[bz], a_train, x[bp], acc[bp]);
        let mut sample = sensor.sample(t, f, v * s.speed_scale);
        if let Some(head) = &mut carbody_head {
            let place = Mounting {
                x_m: floor_x[0],
                h_m: 0.0,
            };
            let (reading, clipped) =
                head.read(specific_force(&place, acc[cz], a_train, x[cp], acc[cp]));
            sample.carbody_z_m_s2 = (!clipped).then_some(reading[2]);
        }
        let deliver = injector.apply(t, &mut sample);
        if deliver {
            on_sample(&sample);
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
                points.push(Point::new(e, Some(rail.height_m(start_m + e.distance_m))));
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
        if let Some(h) = &hertz {
            // RK4 substeps, the rail inputs moving with the vehicle.
            let step = period / hertz_sub as f64;
            let at = |t: f64| wheel_inputs::<W, U>(&plant.wheel_x, &rail, pos + v * t, v);
            for j in 0..hertz_sub {
                let t0 = j as f64 * step;
                let (u0, um, u1) = (at(t0), at(t0 + 0.5 * step), at(t0 + step));
                x = h.rk4_step(&x, step, [&u0, &um, &u1]);
            }
        }
        // The plant's own steps to the next sample, inputs held over each.
        for j in (0..sub).filter(|_| hertz.is_none()) {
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
        if motion
            .last()
            .is_none_or(|m: &Motion| t - m.time_s >= crate::ride::analyse::MOTION_STEP_S)
        {
            motion.push(Motion {
                time_s: t,
                odometry_m: monitor.distance_m(),
                true_run_m: drive.run_m,
                speed_m_s: sample.speed_m_s,
            });
        }
        if k % progress_every == 0 {
            on_progress(k as f64 / steps as f64);
        }
    }
    // The end of the ride: the zero-phase D1 held for its far end is
    // reported.
    let end = (samples as f64 - 1.0).max(0.0) * period;
    loop {
        let more = monitor.finish(end);
        while let Some(ev) = monitor.pop_event() {
            events.push(ev);
        }
        if !more {
            break;
        }
    }
    if s.stops.is_some() && drive.run_m <= s.distance_m {
        return Err(Failure::Other(format!(
            "the run with stops ended at {:.1} m of {:.1} m: its time bound was short",
            drive.run_m, s.distance_m
        )));
    }
    Ok(RunOutput {
        points,
        events,
        start_m,
        sample_rate_hz: fs,
        true_wb,
        true_wk,
        samples,
        counters: monitor.counters(),
        plant_dt_s: dt,
        suspension_margins: (margin_n > 0)
            .then(|| (margin_sum.map(|m| (m / margin_n as f64) as f32), margin_n)),
        suspension_peaks: peaks,
        suspension_at_500_m: at_500_m,
        suspension_scored_m: monitor.suspension_scored_m(),
        motion,
    })
}
