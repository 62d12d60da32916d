//! Comparing two IAGA-2002 files element by element: the numbers beside part 3's overlay
//! plots.

use chrono::{DateTime, NaiveDateTime, Utc};
use serde::{Deserialize, Serialize};

use super::cadence::at_common_cadence;
use super::component::{ComponentComparison, Precision, compare_timed};
use super::error::ComparisonError;
use crate::iaga::IagaFile;

/// Which column of the reference is compared with which column of the candidate.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ElementPair {
    pub reference: String,
    pub candidate: String,
}

impl std::str::FromStr for ElementPair {
    type Err = String;

    /// `H` (the same code in both files) or `H=X` (reference `H` against candidate `X`).
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (reference, candidate) = text.split_once('=').unwrap_or((text, text));
        let (reference, candidate) = (reference.trim(), candidate.trim());
        if reference.is_empty() || candidate.is_empty() {
            return Err(format!(
                "'{text}' is not an element pair: write a code (H) or reference=candidate (H=X)"
            ));
        }
        Ok(ElementPair {
            reference: reference.to_string(),
            candidate: candidate.to_string(),
        })
    }
}

/// One compared column pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(not(feature = "lean-decode"), derive(Deserialize))]
pub struct ElementComparison {
    pub reference_element: String,
    pub candidate_element: String,
    #[serde(flatten)]
    pub stats: ComponentComparison,
}

/// The browser's decoder (see `crate::lean_de`): the two names and the statistics each decoded
/// from the object's text, where the other's keys are unknown ones they ignore, instead of
/// through serde's Content buffer, which `flatten` needs.
#[cfg(feature = "lean-decode")]
impl<'de> Deserialize<'de> for ElementComparison {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Names {
            reference_element: String,
            candidate_element: String,
        }
        let raw = Box::<serde_json::value::RawValue>::deserialize(deserializer)?;
        let decode = || -> serde_json::Result<ElementComparison> {
            let Names {
                reference_element,
                candidate_element,
            } = crate::lean_de::from_str(raw.get())?;
            Ok(ElementComparison {
                reference_element,
                candidate_element,
                stats: crate::lean_de::from_str(raw.get())?,
            })
        };
        decode().map_err(serde::de::Error::custom)
    }
}

/// An element shared by both files that could not be compared, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedElement {
    pub element: String,
    pub reason: String,
}

/// The comparison of a candidate file with a reference file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparisonReport {
    pub reference_station: Option<String>,
    pub candidate_station: Option<String>,
    /// The interval both files cover (UT).
    pub start: Option<DateTime<Utc>>,
    pub end: Option<DateTime<Utc>>,
    pub elements: Vec<ElementComparison>,
    /// Shared elements left out (only when the pairs were not named): e.g. an F column that is
    /// all 99999 in one file.
    #[serde(default)]
    pub skipped: Vec<SkippedElement>,
    /// What was done to bring the two to one cadence, in words (a 1-second file filtered to
    /// minutes against a 1-minute one); `None` when they were paired as they are.
    #[serde(default)]
    pub cadence_note: Option<String>,
}

/// Compares `candidate` with `reference` for each pair, or — with no pairs given — for every
/// element code the two files share, in the reference's column order.
///
/// Named pairs must all compare; found ones that cannot (too few values, a flat reference)
/// are listed in [`ComparisonReport::skipped`], and only when none compares is it an error.
/// Each file must be in time order, and the two must overlap in time. The resolution of each
/// column is found from its values (two decimals in IAGA-2002: 0.01); the tolerance is the
/// default 5·10⁻⁴.
pub fn compare_iaga(
    reference: &IagaFile,
    candidate: &IagaFile,
    pairs: &[ElementPair],
) -> Result<ComparisonReport, ComparisonError> {
    compare_iaga_with(reference, candidate, pairs, &Precision::default())
}

