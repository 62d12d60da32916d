//! The reference readings on disk as they arrive, so that a server killed in the middle of a
//! calibration finds, when it starts again, the readings its reference windows were taking.
//!
//! A reference window is a measurement like the LEMI-025's own: the F windows of an axis are
//! centred on the times of its two positions, which may lie minutes before the step that
//! averages them. Without the readings of before a crash, a window would be filled with what
//! came after it — shorter, off its centre, with the field's diurnal slope in its mean.
//!
//! One JSON line per reading (`ReferenceReading` as the API writes it) in
//! `<data>/reference/<YYYY-MM-DD>.jsonl`, by the reading's UT day; each line is written whole
//! and flushed to the system at once (a `kill -9` loses nothing written), and synced to the
//! disk at most once a second. Live readings only (serial and typed in): an uploaded IAGA-2002
//! file is the user's own and is uploaded again. Files older than the store keeps are removed.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use chrono::{DateTime, NaiveDate, TimeDelta, Utc};
use taratura_shared::api::ReferenceReading;

/// How often the day file is synced to the disk (a power cut may lose at most this).
const SYNC_EVERY: Duration = Duration::from_secs(1);

/// The journal's folder and its open day file.
#[derive(Debug)]
pub struct ReferenceJournal {
    dir: PathBuf,
    open: Option<(NaiveDate, File)>,
    last_sync: Instant,
}

/// What was read back from the journal.
#[derive(Debug, Default)]
pub struct Restored {
    /// The readings, in file order (oldest day first).
    pub readings: Vec<ReferenceReading>,
    /// Lines that were not a reading (a line cut short by a crash): file, line number, why.
    pub skipped: Vec<String>,
}

