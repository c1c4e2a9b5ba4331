//! Sensor faults injected into a simulated sample stream, and the monitor's
//! reports each may rightly give.

use crate::error::InputError;
use railmon_core::messages::event::SensorFaultKind;
use railmon_core::messages::sample::Sample;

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

    pub fn parse(name: &str) -> Option<Self> {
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
        // A duration below the start's precision (3 s + 1e-300 s is 3 s)
        // makes a fault of no time at all, which no sample meets.
        if start_s + duration_s <= start_s {
            return Err(bad(format!(
                "duration {duration_s} s is lost in the start time {start_s} s: the fault would last no time"
            )));
        }
        Ok(Self {
            kind,
            start_s,
            duration_s,
        })
    }

    pub fn active(&self, t: f64) -> bool {
        t >= self.start_s && t < self.start_s + self.duration_s
    }
}

/// Applies the injected faults to each sample in turn.
pub struct Injector<'a> {
    faults: &'a [InjectedFault],
    /// Full scale of a saturated axis, m/s².
    full_scale: f32,
    /// The accelerations a stuck fault holds, from its onset.
    stuck: Option<[f32; 3]>,
}

impl<'a> Injector<'a> {
    pub fn new(faults: &'a [InjectedFault], full_scale_m_s2: f32) -> Self {
        Self {
            faults,
            full_scale: full_scale_m_s2,
            stuck: None,
        }
    }

    /// Applies the faults active at `t` to `sample`; whether it is
    /// delivered at all.
    pub fn apply(&mut self, t: f64, sample: &mut Sample) -> bool {
        let mut deliver = true;
        let mut any_stuck = false;
        for fault in self.faults.iter().filter(|f| f.active(t)) {
            match fault.kind {
                InjectedKind::Stuck => {
                    any_stuck = true;
                    sample.accel_m_s2 = *self.stuck.get_or_insert(sample.accel_m_s2);
                }
                InjectedKind::Saturation => {
                    sample.accel_m_s2 = [self.full_scale; 3];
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
            self.stuck = None;
        }
        deliver
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sensor fault whose duration is lost in its start (3 + 2.5e-323 is
    /// 3) lasts no time and is refused: it was injected into no sample and
    /// scored "not detected", exit 0. Found by the fuzz targets
    /// (tests/fuzz_parsers.rs).
    #[test]
    fn a_sensor_fault_that_lasts_no_time_is_refused() {
        let e = InjectedFault::parse("stuck@3+2.5e-323").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("--sensor-fault"));
        assert!(e.to_string().contains("lost in the start"), "{e}");
        let f = InjectedFault::parse("stuck@0+2.5e-323").unwrap();
        assert!(f.active(0.0));
    }
}