/// [`compare_iaga`] with given resolutions (a resolution given applies to every column of
/// that file) and tolerance.
pub fn compare_iaga_with(
    reference: &IagaFile,
    candidate: &IagaFile,
    pairs: &[ElementPair],
    precision: &Precision,
) -> Result<ComparisonReport, ComparisonError> {
    compare_iaga_running(reference, candidate, pairs, precision, one_after_another)
}

/// Runs the element comparisons in order, one after the other: what [`compare_iaga_with`]
/// does, and all the browser can do.
pub fn one_after_another(jobs: Vec<ElementJob<'_>>) -> Vec<ElementOutcome> {
    jobs.into_iter().map(ElementJob::run).collect()
}

/// One element's comparison, ready to run: independent of the others, so a caller with
/// threads may run several at once (each pairs and sorts a whole day of values).
#[derive(Debug, Clone)]
pub struct ElementJob<'a> {
    reference: &'a IagaFile,
    candidate: &'a IagaFile,
    column_r: usize,
    column_c: usize,
    name: String,
    precision: Precision,
}

/// What one [`ElementJob`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementOutcome {
    name: String,
    result: Result<ElementComparison, ComparisonError>,
}

impl ElementJob<'_> {
    /// Pairs the two columns by time and compares them.
    pub fn run(self) -> ElementOutcome {
        let capacity = self
            .reference
            .records
            .len()
            .min(self.candidate.records.len());
        let (mut x, mut y) = (Vec::with_capacity(capacity), Vec::with_capacity(capacity));
        let mut t = Vec::with_capacity(capacity);
        let mut origin = None;
        both_present(
            self.reference,
            self.candidate,
            self.column_r,
            self.column_c,
            |time, r, c| {
                let origin = *origin.get_or_insert(time);
                let seconds = (time - origin).as_seconds_f64();
                // A time stamp repeated in both files pairs once.
                if t.last().is_none_or(|&last| seconds > last) {
                    t.push(seconds);
                    x.push(r);
                    y.push(c);
                }
            },
        );
        let precision = Precision {
            reference_resolution: self
                .precision
                .reference_resolution
                .or_else(|| Some(column_resolution(self.reference, self.column_r))),
            candidate_resolution: self
                .precision
                .candidate_resolution
                .or_else(|| Some(column_resolution(self.candidate, self.column_c))),
            ..self.precision
        };
        let result = compare_timed(&self.name, Some(&t), &x, &y, &precision).map(|stats| {
            ElementComparison {
                reference_element: self.reference.header.elements[self.column_r].clone(),
                candidate_element: self.candidate.header.elements[self.column_c].clone(),
                stats,
            }
        });
        ElementOutcome {
            name: self.name,
            result,
        }
    }
}

