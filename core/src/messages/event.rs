//! The onboard monitor's events: what it reports, stamped with time and
//! distance along the line.
//!
//! Every type here is `Copy`, heap-free and serde-serialisable, so that
//! [`crate::messages::frame`] can put it on the wire with postcard.

use core::fmt;
use serde::{Deserialize, Serialize};

/// One event of the monitor: when and where, and what.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Event {
    /// Time since the monitor started, s.
    pub time_s: f64,
    /// Distance run since the monitor started, m.
    pub distance_m: f64,
    /// What happened.
    pub kind: EventKind,
}

impl Event {
    pub const fn new(time_s: f64, distance_m: f64, kind: EventKind) -> Self {
        Self {
            time_s,
            distance_m,
            kind,
        }
    }
}

/// What an [`Event`] reports.
///
/// The order of the variants is part of the wire format (postcard encodes the
/// variant index): add new variants at the end only.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum EventKind {
    /// The estimated track irregularity exceeded its limit.
    TrackAlert {
        /// Peak irregularity over the alert, m.
        peak_m: f32,
        /// The limit it exceeded, m.
        limit_m: f32,
        /// Found in the zero-phase D1 of EN 13848-1 (reported once its
        /// far end is in, 860 m on), else in the causal D1 (at once).
        zero_phase: bool,
    },
    /// Statistics of the D1-band (3-25 m wavelength) irregularity over one
    /// track section, from its zero-phase D1 (EN 13848-1).
    Section {
        /// Where the section starts, m.
        start_m: f64,
        /// Its length, m.
        length_m: f32,
        /// Standard deviation of the irregularity, m.
        std_m: f32,
        /// Peak of the absolute irregularity, m.
        peak_m: f32,
        /// Not trustworthy yet: the estimate was settling (after a start
        /// or a reset), or the section is at the edge of a stretch.
        settling: bool,
    },
    /// Ride comfort at one floor point over the last evaluation interval.
    Comfort {
        point: FloorPoint,
        /// Wb-weighted vertical r.m.s. acceleration, m/s^2.
        wb_rms_m_s2: f32,
        /// Wk-weighted vertical r.m.s. acceleration, m/s^2.
        wk_rms_m_s2: f32,
        /// EN 12299 mean comfort N_MV, when all of its axes are known.
        n_mv: Option<f32>,
        /// EN 12299 continuous comfort Cc_z, m/s^2.
        cc_z: f32,
    },
    /// A suspension element looks degraded.
    SuspensionFault {
        element: ElementId,
        /// Estimated remaining fraction of the element's nominal value
        /// (1 = healthy, 0 = broken).
        fraction: f32,
    },
    /// The sensor misbehaves.
    SensorFault { kind: SensorFaultKind },
    /// The estimator was reset.
    FilterReset { reason: ResetReason },
    /// A suspension element's verdict changed (every element has one at
    /// all times, see [`Verdict`]).
    SuspensionState {
        element: ElementId,
        verdict: Verdict,
        /// The estimated remaining fraction when the verdict is a fault.
        fraction: Option<f32>,
    },
}

impl EventKind {
    /// The event's name in reports and JSON (`track_alert`, `section`, ...).
    pub const fn name(&self) -> &'static str {
        match self {
            EventKind::TrackAlert { .. } => "track_alert",
            EventKind::Section { .. } => "section",
            EventKind::Comfort { .. } => "comfort",
            EventKind::SuspensionFault { .. } => "suspension_fault",
            EventKind::SensorFault { .. } => "sensor_fault",
            EventKind::FilterReset { .. } => "filter_reset",
            EventKind::SuspensionState { .. } => "suspension_state",
        }
    }
}

/// Where on the car floor a comfort figure applies (EN 12299).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum FloorPoint {
    Front,
    Centre,
    Rear,
}

impl FloorPoint {
    pub const fn name(self) -> &'static str {
        match self {
            FloorPoint::Front => "front",
            FloorPoint::Centre => "centre",
            FloorPoint::Rear => "rear",
        }
    }
}

impl fmt::Display for FloorPoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which stage of the suspension an element belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ElementKind {
    /// Vertical primary suspension, per wheelset.
    Primary,
    /// Longitudinal primary suspension, per wheelset.
    PrimaryLongitudinal,
    /// Secondary suspension, per bogie.
    Secondary,
}

