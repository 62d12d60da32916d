//! The calibration certificate: one printable page (A4, "Save as PDF" from the browser) with
//! the seed report's tables — K1 inputs and results per axis, the K2 iterations, the
//! coefficients before and after with their differences, the uncertainties, the scalar
//! calibration when it was planned (its nine parameters and the `.def` fields it would change,
//! marked not written), part 3 when it was done — and who, where, when (UT) and with which
//! reference.

use chrono::{DateTime, Utc};
use maud::{DOCTYPE, Markup, PreEscaped, html};
use taratura_shared::Axis;
use taratura_shared::api::{CalibrationStatus, Observatory};
use taratura_shared::coefficients::{CoefficientKey, Coefficients, format_vendor_number};
use taratura_shared::procedure::PerAxis;
use taratura_shared::procedure::VectorResults;
use taratura_shared::procedure::record::{ComparisonRecord, K1AxisRecord, K2Round};
use taratura_shared::vector::{NOT_WRITTEN, NoiseBasis, VectorFit};

use crate::storage::CalibrationRecord;

const STYLE: &str = include_str!("certificate.css");

/// The certificate's Content-Security-Policy: its one inline style, nothing else inline, no
/// script at all (it is printed and archived, not run).
pub fn content_security_policy() -> String {
    crate::guard::headers::static_page_policy(&[STYLE])
}

/// The certificate of session `id` as an HTML document.
pub fn render(
    id: i64,
    record: &CalibrationRecord,
    observatory: Option<&Observatory>,
    printed: DateTime<Utc>,
) -> String {
    let procedure = &record.procedure;
    let status = match record.status {
        CalibrationStatus::Done => "completed",
        CalibrationStatus::Active => "IN PROGRESS — not a final certificate",
        CalibrationStatus::Aborted => "ABORTED — not a valid calibration",
    };
    let serial = record
        .instrument
        .serial_number
        .map_or("unknown".to_string(), |s| s.to_string());
    let page = html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                title { "Calibration certificate — LEMI-025 #" (serial) " — session " (id) }
                style { (PreEscaped(STYLE)) }
            }
            body {
                header {
                    h1 { "LEMI-025 calibration certificate" }
                    p.status data-status=(record.status.name()) { "Session " (id) " · " (status) }
                }
                section.identity {
                    table {
                        tr { th { "Instrument" } td { (record.instrument.model) " serial " (serial)
                            @if let Some(station) = record.instrument.station { " · station " (station) } } }
                        tr { th { "Observatory" } td { (observatory_text(record, observatory)) } }
                        tr { th { "Operator" } td { (record.operator) } }
                        tr { th { "Started" } td { (ut(record.started)) } }
                        tr { th { "Finished" } td { @match record.finished { Some(t) => (ut(t)), None => "—" } } }
                        tr { th { "Reference magnetometer" } td {
                            (record.reference_instrument.as_deref().unwrap_or("not recorded")) } }
                        @if let Some(note) = &record.note { tr { th { "Note" } td { (note) } } }
                    }
                }
                (part1(procedure.k1_records()))
                (part2(procedure.k2_rounds()))
                (coefficient_table(&record.coefficients_before, &record.coefficients_now))
                @if let Some(vector) = procedure.results().vector { (scalar_calibration(&vector)) }
                @if let Some(comparison) = procedure.results().comparison { (part3(&comparison)) }
                @if let Some(aborted) = procedure.results().aborted {
                    section { h2 { "Aborted" } p { (ut(aborted.time)) ": " (aborted.reason) } }
                }
                section.signatures {
                    div { "Operator: " span.line {} }
                    div { "Checked by: " span.line {} }
                }
                footer { "Printed " (ut(printed)) " by Taratura " (env!("CARGO_PKG_VERSION"))
                    ". UT throughout. Uncertainties are standard uncertainties (k = 1)." }
            }
        }
    };
    page.into_string()
}

fn observatory_text(record: &CalibrationRecord, observatory: Option<&Observatory>) -> String {
    match (observatory, &record.observatory) {
        (Some(o), _) => {
            let place = match (o.latitude, o.longitude) {
                (Some(lat), Some(lon)) => format!(" ({lat:.3}° N, {lon:.3}° E)"),
                _ => String::new(),
            };
            format!("{} — {}{place}", o.code, o.name)
        }
        (None, Some(code)) => code.clone(),
        (None, None) => "not given".into(),
    }
}

fn ut(time: DateTime<Utc>) -> String {
    time.format("%Y-%m-%d %H:%M:%S UT").to_string()
}

fn hm(time: DateTime<Utc>) -> String {
    time.format("%H:%M:%S").to_string()
}

fn nt(value: f64) -> String {
    format!("{value:.2}")
}