/// [`compare_iaga_with`], with the element comparisons run by `run_jobs`, which must return
/// one outcome per job in the jobs' order ([`one_after_another`], or on threads: the command
/// line compares a day's three or four elements at once). The report is the same either way.
pub fn compare_iaga_running(
    reference: &IagaFile,
    candidate: &IagaFile,
    pairs: &[ElementPair],
    precision: &Precision,
    run_jobs: impl FnOnce(Vec<ElementJob<'_>>) -> Vec<ElementOutcome>,
) -> Result<ComparisonReport, ComparisonError> {
    if let (Some(r), Some(c)) = (reference.header.station(), candidate.header.station())
        && !precision.any_station
        && !r.trim().eq_ignore_ascii_case(c.trim())
    {
        return Err(ComparisonError::DifferentStations {
            reference: r.trim().to_string(),
            candidate: c.trim().to_string(),
        });
    }
    let (mut reference_span, mut candidate_span) =
        (span(reference, "reference")?, span(candidate, "candidate")?);
    let (reference, candidate, cadence_note) = at_common_cadence(reference, candidate);
    // A file filtered to minutes is checked again (its own span); one left as it is, not.
    if let std::borrow::Cow::Owned(filtered) = &reference {
        reference_span = span(filtered, "reference")?;
    }
    if let std::borrow::Cow::Owned(filtered) = &candidate {
        candidate_span = span(filtered, "candidate")?;
    }
    let (reference, candidate) = (reference.as_ref(), candidate.as_ref());
    let start = reference_span.0.max(candidate_span.0);
    let end = reference_span.1.min(candidate_span.1);
    if start > end {
        return Err(ComparisonError::NoOverlap {
            reference: describe_span(reference_span),
            candidate: describe_span(candidate_span),
        });
    }
    let named = !pairs.is_empty();
    let pairs = if named {
        pairs.to_vec()
    } else {
        common_elements(reference, candidate)?
    };
    let mut jobs = Vec::with_capacity(pairs.len());
    for pair in &pairs {
        jobs.push(ElementJob {
            reference,
            candidate,
            column_r: column(reference, "reference", &pair.reference)?,
            column_c: column(candidate, "candidate", &pair.candidate)?,
            name: if pair.reference == pair.candidate {
                pair.reference.clone()
            } else {
                format!("{}={}", pair.reference, pair.candidate)
            },
            precision: *precision,
        });
    }
    let job_count = jobs.len();
    let outcomes = run_jobs(jobs);
    if outcomes.len() != job_count {
        return Err(ComparisonError::LostElements {
            expected: job_count,
            returned: outcomes.len(),
        });
    }
    let mut elements = Vec::with_capacity(job_count);
    let mut skipped = Vec::new();
    for outcome in outcomes {
        match outcome.result {
            Ok(element) => elements.push(element),
            Err(error) if !named => skipped.push(SkippedElement {
                element: outcome.name,
                reason: error.to_string(),
            }),
            Err(error) => return Err(error),
        }
    }
    if elements.is_empty() {
        return Err(if skipped.is_empty() {
            ComparisonError::NoPairs
        } else {
            ComparisonError::NothingComparable {
                reasons: skipped
                    .iter()
                    .map(|s| s.reason.as_str())
                    .collect::<Vec<_>>()
                    .join("; "),
            }
        });
    }
    Ok(ComparisonReport {
        reference_station: reference.header.station().map(str::to_string),
        candidate_station: candidate.header.station().map(str::to_string),
        start: Some(start.and_utc()),
        end: Some(end.and_utc()),
        elements,
        skipped,
        cadence_note,
    })
}

/// One instant both files have a value of a compared pair at: what the overlay and the
/// difference plots draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedSample {
    pub time: NaiveDateTime,
    pub reference: f64,
    pub candidate: f64,
}

/// The paired values of `pair` with their times, in time order: the same pairing as
/// [`compare_iaga_with`] (exact time stamps, both values present, a repeated time stamp
/// counted once, a 1-second file filtered to minutes against a 1-minute one), so the plots show exactly the points the statistics were computed from.
pub fn paired_series(
    reference: &IagaFile,
    candidate: &IagaFile,
    pair: &ElementPair,
) -> Result<Vec<PairedSample>, ComparisonError> {
    span(reference, "reference")?;
    span(candidate, "candidate")?;
    let (reference, candidate, _) = at_common_cadence(reference, candidate);
    let (reference, candidate) = (reference.as_ref(), candidate.as_ref());
    let column_r = column(reference, "reference", &pair.reference)?;
    let column_c = column(candidate, "candidate", &pair.candidate)?;
    let mut paired = Vec::with_capacity(reference.records.len().min(candidate.records.len()));
    both_present(reference, candidate, column_r, column_c, |time, r, c| {
        paired.push(PairedSample {
            time,
            reference: r,
            candidate: c,
        });
    });
    Ok(paired)
}

/// Calls `pair` with each time both files have a value in their column, in time order: a merge
/// join, as both files are strictly in time order (checked by [`span`] before any pairing).
fn both_present(
    reference: &IagaFile,
    candidate: &IagaFile,
    column_r: usize,
    column_c: usize,
    mut pair: impl FnMut(NaiveDateTime, f64, f64),
) {
    let (r, c) = (&reference.records, &candidate.records);
    let (mut i, mut j) = (0, 0);
    while i < r.len() && j < c.len() {
        match r[i].time.cmp(&c[j].time) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if let (Some(x), Some(y)) =
                    (r[i].values[column_r].value(), c[j].values[column_c].value())
                {
                    pair(r[i].time, x, y);
                }
                i += 1;
                j += 1;
            }
        }
    }
}

