//! Summary of an IAGA-2002 file without keeping its records: counts, time span, cadence and
//! per-element missing count, mean, minimum and maximum.

use chrono::{DateTime, NaiveDateTime, Utc};
use serde::{Deserialize, Serialize};

use super::error::IagaError;
use super::reader::IagaReader;
use super::record::{DataRecord, IagaHeader};

/// Statistics of one element column over the values present (markers excluded).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelStats {
    /// Element code, e.g. `H`.
    pub element: String,
    /// Records holding a marker: missing (`99999`) or not recorded (`88888`).
    pub missing: usize,
    /// `None` when no value is present.
    pub mean: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// Statistics of a whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IagaStats {
    /// IAGA code from the header, if it has one.
    pub station: Option<String>,
    pub records: usize,
    /// Element codes in column order.
    pub channels: Vec<String>,
    /// Earliest and latest record time (UT); `None` without records.
    pub start: Option<DateTime<Utc>>,
    pub end: Option<DateTime<Utc>>,
    /// The most common step between consecutive records, in seconds (the smaller step on a
    /// tie); `None` with fewer than two records.
    pub cadence_s: Option<f64>,
    /// One entry per element, in column order.
    pub per_channel: Vec<ChannelStats>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Channel {
    missing: usize,
    count: usize,
    sum: f64,
    min: f64,
    max: f64,
}

/// Accumulates statistics record by record.
#[derive(Debug, Clone, Default)]
pub struct StatsAccumulator {
    records: usize,
    start: Option<NaiveDateTime>,
    end: Option<NaiveDateTime>,
    previous: Option<NaiveDateTime>,
    /// (step in ms, occurrences): files have one or a few distinct steps, so a short list.
    steps: Vec<(i64, usize)>,
    channels: [Channel; 4],
}

impl StatsAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one record.
    pub fn add(&mut self, record: &DataRecord) {
        self.records += 1;
        let time = record.time;
        self.start = Some(self.start.map_or(time, |start| start.min(time)));
        self.end = Some(self.end.map_or(time, |end| end.max(time)));
        if let Some(previous) = self.previous {
            let step = (time - previous).num_milliseconds();
            match self.steps.iter_mut().find(|(s, _)| *s == step) {
                Some((_, count)) => *count += 1,
                None => self.steps.push((step, 1)),
            }
        }
        self.previous = Some(time);
        for (channel, value) in self.channels.iter_mut().zip(record.values) {
            match value.value() {
                Some(value) => {
                    if channel.count == 0 {
                        channel.min = value;
                        channel.max = value;
                    } else {
                        channel.min = channel.min.min(value);
                        channel.max = channel.max.max(value);
                    }
                    channel.count += 1;
                    channel.sum += value;
                }
                None => channel.missing += 1,
            }
        }
    }

    /// The statistics so far, named with the header's station and element codes.
    pub fn finish(&self, header: &IagaHeader) -> IagaStats {
        let cadence_ms = self
            .steps
            .iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            .map(|(step, _)| *step);
        IagaStats {
            station: header.station().map(str::to_string),
            records: self.records,
            channels: header.elements.to_vec(),
            start: self.start.map(|t| t.and_utc()),
            end: self.end.map(|t| t.and_utc()),
            cadence_s: cadence_ms.map(|ms| ms as f64 / 1000.0),
            per_channel: header
                .elements
                .iter()
                .zip(&self.channels)
                .map(|(element, channel)| {
                    let present = channel.count > 0;
                    ChannelStats {
                        element: element.clone(),
                        missing: channel.missing,
                        mean: present.then(|| channel.sum / channel.count as f64),
                        min: present.then_some(channel.min),
                        max: present.then_some(channel.max),
                    }
                })
                .collect(),
        }
    }
}

/// Statistics of an IAGA-2002 text, streaming over its records.
pub fn iaga_stats(input: &[u8]) -> Result<IagaStats, IagaError> {
    let mut reader = IagaReader::new(input)?;
    let mut accumulator = StatsAccumulator::new();
    for record in &mut reader {
        accumulator.add(&record?);
    }
    Ok(accumulator.finish(reader.header()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = " IAGA CODE              TST                                          |
DATE       TIME         DOY     TSTX      TSTY      TSTZ      TSTF   |
2020-01-01 00:00:00.000 001         1.00      5.00  99999.00  88888.00
2020-01-01 00:00:01.000 001         2.00     -5.00  99999.00  88888.00
2020-01-01 00:00:02.000 001         6.00      0.50  99999.00  88888.00
2020-01-01 00:00:04.000 001     99999.00      1.50  99999.00  88888.00
";

    #[test]
    fn counts_means_extremes_and_cadence() {
        let stats = iaga_stats(TEXT.as_bytes()).expect("valid");
        assert_eq!(stats.station.as_deref(), Some("TST"));
        assert_eq!(stats.records, 4);
        assert_eq!(stats.channels, ["X", "Y", "Z", "F"]);
        assert_eq!(
            stats.start.map(|t| t.to_rfc3339()).as_deref(),
            Some("2020-01-01T00:00:00+00:00")
        );
        assert_eq!(
            stats.end.map(|t| t.to_rfc3339()).as_deref(),
            Some("2020-01-01T00:00:04+00:00")
        );
        // Steps 1 s, 1 s, 2 s: the most common is 1 s.
        assert_eq!(stats.cadence_s, Some(1.0));
        let x = &stats.per_channel[0];
        assert_eq!((x.element.as_str(), x.missing), ("X", 1));
        assert_eq!((x.mean, x.min, x.max), (Some(3.0), Some(1.0), Some(6.0)));
        let y = &stats.per_channel[1];
        assert_eq!(y.missing, 0);
        assert_eq!((y.mean, y.min, y.max), (Some(0.5), Some(-5.0), Some(5.0)));
        for all_missing in &stats.per_channel[2..] {
            assert_eq!(all_missing.missing, 4);
            assert_eq!(
                (all_missing.mean, all_missing.min, all_missing.max),
                (None, None, None)
            );
        }
    }

    #[test]
    fn cadence_tie_takes_the_smaller_step_and_needs_two_records() {
        let lines: Vec<&str> = TEXT.lines().collect();
        // 00:00:01, 00:00:02, 00:00:04: steps of 1 s and 2 s once each.
        let tie = [lines[0], lines[1], lines[3], lines[4], lines[5]].join("\n");
        assert_eq!(
            iaga_stats(tie.as_bytes()).expect("valid").cadence_s,
            Some(1.0)
        );
        // 00:00:00, 00:00:02, 00:00:04: 2 s twice.
        let even = [lines[0], lines[1], lines[2], lines[4], lines[5]].join("\n");
        assert_eq!(
            iaga_stats(even.as_bytes()).expect("valid").cadence_s,
            Some(2.0)
        );
        let single = lines[..3].join("\n");
        let stats = iaga_stats(single.as_bytes()).expect("valid");
        assert_eq!((stats.records, stats.cadence_s), (1, None));
        let empty = lines[..2].join("\n");
        let stats = iaga_stats(empty.as_bytes()).expect("valid");
        assert_eq!(
            (stats.records, stats.start, stats.cadence_s),
            (0, None, None)
        );
        assert_eq!(stats.per_channel[0].mean, None);
    }

    #[test]
    fn errors_pass_through_with_their_line() {
        let text = format!("{TEXT}2020-01-01 00:00:05.000 002 1 2 3 4\n");
        let err = iaga_stats(text.as_bytes()).expect_err("wrong DOY");
        assert_eq!(err.line, 7);
    }
}