impl ElementKind {
    /// The kind's part of an element's name (`primary` in `primary.damper.1`).
    pub const fn name(self) -> &'static str {
        match self {
            ElementKind::Primary => "primary",
            ElementKind::PrimaryLongitudinal => "primary_longitudinal",
            ElementKind::Secondary => "secondary",
        }
    }
}

/// Which half of a spring-damper pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ElementPart {
    Spring,
    Damper,
}

impl ElementPart {
    pub const fn name(self) -> &'static str {
        match self {
            ElementPart::Spring => "spring",
            ElementPart::Damper => "damper",
        }
    }
}

/// One suspension element, named `kind.part.index`: `primary.damper.1`,
/// `secondary.spring.2`, ...
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ElementId {
    pub kind: ElementKind,
    pub part: ElementPart,
    /// Wheelset (1..=4) or bogie (1..=2), counted from the front.
    pub index: u8,
}

/// Room for the longest element name, `primary_longitudinal.damper.255`.
pub const ELEMENT_NAME_LEN: usize = 32;

impl ElementId {
    pub const fn new(kind: ElementKind, part: ElementPart, index: u8) -> Self {
        Self { kind, part, index }
    }

    /// The name's three parts: kind, part and index.
    pub const fn name_parts(&self) -> (&'static str, &'static str, u8) {
        (self.kind.name(), self.part.name(), self.index)
    }

    /// The name, e.g. `primary.damper.1`, in a fixed-capacity string.
    pub fn name(&self) -> heapless::String<ELEMENT_NAME_LEN> {
        let mut s = heapless::String::new();
        // Cannot fail: the longest name fits in ELEMENT_NAME_LEN.
        let _ = fmt::write(&mut s, format_args!("{self}"));
        s
    }

    /// Parses an element's name, `kind.part.index`; the index must be
    /// 1..=4 for primary elements and 1..=2 for secondary ones.
    pub fn parse(text: &str) -> Option<Self> {
        let mut it = text.split('.');
        let (kind, part, index) = (it.next()?, it.next()?, it.next()?);
        if it.next().is_some() {
            return None;
        }
        let kind = match kind {
            "primary" => ElementKind::Primary,
            "primary_longitudinal" => ElementKind::PrimaryLongitudinal,
            "secondary" => ElementKind::Secondary,
            _ => return None,
        };
        let part = match part {
            "spring" => ElementPart::Spring,
            "damper" => ElementPart::Damper,
            _ => return None,
        };
        let max = if kind == ElementKind::Secondary { 2 } else { 4 };
        let index: u8 = index.parse().ok().filter(|i| (1..=max).contains(i))?;
        Some(Self { kind, part, index })
    }
}

impl fmt::Display for ElementId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}.{}.{}",
            self.kind.name(),
            self.part.name(),
            self.index
        )
    }
}

/// What is wrong with the sensor: the one list the health checks detect,
/// the driver reports and the events carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SensorFaultKind {
    /// The accelerometer clipped (flag, or an axis near full scale).
    Saturation,
    /// An axis repeated exactly the same value for too long.
    Stuck,
    /// The driver flagged samples as missing.
    MissingSamples,
    /// The time step was too long, zero or negative.
    TimeGap,
    /// NaN or infinity in the time, accelerations or speed.
    NotFinite,
    /// The slow mean of an axis is far from its expected static value.
    BiasDrift,
    /// The bus to the sensor failed.
    BusError,
    /// The speed is not known.
    SpeedUnknown,
}

impl SensorFaultKind {
    /// Number of kinds.
    pub const COUNT: usize = 8;

    /// All kinds, in declaration (and report) order.
    pub const ALL: [Self; Self::COUNT] = [
        Self::Saturation,
        Self::Stuck,
        Self::MissingSamples,
        Self::TimeGap,
        Self::NotFinite,
        Self::BiasDrift,
        Self::BusError,
        Self::SpeedUnknown,
    ];