fn part1(records: &PerAxis<K1AxisRecord>) -> Markup {
    let measured: Vec<(Axis, &K1AxisRecord)> = Axis::ALL
        .into_iter()
        .map(|axis| (axis, records.get(axis)))
        .filter(|(_, r)| r.reference.is_some())
        .collect();
    html! {
        section.part1 {
            h2 { "Part 1 — K1 (nT per DAC code)" }
            @if measured.is_empty() {
                p { "No axis was measured." }
            } @else {
                h3 { "Inputs" }
                table.numbers {
                    thead { tr {
                        th { "Axis" } th { "DAC1" } th { "DAC2" } th { "UT window 1" } th { "UT window 2" }
                        th { "Ft1 (nT)" } th { "Ft2 (nT)" } th { "R1, R2 (nT)" } th { "ΔF (nT)" }
                    } }
                    tbody {
                        @for (axis, record) in &measured {
                            @if let Some(reference) = &record.reference {
                                @let m = &reference.measurement;
                                tr data-axis=(axis.to_string()) {
                                    th { (axis.to_string()) }
                                    td { (m.dac[0]) } td { (m.dac[1]) }
                                    td { (hm(reference.intervals[0][0])) "–" (hm(reference.intervals[0][1])) }
                                    td { (hm(reference.intervals[1][0])) "–" (hm(reference.intervals[1][1])) }
                                    td { (nt(m.f_nt[0])) } td { (nt(m.f_nt[1])) }
                                    td { @match m.residual_nt { Some([a, b]) => (format!("{a:+.2}, {b:+.2}")), None => "—" } }
                                    td { @match m.site_difference_nt { Some(d) => (format!("{d:+.2}")), None => "—" } }
                                }
                            }
                        }
                    }
                }
                h3 { "Results" }
                table.numbers {
                    thead { tr {
                        th { "Axis" } th { "K1 report" } th { "K1 refined" } th { "Refined − report (ppm)" }
                        th { "u(K1) (ppm)" } th { "u(K1) (nT/code)" }
                    } }
                    tbody {
                        @for (axis, record) in &measured {
                            @if let Some(reference) = &record.reference {
                                @let k = &reference.k1;
                                tr data-axis=(axis.to_string()) {
                                    th { (axis.to_string()) }
                                    td { (format!("{:.7}", k.k1_report)) }
                                    td.result { (format!("{:.7}", k.k1)) }
                                    td { (format!("{:+.1}", k.refined_minus_report_ppm)) }
                                    td { (format!("{:.1}", k.uncertainty.combined_ppm)) }
                                    td { (format!("{:.2e}", k.uncertainty.combined_nt_per_code)) }
                                }
                            }
                        }
                    }
                }
                p.explain { "K1 report: −(Ft1 + Ft2)/(DAC1 − DAC2), the report's formula. K1 refined: \
                    with the null residuals R and the site difference ΔF where measured. \
                    Transverse readings in each position:" }
                ul.transverse {
                    @for (axis, record) in &measured {
                        @if let Some(reference) = &record.reference {
                            @if let Some(t) = reference.measurement.transverse_nt {
                                li { (axis.to_string()) ": parallel " (nt(t[0][0])) ", " (nt(t[0][1]))
                                    " nT; antiparallel " (nt(t[1][0])) ", " (nt(t[1][1])) " nT" }
                            }
                        }
                    }
                }
            }
        }
    }
}

fn part2(rounds: &[K2Round]) -> Markup {
    html! {
        section.part2.narrow {
            h2 { "Part 2 — K2 (three-point test)" }
            @if rounds.iter().all(|r| Axis::ALL.iter().all(|&a| r.measurements.get(a).is_none())) {
                p { "No K was measured." }
            } @else {
                table.numbers {
                    thead { tr {
                        th { "Axis, round" } th { "DAC0" } th { "DAC+" } th { "DAC−" }
                        th { "B+ (nT)" } th { "B− (nT)" } th { "K plain" } th { "K" } th { "u(K) (ppm)" }
                        th { "K2 before" } th { "K2 after" } th { "In tol." }
                    } }
                    tbody {
                        @for axis in Axis::ALL {
                            @for round in rounds {
                                @if let Some(k) = round.measurements.get(axis) {
                                    tr data-axis=(axis.to_string()) {
                                        th { (axis.to_string()) " " (k.iteration) }
                                        td { (k.dac0) } td { (k.dac_plus) } td { (k.dac_minus) }
                                        td { (nt(k.b_plus.mean_nt)) } td { (nt(k.b_minus.mean_nt)) }
                                        td { (format!("{:.7}", k.k_plain)) }
                                        td.result { (format!("{:.7}", k.k)) }
                                        td { @match k.k_uncertainty { Some(u) => (format!("{:.1}", u * 1e6)), None => "—" } }
                                        td { (format!("{:.5e}", k.k2_old)) }
                                        td { (format!("{:.5e}", k.k2_new)) }
                                        td { @if k.within_tolerance { "yes" } @else { "no" } }
                                    }
                                }
                            }
                        }
                    }
                }
                p.explain { "K = measured / expected field of the DAC steps, corrected for drift when \
                    the DAC0 windows around them were measured; K2 after = K2 before · K." }
            }
        }
    }
}

