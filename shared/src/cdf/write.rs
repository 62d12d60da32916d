//! Writing a [`CdfFile`]: the records in file order (magic, CDR, GDR, the ADRs each followed by
//! its entries, then per variable its zVDR, VXR and VVR), the forward links patched in once
//! every record's offset is known.

use thiserror::Error;

use super::layout::*;
use super::{AttrValue, CdfFile, Values};

/// Why a file cannot be written.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CdfWriteError {
    #[error("name {0:?} must be 1 to 256 bytes of printable ASCII")]
    BadName(String),
    #[error("attribute {0:?} is both a global and a variable attribute")]
    AttributeScope(String),
    #[error("attribute {attribute:?} has an empty text entry (CDF text holds at least one byte)")]
    EmptyText { attribute: String },
    #[error("variable {0:?} appears twice")]
    DuplicateVariable(String),
    #[error("variable {variable:?} has attribute {attribute:?} twice")]
    DuplicateEntry { variable: String, attribute: String },
    #[error("variable {0:?} has more records than a CDF counts (2³¹ − 1)")]
    TooManyRecords(String),
    #[error("global attribute {0:?} has more entries than a CDF counts")]
    TooManyEntries(String),
}

fn check_name(name: &str) -> Result<(), CdfWriteError> {
    let valid = !name.is_empty()
        && name.len() <= NAME_LEN
        && name.bytes().all(|b| b.is_ascii_graphic() || b == b' ');
    if valid {
        Ok(())
    } else {
        Err(CdfWriteError::BadName(name.to_string()))
    }
}

fn count(n: usize, error: impl FnOnce() -> CdfWriteError) -> Result<i32, CdfWriteError> {
    i32::try_from(n).map_err(|_| error())
}

/// A growing file whose header fields can be set after the fact.
struct Out(Vec<u8>);

impl Out {
    fn at(&self) -> i64 {
        self.0.len() as i64
    }
    fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_be_bytes());
    }
    fn i64(&mut self, v: i64) {
        self.0.extend_from_slice(&v.to_be_bytes());
    }
    fn set_i32(&mut self, at: i64, field: usize, v: i32) {
        let at = at as usize + field;
        self.0[at..at + 4].copy_from_slice(&v.to_be_bytes());
    }
    fn set_i64(&mut self, at: i64, field: usize, v: i64) {
        let at = at as usize + field;
        self.0[at..at + 8].copy_from_slice(&v.to_be_bytes());
    }
    fn name(&mut self, name: &str) {
        let mut field = [0u8; NAME_LEN];
        field[..name.len()].copy_from_slice(name.as_bytes());
        self.0.extend_from_slice(&field);
    }
}

/// Data type, element count and little-endian bytes of an entry.
fn entry_bytes(value: &AttrValue) -> (i32, i32, Vec<u8>) {
    match value {
        AttrValue::Text(text) => (CDF_CHAR, text.len() as i32, text.as_bytes().to_vec()),
        AttrValue::Double(v) => (CDF_DOUBLE, 1, v.to_le_bytes().to_vec()),
        AttrValue::Int4(v) => (CDF_INT4, 1, v.to_le_bytes().to_vec()),
        AttrValue::Tt2000(v) => (CDF_TIME_TT2000, 1, v.to_le_bytes().to_vec()),
    }
}

/// Appends an AEDR; returns its offset.
fn write_aedr(
    out: &mut Out,
    kind: i32,
    attribute: i32,
    number: i32,
    name: &str,
    value: &AttrValue,
) -> Result<i64, CdfWriteError> {
    let (data_type, elements, bytes) = entry_bytes(value);
    if bytes.is_empty() {
        return Err(CdfWriteError::EmptyText {
            attribute: name.to_string(),
        });
    }
    let at = out.at();
    out.i64((AEDR_HEAD_LEN + bytes.len()) as i64);
    out.i32(kind);
    out.i64(0); // AEDRnext
    out.i32(attribute);
    out.i32(data_type);
    out.i32(number);
    out.i32(elements);
    // NumStrings: one string per text entry (CDF 3.8's multi-string entries are not written).
    out.i32(i32::from(data_type == CDF_CHAR));
    out.i32(0);
    out.i32(0);
    out.i32(-1);
    out.i32(-1);
    out.0.extend_from_slice(&bytes);
    Ok(at)
}

