//! `taratura decode FILE`: a raw LEMI-025 capture or a LemiBin recording as JSON Lines, one
//! object per 10 Hz sample, then one line of decoder statistics.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::Context;
use chrono::{DateTime, Datelike, TimeDelta, Timelike, Utc};
use clap::{Args, ValueEnum};
use serde::Serialize;
use taratura_shared::protocol::{
    ChecksumPolicy, DataFrame, DecoderConfig, DecoderStats, FrameDecoder, LemiBinReader,
    MismatchAction, RECORD_LEN,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InputFormat {
    /// Bytes as received from the serial line.
    Raw,
    /// MagPy/MARTAS LemiBin recording (header line + 169-byte records).
    Lemibin,
}

#[derive(Debug, Args)]
pub struct DecodeArgs {
    /// The file to decode.
    pub file: PathBuf,
    /// What the file holds.
    #[arg(long, value_enum, default_value_t = InputFormat::Raw)]
    pub format: InputFormat,
    /// Seconds between a frame's GPS mark and its first sample (the vendor says 0.3).
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    pub time_shift: f64,
    /// Check-byte verification: ignore, sum8, sum8-station, xor8, xor8-station or neg-sum8.
    #[arg(long, default_value = "ignore")]
    pub checksum: ChecksumPolicy,
    /// With a check-sum algorithm, still print frames whose check byte does not match (they
    /// are counted either way; by default they are dropped).
    #[arg(long)]
    pub keep_bad_checksum: bool,
}

/// What `decode` needs besides the bytes.
#[derive(Debug, Clone, Copy)]
pub struct DecodeOptions {
    pub format: InputFormat,
    pub time_shift: TimeDelta,
    pub config: DecoderConfig,
}

impl DecodeOptions {
    fn from_args(args: &DecodeArgs) -> anyhow::Result<Self> {
        Ok(Self {
            format: args.format,
            time_shift: time_shift(args.time_shift)?,
            config: DecoderConfig {
                checksum: args.checksum,
                on_checksum_mismatch: if args.keep_bad_checksum {
                    MismatchAction::Keep
                } else {
                    MismatchAction::Drop
                },
                ..DecoderConfig::default()
            },
        })
    }
}

/// The shift in seconds as a duration, rounded to the nanosecond; at most an hour either way.
fn time_shift(seconds: f64) -> anyhow::Result<TimeDelta> {
    if !seconds.is_finite() || seconds.abs() > 3600.0 {
        anyhow::bail!("--time-shift {seconds} must be a number of seconds within ±3600");
    }
    Ok(TimeDelta::nanoseconds((seconds * 1e9).round() as i64))
}

pub fn run(args: DecodeArgs) -> anyhow::Result<()> {
    let options = DecodeOptions::from_args(&args)?;
    let bytes =
        std::fs::read(&args.file).with_context(|| format!("reading {}", args.file.display()))?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::with_capacity(1 << 16, stdout.lock());
    decode(&bytes, &options, &mut out).with_context(|| args.file.display().to_string())?;
    out.flush().context("writing to stdout")?;
    Ok(())
}

/// One output line per sample. Field order is the documented key order.
#[derive(Serialize)]
struct SampleLine<'a> {
    time: &'a str,
    station: u8,
    variation_nt: [f64; 3],
    bias_nt: [f64; 3],
    field_nt: [f64; 3],
    dac: [i16; 3],
    temp_sensor_c: f64,
    temp_electronics_c: f64,
    supply_v: f64,
    gps: &'a str,
}

#[derive(Serialize)]
struct StatsLine {
    stats: Stats,
}

#[derive(Serialize)]
struct Stats {
    frames: u64,
    samples: u64,
    skipped_bytes: u64,
    resyncs: u64,
    checksum_mismatches: u64,
}

