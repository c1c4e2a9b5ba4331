//! The QEMU replay binary's command line (what `-append` or
//! `-semihosting-config arg=` pass): parsed here, in the library, so that it
//! is tested on the host.
//!
//! `PROGRAM [RECORDING] [--frames FILE] [--line FILE] [--fault KIND@RECORD+COUNT]... [--cost]`
//!
//! - `RECORDING`: a `railmon record` file (default: the one committed in
//!   `firmware/recordings/`);
//! - `--frames FILE`: write the telemetry frames there (else they are only
//!   counted);
//! - `--line FILE`: the board's line (`board::line`), to place its events;
//! - `--fault`: a replay fault ([`Fault`]): `bus@R+T` (T transactions fail
//!   from record R), `stuck@R+N`, `saturation@R+N`, `missing@R+N` (N records);
//! - `--cost`: measure instructions per sample, with the sensor converting
//!   at its data rate on the board's clock (run QEMU with `-icount`).

use heapless::Vec;

use crate::replay::spi::{Fault, MAX_FAULTS};

/// The parsed command line; paths borrow from it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReplayArgs<'a> {
    pub recording: Option<&'a str>,
    pub frames: Option<&'a str>,
    pub line: Option<&'a str>,
    pub faults: Vec<Fault, MAX_FAULTS>,
    pub cost: bool,
}

/// What is wrong with the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArgError<'a> {
    /// An option that needs a value came last.
    MissingValue(&'a str),
    /// A `--fault` that does not parse.
    BadFault(&'a str),
    TooManyFaults,
    /// An unknown option, or a second recording.
    Unexpected(&'a str),
}

impl core::fmt::Display for ArgError<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::MissingValue(o) => write!(f, "{o} needs a value"),
            Self::BadFault(s) => write!(
                f,
                "--fault '{s}': expected bus@RECORD+TRANSACTIONS, or stuck, \
                 saturation or missing @RECORD+RECORDS"
            ),
            Self::TooManyFaults => write!(f, "more than {MAX_FAULTS} --fault options"),
            Self::Unexpected(s) => write!(f, "unexpected argument '{s}'"),
        }
    }
}

/// Parses `KIND@RECORD+COUNT`.
pub fn parse_fault(text: &str) -> Option<Fault> {
    let (kind, rest) = text.split_once('@')?;
    let (at, count) = rest.split_once('+')?;
    let at: u32 = at.parse().ok()?;
    let count: u32 = count.parse().ok()?;
    if count == 0 {
        return None;
    }
    Some(match kind {
        "bus" => Fault::BusError {
            at,
            transactions: count,
        },
        "stuck" => Fault::Stuck { at, records: count },
        "saturation" => Fault::Saturation { at, records: count },
        "missing" => Fault::Missing { at, records: count },
        _ => return None,
    })
}

impl<'a> ReplayArgs<'a> {
    /// Parses a whole command line, program name first.
    pub fn parse(cmdline: &'a str) -> Result<Self, ArgError<'a>> {
        let mut args = ReplayArgs {
            recording: None,
            frames: None,
            line: None,
            faults: Vec::new(),
            cost: false,
        };
        let mut words = cmdline.split_ascii_whitespace().skip(1);
        while let Some(w) = words.next() {
            match w {
                "--cost" => args.cost = true,
                "--frames" => args.frames = Some(words.next().ok_or(ArgError::MissingValue(w))?),
                "--line" => args.line = Some(words.next().ok_or(ArgError::MissingValue(w))?),
                "--fault" => {
                    let v = words.next().ok_or(ArgError::MissingValue(w))?;
                    let fault = parse_fault(v).ok_or(ArgError::BadFault(v))?;
                    args.faults
                        .push(fault)
                        .map_err(|_| ArgError::TooManyFaults)?;
                }
                _ if w.starts_with("--") || args.recording.is_some() => {
                    return Err(ArgError::Unexpected(w))
                }
                _ => args.recording = Some(w),
            }
        }
        Ok(args)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn parses_every_option() {
        let a = ReplayArgs::parse(
            "qemu rec.bin --frames out.bin --line l.txt --fault bus@100+7 --fault stuck@5+300 \
             --fault saturation@9+2 --fault missing@1000+40 --cost",
        )
        .unwrap();
        assert_eq!(a.recording, Some("rec.bin"));
        assert_eq!(a.frames, Some("out.bin"));
        assert_eq!(a.line, Some("l.txt"));
        assert!(a.cost);
        assert_eq!(
            a.faults.as_slice(),
            &[
                Fault::BusError {
                    at: 100,
                    transactions: 7
                },
                Fault::Stuck {
                    at: 5,
                    records: 300
                },
                Fault::Saturation { at: 9, records: 2 },
                Fault::Missing {
                    at: 1000,
                    records: 40
                },
            ]
        );
    }

    #[test]
    fn program_alone_takes_the_defaults() {
        let a = ReplayArgs::parse("/path/to/qemu").unwrap();
        assert_eq!(a.recording, None);
        assert_eq!(a.frames, None);
        assert_eq!(a.line, None);
        assert!(a.faults.is_empty() && !a.cost);
        assert_eq!(ReplayArgs::parse("").unwrap().recording, None);
    }

    #[test]
    fn refuses_what_it_cannot_read() {
        assert_eq!(
            ReplayArgs::parse("q --frames"),
            Err(ArgError::MissingValue("--frames"))
        );
        assert_eq!(
            ReplayArgs::parse("q x --line"),
            Err(ArgError::MissingValue("--line"))
        );
        assert_eq!(
            ReplayArgs::parse("q --fault bus@1"),
            Err(ArgError::BadFault("bus@1"))
        );
        assert_eq!(
            ReplayArgs::parse("q --fault stuck@1+0"),
            Err(ArgError::BadFault("stuck@1+0"))
        );
        assert_eq!(
            ReplayArgs::parse("q --fault melt@1+2"),
            Err(ArgError::BadFault("melt@1+2"))
        );
        assert_eq!(ReplayArgs::parse("q a b"), Err(ArgError::Unexpected("b")));
        assert_eq!(ReplayArgs::parse("q --x"), Err(ArgError::Unexpected("--x")));
        let many = "q ".to_string() + &"--fault bus@1+1 ".repeat(MAX_FAULTS + 1);
        assert_eq!(ReplayArgs::parse(&many), Err(ArgError::TooManyFaults));
    }
}
