//! The shared `.def` reader's errors, in the page's language.

use taratura_shared::coefficients::{CoefficientKey, DefError};

use crate::i18n::tf;

pub fn def_error_text(error: &DefError) -> String {
    match error {
        DefError::NotKeyValue { line, token } => tf(
            "coefficients.def_error.not_key_value",
            &[("line", line.to_string()), ("token", token.clone())],
        ),
        DefError::MissingValue { line, key } => tf(
            "coefficients.def_error.missing_value",
            &[("line", line.to_string()), ("key", key.clone())],
        ),
        DefError::UnknownKey {
            line,
            key,
            suggestion: Some(s),
        } => tf(
            "coefficients.def_error.unknown_key_suggestion",
            &[
                ("line", line.to_string()),
                ("key", key.clone()),
                ("suggestion", s.def_name().into()),
            ],
        ),
        DefError::UnknownKey {
            line,
            key,
            suggestion: None,
        } => tf(
            "coefficients.def_error.unknown_key",
            &[("line", line.to_string()), ("key", key.clone())],
        ),
        DefError::DuplicateKey {
            line,
            key,
            first_line,
        } => tf(
            "coefficients.def_error.duplicate_key",
            &[
                ("line", line.to_string()),
                ("key", key.def_name().into()),
                ("first_line", first_line.to_string()),
            ],
        ),
        DefError::NotANumber { line, key, value } => tf(
            "coefficients.def_error.not_a_number",
            &[
                ("line", line.to_string()),
                ("key", key.def_name().into()),
                ("value", value.clone()),
            ],
        ),
        DefError::MissingKeys { last_line, keys } => tf(
            "coefficients.def_error.missing_keys",
            &[("keys", names(keys)), ("last_line", last_line.to_string())],
        ),
    }
}

fn names(keys: &[CoefficientKey]) -> String {
    keys.iter()
        .map(|k| k.def_name())
        .collect::<Vec<_>>()
        .join(", ")
}