    /// Position in [`Self::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The name events carry (`sensor_fault` kinds in JSON).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Saturation => "saturation",
            Self::Stuck => "stuck",
            Self::MissingSamples => "missing_samples",
            Self::TimeGap => "time_gap",
            Self::NotFinite => "not_finite",
            Self::BiasDrift => "bias_drift",
            Self::BusError => "bus_error",
            Self::SpeedUnknown => "speed_unknown",
        }
    }

    /// Whether an active fault of this kind makes samples unusable
    /// (saturation, stuck, missing, not finite, bus error) rather than being
    /// purely informational (time gap, bias drift, speed unknown).
    pub const fn poisons_data(self) -> bool {
        matches!(
            self,
            Self::Saturation
                | Self::Stuck
                | Self::MissingSamples
                | Self::NotFinite
                | Self::BusError
        )
    }
}

impl fmt::Display for SensorFaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Saturation => "accelerometer saturation",
            Self::Stuck => "stuck accelerometer axis",
            Self::MissingSamples => "missing samples",
            Self::TimeGap => "time gap or non-increasing time",
            Self::NotFinite => "non-finite value in sample",
            Self::BiasDrift => "gross accelerometer bias drift",
            Self::BusError => "sensor bus error",
            Self::SpeedUnknown => "speed unknown",
        })
    }
}

/// What the monitor says of a suspension element: never silence, so that
/// "healthy" can be told from "could not tell".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Verdict {
    /// Enough evidence for health: the element broken is ruled out as
    /// firmly as a fault is declared, and no fault is found.
    Healthy,
    /// Found degraded (the fraction is the event's).
    Fault,
    /// Not enough evidence either way, and why.
    NotJudged(NotJudged),
    /// The board's sensor set cannot see the element.
    NotObservable,
}

/// Why an element is not judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NotJudged {
    /// The sensor is faulty, or its data were bad (a fault, a diverged
    /// estimate) and the evidence gathered before was forgotten.
    SensorFault,
    /// The train stands or runs too slowly to gather evidence, and not
    /// enough was gathered before.
    Speed,
    /// Too little run scored yet.
    Distance,
    /// Run enough, but the rail excites the element's band too little for
    /// the evidence to decide.
    Excitation,
    /// Another element's fault explains the data better than the healthy
    /// car (its hypothesis leads by the isolation margin): the one-fault
    /// comparison cannot clear this one beside it.
    OtherFault,
}

impl Verdict {
    /// The verdict's name in reports and JSON (`healthy`, `fault`,
    /// `not_judged`, `not_observable`).
    pub const fn name(self) -> &'static str {
        match self {
            Verdict::Healthy => "healthy",
            Verdict::Fault => "fault",
            Verdict::NotJudged(_) => "not_judged",
            Verdict::NotObservable => "not_observable",
        }
    }

    /// Why not judged, when not.
    pub const fn why(self) -> Option<NotJudged> {
        match self {
            Verdict::NotJudged(w) => Some(w),
            _ => None,
        }
    }
}

impl NotJudged {
    pub const fn name(self) -> &'static str {
        match self {
            NotJudged::SensorFault => "sensor_fault",
            NotJudged::Speed => "speed",
            NotJudged::Distance => "distance",
            NotJudged::Excitation => "excitation",
            NotJudged::OtherFault => "other_fault",
        }
    }
}

/// Why the estimator was reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ResetReason {
    /// First start, or a restart of the monitor.
    Startup,
    /// The state or its covariance became NaN or infinite.
    NotFinite,
    /// The innovations grew beyond what the model explains.
    Diverged,
    /// A sensor fault: a bias step raised, or a gap in the samples too long
    /// to bridge.
    SensorFault,
    /// The vehicle stopped or the speed left the model's range.
    SpeedRange,
    /// The observer ran on prediction alone for longer than
    /// `monitor::BLIND_RESTART_S` and starts again from the prior, keeping
    /// its bias.
    Blind,
}

impl ResetReason {
    pub const fn name(self) -> &'static str {
        match self {
            ResetReason::Startup => "startup",
            ResetReason::NotFinite => "not_finite",
            ResetReason::Diverged => "diverged",
            ResetReason::SensorFault => "sensor_fault",
            ResetReason::SpeedRange => "speed_range",
            ResetReason::Blind => "blind",
        }
    }
}

impl fmt::Display for ResetReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