fn coefficient_table(before: &Coefficients, after: &Coefficients) -> Markup {
    html! {
        section.coefficients {
            h2 { "Coefficients before and after" }
            table.numbers {
                thead { tr { th { ".def name" } th { "Before" } th { "After" } th { "Change" } } }
                tbody {
                    @for key in CoefficientKey::ALL {
                        @let (old, new) = (before.get(key), after.get(key));
                        tr data-key=(key.def_name()) class=[(old != new).then_some("changed")] {
                            th { (key.def_name()) }
                            td { (vendor(old)) }
                            td { (vendor(new)) }
                            td { (change(old, new)) }
                        }
                    }
                }
            }
        }
    }
}

fn vendor(value: f64) -> String {
    format_vendor_number(value).unwrap_or_else(|| value.to_string())
}

fn change(old: f64, new: f64) -> String {
    if old == new {
        "—".into()
    } else if old != 0.0 && old.is_finite() {
        format!("{:+.1} ppm", (new - old) / old.abs() * 1e6)
    } else {
        format!("{:+e}", new - old)
    }
}

/// The nine parameters in the fit's order: name, value, standard error, unit, decimals.
fn parameter_rows(fit: &VectorFit) -> Vec<(String, f64, f64, &'static str, usize)> {
    let mut rows = Vec::with_capacity(9);
    for (a, axis) in ["x", "y", "z"].into_iter().enumerate() {
        // Scale factors as their departure from 1, in ppm.
        rows.push((
            format!("s_{axis} − 1"),
            (fit.scale[a] - 1.0) * 1e6,
            fit.scale_std_error[a] * 1e6,
            "ppm",
            2,
        ));
    }
    for (a, axis) in ["X", "Y", "Z"].into_iter().enumerate() {
        rows.push((
            format!("offset {axis}"),
            fit.offset_nt[a],
            fit.offset_std_error_nt[a],
            "nT",
            4,
        ));
    }
    for (a, angle) in ["xy", "xz", "yz"].into_iter().enumerate() {
        rows.push((
            format!("angle {angle}"),
            fit.non_orthogonality_arcmin[a],
            fit.non_orthogonality_std_error_arcmin[a],
            "′",
            5,
        ));
    }
    rows
}

fn scalar_calibration(vector: &VectorResults) -> Markup {
    let fit = vector.fit.as_ref();
    html! {
        section.vector {
            h2 { "Scalar calibration — offsets, scale factors, non-orthogonality" }
            p.not-written { strong { (NOT_WRITTEN) } }
            p { (vector.positions.len()) " of " (vector.orientations) " level positions recorded"
                @if vector.skipped { " (the rest skipped)" }
                @if let Some(i) = vector.inclination_deg { (format!("; inclination from part 2 {i:.2}°")) }
                ". Model B_corrected = T⁻¹·S⁻¹·(B_measured − O), B_measured = V − K1·DAC; X the \
                reference axis, Y in the XY plane (docs/vector-calibration.md)." }
            @match fit.and_then(|f| f.fit.as_ref()) {
                Some(f) => {
                    @let k = f.coverage_factor_95;
                    table.numbers.vector-summary {
                        thead { tr { th { "n" } th { "RMS |B| − F before (nT)" } th { "RMS after (nT)" }
                            th { "Condition number" } th { "Noise" } th { "χ²/ν" } th { "k (95 %)" } } }
                        tbody { tr {
                            td { (f.n) }
                            td { (format!("{:.3}", f.uncorrected_rms_nt)) }
                            td.result { (format!("{:.4}", f.rms_residual_nt)) }
                            td { (format!("{:.2}", f.condition_number)) }
                            td { @match f.noise { NoiseBasis::Stated => "stated", NoiseBasis::APosteriori => "a posteriori" } }
                            td { @match f.chi2_per_dof { Some(c) => (format!("{c:.2}")), None => "—" } }
                            td { (format!("{k:.2}")) }
                        } }
                    }
                    table.numbers.vector-parameters {
                        thead { tr { th { "Parameter" } th { "Value" } th { "u (k = 1)" }
                            th { (format!("95 % interval (± {k:.2}·u)")) } th { "Unit" } } }
                        tbody {
                            @for (name, value, u, unit, digits) in parameter_rows(f) {
                                tr data-parameter=(name) {
                                    th { (name) }
                                    td.result { (format!("{value:+.digits$}")) }
                                    td { (format!("{u:.digits$}")) }
                                    td { (format!("{:+.digits$} … {:+.digits$}", value - k * u, value + k * u)) }
                                    td { (unit) }
                                }
                            }
                        }
                    }
                    p.explain { "The scale factors include the site difference's uncertainty (±"
                        (format!("{:.2}", f.common_f_uncertainty_nt)) " nT, common to every F). s = K1stored/K1true: \
                        part 1's K1 stays the one written." }
                    @if let Some(record) = fit {
                        h3 { ".def fields it would change — not written" }
                        table.numbers.vector-def {
                            thead { tr { th { "Field" } th { "Now" } th { "Would be" } th { "Change" }
                                th { "u" } th { "Unit" } th { "Meaning" } } }
                            tbody {
                                @for field in &record.def_fields {
                                    tr data-key=(field.key.def_name()) {
                                        th { (field.key.def_name()) }
                                        td { @match field.current { Some(v) => (format!("{v:.6e}")), None => "—" } }
                                        td { @match field.proposed { Some(v) => (format!("{v:.6e}")), None => "—" } }
                                        td { (format!("{:+.3e}", field.change)) }
                                        td { (format!("{:.1e}", field.std_uncertainty)) }
                                        td { (field.unit) }
                                        td.verdict { @if field.meaning_confirmed { "known" } @else { "to be confirmed" } }
                                    }
                                }
                            }
                        }
                    }
                }
                None => {
                    @match fit.and_then(|f| f.refused.as_ref()) {
                        Some(why) => p { "No fit: " (why) },
                        None => p { "No fit yet: it is made when the last position is recorded." },
                    }
                }
            }
        }
    }
}

