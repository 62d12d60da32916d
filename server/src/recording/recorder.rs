//! Writing frames as LemiBin records, one file per UT day of reception.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use chrono::{DateTime, NaiveDate, Utc};
use taratura_shared::protocol::{
    DataFrame, FRAME_LEN, LemiBinHeader, LemiBinRecord, PcTime, Plausibility,
};

use super::day_file::{DayFile, day_file_name, open_day_file};

/// Writes `<dir>/<sensor-id>_<YYYY-MM-DD>.bin`: the MARTAS header line, then one 169-byte
/// record per frame (the 153 bytes as received, then the reception time).
///
/// Every record is written straight to the file (no user-space buffer): a crash loses at most
/// the record being written, and a restart resumes the file of the day.
#[derive(Debug)]
pub struct LemiBinRecorder {
    dir: PathBuf,
    sensor_id: String,
    header_line: Vec<u8>,
    current: Option<DayFile>,
    last_sync: Option<std::time::Instant>,
}

/// How often the file is synced to the disk.
const SYNC_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

impl LemiBinRecorder {
    /// A recorder writing into `dir` (created if missing) for the sensor `sensor_id`
    /// (e.g. `LEMI025_22_0003`: printable ASCII without spaces). No file is opened until the
    /// first frame.
    pub fn new(dir: impl Into<PathBuf>, sensor_id: &str) -> io::Result<Self> {
        let header = LemiBinHeader::new(sensor_id)
            .map_err(|err| io::Error::new(io::ErrorKind::InvalidInput, err.to_string()))?;
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|err| {
            io::Error::new(err.kind(), format!("creating {}: {err}", dir.display()))
        })?;
        Ok(Self {
            dir,
            sensor_id: header.sensor_id.clone(),
            header_line: header.encode().into_bytes(),
            current: None,
            last_sync: None,
        })
    }

    /// The folder of the recordings.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file being written, once a frame has been recorded.
    pub fn current_path(&self) -> Option<&Path> {
        self.current.as_ref().map(|day| day.path.as_path())
    }

    /// The usual path of the file of `date` (a suffixed name is used instead if that file
    /// exists with another header).
    pub fn day_path(&self, date: NaiveDate) -> PathBuf {
        self.dir.join(day_file_name(&self.sensor_id, date, 0))
    }

    /// Appends a frame received at `received_at` to the file of that UT day, opening or
    /// starting it first if the day changed. The frame must be a LEMI-025 frame (tag, time
    /// mark, mode, GPS letter); its bytes are stored exactly as given.
    pub fn record(&mut self, raw: &[u8; FRAME_LEN], received_at: DateTime<Utc>) -> io::Result<()> {
        let bytes = record_bytes(raw, received_at)?;
        let date = received_at.date_naive();
        let day = match self.current.take() {
            Some(day) if day.date == date => day,
            _ => open_day_file(&self.dir, &self.sensor_id, &self.header_line, date)?,
        };
        let DayFile { file, path, .. } = &day;
        let mut file = file;
        // Synced to the disk about once a second: after a power cut the file then ends at most
        // a second early, never in a tail the file system did not keep.
        let sync = self
            .last_sync
            .is_none_or(|last| last.elapsed() >= SYNC_EVERY);
        file.write_all(&bytes)
            .and_then(|()| file.flush())
            .and_then(|()| if sync { file.sync_data() } else { Ok(()) })
            .map_err(|err| {
                io::Error::new(err.kind(), format!("writing {}: {err}", path.display()))
            })?;
        if sync {
            self.last_sync = Some(std::time::Instant::now());
        }
        // Kept only after a good write: after a failure the next frame reopens the file (and
        // cuts off a torn record).
        self.current = Some(day);
        Ok(())
    }
}

/// The 169 bytes of the record of `raw` received at `received_at`.
fn record_bytes(
    raw: &[u8; FRAME_LEN],
    received_at: DateTime<Utc>,
) -> io::Result<[u8; taratura_shared::protocol::RECORD_LEN]> {
    let pc_time = PcTime::from_utc(&received_at)
        .map_err(|err| io::Error::new(io::ErrorKind::InvalidInput, err.to_string()))?;
    // Only believable frames go into a recording (MagPy and our reader expect them), but the
    // variation limit is the driver's business: accept any finite reading.
    let lenient = Plausibility {
        max_abs_variation_ut: f32::MAX,
    };
    let frame = DataFrame::decode_with(raw, &lenient).map_err(|err| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("not a LEMI-025 frame: {err}"),
        )
    })?;
    let mut bytes = LemiBinRecord { frame, pc_time }.encode();
    // The bytes exactly as received, whatever re-encoding would make of them.
    bytes[..FRAME_LEN].copy_from_slice(raw);
    Ok(bytes)
}

#[cfg(test)]
#[path = "recorder_tests.rs"]
mod tests;
