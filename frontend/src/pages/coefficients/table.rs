//! The 20 coefficients in `.def` order: the instrument's value, the value prepared (editable
//! for operators), the change in ppm or %, and the shared plausibility check per row.

use leptos::prelude::*;
use taratura_shared::coefficients::{CoefficientKey, Coefficients};

use super::editor::{Editor, as_stored, relative_text, show_value};
use super::meaning::meaning_key;
use crate::i18n::{t, tf};

#[component]
pub fn CoefficientTable(
    editor: Editor,
    instrument: Memo<Option<Coefficients>>,
    #[prop(into)] editable: Signal<bool>,
) -> impl IntoView {
    let values = Memo::new(move |_| editor.values());
    // Plausibility needs a whole set: fields that are not numbers yet count as the
    // instrument's value (or zero) for the check of the others.
    let implausible = Memo::new(move |_| {
        let base = instrument.get().unwrap_or(Coefficients::zero());
        let mut set = base;
        for (key, value) in CoefficientKey::ALL.into_iter().zip(values.get()) {
            if let Some(v) = value {
                set.set(key, v);
            }
        }
        set.check_plausible()
    });
    let changes = Memo::new(move |_| match (instrument.get(), editor.coefficients()) {
        (Some(held), Some(prepared)) => held.diff(&as_stored(&prepared)),
        _ => Vec::new(),
    });

    view! {
        // Observers prepare nothing: only the instrument's values are shown to them.
        <table class="coefficients" id="coefficient-table" class:read-only=move || !editable.get()>
            <thead>
                <tr>
                    <th>"#"</th>
                    <th>{move || t("coefficients.col.name")}</th>
                    <th class="meaning">{move || t("coefficients.col.meaning")}</th>
                    <th class="num">{move || t("coefficients.col.instrument")}</th>
                    <th class="num prepared">{move || t("coefficients.col.prepared")}</th>
                    <th class="num prepared">{move || t("coefficients.col.change")}</th>
                </tr>
            </thead>
            <tbody>
                {CoefficientKey::ALL
                    .into_iter()
                    .map(|key| {
                        let i = key.index();
                        let text = move || editor.texts.with(|texts| texts.get(i).cloned().unwrap_or_default());
                        let invalid = move || values.with(|v| v.get(i).is_some_and(Option::is_none));
                        let bad_range = move || implausible.with(|list| list.iter().find(|p| p.key == key).map(|p| p.range));
                        let change = move || changes.with(|list| list.iter().find(|c| c.key == key).copied());
                        view! {
                            <tr id=format!("coef-{}", key.def_name())
                                class:changed=move || change().is_some()
                                class:invalid=invalid
                                class:implausible=move || bad_range().is_some()>
                                <td class="muted">{i + 1}</td>
                                <td class="name">
                                    <strong>{key.def_name()}</strong>
                                    {key.name_mapping_unconfirmed().then(|| view! {
                                        <span class="protocol-name" title=move || t("coefficients.unconfirmed_mapping")>
                                            {format!(" ({})", key.protocol_name())} "*"
                                        </span>
                                    })}
                                </td>
                                <td class="meaning">{move || t(meaning_key(key))}</td>
                                <td class="num mono instrument-value">
                                    {move || instrument.get().map(|c| show_value(c.get(key))).unwrap_or_else(|| "—".into())}
                                </td>
                                <td class="num prepared">
                                    <input class="mono" type="text" inputmode="decimal" spellcheck="false"
                                        aria-label=key.def_name()
                                        name=key.def_name()
                                        readonly=move || !editable.get()
                                        prop:value=text
                                        on:input=move |ev| editor.edit(key, event_target_value(&ev)) />
                                    {move || invalid().then(|| view! { <div class="field-error">{t("coefficients.not_a_number")}</div> })}
                                    {move || bad_range().map(|r| view! {
                                        <div class="field-warning">{tf("coefficients.implausible", &[("min", r.min_abs.to_string()), ("max", r.max_abs.to_string())])}</div>
                                    })}
                                </td>
                                <td class="num mono change prepared">
                                    {move || change().map(|c| relative_text(&c).unwrap_or_else(|| tf("coefficients.change.from_zero", &[("new", show_value(c.new))])))}
                                </td>
                            </tr>
                        }
                    })
                    .collect_view()}
            </tbody>
        </table>
        <p class="muted note">{move || t("coefficients.unconfirmed_mapping")}</p>
    }
}
