//! The set being prepared for the instrument: 20 texts as typed, imported or restored, and
//! where they came from. Texts stay texts until they parse, so a half-typed number is shown
//! as typed, flagged, and never sent.

use leptos::prelude::*;
use taratura_shared::coefficients::{
    CoefficientChange, CoefficientKey, Coefficients, format_vendor_number, parse_vendor_number,
};

/// Where the prepared set came from (shown, and written in the audit note).
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    Instrument,
    File(String),
    Snapshot(i64),
    Edited,
}

#[derive(Debug, Clone, Copy)]
pub struct Editor {
    pub texts: RwSignal<Vec<String>>,
    pub origin: RwSignal<Origin>,
}

impl Editor {
    pub fn new() -> Editor {
        Editor {
            texts: RwSignal::new(vec![String::new(); 20]),
            origin: RwSignal::new(Origin::Instrument),
        }
    }

    pub fn load(&self, coefficients: &Coefficients, origin: Origin) {
        self.texts.set(
            coefficients
                .values()
                .iter()
                .map(|v| show_value(*v))
                .collect(),
        );
        self.origin.set(origin);
    }

    /// The operator typed in one field.
    pub fn edit(&self, key: CoefficientKey, text: String) {
        self.texts.update(|texts| {
            if let Some(slot) = texts.get_mut(key.index()) {
                *slot = text;
            }
        });
        self.origin.set(Origin::Edited);
    }

    /// Each field's number, `None` where the text is not one (reactive).
    pub fn values(&self) -> Vec<Option<f64>> {
        self.texts
            .with(|texts| texts.iter().map(|t| parse_value(t)).collect())
    }

    /// The whole set when every field is a number (reactive).
    pub fn coefficients(&self) -> Option<Coefficients> {
        let values: Option<Vec<f64>> = self.values().into_iter().collect();
        let values: [f64; 20] = values?.try_into().ok()?;
        Some(Coefficients::from_values(values))
    }
}

/// A field's text as a number: the vendor's format or any plain decimal (`2.1166`, `-9.3e-5`).
pub fn parse_value(text: &str) -> Option<f64> {
    parse_vendor_number(text)
}

/// A value as the vendor writes it, without the sign column's space: exact for float32 (all
/// instrument values), and what an operator compares with a `.def` file by eye.
pub fn show_value(value: f64) -> String {
    format_vendor_number(value).map_or_else(|| value.to_string(), |t| t.trim().to_string())
}

/// What the instrument will hold: it stores float32, so a typed value is rounded the way the
/// server rounds it before comparing and writing.
pub fn as_stored(coefficients: &Coefficients) -> Coefficients {
    Coefficients::from_protocol_block(coefficients.to_protocol_block())
}

/// A relative change in the unit that reads best: ppm below 0.1 %, % above.
pub fn relative_text(change: &CoefficientChange) -> Option<String> {
    let r = change.relative_change.filter(|r| r.is_finite())?;
    Some(if r.abs() < 1e-3 {
        format!("{:+.1} ppm", r * 1e6)
    } else {
        format!("{:+.3} %", r * 100.0)
    })
}
