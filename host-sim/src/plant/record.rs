//! What a run records: time series for files and plots, and statistics
//! (peak, r.m.s.) over every step.

use railmon_core::vehicle::model::Model;
use serde::Serialize;

use super::{carbody_indices, floor_points, FLOOR_NAMES};

/// A named column with its unit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Column {
    pub name: String,
    pub unit: &'static str,
}

impl Column {
    /// The name with its unit, as files carry it: `carbody_z_acc_m_s2`.
    pub fn header(&self) -> String {
        let suffix = self.unit.replace('/', "_").replace("^2", "2");
        format!("{}_{suffix}", self.name)
    }
}

/// Peak and r.m.s. of one channel over every step of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Stats {
    pub peak: f64,
    pub rms: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Accumulator {
    peak: f64,
    sum_sq: f64,
}

/// The time series of a run (row-major, one row per kept step) and the
/// statistics of every column.
#[derive(Debug, Clone)]
pub struct Recording {
    pub columns: Vec<Column>,
    pub data: Vec<f64>,
    pub rows: usize,
    pub stats: Vec<Stats>,
    /// Steps the statistics cover.
    pub steps: usize,
    /// Carbody floor vertical acceleration at every step (front, centre,
    /// rear; m/s²), for comfort analysis at the full rate.
    pub floor_acc: [Vec<f64>; 3],
}

impl Recording {
    /// Index of the column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// Values of column `j` over the kept rows.
    pub fn series(&self, j: usize) -> Vec<f64> {
        let w = self.columns.len();
        (0..self.rows).map(|r| self.data[r * w + j]).collect()
    }

    /// Statistics of the column `name`.
    pub fn stats_of(&self, name: &str) -> Option<Stats> {
        self.column(name).map(|j| self.stats[j])
    }
}

/// Builds a [`Recording`] step by step with no allocation per step: the row
/// storage is reserved up front.
pub struct Recorder {
    columns: Vec<Column>,
    data: Vec<f64>,
    acc: Vec<Accumulator>,
    every: usize,
    step: usize,
    row: Vec<f64>,
    floor_x: [f64; 3],
    floor: [Vec<f64>; 3],
    carbody: (usize, usize),
    n: usize,
}

fn unit(is_angle: bool, order: usize) -> &'static str {
    match (is_angle, order) {
        (false, 0) => "m",
        (false, 1) => "m/s",
        (false, _) => "m/s^2",
        (true, 0) => "rad",
        (true, 1) => "rad/s",
        (true, _) => "rad/s^2",
    }
}

impl Recorder {
    /// The values a row holds for a model of `N` coordinates and `W`
    /// wheelsets: time, distance, speed; the coordinates, their rates and
    /// accelerations; the rail inputs and their rates; the floor points.
    pub const fn width<const N: usize, const W: usize>() -> usize {
        3 + 3 * N + 2 * W + FLOOR_NAMES.len()
    }

    /// The bytes [`Recorder::new`] reserves for `steps` steps.
    pub fn bytes<const N: usize, const W: usize>(steps: usize, every: usize) -> f64 {
        let kept = (steps / every.max(1) + 2) as f64;
        let value = core::mem::size_of::<f64>() as f64;
        kept * Self::width::<N, W>() as f64 * value
            + (steps + 2) as f64 * FLOOR_NAMES.len() as f64 * value
    }

    /// A recorder for `steps` steps of `model`, keeping every `every`-th.
    pub fn new<const N: usize, const W: usize>(
        model: &Model<N, W>,
        steps: usize,
        every: usize,
    ) -> Self {
        let mut columns = vec![
            Column {
                name: "time".into(),
                unit: "s",
            },
            Column {
                name: "distance".into(),
                unit: "m",
            },
            Column {
                name: "speed".into(),
                unit: "m/s",
            },
        ];
        for (order, suffix) in [(0, ""), (1, "_vel"), (2, "_acc")] {
            for c in &model.coords {
                columns.push(Column {
                    name: format!("{}{suffix}", c.name()),
                    unit: unit(c.is_angle(), order),
                });
            }
        }
        for i in 1..=W {
            columns.push(Column {
                name: format!("rail{i}"),
                unit: "m",
            });
        }
        for i in 1..=W {
            columns.push(Column {
                name: format!("rail{i}_rate"),
                unit: "m/s",
            });
        }
        for name in FLOOR_NAMES {
            columns.push(Column {
                name: format!("{name}_acc"),
                unit: "m/s^2",
            });
        }
        let every = every.max(1);
        let kept = steps / every + 2;
        let width = columns.len();
        debug_assert_eq!(width, Self::width::<N, W>());
        Self {
            data: Vec::with_capacity(kept * width),
            acc: vec![Accumulator::default(); width],
            row: Vec::with_capacity(width),
            columns,
            every,
            step: 0,
            floor_x: floor_points(model),
            floor: core::array::from_fn(|_| Vec::with_capacity(steps + 2)),
            carbody: carbody_indices(model),
            n: N,
        }
    }

    /// Adds one step: coordinates, their rates and accelerations, inputs.
    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, t: f64, s: f64, v: f64, q: &[f64], qd: &[f64], qdd: &[f64], u: &[f64]) {
        debug_assert_eq!(q.len(), self.n);
        self.row.clear();
        self.row.extend_from_slice(&[t, s, v]);
        self.row.extend_from_slice(q);
        self.row.extend_from_slice(qd);
        self.row.extend_from_slice(qdd);
        self.row.extend_from_slice(u);
        let (z, p) = self.carbody;
        for (x, series) in self.floor_x.iter().zip(&mut self.floor) {
            let a = qdd[z] + x * qdd[p];
            self.row.push(a);
            series.push(a);
        }
        for (a, &value) in self.acc.iter_mut().zip(&self.row) {
            a.peak = a.peak.max(value.abs());
            a.sum_sq += value * value;
        }
        if self.step.is_multiple_of(self.every) {
            self.data.extend_from_slice(&self.row);
        }
        self.step += 1;
    }

    pub fn finish(self) -> Recording {
        let steps = self.step.max(1);
        let stats = self
            .acc
            .iter()
            .map(|a| Stats {
                peak: a.peak,
                rms: (a.sum_sq / steps as f64).sqrt(),
            })
            .collect();
        let rows = self.data.len() / self.columns.len();
        Recording {
            columns: self.columns,
            data: self.data,
            rows,
            stats,
            steps: self.step,
            floor_acc: self.floor,
        }
    }
}
