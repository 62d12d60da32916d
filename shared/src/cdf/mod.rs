//! NASA's Common Data Format (CDF 3, the internal format of the CDF Internal Format
//! Description), the subset ImagCDF needs: one uncompressed single file, little-endian (IBMPC
//! encoding), zVariables without dimensions holding doubles or TT2000 times, and global and
//! variable attributes of text, doubles, 32-bit integers or TT2000 times. Bytes in, bytes out:
//! no file is touched here.
//!
//! No maintained Rust crate writes CDF (the `cdf` crate reads only), so the records are written
//! here: the CDF descriptor (CDR), the global descriptor (GDR), one attribute descriptor (ADR) per
//! attribute with its entries (AgrEDR for global, AzEDR for variable attributes), and per
//! variable its descriptor (zVDR), one index (VXR) and one value record (VVR). The reader reads
//! what the writer writes and the same subset from other writers (nested VXRs included), and
//! says which record at which byte is wrong otherwise.

mod layout;
mod read;
pub mod tt2000;
mod write;

pub use read::CdfReadError;
pub use write::CdfWriteError;

/// One value of an attribute entry.
#[derive(Debug, Clone, PartialEq)]
pub enum AttrValue {
    /// CDF_CHAR text (UTF-8, as CDF 3.8 allows).
    Text(String),
    /// CDF_DOUBLE.
    Double(f64),
    /// CDF_INT4.
    Int4(i32),
    /// CDF_TIME_TT2000 nanoseconds.
    Tt2000(i64),
}

/// The records of a variable (one value per record, no dimensions).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// CDF_DOUBLE.
    Double(Vec<f64>),
    /// CDF_TIME_TT2000.
    Tt2000(Vec<i64>),
}

impl Values {
    /// Number of records.
    pub fn len(&self) -> usize {
        match self {
            Values::Double(v) => v.len(),
            Values::Tt2000(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A zVariable: its name, records and variable-attribute entries.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub values: Values,
    /// (attribute name, entry) for this variable, in the file's attribute order.
    pub attributes: Vec<(String, AttrValue)>,
}

impl Variable {
    /// The entry of attribute `name`, if the variable has one.
    pub fn attribute(&self, name: &str) -> Option<&AttrValue> {
        self.attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

/// A CDF file's content.
#[derive(Debug, Clone, PartialEq)]
pub struct CdfFile {
    /// Global attributes in order, each with its entries (entry numbers 0, 1, …).
    pub global_attributes: Vec<(String, Vec<AttrValue>)>,
    pub variables: Vec<Variable>,
    /// The day after the last leap second in the writer's table (yyyymmdd); see [`tt2000`].
    pub leap_second_last_updated: i32,
}

impl CdfFile {
    /// The entries of global attribute `name`.
    pub fn global(&self, name: &str) -> Option<&[AttrValue]> {
        self.global_attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, CdfWriteError> {
        write::write(self)
    }

    /// Reads a file written by [`Self::to_bytes`] (or by another writer, within the subset).
    pub fn parse(bytes: &[u8]) -> Result<CdfFile, CdfReadError> {
        read::read(bytes)
    }
}

#[cfg(test)]
mod tests;
