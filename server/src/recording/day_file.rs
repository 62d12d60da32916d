//! The LemiBin file of one UT day: found, checked and resumed after a restart, or created.

use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use chrono::NaiveDate;
use taratura_shared::protocol::RECORD_LEN;

/// Suffixed names tried when files of the day exist with another header.
const MAX_SUFFIX: u32 = 999;

/// An open day file, positioned to append records.
#[derive(Debug)]
pub struct DayFile {
    pub date: NaiveDate,
    pub path: PathBuf,
    pub file: File,
}

/// The MARTAS name of the file of `date`: `<sensor-id>_<YYYY-MM-DD>.bin`; with a suffix `n`,
/// `<sensor-id>_<YYYY-MM-DD>_<n>.bin`.
pub fn day_file_name(sensor_id: &str, date: NaiveDate, suffix: u32) -> String {
    let date = date.format("%Y-%m-%d");
    match suffix {
        0 => format!("{sensor_id}_{date}.bin"),
        n => format!("{sensor_id}_{date}_{n}.bin"),
    }
}

/// Opens the file of `date` in `dir` for appending records after `header` (the exact header
/// line, `\n` included).
///
/// A new or empty file gets the header. An existing file whose header line is exactly
/// `header` is resumed: no second header; a torn last record (a crash mid-write) is cut off,
/// since records after it would be misaligned. A file with another header is left alone with
/// a warning and the next suffixed name is tried.
pub fn open_day_file(
    dir: &Path,
    sensor_id: &str,
    header: &[u8],
    date: NaiveDate,
) -> io::Result<DayFile> {
    for suffix in 0..=MAX_SUFFIX {
        let path = dir.join(day_file_name(sensor_id, date, suffix));
        if let Some(file) = open_if_ours(&path, header)? {
            return Ok(DayFile { date, path, file });
        }
        tracing::warn!(
            path = %path.display(),
            "recording file of the day has another header; leaving it alone and trying the next name"
        );
    }
    Err(io::Error::other(format!(
        "{} files of {date} for {sensor_id} in {} all have another header",
        MAX_SUFFIX + 1,
        dir.display()
    )))
}

/// The file at `path` ready to append to, or `None` if it holds something else.
fn open_if_ours(path: &Path, header: &[u8]) -> io::Result<Option<File>> {
    let mut file = OpenOptions::new()
        .read(true)
        .append(true)
        .create(true)
        .open(path)
        .map_err(|err| with_path(err, "opening", path))?;
    let len = file.metadata()?.len();
    let header_len = header.len() as u64;
    let mut start = vec![0u8; header.len().min(len as usize)];
    file.read_exact(&mut start)
        .map_err(|err| with_path(err, "reading", path))?;
    if len < header_len {
        if !header.starts_with(&start) {
            return Ok(None);
        }
        if len > 0 {
            tracing::warn!(path = %path.display(), bytes = len, "rewriting a torn header line");
        }
        file.set_len(0)?;
        file.write_all(header)
            .map_err(|err| with_path(err, "writing", path))?;
        tracing::info!(path = %path.display(), "new recording file");
        return Ok(Some(file));
    }
    if start != header {
        return Ok(None);
    }
    let records = (len - header_len) / RECORD_LEN as u64;
    let whole = header_len + records * RECORD_LEN as u64;
    if whole != len {
        tracing::warn!(
            path = %path.display(),
            torn_bytes = len - whole,
            "cutting off a torn last record before appending"
        );
        file.set_len(whole)?;
    }
    tracing::info!(path = %path.display(), records, "resuming recording file");
    Ok(Some(file))
}

fn with_path(err: io::Error, doing: &str, path: &Path) -> io::Error {
    io::Error::new(err.kind(), format!("{doing} {}: {err}", path.display()))
}