/// Decodes `bytes` and writes the JSON Lines to `out`; returns the statistics it printed last.
pub fn decode(
    bytes: &[u8],
    options: &DecodeOptions,
    out: &mut impl Write,
) -> anyhow::Result<DecoderStats> {
    let mut writer = SampleWriter {
        out,
        time: String::with_capacity(32),
        shift: options.time_shift,
    };
    let stats = match options.format {
        InputFormat::Raw => decode_raw(bytes, options, &mut writer)?,
        InputFormat::Lemibin => decode_lemibin(bytes, options, &mut writer)?,
    };
    let line = StatsLine {
        stats: Stats {
            frames: stats.frames,
            samples: stats.frames * 10,
            skipped_bytes: stats.skipped_bytes,
            resyncs: stats.resyncs,
            checksum_mismatches: stats.checksum_mismatches,
        },
    };
    serde_json::to_writer(&mut *writer.out, &line)?;
    writer.out.write_all(b"\n")?;
    Ok(stats)
}

fn decode_raw<W: Write>(
    bytes: &[u8],
    options: &DecodeOptions,
    writer: &mut SampleWriter<'_, W>,
) -> anyhow::Result<DecoderStats> {
    let mut decoder = FrameDecoder::new(options.config);
    let mut rest = bytes;
    loop {
        let step = decoder.decode_slice(rest);
        rest = &rest[step.consumed..];
        match step.frame {
            Some(frame) => writer.frame(&frame)?,
            None => break,
        }
    }
    decoder.end_of_input(rest.len());
    Ok(decoder.stats())
}

/// LemiBin records are aligned by construction: no resync. A record whose check byte fails
/// under a verifying policy is counted and, unless kept, skipped (its 169 bytes counted as
/// skipped). A truncated or unbelievable record is an error.
fn decode_lemibin<W: Write>(
    bytes: &[u8],
    options: &DecodeOptions,
    writer: &mut SampleWriter<'_, W>,
) -> anyhow::Result<DecoderStats> {
    let reader = LemiBinReader::with_plausibility(bytes, options.config.plausibility)?;
    let mut stats = DecoderStats::default();
    for record in reader {
        let frame = record?.frame;
        if let ChecksumPolicy::Verify(algorithm) = options.config.checksum
            && !frame.checksum_matches(algorithm)
        {
            stats.checksum_mismatches += 1;
            if options.config.on_checksum_mismatch == MismatchAction::Drop {
                stats.skipped_bytes += RECORD_LEN as u64;
                continue;
            }
        }
        writer.frame(&frame)?;
        stats.frames += 1;
    }
    Ok(stats)
}

struct SampleWriter<'a, W: Write> {
    out: &'a mut W,
    /// Reused for every time stamp.
    time: String,
    shift: TimeDelta,
}

impl<W: Write> SampleWriter<'_, W> {
    fn frame(&mut self, frame: &DataFrame) -> anyhow::Result<()> {
        let samples = frame
            .samples(self.shift)
            .with_context(|| format!("frame of {}", frame.time_mark))?;
        let mut gps = [0u8; 4];
        let gps = frame.gps.letter().encode_utf8(&mut gps);
        for sample in &samples {
            self.time.clear();
            write_iso_time(&mut self.time, &sample.time);
            let line = SampleLine {
                time: &self.time,
                station: frame.station,
                variation_nt: sample.variation_nt,
                bias_nt: sample.bias_nt,
                field_nt: sample.field_nt,
                dac: frame.dac_codes,
                temp_sensor_c: frame.temp_sensor_c(),
                temp_electronics_c: frame.temp_electronics_c(),
                supply_v: frame.supply_v(),
                gps,
            };
            serde_json::to_writer(&mut *self.out, &line)?;
            self.out.write_all(b"\n")?;
        }
        Ok(())
    }
}