fn common_elements(
    reference: &IagaFile,
    candidate: &IagaFile,
) -> Result<Vec<ElementPair>, ComparisonError> {
    let common: Vec<ElementPair> = reference
        .header
        .elements
        .iter()
        .filter(|code| {
            candidate
                .header
                .elements
                .iter()
                .any(|other| other.eq_ignore_ascii_case(code))
        })
        .map(|code| ElementPair {
            reference: code.clone(),
            candidate: code.clone(),
        })
        .collect();
    if common.is_empty() {
        Err(ComparisonError::NoCommonElement {
            reference: reference.header.elements.join(","),
            candidate: candidate.header.elements.join(","),
        })
    } else {
        Ok(common)
    }
}

fn column(file: &IagaFile, series: &'static str, code: &str) -> Result<usize, ComparisonError> {
    file.header
        .elements
        .iter()
        .position(|element| element.eq_ignore_ascii_case(code))
        .ok_or_else(|| ComparisonError::UnknownElement {
            series,
            element: code.to_string(),
            available: file.header.elements.join(","),
        })
}

/// The resolution of a column over all its values, not only the paired ones (a few pairs
/// could sit on a coarser grid by chance).
fn column_resolution(file: &IagaFile, column: usize) -> f64 {
    let values: Vec<f64> = file
        .records
        .iter()
        .filter_map(|record| record.values[column].value())
        .collect();
    super::component::detect_resolution(&values)
}

/// First and last record time, checking the records are in time order (a merge of two files
/// or a clock step would otherwise pair the wrong samples without a word).
fn span(
    file: &IagaFile,
    series: &'static str,
) -> Result<(NaiveDateTime, NaiveDateTime), ComparisonError> {
    let (Some(first), Some(last)) = (file.records.first(), file.records.last()) else {
        return Err(ComparisonError::NoRecords { series });
    };
    for (i, pair) in file.records.windows(2).enumerate() {
        if pair[1].time <= pair[0].time {
            return Err(ComparisonError::NotInTimeOrder {
                series,
                record: i + 2,
                time: pair[1].time.to_string(),
                previous: pair[0].time.to_string(),
            });
        }
    }
    Ok((first.time, last.time))
}

