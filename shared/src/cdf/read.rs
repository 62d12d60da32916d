//! Reading a CDF file into a [`CdfFile`]: every offset and count is checked against the file
//! before it is followed, every chain of records is bounded by the count its descriptor
//! gives, so bad bytes give an error naming the record and its byte offset, never a panic or
//! an endless walk.

use thiserror::Error;

use super::layout::*;
use super::{AttrValue, CdfFile, Values, Variable};

/// Why bytes are not a CDF file this reader reads.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CdfReadError {
    #[error("not a CDF 3 file: it starts with {0:02X?}, not CD F3 00 01")]
    NotCdf(Vec<u8>),
    #[error("the file is compressed as a whole, which this reader does not read")]
    Compressed,
    #[error("the {record} at byte {offset} runs past the end of the file ({len} bytes)")]
    Truncated {
        record: &'static str,
        offset: u64,
        len: usize,
    },
    #[error("the {record} at byte {offset} is malformed: {what}")]
    Malformed {
        record: &'static str,
        offset: u64,
        what: String,
    },
    #[error("{0}, which this reader does not read")]
    Unsupported(String),
}

type Result<T> = std::result::Result<T, CdfReadError>;

/// One record of the file: its bytes, with checked field access.
struct Record<'a> {
    name: &'static str,
    offset: u64,
    bytes: &'a [u8],
}

impl<'a> Record<'a> {
    fn at(file: &'a [u8], offset: i64, name: &'static str, expected_type: i32) -> Result<Self> {
        let truncated = || CdfReadError::Truncated {
            record: name,
            offset: offset.max(0) as u64,
            len: file.len(),
        };
        let start = usize::try_from(offset).map_err(|_| truncated())?;
        let head = file.get(start..start.checked_add(12).ok_or_else(truncated)?);
        let head = head.ok_or_else(truncated)?;
        let size = i64::from_be_bytes(head[..8].try_into().map_err(|_| truncated())?);
        let size = usize::try_from(size)
            .ok()
            .filter(|&s| s >= 12)
            .ok_or_else(|| CdfReadError::Malformed {
                record: name,
                offset: start as u64,
                what: format!("record size {size}"),
            })?;
        let bytes = file
            .get(start..start.checked_add(size).ok_or_else(truncated)?)
            .ok_or_else(truncated)?;
        let record = Record {
            name,
            offset: start as u64,
            bytes,
        };
        let found = record.i32(8)?;
        if found != expected_type {
            return Err(record.malformed(format!("record type {found}, expected {expected_type}")));
        }
        Ok(record)
    }

    fn malformed(&self, what: String) -> CdfReadError {
        CdfReadError::Malformed {
            record: self.name,
            offset: self.offset,
            what,
        }
    }