impl ReferenceJournal {
    /// The journal in `dir`, created if missing.
    pub fn open(dir: &Path) -> io::Result<Self> {
        fs::create_dir_all(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            open: None,
            last_sync: Instant::now(),
        })
    }

    fn day_file(&self, day: NaiveDate) -> PathBuf {
        self.dir.join(format!("{}.jsonl", day.format("%Y-%m-%d")))
    }

    /// The day files' dates, oldest first (other files in the folder are left alone).
    fn days(&self) -> io::Result<Vec<NaiveDate>> {
        let mut days: Vec<NaiveDate> = fs::read_dir(&self.dir)?
            .filter_map(Result::ok)
            .filter_map(|entry| {
                let name = entry.file_name();
                let stem = name.to_str()?.strip_suffix(".jsonl")?.to_string();
                NaiveDate::parse_from_str(&stem, "%Y-%m-%d").ok()
            })
            .collect();
        days.sort();
        Ok(days)
    }

    /// The readings from `since` on (the days that can hold any), and the lines skipped.
    pub fn restore(&self, since: DateTime<Utc>) -> io::Result<Restored> {
        let mut restored = Restored::default();
        for day in self.days()? {
            if day < since.date_naive() {
                continue;
            }
            let path = self.day_file(day);
            let reader = BufReader::new(File::open(&path)?);
            for (index, line) in reader.lines().enumerate() {
                let line = match line {
                    Ok(line) => line,
                    Err(err) => {
                        restored.skipped.push(format!(
                            "{} line {}: {err}",
                            path.display(),
                            index + 1
                        ));
                        continue;
                    }
                };
                if line.trim().is_empty() {
                    continue;
                }
                match serde_json::from_str::<ReferenceReading>(&line) {
                    Ok(reading) if reading.time >= since => restored.readings.push(reading),
                    Ok(_) => {}
                    Err(err) => restored.skipped.push(format!(
                        "{} line {}: not a reading ({err})",
                        path.display(),
                        index + 1
                    )),
                }
            }
        }
        Ok(restored)
    }

    /// Removes the day files wholly before `before`'s day.
    pub fn remove_before(&self, before: DateTime<Utc>) -> io::Result<usize> {
        let mut removed = 0;
        for day in self.days()? {
            if day < before.date_naive() {
                fs::remove_file(self.day_file(day))?;
                removed += 1;
            }
        }
        Ok(removed)
    }

    /// Appends one reading to its day's file, flushed; synced at most once a second. A new day
    /// removes the files older than `retention` before it.
    pub fn append(&mut self, reading: &ReferenceReading, retention: TimeDelta) -> io::Result<()> {
        let day = reading.time.date_naive();
        if self
            .open
            .as_ref()
            .is_none_or(|(open_day, _)| *open_day != day)
        {
            let file = OpenOptions::new()
                .create(true)
                .append(true)
                .open(self.day_file(day))?;
            self.open = Some((day, file));
            self.remove_before(reading.time - retention - TimeDelta::days(1))?;
        }
        let Some((_, file)) = self.open.as_mut() else {
            return Ok(());
        };
        let mut line = serde_json::to_vec(reading).map_err(io::Error::other)?;
        line.push(b'\n');
        // One write of the whole line: a crash leaves at most this line cut short.
        file.write_all(&line)?;
        if self.last_sync.elapsed() >= SYNC_EVERY {
            file.sync_data()?;
            self.last_sync = Instant::now();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use taratura_shared::api::ReferenceSource;

    use super::*;

    fn reading(time: &str, f_nt: f64) -> ReferenceReading {
        ReferenceReading {
            time: time.parse().expect("time"),
            f_nt,
            quality: Some(99),
            source: ReferenceSource::Gsm90,
        }
    }

    #[test]
    fn readings_come_back_exactly_across_days_and_a_cut_line_is_named() {
        let dir = tempfile::tempdir().expect("dir");
        let mut journal = ReferenceJournal::open(dir.path()).expect("open");
        let written = [
            reading("2026-12-21T23:59:59Z", 46_512.345_678_9),
            reading("2026-12-22T00:00:00Z", 46_512.1),
            reading("2026-12-22T00:00:01Z", 0.1 + 0.2),
        ];
        for r in &written {
            journal.append(r, TimeDelta::hours(48)).expect("append");
        }
        // A crash in the middle of a line.
        let mut file = OpenOptions::new()
            .append(true)
            .open(dir.path().join("2026-12-22.jsonl"))
            .expect("day file");
        file.write_all(br#"{"time":"2026-12-22T00:00:02Z","f_n"#)
            .expect("cut line");

        let again = ReferenceJournal::open(dir.path()).expect("reopen");
        let restored = again
            .restore("2026-12-21T00:00:00Z".parse().expect("since"))
            .expect("restore");
        assert_eq!(restored.readings, written);
        assert_eq!(restored.skipped.len(), 1, "{:?}", restored.skipped);
        assert!(
            restored.skipped[0].contains("2026-12-22.jsonl line 3"),
            "{:?}",
            restored.skipped
        );
        // `since` leaves out what is older.
        let later = again
            .restore("2026-12-22T00:00:00Z".parse().expect("since"))
            .expect("restore");
        assert_eq!(later.readings, written[1..]);
    }

    #[test]
    fn old_days_are_removed_when_a_new_day_starts() {
        let dir = tempfile::tempdir().expect("dir");
        let mut journal = ReferenceJournal::open(dir.path()).expect("open");
        for time in [
            "2026-12-10T12:00:00Z",
            "2026-12-20T12:00:00Z",
            "2026-12-22T12:00:00Z",
        ] {
            journal
                .append(&reading(time, 46_000.0), TimeDelta::hours(48))
                .expect("append");
        }
        fs::write(dir.path().join("notes.txt"), "kept").expect("other file");
        let days = journal.days().expect("days");
        assert_eq!(
            days,
            vec![
                NaiveDate::from_ymd_opt(2026, 12, 20).expect("date"),
                NaiveDate::from_ymd_opt(2026, 12, 22).expect("date")
            ]
        );
        assert!(dir.path().join("notes.txt").exists());
    }
}