fn part3(comparison: &ComparisonRecord) -> Markup {
    html! {
        section.part3 {
            h2 { "Part 3 — comparison with the reference vector magnetometer" }
            @match comparison {
                ComparisonRecord::Skipped => p { "Skipped." },
                ComparisonRecord::Recorded { start, end, note, before, after } => {
                    p { (ut(*start)) " – " (ut(*end)) @if !note.is_empty() { " · " (note) } }
                    table.numbers {
                        thead { tr { th { "Day" } th { "Element" } th { "Pairs" } th { "Mean diff. (nT)" }
                            th { "Scale error (ppm)" } th { "± (ppm)" } th { "Verdict" } } }
                        tbody {
                            @for (day, report) in [("before", before), ("after", after)] {
                                @if let Some(report) = report {
                                    @for e in &report.elements {
                                        tr {
                                            th { (day) } td { (e.reference_element) "=" (e.candidate_element) }
                                            td { (e.stats.pairs) }
                                            td { (format!("{:+.2}", e.stats.mean_difference)) }
                                            td { (format!("{:+.1}", e.stats.scale_error_ppm())) }
                                            td { (format!("{:.1}", e.stats.scale_ratio_std_error * 1e6)) }
                                            td.verdict { (e.stats.verdict) }
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_a_person_typed_is_escaped_and_an_unfinished_session_says_so() {
        let mut record = crate::storage::tests::calibration(3, 0);
        record.operator = "<script>alert(1)</script>".into();
        record.note = Some("K1 & K2 \"before\"".into());
        let html = render(7, &record, None, chrono::DateTime::UNIX_EPOCH);
        assert!(!html.contains("<script>"), "{html}");
        assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt;"));
        assert!(html.contains("K1 &amp; K2 &quot;before&quot;"));
        assert!(html.contains("IN PROGRESS — not a final certificate"));
        assert!(html.contains("No axis was measured."));
        assert!(
            html.contains("<th>LAQ</th>") || html.contains("<td>LAQ</td>"),
            "{html}"
        );
        // All 20 coefficients in the .def order, none changed.
        let rows: Vec<usize> = CoefficientKey::ALL
            .iter()
            .map(|k| {
                html.find(&format!("data-key=\"{}\"", k.def_name()))
                    .unwrap_or_else(|| panic!("{} missing", k.def_name()))
            })
            .collect();
        assert!(rows.windows(2).all(|w| w[0] < w[1]), "in .def order");
        assert!(!html.contains("class=\"changed\""));
    }

    #[test]
    fn the_policy_allows_the_certificates_own_style_and_no_script() {
        use base64::Engine as _;
        use sha2::Digest as _;

        let policy = content_security_policy();
        let hash = base64::engine::general_purpose::STANDARD.encode(sha2::Sha256::digest(STYLE));
        assert!(
            policy.contains(&format!("style-src 'sha256-{hash}'")),
            "{policy}"
        );
        assert!(policy.starts_with("default-src 'none'"), "{policy}");
        assert!(!policy.contains("script-src"), "{policy}");
        assert!(!policy.contains("unsafe"), "{policy}");
    }
}
