//! Which reference element is compared with which candidate element: the same code where the
//! two files share it, otherwise by position among the vector components (the report compares
//! the LEMI-025's X, Y, Z with the FGE's H, D, Z in that order). The operator can change each.

use leptos::prelude::*;
use taratura_shared::comparison::ElementPair;
use taratura_shared::iaga::IagaFile;

use crate::i18n::t;

/// The element codes of a file, in column order.
pub fn elements(file: &IagaFile) -> Vec<String> {
    file.header.elements.to_vec()
}

/// The element codes of a file that have at least one value (not all 99999: an F column
/// the instrument does not measure), in column order: what can be paired by default.
pub fn measured_elements(file: &IagaFile) -> Vec<String> {
    file.header
        .elements
        .iter()
        .enumerate()
        .filter(|(i, _)| file.records.iter().any(|r| r.values[*i].value().is_some()))
        .map(|(_, code)| code.clone())
        .collect()
}

/// One pair per reference element that has a partner: the same code, else the candidate's
/// element in the same column (the first three: the vector), else none.
pub fn default_pairs(reference: &[String], candidate: &[String]) -> Vec<ElementPair> {
    reference
        .iter()
        .enumerate()
        .filter_map(|(i, code)| {
            let same = candidate.iter().find(|c| c.eq_ignore_ascii_case(code));
            let by_position = (i < 3).then(|| candidate.get(i)).flatten();
            same.or(by_position).map(|c| ElementPair {
                reference: code.clone(),
                candidate: c.clone(),
            })
        })
        .collect()
}

/// One select per reference element: the candidate element it is compared with, or none.
#[component]
pub fn PairingEditor(
    /// The side's id prefix (`before`, `after`), for the tests and the labels.
    side: &'static str,
    reference: Vec<String>,
    candidate: Vec<String>,
    pairs: RwSignal<Vec<ElementPair>>,
) -> impl IntoView {
    let rows = reference
        .into_iter()
        .map(|code| {
            let id = format!("{side}-pair-{code}");
            let code_for_value = code.clone();
            let current = move || {
                pairs
                    .get()
                    .iter()
                    .find(|p| p.reference == code_for_value)
                    .map(|p| p.candidate.clone())
                    .unwrap_or_default()
            };
            let code_for_change = code.clone();
            let change = move |ev: leptos::ev::Event| {
                let chosen = event_target_value(&ev);
                pairs.update(|pairs| {
                    pairs.retain(|p| p.reference != code_for_change);
                    if !chosen.is_empty() {
                        pairs.push(ElementPair {
                            reference: code_for_change.clone(),
                            candidate: chosen,
                        });
                    }
                });
            };
            let options = candidate
                .iter()
                .map(|c| {
                    let (value, label, c2) = (c.clone(), c.clone(), c.clone());
                    let selected = {
                        let current = current.clone();
                        move || current() == c2
                    };
                    view! { <option value=value selected=selected>{label}</option> }
                })
                .collect_view();
            let label_for = id.clone();
            view! {
                <label class="pair" for=label_for>
                    <span class="pair-reference">{code.clone()}</span>
                    <span class="pair-arrow" aria-hidden="true">"↔"</span>
                    <select id=id on:change=change>
                        <option value="" selected=move || current().is_empty()>{move || t("compare.pair.none")}</option>
                        {options}
                    </select>
                </label>
            }
        })
        .collect_view();
    view! {
        <fieldset class="pairing">
            <legend>{move || t("compare.pair.title")}</legend>
            {rows}
        </fieldset>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn codes(s: &str) -> Vec<String> {
        s.chars().map(String::from).collect()
    }

    #[test]
    fn same_codes_pair_first_then_by_position() {
        let pairs = default_pairs(&codes("HDZF"), &codes("XYZF"));
        let text: Vec<String> = pairs
            .iter()
            .map(|p| format!("{}={}", p.reference, p.candidate))
            .collect();
        assert_eq!(text, ["H=X", "D=Y", "Z=Z", "F=F"]);
    }
}
