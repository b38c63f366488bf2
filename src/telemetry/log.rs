//! Writing and reading telemetry files (JSON lines).
//!
//! The writer flushes after every line, so a crash or a fault loses nothing already written, and
//! a reader accepts a file cut short after its last complete line.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::telemetry::record::{Header, Line, Summary, TickRecord};

/// A telemetry I/O or format error.
#[derive(Debug, Error)]
pub enum TelemetryError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Format {
        path: PathBuf,
        line: usize,
        message: String,
    },
}

/// Appends lines to a telemetry file.
pub struct TelemetryWriter {
    path: PathBuf,
    out: BufWriter<File>,
    /// The line being written, serialised, before it goes to the file.
    buf: Vec<u8>,
    /// Why the last tick line could not be written as it was (taken by the caller).
    unreadable: Option<String>,
}

impl TelemetryWriter {
    /// Creates (truncates) the file and writes the header.
    pub fn create(path: &Path, header: &Header) -> Result<Self, TelemetryError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| TelemetryError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let file = File::create(path).map_err(|source| TelemetryError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut w = TelemetryWriter {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
            buf: Vec::new(),
            unreadable: None,
        };
        w.write(&Line::Header(header.clone()))?;
        Ok(w)
    }

    /// Writes one line and flushes it. A line is written only if it reads back: JSON has no
    /// NaN or infinity (they would be written as `null`, which a number field cannot read). A
    /// tick line that would not read back is replaced by one with its time, phase, mode and
    /// events only, plus an event saying what was left out, and the reason is kept for
    /// [`take_unreadable`](Self::take_unreadable); any other such line is an error.
    pub fn write(&mut self, line: &Line) -> Result<(), TelemetryError> {
        let path = self.path.clone();
        let io = |source| TelemetryError::Io {
            path: path.clone(),
            source,
        };
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, line).map_err(|e| io(std::io::Error::other(e)))?;
        // Only a line with a non-finite number can fail to read back: one without is written
        // as it is, without parsing it again ([`super::finite`]).
        let reads_back = || {
            if super::finite::all_finite(line) {
                Ok(())
            } else {
                serde_json::from_slice::<Line>(&self.buf).map(|_| ())
            }
        };
        if let Err(e) = reads_back() {
            let Line::Tick(t) = line else {
                return Err(io(std::io::Error::other(format!(
                    "a line that would not read back ({e}): a non-finite number"
                ))));
            };
            let reason = format!("the tick at {} s holds a non-finite number ({e})", t.t);
            let mut events = t.events.clone();
            events.push(format!(
                "fault: telemetry: {reason}; its values are left out"
            ));
            let reduced = TickRecord {
                t: if t.t.is_finite() { t.t } else { 0.0 },
                phase: t.phase.clone(),
                phase_t: if t.phase_t.is_finite() {
                    t.phase_t
                } else {
                    0.0
                },
                controller: t.controller.clone(),
                mode: t.mode.clone(),
                hook: t.hook.clone(),
                events,
                ..Default::default()
            };
            self.unreadable = Some(reason);
            self.buf.clear();
            serde_json::to_writer(&mut self.buf, &Line::Tick(Box::new(reduced)))
                .map_err(|e| io(std::io::Error::other(e)))?;
        }
        self.out.write_all(&self.buf).map_err(io)?;
        self.out.write_all(b"\n").map_err(io)?;
        self.out.flush().map_err(io)
    }

    /// Why the last tick line had to be written without its values, once.
    pub fn take_unreadable(&mut self) -> Option<String> {
        self.unreadable.take()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// A telemetry file read back.
#[derive(Debug, Clone)]
pub struct Telemetry {
    pub header: Header,
    pub ticks: Vec<TickRecord>,
    pub summary: Option<Summary>,
}

impl Telemetry {
    /// Reads a file; a last line cut short (a crash mid-write) is ignored, any other bad line is
    /// an error naming its line number.
    pub fn read(path: &Path) -> Result<Telemetry, TelemetryError> {
        let file = File::open(path).map_err(|source| TelemetryError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let lines: Vec<String> = BufReader::new(file)
            .lines()
            .collect::<Result<_, _>>()
            .map_err(|source| TelemetryError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        let fmt = |line: usize, message: String| TelemetryError::Format {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut header = None;
        let mut ticks = Vec::new();
        let mut summary = None;
        let last = lines.len();
        for (i, text) in lines.iter().enumerate() {
            if text.trim().is_empty() {
                continue;
            }
            match parse_line(text) {
                Ok(Line::Header(h)) => header = Some(h),
                Ok(Line::Tick(t)) => ticks.push(*t),
                Ok(Line::Summary(s)) => summary = Some(s),
                Err(_) if i + 1 == last && !text.ends_with('}') => {}
                Err(e) => return Err(fmt(i + 1, e.to_string())),
            }
        }
        let header = header.ok_or_else(|| fmt(1, "no header line".into()))?;
        Ok(Telemetry {
            header,
            ticks,
            summary,
        })
    }
}

/// The `type` of a telemetry line. Read first and alone, it lets the record be parsed straight
/// into its struct: parsing the internally tagged [`Line`] buffers every value of the line
/// before it can look at the tag, which took most of the time of reading a file back.
#[derive(serde::Deserialize)]
struct Kind<'a> {
    #[serde(rename = "type", borrow)]
    kind: std::borrow::Cow<'a, str>,
}

/// One line as [`Line`]; where the direct parse fails, the error is [`Line`]'s own.
fn parse_line(text: &str) -> Result<Line, serde_json::Error> {
    let direct = match serde_json::from_str::<Kind>(text).map(|k| k.kind) {
        Ok(kind) if kind == "tick" => serde_json::from_str(text).map(|t| Line::Tick(Box::new(t))),
        Ok(kind) if kind == "header" => serde_json::from_str(text).map(Line::Header),
        Ok(kind) if kind == "summary" => serde_json::from_str(text).map(Line::Summary),
        _ => return serde_json::from_str::<Line>(text),
    };
    direct.or_else(|_| serde_json::from_str::<Line>(text))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::record::{RobotInfo, WorldInfo};

    fn header() -> Header {
        Header {
            schema_version: 1,
            mission: "m".into(),
            backend: "sim".into(),
            robot: RobotInfo {
                name: "r".into(),
                n: 4,
                n_h: 1,
                link_length_m: 0.1,
                wheel_radius_m: 0.04,
                body_radius_m: 0.04,
                joint_limits_rad: vec![1.0; 7],
                joint_thresholds_rad: vec![0.5; 7],
            },
            world: WorldInfo::default(),
            t_s: 0.1,
            w_v: [1.0, 1.0, 1.0],
            phases: vec!["p".into()],
            forces: false,
        }
    }

    #[test]
    fn a_line_parsed_by_its_type_equals_the_tagged_parse_and_errors_as_it() {
        let tick = TickRecord {
            t: 0.3,
            phase: "p".into(),
            u: vec![0.5, -0.25],
            events: vec!["enter phase p".into()],
            ..Default::default()
        };
        for line in [Line::Header(header()), Line::Tick(Box::new(tick))] {
            let text = serde_json::to_string(&line).unwrap();
            assert_eq!(parse_line(&text).unwrap(), line);
            assert_eq!(
                parse_line(&text).unwrap(),
                serde_json::from_str::<Line>(&text).unwrap()
            );
        }
        for bad in [
            r#"{"type":"tick","t":"soon"}"#,
            r#"{"type":"nonsense","t":1.0}"#,
            r#"{"t":1.0}"#,
            r#"{"type":"tick","t":0.1,"#,
        ] {
            let expected = serde_json::from_str::<Line>(bad).unwrap_err().to_string();
            assert_eq!(parse_line(bad).unwrap_err().to_string(), expected, "{bad}");
        }
    }

    #[test]
    fn a_tick_with_a_non_finite_number_is_written_readable_and_reported() {
        let dir = std::env::temp_dir().join(format!("serpens-log-nan-{}", std::process::id()));
        let path = dir.join("t.jsonl");
        let mut w = TelemetryWriter::create(&path, &header()).unwrap();
        let good = TickRecord {
            t: 0.1,
            phase: "p".into(),
            u: vec![0.5, -0.25],
            ..Default::default()
        };
        w.write(&Line::Tick(Box::new(good.clone()))).unwrap();
        assert_eq!(w.take_unreadable(), None);
        let bad = TickRecord {
            t: 0.2,
            phase: "p".into(),
            u: vec![f64::NAN, 1.0],
            v: [1.0, f64::INFINITY, 0.0],
            events: vec!["enter phase p".into()],
            ..Default::default()
        };
        w.write(&Line::Tick(Box::new(bad))).unwrap();
        let reason = w.take_unreadable().expect("reported");
        assert!(reason.contains("0.2 s"), "{reason}");
        assert_eq!(w.take_unreadable(), None, "reported once");
        drop(w);
        let t = Telemetry::read(&path).expect("the file reads back");
        assert_eq!(t.ticks.len(), 2);
        assert_eq!(t.ticks[0], good);
        let kept = &t.ticks[1];
        assert_eq!((kept.t, kept.phase.as_str()), (0.2, "p"));
        assert!(kept.u.is_empty());
        assert_eq!(kept.events[0], "enter phase p");
        assert!(
            kept.events[1].starts_with("fault: telemetry: "),
            "{:?}",
            kept.events
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_summary_with_a_non_finite_number_is_an_error_and_not_written() {
        let dir = std::env::temp_dir().join(format!("serpens-log-sum-{}", std::process::id()));
        let path = dir.join("t.jsonl");
        let mut w = TelemetryWriter::create(&path, &header()).unwrap();
        let s = Summary {
            outcome: "passed".into(),
            reason: "done".into(),
            duration_s: f64::NAN,
            phases: Vec::new(),
            collisions: 0,
            max_joint_ratio: 0.0,
            min_v2: 0.0,
            v_evaluated: true,
            diagnosis: Vec::new(),
            min_v3: 0.0,
            mode_switches: 0,
            door_max_angle_rad: None,
            limit_trips: 0,
            max_estimate_error_m: None,
            sim_passed: None,
            min_wall_clearance_m: None,
            missed_deadlines: 0,
            max_compute_ms: None,
        };
        assert!(w.write(&Line::Summary(s)).is_err());
        drop(w);
        let t = Telemetry::read(&path).expect("reads");
        assert!(t.summary.is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
