//! Which quantity the component plots show: the variation reading (what the procedure nulls)
//! or the full field along each axis (variation − bias, what an observatory records).

use leptos::prelude::*;

use crate::i18n::t;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Variation,
    Field,
}

impl Quantity {
    pub const fn is_field(self) -> bool {
        matches!(self, Quantity::Field)
    }

    pub const fn key(self) -> &'static str {
        match self {
            Quantity::Variation => "live.quantity.variation",
            Quantity::Field => "live.quantity.field",
        }
    }
}

/// Two buttons, the chosen one pressed.
#[component]
pub fn QuantityPicker(quantity: RwSignal<Quantity>) -> impl IntoView {
    view! {
        <div class="span-picker" role="group" aria-label=move || t("live.quantity.label")>
            {[Quantity::Variation, Quantity::Field]
                .into_iter()
                .map(|q| view! {
                    <button
                        id=if q.is_field() { "quantity-field" } else { "quantity-variation" }
                        class:pressed=move || quantity.get() == q
                        aria-pressed=move || (quantity.get() == q).to_string()
                        on:click=move |_| quantity.set(q)
                    >
                        {move || t(q.key())}
                    </button>
                })
                .collect_view()}
        </div>
    }
}