/// Appends an ADR (counts and links patched later); returns its offset.
fn write_adr(out: &mut Out, scope: i32, number: i32, name: &str) -> i64 {
    let at = out.at();
    out.i64(ADR_LEN as i64);
    out.i32(ADR);
    out.i64(0); // ADRnext
    out.i64(0); // AgrEDRhead
    out.i32(scope);
    out.i32(number);
    out.i32(0); // NgrEntries
    out.i32(-1); // MAXgrEntry
    out.i32(0);
    out.i64(0); // AzEDRhead
    out.i32(0); // NzEntries
    out.i32(-1); // MAXzEntry
    out.i32(-1);
    out.name(name);
    at
}

pub(super) fn write(file: &CdfFile) -> Result<Vec<u8>, CdfWriteError> {
    // The variable attributes, in order of first use.
    let mut variable_attributes: Vec<&str> = Vec::new();
    for (index, variable) in file.variables.iter().enumerate() {
        check_name(&variable.name)?;
        if file.variables[..index]
            .iter()
            .any(|v| v.name == variable.name)
        {
            return Err(CdfWriteError::DuplicateVariable(variable.name.clone()));
        }
        for (k, (name, _)) in variable.attributes.iter().enumerate() {
            check_name(name)?;
            if variable.attributes[..k].iter().any(|(n, _)| n == name) {
                return Err(CdfWriteError::DuplicateEntry {
                    variable: variable.name.clone(),
                    attribute: name.clone(),
                });
            }
            if !variable_attributes.contains(&name.as_str()) {
                variable_attributes.push(name);
            }
        }
    }
    for (name, _) in &file.global_attributes {
        check_name(name)?;
        if variable_attributes.contains(&name.as_str()) {
            return Err(CdfWriteError::AttributeScope(name.clone()));
        }
    }

    let mut out = Out(Vec::new());
    out.0.extend_from_slice(&MAGIC);
    // CDR
    let cdr = out.at();
    out.i64(CDR_LEN as i64);
    out.i32(CDR);
    out.i64(cdr + CDR_LEN as i64); // the GDR follows
    out.i32(3); // version
    out.i32(9); // release
    out.i32(IBMPC_ENCODING);
    out.i32(CDR_ROW_MAJOR_SINGLE_FILE);
    out.i32(0);
    out.i32(0);
    out.i32(0); // increment
    out.i32(2); // identifier (as cdflib writes)
    out.i32(-1);
    let mut copyright = [0u8; COPYRIGHT_LEN];
    let notice = b"\nCommon Data Format (CDF)\nhttps://cdf.gsfc.nasa.gov\nWritten by Taratura\n";
    copyright[..notice.len()].copy_from_slice(notice);
    out.0.extend_from_slice(&copyright);
    // GDR
    let gdr = out.at();
    out.i64(GDR_LEN as i64);
    out.i32(GDR);
    out.i64(0); // rVDRhead
    out.i64(0); // zVDRhead
    out.i64(0); // ADRhead
    out.i64(0); // eof
    out.i32(0); // NrVars
    out.i32(0); // NumAttr
    out.i32(-1); // rMaxRec
    out.i32(0); // rNumDims
    out.i32(0); // NzVars
    out.i64(0); // UIRhead
    out.i32(0);
    out.i32(file.leap_second_last_updated);
    out.i32(-1);

    // Attributes: the global ones, then the variable ones.
    let attribute_count = file.global_attributes.len() + variable_attributes.len();
    let mut previous_adr: Option<i64> = None;
    let mut link_adr = |out: &mut Out, adr: i64| {
        match previous_adr {
            Some(previous) => out.set_i64(previous, ADR_NEXT, adr),
            None => out.set_i64(gdr, GDR_ADR_HEAD, adr),
        }
        previous_adr = Some(adr);
    };
    for (number, (name, entries)) in file.global_attributes.iter().enumerate() {
        let number = number as i32;
        let adr = write_adr(&mut out, SCOPE_GLOBAL, number, name);
        link_adr(&mut out, adr);
        let mut previous: Option<i64> = None;
        for (entry, value) in entries.iter().enumerate() {
            let entry = count(entry, || CdfWriteError::TooManyEntries(name.clone()))?;
            let aedr = write_aedr(&mut out, AGREDR, number, entry, name, value)?;
            match previous {
                Some(p) => out.set_i64(p, AEDR_NEXT, aedr),
                None => out.set_i64(adr, ADR_AGREDR_HEAD, aedr),
            }
            previous = Some(aedr);
        }
        let n = count(entries.len(), || {
            CdfWriteError::TooManyEntries(name.clone())
        })?;
        out.set_i32(adr, ADR_NGR_ENTRIES, n);
        out.set_i32(adr, ADR_MAX_GR_ENTRY, n - 1);
    }
    for (k, name) in variable_attributes.iter().enumerate() {
        let number = (file.global_attributes.len() + k) as i32;
        let adr = write_adr(&mut out, SCOPE_VARIABLE, number, name);
        link_adr(&mut out, adr);
        let mut previous: Option<i64> = None;
        let mut entries = 0;
        let mut max_entry = -1;
        for (variable_number, variable) in file.variables.iter().enumerate() {
            let Some(value) = variable.attribute(name) else {
                continue;
            };
            let variable_number = variable_number as i32;
            let aedr = write_aedr(&mut out, AZEDR, number, variable_number, name, value)?;
            match previous {
                Some(p) => out.set_i64(p, AEDR_NEXT, aedr),
                None => out.set_i64(adr, ADR_AZEDR_HEAD, aedr),
            }
            previous = Some(aedr);
            entries += 1;
            max_entry = variable_number;
        }
        out.set_i32(adr, ADR_NZ_ENTRIES, entries);
        out.set_i32(adr, ADR_MAX_Z_ENTRY, max_entry);
    }
    out.set_i32(gdr, GDR_NUM_ATTR, attribute_count as i32);

    // Variables.
    let mut previous_vdr: Option<i64> = None;
    for (number, variable) in file.variables.iter().enumerate() {
        let records = count(variable.values.len(), || {
            CdfWriteError::TooManyRecords(variable.name.clone())
        })?;
        let (data_type, pad, data): (i32, [u8; 8], Vec<u8>) = match &variable.values {
            Values::Double(values) => (
                CDF_DOUBLE,
                PAD_DOUBLE.to_le_bytes(),
                values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            ),
            Values::Tt2000(values) => (
                CDF_TIME_TT2000,
                PAD_TT2000.to_le_bytes(),
                values.iter().flat_map(|v| v.to_le_bytes()).collect(),
            ),
        };
        let vdr = out.at();
        out.i64((ZVDR_HEAD_LEN + pad.len()) as i64);
        out.i32(ZVDR);
        out.i64(0); // VDRnext
        out.i32(data_type);
        out.i32(records - 1); // MaxRec
        out.i64(0); // VXRhead
        out.i64(0); // VXRtail
        out.i32(VDR_RECORD_VARIES | VDR_HAS_PAD);
        out.i32(0); // sRecords: none
        out.i32(0);
        out.i32(-1);
        out.i32(-1);
        out.i32(1); // NumElems
        out.i32(number as i32);
        out.i64(-1); // CPRorSPRoffset: none
        out.i32(1); // BlockingFactor
        out.name(&variable.name);
        out.i32(0); // zNumDims
        out.0.extend_from_slice(&pad);
        match previous_vdr {
            Some(previous) => out.set_i64(previous, VDR_NEXT, vdr),
            None => out.set_i64(gdr, GDR_ZVDR_HEAD, vdr),
        }
        previous_vdr = Some(vdr);
        if records > 0 {
            let vxr = out.at();
            out.i64((VXR_HEAD_LEN + 16) as i64);
            out.i32(VXR);
            out.i64(0); // VXRnext
            out.i32(1); // Nentries
            out.i32(1); // NusedEntries
            out.i32(0); // First
            out.i32(records - 1); // Last
            let vvr = vxr + (VXR_HEAD_LEN + 16) as i64;
            out.i64(vvr); // Offset
            out.i64((VVR_HEAD_LEN + data.len()) as i64);
            out.i32(VVR);
            out.0.extend_from_slice(&data);
            out.set_i64(vdr, VDR_VXR_HEAD, vxr);
            out.set_i64(vdr, VDR_VXR_TAIL, vxr);
        }
    }
    out.set_i32(gdr, GDR_NZ_VARS, file.variables.len() as i32);
    let eof = out.at();
    out.set_i64(gdr, GDR_EOF, eof);
    Ok(out.0)
}