/// ISO 8601 UTC with as many decimals as the time needs, at least one:
/// `2026-12-12T05:25:54.7Z`, or `.75Z` / `.123456Z` when a shift is not a multiple of 0.1 s.
fn write_iso_time(out: &mut String, time: &DateTime<Utc>) {
    use std::fmt::Write as _;
    // A leap second shows as nanoseconds ≥ 10⁹; samples never fall on one, but stay in range.
    let mut fraction = time.nanosecond() % 1_000_000_000;
    let mut digits = 9;
    while digits > 1 && fraction.is_multiple_of(10) {
        fraction /= 10;
        digits -= 1;
    }
    // Writing to a String cannot fail.
    let _ = write!(
        out,
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:0digits$}Z",
        time.year(),
        time.month(),
        time.day(),
        time.hour(),
        time.minute(),
        time.second(),
        fraction,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::NaiveDate;
    use taratura_shared::protocol::{
        AcquisitionMode, ChecksumAlgorithm, GpsStatus, InstrumentTime, LemiBinHeader,
        LemiBinRecord, PcTime,
    };

    fn frame(second: u8) -> DataFrame {
        let mut readings_ut = [[0f32; 3]; 10];
        for (i, reading) in readings_ut.iter_mut().enumerate() {
            *reading = [1.5 + i as f32, -2.25, 0.125];
        }
        DataFrame {
            station: 22,
            time_mark: InstrumentTime::new(26, 12, 12, 5, 25, second).expect("two digits"),
            temp_sensor_raw: 2345,
            temp_electronics_raw: -150,
            dac_codes: [1000, -1000, 32767],
            bias_raw: [400, -4000, 1],
            reserved: 0,
            readings_ut,
            mode: AcquisitionMode::FlashAndPc,
            free_flash_percent: 87,
            supply_raw: 123,
            gps: GpsStatus::Passive,
            checksum: 0,
        }
        .with_checksum(ChecksumAlgorithm::Sum8)
    }

    fn options(format: InputFormat) -> DecodeOptions {
        DecodeOptions {
            format,
            time_shift: TimeDelta::milliseconds(300),
            config: DecoderConfig::default(),
        }
    }

    fn run_decode(bytes: &[u8], options: &DecodeOptions) -> Vec<serde_json::Value> {
        let mut out = Vec::new();
        decode(bytes, options, &mut out).expect("decodes");
        String::from_utf8(out)
            .expect("UTF-8")
            .lines()
            .map(|line| serde_json::from_str(line).expect("one JSON object per line"))
            .collect()
    }

    #[test]
    fn one_line_per_sample_then_stats() {
        let mut bytes = b"noise L0".to_vec();
        bytes.extend_from_slice(&frame(55).encode());
        bytes.extend_from_slice(&frame(56).encode());
        let lines = run_decode(&bytes, &options(InputFormat::Raw));
        assert_eq!(lines.len(), 21);
        let first = &lines[0];
        assert_eq!(first["time"], "2026-12-12T05:25:54.7Z");
        assert_eq!(first["station"], 22);
        assert_eq!(
            first["variation_nt"],
            serde_json::json!([1500.0, -2250.0, 125.0])
        );
        assert_eq!(first["bias_nt"], serde_json::json!([1000.0, -10000.0, 2.5]));
        assert_eq!(first["field_nt"], serde_json::json!([500.0, 7750.0, 122.5]));
        assert_eq!(first["dac"], serde_json::json!([1000, -1000, 32767]));
        assert_eq!(first["temp_sensor_c"], 23.45);
        assert_eq!(first["temp_electronics_c"], -1.5);
        assert_eq!(first["supply_v"], 12.3);
        assert_eq!(first["gps"], "P");
        assert_eq!(lines[9]["time"], "2026-12-12T05:25:55.6Z");
        assert_eq!(lines[9]["variation_nt"][0], 10500.0);
        assert_eq!(lines[10]["time"], "2026-12-12T05:25:55.7Z");
        assert_eq!(
            lines[20],
            serde_json::json!({"stats": {"frames": 2, "samples": 20, "skipped_bytes": 8,
                "resyncs": 1, "checksum_mismatches": 0}})
        );
    }

    #[test]
    fn key_order_is_the_documented_one() {
        let mut out = Vec::new();
        decode(&frame(1).encode(), &options(InputFormat::Raw), &mut out).expect("decodes");
        let text = String::from_utf8(out).expect("UTF-8");
        let first = text.lines().next().expect("a sample line");
        let keys = [
            "time",
            "station",
            "variation_nt",
            "bias_nt",
            "field_nt",
            "dac",
            "temp_sensor_c",
            "temp_electronics_c",
            "supply_v",
            "gps",
        ];
        let positions: Vec<_> = keys
            .iter()
            .map(|key| first.find(&format!("\"{key}\"")).expect("key present"))
            .collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]), "{first}");
    }

    #[test]
    fn checksum_verification_counts_and_drops() {
        let mut bad = frame(2).encode();
        bad[152] ^= 0xFF;
        let bytes = [frame(1).encode(), bad].concat();
        let mut verify = options(InputFormat::Raw);
        verify.config.checksum = ChecksumPolicy::Verify(ChecksumAlgorithm::Sum8);
        let lines = run_decode(&bytes, &verify);
        assert_eq!(lines.len(), 11);
        assert_eq!(lines[10]["stats"]["checksum_mismatches"], 1);
        assert_eq!(lines[10]["stats"]["skipped_bytes"], 153);
        verify.config.on_checksum_mismatch = MismatchAction::Keep;
        let lines = run_decode(&bytes, &verify);
        assert_eq!(lines.len(), 21);
        assert_eq!(lines[20]["stats"]["checksum_mismatches"], 1);
    }

    #[test]
    fn lemibin_input() {
        let mut bytes = LemiBinHeader::new("LEMI025_22_0003")
            .expect("valid id")
            .encode()
            .into_bytes();
        let received = NaiveDate::from_ymd_opt(2026, 12, 12)
            .and_then(|d| d.and_hms_micro_opt(5, 25, 56, 10))
            .expect("valid")
            .and_utc();
        for second in [55, 56, 57] {
            let record = LemiBinRecord {
                frame: frame(second),
                pc_time: PcTime::from_utc(&received).expect("in range"),
            };
            bytes.extend_from_slice(&record.encode());
        }
        let lines = run_decode(&bytes, &options(InputFormat::Lemibin));
        assert_eq!(lines.len(), 31);
        assert_eq!(lines[20]["time"], "2026-12-12T05:25:56.7Z");
        assert_eq!(lines[30]["stats"]["frames"], 3);
        assert_eq!(lines[30]["stats"]["samples"], 30);

        let mut out = Vec::new();
        let cut = &bytes[..bytes.len() - 1];
        let err = decode(cut, &options(InputFormat::Lemibin), &mut out).expect_err("truncated");
        let offset = bytes.len() - 169;
        assert!(
            err.to_string().contains(&format!("offset {offset}")),
            "{err}"
        );
    }

    #[test]
    fn iso_time_keeps_the_needed_decimals() {
        let time = |millis: u32| {
            NaiveDate::from_ymd_opt(2026, 12, 12)
                .and_then(|d| d.and_hms_milli_opt(5, 25, 54, millis))
                .expect("valid")
                .and_utc()
        };
        let text = |t: &DateTime<Utc>| {
            let mut s = String::new();
            write_iso_time(&mut s, t);
            s
        };
        assert_eq!(text(&time(700)), "2026-12-12T05:25:54.7Z");
        assert_eq!(text(&time(0)), "2026-12-12T05:25:54.0Z");
        assert_eq!(text(&time(750)), "2026-12-12T05:25:54.75Z");
        assert_eq!(text(&time(1)), "2026-12-12T05:25:54.001Z");
    }

    #[test]
    fn time_shift_is_checked() {
        assert_eq!(
            time_shift(0.3).expect("valid"),
            TimeDelta::milliseconds(300)
        );
        assert_eq!(
            time_shift(-0.05).expect("valid"),
            TimeDelta::milliseconds(-50)
        );
        assert!(time_shift(f64::NAN).is_err());
        assert!(time_shift(7200.0).is_err());
    }
}