    fn slice(&self, at: usize, len: usize) -> Result<&'a [u8]> {
        at.checked_add(len)
            .and_then(|end| self.bytes.get(at..end))
            .ok_or_else(|| {
                self.malformed(format!(
                    "{len} bytes at field offset {at} exceed the record"
                ))
            })
    }

    fn i32(&self, at: usize) -> Result<i32> {
        let b = self.slice(at, 4)?;
        Ok(i32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn i64(&self, at: usize) -> Result<i64> {
        let b = self.slice(at, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(i64::from_be_bytes(a))
    }

    fn count(&self, at: usize, field: &str) -> Result<usize> {
        let n = self.i32(at)?;
        usize::try_from(n).map_err(|_| self.malformed(format!("{field} is {n}")))
    }

    fn name(&self, at: usize) -> Result<String> {
        let raw = self.slice(at, NAME_LEN)?;
        let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
        String::from_utf8(raw[..end].to_vec())
            .map_err(|_| self.malformed("name is not text".to_string()))
    }
}

#[derive(Clone, Copy)]
enum Endian {
    Little,
    Big,
}

impl Endian {
    fn f64(self, b: [u8; 8]) -> f64 {
        match self {
            Endian::Little => f64::from_le_bytes(b),
            Endian::Big => f64::from_be_bytes(b),
        }
    }
    fn i64(self, b: [u8; 8]) -> i64 {
        match self {
            Endian::Little => i64::from_le_bytes(b),
            Endian::Big => i64::from_be_bytes(b),
        }
    }
    fn i32(self, b: [u8; 4]) -> i32 {
        match self {
            Endian::Little => i32::from_le_bytes(b),
            Endian::Big => i32::from_be_bytes(b),
        }
    }
}

fn eight(b: &[u8]) -> [u8; 8] {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    a
}

fn entry_value(record: &Record, endian: Endian, attribute: &str) -> Result<AttrValue> {
    let data_type = record.i32(AEDR_DATA_TYPE)?;
    let elements = record.count(AEDR_NUM_ELEMS, "NumElems")?;
    let value = |size: usize| -> Result<&[u8]> {
        if elements != 1 {
            return Err(CdfReadError::Unsupported(format!(
                "attribute {attribute:?} has an entry of {elements} numbers"
            )));
        }
        record.slice(AEDR_HEAD_LEN, size)
    };
    Ok(match data_type {
        CDF_CHAR | CDF_UCHAR => {
            let raw = record.slice(AEDR_HEAD_LEN, elements)?;
            AttrValue::Text(String::from_utf8(raw.to_vec()).map_err(|_| {
                record.malformed(format!("the text of attribute {attribute:?} is not UTF-8"))
            })?)
        }
        CDF_DOUBLE | CDF_REAL8 => AttrValue::Double(endian.f64(eight(value(8)?))),
        CDF_INT4 => {
            let b = value(4)?;
            AttrValue::Int4(endian.i32([b[0], b[1], b[2], b[3]]))
        }
        CDF_TIME_TT2000 => AttrValue::Tt2000(endian.i64(eight(value(8)?))),
        other => {
            return Err(CdfReadError::Unsupported(format!(
                "attribute {attribute:?} has an entry of CDF data type {other}"
            )));
        }
    })
}

/// The entries of an attribute's chain: (number, value), at most `count` of them.
fn entries(
    file: &[u8],
    head: i64,
    count: usize,
    kind: i32,
    endian: Endian,
    attribute: &str,
) -> Result<Vec<(i32, AttrValue)>> {
    let name = if kind == AGREDR { "AgrEDR" } else { "AzEDR" };
    let mut out = Vec::with_capacity(count.min(1024));
    let mut at = head;
    for _ in 0..count {
        let record = Record::at(file, at, name, kind)?;
        out.push((
            record.i32(AEDR_NUM)?,
            entry_value(&record, endian, attribute)?,
        ));
        at = record.i64(AEDR_NEXT)?;
    }
    Ok(out)
}

/// The VVRs under a VXR tree, in record order: (first, last, data bytes).
fn value_records<'a>(
    file: &'a [u8],
    head: i64,
    depth: usize,
    budget: &mut usize,
    out: &mut Vec<(i32, i32, &'a [u8])>,
) -> Result<()> {
    let mut at = head;
    while at != 0 {
        if *budget == 0 || depth > 8 {
            return Err(CdfReadError::Malformed {
                record: "VXR",
                offset: at.max(0) as u64,
                what: "the index does not end".to_string(),
            });
        }
        *budget -= 1;
        let vxr = Record::at(file, at, "VXR", VXR)?;
        let n = vxr.count(VXR_N_ENTRIES, "Nentries")?;
        let used = vxr.count(VXR_N_USED, "NusedEntries")?;
        if used > n {
            return Err(vxr.malformed(format!("{used} of {n} entries used")));
        }
        for k in 0..used {
            let first = vxr.i32(VXR_FIRST + 4 * k)?;
            let last = vxr.i32(VXR_FIRST + 4 * n + 4 * k)?;
            let offset = vxr.i64(VXR_FIRST + 8 * n + 8 * k)?;
            let start = usize::try_from(offset)
                .ok()
                .filter(|&s| s + 12 <= file.len());
            let kind = start.map(|s| {
                i32::from_be_bytes([file[s + 8], file[s + 9], file[s + 10], file[s + 11]])
            });
            match kind {
                Some(VVR) => {
                    let vvr = Record::at(file, offset, "VVR", VVR)?;
                    out.push((first, last, &vvr.bytes[VVR_HEAD_LEN..]));
                }
                Some(VXR) => value_records(file, offset, depth + 1, budget, out)?,
                Some(CVVR) => {
                    return Err(CdfReadError::Unsupported(
                        "a compressed variable".to_string(),
                    ));
                }
                _ => {
                    return Err(vxr.malformed(format!(
                        "entry {k} points to byte {offset}, not a VVR or VXR"
                    )));
                }
            }
        }
        at = vxr.i64(VXR_NEXT)?;
    }
    Ok(())
}

fn variable_values(file: &[u8], vdr: &Record, endian: Endian, name: &str) -> Result<Values> {
    let data_type = vdr.i32(VDR_DATA_TYPE)?;
    let max_rec = vdr.i32(VDR_MAX_REC)?;
    if vdr.i32(VDR_FLAGS)? & VDR_COMPRESSED != 0 {
        return Err(CdfReadError::Unsupported(format!(
            "variable {name:?} is compressed"
        )));
    }
    if vdr.i32(VDR_NUM_ELEMS)? != 1 || vdr.i32(VDR_Z_NUM_DIMS)? != 0 {
        return Err(CdfReadError::Unsupported(format!(
            "variable {name:?} has dimensions or several elements a record"
        )));
    }
    let records = usize::try_from(i64::from(max_rec) + 1)
        .map_err(|_| vdr.malformed(format!("MaxRec {max_rec}")))?;
    if records > file.len() / 8 + 1 {
        return Err(vdr.malformed(format!("{records} records cannot fit in the file")));
    }
    let mut blocks = Vec::new();
    let mut budget = file.len() / VXR_HEAD_LEN + 1;
    value_records(file, vdr.i64(VDR_VXR_HEAD)?, 0, &mut budget, &mut blocks)?;
    let mut raw = vec![0u8; records * 8];
    let mut written = vec![false; records];
    for (first, last, data) in blocks {
        let (Ok(first), Ok(last)) = (usize::try_from(first), usize::try_from(last)) else {
            return Err(vdr.malformed(format!("records {first}..={last}")));
        };
        if first > last || last >= records || data.len() < (last - first + 1) * 8 {
            return Err(vdr.malformed(format!(
                "records {first}..={last} of {records} in {} bytes",
                data.len()
            )));
        }
        raw[first * 8..(last + 1) * 8].copy_from_slice(&data[..(last - first + 1) * 8]);
        written[first..=last].iter_mut().for_each(|w| *w = true);
    }
    if let Some(missing) = written.iter().position(|w| !w) {
        return Err(CdfReadError::Unsupported(format!(
            "variable {name:?} has no value for record {missing} (sparse or virtual records)"
        )));
    }
    let chunks = raw.chunks_exact(8).map(eight);
    Ok(match data_type {
        CDF_DOUBLE | CDF_REAL8 => Values::Double(chunks.map(|b| endian.f64(b)).collect()),
        CDF_TIME_TT2000 | CDF_INT8 => Values::Tt2000(chunks.map(|b| endian.i64(b)).collect()),
        other => {
            return Err(CdfReadError::Unsupported(format!(
                "variable {name:?} of CDF data type {other}"
            )));
        }
    })
}

pub(super) fn read(file: &[u8]) -> Result<CdfFile> {
    let magic = file
        .get(..8)
        .ok_or_else(|| CdfReadError::NotCdf(file.to_vec()))?;
    if magic[..4] != MAGIC[..4] {
        return Err(CdfReadError::NotCdf(magic[..4].to_vec()));
    }
    if magic[4..] == MAGIC_COMPRESSED {
        return Err(CdfReadError::Compressed);
    }
    let cdr = Record::at(file, 8, "CDR", CDR)?;
    if cdr.i32(CDR_VERSION)? != 3 {
        return Err(CdfReadError::Unsupported(format!(
            "CDF version {}",
            cdr.i32(CDR_VERSION)?
        )));
    }
    let encoding = cdr.i32(CDR_ENCODING)?;
    let endian = if LITTLE_ENDIAN_ENCODINGS.contains(&encoding) {
        Endian::Little
    } else if BIG_ENDIAN_ENCODINGS.contains(&encoding) {
        Endian::Big
    } else {
        return Err(CdfReadError::Unsupported(format!(
            "data encoding {encoding}"
        )));
    };
    if cdr.i32(CDR_FLAGS)? & 2 == 0 {
        return Err(CdfReadError::Unsupported("a multi-file CDF".to_string()));
    }
    let gdr = Record::at(file, cdr.i64(CDR_GDR_OFFSET)?, "GDR", GDR)?;
    if gdr.i32(GDR_NR_VARS)? != 0 {
        return Err(CdfReadError::Unsupported("rVariables".to_string()));
    }
    let attribute_count = gdr.count(GDR_NUM_ATTR, "NumAttr")?;
    let variable_count = gdr.count(GDR_NZ_VARS, "NzVars")?;

    let mut global_attributes = Vec::new();
    // Variable attributes: (name, entries by variable number).
    let mut variable_attributes: Vec<(String, Vec<(i32, AttrValue)>)> = Vec::new();
    let mut at = gdr.i64(GDR_ADR_HEAD)?;
    for _ in 0..attribute_count {
        let adr = Record::at(file, at, "ADR", ADR)?;
        let name = adr.name(ADR_NAME)?;
        let scope = adr.i32(ADR_SCOPE)?;
        let global_entries = entries(
            file,
            adr.i64(ADR_AGREDR_HEAD)?,
            adr.count(ADR_NGR_ENTRIES, "NgrEntries")?,
            AGREDR,
            endian,
            &name,
        )?;
        match scope {
            SCOPE_GLOBAL | SCOPE_GLOBAL_ASSUMED => {
                let mut sorted = global_entries;
                sorted.sort_by_key(|(n, _)| *n);
                global_attributes.push((name, sorted.into_iter().map(|(_, v)| v).collect()));
            }
            SCOPE_VARIABLE | SCOPE_VARIABLE_ASSUMED => {
                if !global_entries.is_empty() {
                    return Err(CdfReadError::Unsupported(format!(
                        "attribute {name:?} has rVariable entries"
                    )));
                }
                let z = entries(
                    file,
                    adr.i64(ADR_AZEDR_HEAD)?,
                    adr.count(ADR_NZ_ENTRIES, "NzEntries")?,
                    AZEDR,
                    endian,
                    &name,
                )?;
                variable_attributes.push((name, z));
            }
            other => return Err(adr.malformed(format!("scope {other}"))),
        }
        at = adr.i64(ADR_NEXT)?;
    }

    let mut variables = Vec::with_capacity(variable_count.min(1024));
    let mut at = gdr.i64(GDR_ZVDR_HEAD)?;
    for _ in 0..variable_count {
        let vdr = Record::at(file, at, "zVDR", ZVDR)?;
        let name = vdr.name(VDR_NAME)?;
        let values = variable_values(file, &vdr, endian, &name)?;
        let own = vdr.i32(VDR_NUM)?;
        let attributes = variable_attributes
            .iter()
            .filter_map(|(attribute, entries)| {
                entries
                    .iter()
                    .find(|(n, _)| *n == own)
                    .map(|(_, v)| (attribute.clone(), v.clone()))
            })
            .collect();
        variables.push(Variable {
            name,
            values,
            attributes,
        });
        at = vdr.i64(VDR_NEXT)?;
    }

    Ok(CdfFile {
        global_attributes,
        variables,
        leap_second_last_updated: gdr.i32(GDR_LEAP_SECOND)?,
    })
}
