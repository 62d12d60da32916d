//! Getting the two series of a comparison into the browser: an uploaded IAGA-2002 file (any
//! cadence), an uploaded LemiBin recording (converted here by the shared core), or one of the
//! server's recorded days (converted by the server with the same code). Each ends as a parsed
//! IAGA-2002 file, or as a message naming what is wrong.

use std::sync::Arc;

use taratura_shared::comparison::{cadence_for_reference, record_interval_s};
use taratura_shared::convert::Cadence;
use taratura_shared::convert_lemibin::{Site, lemibin_to_iaga};
use taratura_shared::iaga::{IagaFile, parse_iaga};
use taratura_shared::protocol::DEFAULT_TIME_SHIFT;
use wasm_bindgen_futures::JsFuture;

use crate::i18n::tf;

/// A series ready to compare: where it came from, and its records.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// What the page says it is: a file name, or a recorded day.
    pub label: String,
    pub file: Arc<IagaFile>,
    /// Converted from 10 Hz data here or by the server: its station code is a label chosen
    /// for the conversion, not a claim about where it was measured.
    pub converted: bool,
}

impl Loaded {
    /// The interval between records, in seconds, from the first two (60 for minute files).
    pub fn cadence_s(&self) -> Option<i64> {
        record_interval_s(&self.file)
    }
}

/// The cadence to convert 10 Hz data to so that it pairs with a reference of `reference_s`
/// (the shared rule, as the server's session applies it).
pub fn cadence_for(reference_s: Option<i64>) -> Cadence {
    cadence_for_reference(reference_s)
}

pub fn cadence_query(cadence: Cadence) -> &'static str {
    match cadence {
        Cadence::Second => "1s",
        Cadence::Minute => "1min",
    }
}

/// The bytes of a chosen file.
pub async fn file_bytes(file: &web_sys::File) -> Result<Vec<u8>, String> {
    let buffer = JsFuture::from(file.array_buffer())
        .await
        .map_err(|_| tf("compare.error.unreadable", &[("file", file.name())]))?;
    Ok(js_sys::Uint8Array::new(&buffer).to_vec())
}

/// An uploaded file: IAGA-2002 as it is, a LemiBin recording converted at `cadence`.
/// `lemibin_allowed` is false for the reference, which must be an IAGA-2002 file.
pub fn parse_upload(
    name: &str,
    bytes: &[u8],
    cadence: Cadence,
    lemibin_allowed: bool,
) -> Result<Loaded, String> {
    let is_lemibin = bytes.starts_with(b"LemiBin") || name.to_ascii_lowercase().ends_with(".bin");
    let file = if is_lemibin && lemibin_allowed {
        let time_shift_s = DEFAULT_TIME_SHIFT.num_milliseconds() as f64 / 1000.0;
        let converted = lemibin_to_iaga(bytes, cadence, time_shift_s, &Site::coded("LEM"))
            .map_err(|e| format!("{name}: {e}"))?;
        IagaFile {
            header: converted.header,
            records: converted.records,
        }
    } else {
        parse_iaga(bytes).map_err(|e| format!("{name}: {e}"))?
    };
    if file.records.is_empty() {
        return Err(tf(
            "compare.error.no_records",
            &[("file", name.to_string())],
        ));
    }
    Ok(Loaded {
        label: name.to_string(),
        file: Arc::new(file),
        converted: is_lemibin && lemibin_allowed,
    })
}

/// One of the server's recorded days, converted at `cadence` by the server.
pub async fn fetch_recording(name: &str, cadence: Cadence) -> Result<Loaded, String> {
    let path = format!(
        "/api/recordings/{}/iaga2002?cadence={}",
        js_sys::encode_uri_component(name),
        cadence_query(cadence)
    );
    let text = crate::api::get_text(&path).await?;
    let file = parse_iaga(text.as_bytes()).map_err(|e| format!("{name}: {e}"))?;
    Ok(Loaded {
        label: format!("{name} ({})", cadence_query(cadence)),
        file: Arc::new(file),
        converted: true,
    })
}
