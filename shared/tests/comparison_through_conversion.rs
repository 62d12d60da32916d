//! Part 3 end to end in the core: synthetic 10 Hz readings of a known field by two instruments
//! — the candidate with a known scale ratio and offset, gaps and a spike; the reference with
//! its own noise — each converted to 1-second IAGA-2002 by the conversion the product uses
//! (`convert::to_iaga`), written and read back as text, and compared (`compare_iaga`). The
//! true ratio must lie within the stated standard error as often as the error claims.

use chrono::{DateTime, TimeDelta, Utc};
use taratura_shared::comparison::{ElementPair, compare_iaga};
use taratura_shared::convert::{Cadence, FieldSample, Provenance, to_iaga};
use taratura_shared::iaga::{IagaFile, parse_iaga, write_iaga};

/// SplitMix64 with Box–Muller: reproducible draws without a dependency.
struct Draws(u64);

impl Draws {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let u = self.uniform(f64::MIN_POSITIVE, 1.0);
        let v = self.uniform(0.0, 1.0);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn provenance(code: &str) -> Provenance {
    Provenance {
        station_code: code.into(),
        station_name: code.into(),
        source: "test".into(),
        latitude: None,
        longitude: None,
        elevation_m: None,
        sensor_id: "LEMI025_22_0003".into(),
        instrument_station: Some(22),
    }
}

/// One scenario: what was drawn, and the two converted files.
struct Scenario {
    ratio: f64,
    gap_seconds: usize,
    reference: IagaFile,
    candidate: IagaFile,
}

impl Scenario {
    /// Both files as text, read back: what a user would compare.
    fn through_text(&self) -> (IagaFile, IagaFile) {
        let text = |file: &IagaFile| write_iaga(&file.header, &file.records).expect("writes");
        let read = |text: String| parse_iaga(text.as_bytes()).expect("reads back");
        (read(text(&self.reference)), read(text(&self.candidate)))
    }
}

/// `minutes` of a field varying by a few tens of nT (a disturbed hour: a wave and a random
/// walk), read at 10 Hz by both instruments.
fn scenario(draws: &mut Draws, minutes: i64) -> Scenario {
    let ratio = draws.uniform(0.999, 1.001);
    let offset = draws.uniform(-20.0, 20.0);
    let amplitude = draws.uniform(5.0, 60.0);
    let period_s = draws.uniform(900.0, 3600.0);
    let phase = draws.uniform(0.0, std::f64::consts::TAU);
    let noise = [0.005, 0.01, 0.03][(draws.next_u64() % 3) as usize];
    let walk_step = draws.uniform(0.0, 0.01);
    // Gaps of the candidate (a cable pulled, frames lost): 1 to 3, each 2 s to 2 min.
    let tenths = minutes * 600;
    let mut gaps = Vec::new();
    for _ in 0..1 + draws.next_u64() % 3 {
        let start = (draws.next_u64() % tenths as u64) as i64;
        let length = 20 + (draws.next_u64() % 1200) as i64;
        gaps.push(start..start + length);
    }
    // One spike of the candidate: a single 10 Hz reading off by 200 nT.
    let spike_at = (draws.next_u64() % tenths as u64) as i64;

    let day = DateTime::<Utc>::UNIX_EPOCH + TimeDelta::days(20_800) + TimeDelta::hours(10);
    let mut walk = 0.0;
    let (mut reference, mut candidate) = (Vec::new(), Vec::new());
    for tenth in 0..tenths {
        walk += walk_step * draws.gauss();
        let t = tenth as f64 / 10.0;
        let wave = amplitude * (std::f64::consts::TAU * t / period_s + phase).sin();
        let field = [
            21_000.0 + wave + walk,
            150.0 - wave / 3.0,
            43_000.0 + wave / 2.0,
        ];
        let time = day + TimeDelta::milliseconds(tenth * 100);
        reference.push(FieldSample {
            time,
            field_nt: field.map(|f| f + noise * draws.gauss()),
        });
        if gaps.iter().any(|gap| gap.contains(&tenth)) {
            continue;
        }
        let mut measured = field.map(|f| ratio * f + offset + noise * draws.gauss());
        if tenth == spike_at {
            measured[0] += 200.0;
        }
        candidate.push(FieldSample {
            time,
            field_nt: measured,
        });
    }
    let convert = |samples: &[FieldSample], code: &str| {
        let converted = to_iaga(samples, Cadence::Second, &provenance(code)).expect("converts");
        IagaFile {
            header: converted.header,
            records: converted.records,
        }
    };
    Scenario {
        ratio,
        gap_seconds: gaps.iter().map(|g| g.end - g.start).sum::<i64>() as usize / 10,
        // Both at the observatory: the comparison refuses files of different stations.
        reference: convert(&reference, "LAQ"),
        candidate: convert(&candidate, "LAQ"),
    }
}

fn x_pair() -> Vec<ElementPair> {
    vec![ElementPair {
        reference: "X".into(),
        candidate: "X".into(),
    }]
}

#[test]
fn gaps_stay_missing_and_the_ratio_is_recovered_through_conversion() {
    let mut draws = Draws(0xC0DE_0011);
    let s = scenario(&mut draws, 60);
    let (reference, candidate) = s.through_text();
    let present = |file: &IagaFile| {
        file.records
            .iter()
            .filter(|r| r.values[0].value().is_some())
            .count()
    };
    // A whole day of records, the recorded hour present (less its first and last second,
    // whose windows are cut by the recording's ends); the candidate less its gaps.
    assert_eq!(reference.records.len(), 86_400);
    let hour = present(&reference);
    assert!((3598..=3600).contains(&hour), "{hour}");
    let missing = hour - present(&candidate);
    assert!(
        missing >= s.gap_seconds.saturating_sub(2) && missing <= s.gap_seconds + 6 * 3,
        "{missing} seconds missing for {} seconds of gaps",
        s.gap_seconds
    );
    let report = compare_iaga(&reference, &candidate, &x_pair()).expect("compares");
    let x = &report.elements[0].stats;
    let z = (x.scale_ratio - s.ratio) / x.scale_ratio_std_error;
    assert!(x.resolvable, "{}", x.verdict);
    assert!(
        z.abs() <= 3.0,
        "ratio {} ± {} for {}: z {z}",
        x.scale_ratio,
        x.scale_ratio_std_error,
        s.ratio
    );
}

#[test]
fn the_stated_error_is_calibrated_through_conversion() {
    let mut draws = Draws(0xC0DE_0012);
    let trials = 200;
    let mut within = 0;
    let mut worst: f64 = 0.0;
    for _ in 0..trials {
        let s = scenario(&mut draws, 20);
        let report = compare_iaga(&s.reference, &s.candidate, &x_pair()).expect("compares");
        let x = &report.elements[0].stats;
        let z = (x.scale_ratio - s.ratio) / x.scale_ratio_std_error;
        worst = worst.max(z.abs());
        if z.abs() <= 2.0 {
            within += 1;
        }
    }
    let share = within as f64 / trials as f64;
    eprintln!("{within} of {trials} within ±2 standard errors (worst |z| {worst:.2})");
    assert!(
        (0.91..=0.99).contains(&share),
        "{within} of {trials} within ±2 standard errors (worst |z| {worst:.1})"
    );
}
