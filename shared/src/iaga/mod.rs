//! IAGA-2002, the exchange format of geomagnetic observatory data (INTERMAGNET): a fast
//! streaming reader, a strict writer and the summary statistics used by `taratura iaga stats`.
//!
//! A file is: header records (` Label                  value                    |`), comment
//! records (` # text                                 |`), one column-header line
//! (`DATE       TIME         DOY     BOUH      BOUD      BOUZ      BOUF   |`) and one data
//! record per sample (`2014-11-01 00:00:00.000 305     20873.75     -9.99  47477.30  52397.33`).
//! Times are UT. `99999.00` marks a missing value, `88888.00` an element not recorded.

mod error;
pub(crate) mod number;
mod reader;
mod record;
mod stats;
mod writer;

pub use error::{IagaError, IagaErrorKind, IagaWriteError};
pub use reader::{IagaFile, IagaReader, parse_iaga};
pub use record::{DataRecord, HeaderRecord, IagaHeader, IagaValue, STANDARD_LABELS};
pub use stats::{ChannelStats, IagaStats, StatsAccumulator, iaga_stats};
pub use writer::write_iaga;