fn describe_span((first, last): (NaiveDateTime, NaiveDateTime)) -> String {
    format!("{first} – {last} UT")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iaga::{DataRecord, IagaHeader, IagaValue, parse_iaga, write_iaga};

    fn file(elements: [&str; 4], start_minute: i64, values: impl Fn(i64) -> [f64; 4]) -> IagaFile {
        let records = crate::iaga::STANDARD_LABELS
            .iter()
            .map(|&label| crate::iaga::HeaderRecord {
                label: label.into(),
                value: match label {
                    "Format" => "IAGA-2002",
                    "IAGA CODE" => "TST",
                    _ => "test",
                }
                .into(),
            })
            .collect();
        let header = IagaHeader::new(records, vec![], elements.map(String::from));
        let base = chrono::NaiveDate::from_ymd_opt(2015, 3, 25)
            .and_then(|d| d.and_hms_opt(0, 0, 0))
            .expect("date");
        let records = (start_minute..start_minute + 600)
            .map(|m| {
                DataRecord::new(
                    base + chrono::Duration::minutes(m),
                    values(m).map(IagaValue::from_number),
                )
            })
            .collect();
        IagaFile { header, records }
    }

    fn wave(m: i64) -> f64 {
        30.0 * (m as f64 / 90.0).sin()
    }

    #[test]
    fn files_of_different_stations_are_refused_unless_allowed() {
        let reference = file(["X", "Y", "Z", "F"], 0, |m| {
            [20_000.0 + m as f64, 0.0, 0.0, 0.0]
        });
        let mut candidate = reference.clone();
        for record in &mut candidate.header.records {
            if record.label == "IAGA CODE" {
                record.value = "LAQ".into();
            }
        }
        let error = compare_iaga(&reference, &candidate, &[]).map_err(|e| e.to_string());
        assert_eq!(
            error,
            Err(
                "the reference is from station TST but the candidate from LAQ: the files are not \
                 from the same observatory (if that is meant, allow different stations)"
                    .to_string()
            )
        );
        let allowed = Precision {
            any_station: true,
            ..Precision::default()
        };
        let report = compare_iaga_with(&reference, &candidate, &[], &allowed).expect("allowed");
        assert_eq!(report.candidate_station.as_deref(), Some("LAQ"));
    }

    #[test]
    fn the_plotted_pairs_are_the_compared_ones() {
        let reference = file(["X", "Y", "Z", "F"], 0, |m| {
            [22_000.0 + wave(m), 150.0, 41_000.0, 99_999.0]
        });
        // Starts 100 minutes later, and has a gap in X at minute 200.
        let candidate = file(["X", "Y", "Z", "F"], 100, |m| {
            let x = if m == 200 {
                99_999.0
            } else {
                22_003.0 + wave(m) * 1.0005
            };
            [x, 150.0, 41_000.0, 99_999.0]
        });
        let pair: ElementPair = "X".parse().expect("pair");
        let paired = paired_series(&reference, &candidate, &pair).expect("paired");
        let report =
            compare_iaga(&reference, &candidate, std::slice::from_ref(&pair)).expect("report");
        assert_eq!(paired.len(), report.elements[0].stats.pairs);
        assert_eq!(paired.len(), 500 - 1);
        assert!(paired.windows(2).all(|w| w[0].time < w[1].time));
        let first = paired[0];
        assert_eq!(first.time.and_utc().timestamp() % 86_400, 100 * 60);
        assert!(
            (first.candidate - first.reference - 3.0).abs() < 0.02,
            "{first:?}"
        );
        let missing = paired_series(&reference, &candidate, &"Q".parse().expect("pair"));
        assert!(
            matches!(missing, Err(ComparisonError::UnknownElement { .. })),
            "{missing:?}"
        );
    }

    #[test]
    fn elements_run_on_threads_give_the_same_report() {
        let reference = file(["X", "Y", "Z", "F"], 0, |m| {
            [22_000.0 + wave(m), 150.0 - wave(m), 41_000.0, 99_999.0]
        });
        let candidate = file(["X", "Y", "Z", "F"], 30, |m| {
            [
                22_003.0 + 1.0005 * wave(m),
                149.0 - wave(m),
                41_002.0,
                99_999.0,
            ]
        });
        let in_order = compare_iaga(&reference, &candidate, &[]).expect("in order");
        let threaded =
            compare_iaga_running(&reference, &candidate, &[], &Precision::default(), |jobs| {
                std::thread::scope(|scope| {
                    let handles: Vec<_> = jobs
                        .into_iter()
                        .map(|job| scope.spawn(move || job.run()))
                        .collect();
                    handles
                        .into_iter()
                        .map(|h| h.join().expect("job"))
                        .collect()
                })
            })
            .expect("threaded");
        assert_eq!(threaded, in_order);
        // X and Y compare; Z (flat reference) and F (all missing) are skipped, in order.
        let compared: Vec<&str> = in_order
            .elements
            .iter()
            .map(|e| e.reference_element.as_str())
            .collect();
        assert_eq!(compared, ["X", "Y"]);
        let skipped: Vec<&str> = in_order
            .skipped
            .iter()
            .map(|s| s.element.as_str())
            .collect();
        assert_eq!(skipped, ["Z", "F"]);
    }

    #[test]
    fn a_runner_that_loses_an_element_is_an_error() {
        let reference = file(["X", "Y", "Z", "F"], 0, |m| {
            [22_000.0 + wave(m), 150.0 - wave(m), 41_000.0, 99_999.0]
        });
        let lost = compare_iaga_running(
            &reference,
            &reference.clone(),
            &[],
            &Precision::default(),
            |mut jobs| {
                jobs.pop();
                one_after_another(jobs)
            },
        );
        assert_eq!(
            lost,
            Err(ComparisonError::LostElements {
                expected: 4,
                returned: 3
            })
        );
    }

    #[test]
    fn shared_elements_are_compared_over_the_overlap() {
        let reference = file(["X", "Y", "Z", "F"], 0, |m| {
            [
                22_000.0 + wave(m),
                150.0 - wave(m),
                41_000.0 + 0.5 * wave(m),
                99_999.0,
            ]
        });
        // The candidate reads X 400 ppm high, has its own baselines, and starts 100 min later.
        let candidate = file(["X", "Y", "Z", "T"], 100, |m| {
            [
                1.0004 * (22_000.0 + wave(m)) - 8_800.0,
                150.0 - wave(m) + 3.0,
                41_000.0 + 0.5 * wave(m) - 2.0,
                21.5,
            ]
        });
        // Through the strict writer and the reader, as the files would come from disk.
        let reference = parse_iaga(
            write_iaga(&reference.header, &reference.records)
                .expect("write")
                .as_bytes(),
        )
        .expect("read");
        let report = compare_iaga(&reference, &candidate, &[]).expect("report");
        let codes: Vec<_> = report
            .elements
            .iter()
            .map(|e| e.reference_element.as_str())
            .collect();
        assert_eq!(codes, ["X", "Y", "Z"]);
        let x = &report.elements[0].stats;
        assert_eq!(x.pairs, 500);
        // The reference went through a two-decimal file: rounding by up to 0.005 nT against a
        // ±30 nT wave leaves the ratio uncertain by a few ppm, and the fit says how much.
        let sigma_ppm = x.scale_ratio_std_error * 1e6;
        assert!(sigma_ppm > 1.0 && sigma_ppm < 10.0, "{sigma_ppm}");
        assert!(
            (x.scale_error_ppm() - 400.0).abs() < 3.0 * sigma_ppm,
            "{} ± {sigma_ppm}",
            x.scale_error_ppm()
        );
        let y = &report.elements[1].stats;
        assert!((y.mean_difference - 3.0).abs() < 0.01);
        assert!(
            (y.scale_ratio - 1.0).abs() < 3.0 * y.scale_ratio_std_error,
            "{} ± {}",
            y.scale_ratio,
            y.scale_ratio_std_error
        );
        assert!(report.skipped.is_empty());
        let z = &report.elements[2].stats;
        assert!((z.mean_difference + 2.0).abs() < 0.01);
        assert_eq!(report.reference_station.as_deref(), Some("TST"));
        assert_eq!(
            report.start.map(|t| t.to_rfc3339()),
            Some("2015-03-25T01:40:00+00:00".to_string())
        );
        assert_eq!(
            report.end.map(|t| t.to_rfc3339()),
            Some("2015-03-25T09:59:00+00:00".to_string())
        );
    }

    #[test]
    fn named_pairs_compare_different_codes_and_unknown_codes_are_named() {
        let reference = file(["H", "D", "Z", "F"], 0, |m| {
            [20_000.0 + wave(m), 1.0, 2.0, 3.0]
        });
        let candidate = file(["X", "Y", "Z", "F"], 0, |m| {
            [20_010.0 + wave(m), 1.0, 2.0, 3.0]
        });
        let pair: ElementPair = "H=X".parse().expect("pair");
        let report = compare_iaga(&reference, &candidate, &[pair]).expect("report");
        assert_eq!(report.elements[0].candidate_element, "X");
        assert!((report.elements[0].stats.mean_difference - 10.0).abs() < 1e-9);

        let err = compare_iaga(&reference, &candidate, &["Q".parse().expect("pair")]);
        assert_eq!(
            err.map_err(|e| e.to_string()),
            Err("the reference file has no element Q (its elements are H,D,Z,F)".to_string())
        );
        assert!("=X".parse::<ElementPair>().is_err());
    }

    #[test]
    fn files_without_shared_codes_or_times_are_refused() {
        let reference = file(["H", "D", "Z", "F"], 0, |m| [wave(m); 4]);
        let candidate = file(["X", "Y", "U", "T"], 0, |m| [wave(m); 4]);
        assert!(matches!(
            compare_iaga(&reference, &candidate, &[]),
            Err(ComparisonError::NoCommonElement { .. })
        ));
        let later = file(["H", "D", "Z", "F"], 10_000, |m| [wave(m); 4]);
        let err = compare_iaga(&reference, &later, &[]).map_err(|e| e.to_string());
        assert_eq!(
            err,
            Err(
                "the two files do not overlap in time: the reference covers 2015-03-25 00:00:00 \
                 – 2015-03-25 09:59:00 UT, the candidate 2015-03-31 22:40:00 – 2015-04-01 \
                 08:39:00 UT"
                    .to_string()
            )
        );
        // Overlapping but at other instants (a seconds file against a minutes file shifted by
        // 30 s): nothing pairs, and the message says so per element.
        let mut shifted = reference.clone();
        for record in &mut shifted.records {
            record.time += chrono::Duration::seconds(30);
        }
        let err = compare_iaga(&reference, &shifted, &[]).map_err(|e| e.to_string());
        assert_eq!(
            err,
            Err(
                "no element could be compared: H: 0 sample(s) at common times with values in \
                 both series; at least 3 needed; D: 0 sample(s) at common times with values in \
                 both series; at least 3 needed; Z: 0 sample(s) at common times with values in \
                 both series; at least 3 needed; F: 0 sample(s) at common times with values in \
                 both series; at least 3 needed"
                    .to_string()
            )
        );
    }

    #[test]
    fn an_element_missing_throughout_is_skipped_unless_named() {
        let reference = file(["X", "Y", "Z", "F"], 0, |m| {
            [22_000.0 + wave(m), 150.0 - wave(m), 41_000.0, 99_999.0]
        });
        let candidate = file(["X", "Y", "Z", "F"], 0, |m| {
            [
                22_001.0 + wave(m),
                150.0 - wave(m),
                41_000.0 + wave(m),
                47_000.0 + wave(m),
            ]
        });
        let report = compare_iaga(&reference, &candidate, &[]).expect("report");
        let codes: Vec<_> = report
            .elements
            .iter()
            .map(|e| e.reference_element.as_str())
            .collect();
        assert_eq!(codes, ["X", "Y"]);
        assert_eq!(
            report.skipped,
            vec![
                SkippedElement {
                    element: "Z".into(),
                    reason: "Z: the reference does not vary over the common interval (all 600 \
                             values equal), so no scale ratio can be fitted"
                        .into(),
                },
                SkippedElement {
                    element: "F".into(),
                    reason: "F: 0 sample(s) at common times with values in both series; at \
                             least 3 needed"
                        .into(),
                },
            ]
        );
        let named = compare_iaga(&reference, &candidate, &["F".parse().expect("pair")]);
        assert!(
            matches!(named, Err(ComparisonError::TooFewPairs { pairs: 0, .. })),
            "{named:?}"
        );
    }

    #[test]
    fn records_out_of_time_order_are_refused_with_their_position() {
        let reference = file(["H", "D", "Z", "F"], 0, |m| [wave(m); 4]);
        let mut candidate = reference.clone();
        candidate.records.swap(41, 42);
        let err = compare_iaga(&reference, &candidate, &[]).map_err(|e| e.to_string());
        assert_eq!(
            err,
            Err(
                "the candidate file's records are not in time order: record 43 (2015-03-25 \
                 00:41:00) does not follow 2015-03-25 00:42:00"
                    .to_string()
            )
        );
        let empty = IagaFile {
            header: reference.header.clone(),
            records: vec![],
        };
        assert_eq!(
            compare_iaga(&empty, &reference, &[]),
            Err(ComparisonError::NoRecords {
                series: "reference"
            })
        );
    }
}
