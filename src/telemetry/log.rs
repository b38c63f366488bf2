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
        };
        w.write(&Line::Header(header.clone()))?;
        Ok(w)
    }

    /// Writes one line and flushes it.
    pub fn write(&mut self, line: &Line) -> Result<(), TelemetryError> {
        let io = |source| TelemetryError::Io {
            path: self.path.clone(),
            source,
        };
        serde_json::to_writer(&mut self.out, line).map_err(|e| io(std::io::Error::other(e)))?;
        self.out.write_all(b"\n").map_err(io)?;
        self.out.flush().map_err(io)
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
            match serde_json::from_str::<Line>(text) {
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
