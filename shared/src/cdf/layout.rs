//! Record types, fixed sizes and field offsets of CDF 3 (64-bit offsets). Every record starts
//! with its size (8 bytes) and type (4 bytes); header fields are big-endian whatever the data
//! encoding.

pub const MAGIC: [u8; 8] = [0xCD, 0xF3, 0x00, 0x01, 0x00, 0x00, 0xFF, 0xFF];
/// The second magic word of a file compressed as a whole.
pub const MAGIC_COMPRESSED: [u8; 4] = [0xCC, 0xCC, 0x00, 0x01];

pub const CDR: i32 = 1;
pub const GDR: i32 = 2;
pub const ADR: i32 = 4;
pub const AGREDR: i32 = 5;
pub const VXR: i32 = 6;
pub const VVR: i32 = 7;
pub const ZVDR: i32 = 8;
pub const AZEDR: i32 = 9;
pub const CVVR: i32 = 13;

pub const CDF_INT4: i32 = 4;
pub const CDF_INT8: i32 = 8;
pub const CDF_REAL8: i32 = 22;
pub const CDF_TIME_TT2000: i32 = 33;
pub const CDF_DOUBLE: i32 = 45;
pub const CDF_CHAR: i32 = 51;
pub const CDF_UCHAR: i32 = 52;

/// Data encodings: IBMPC (little-endian IEEE), the one written.
pub const IBMPC_ENCODING: i32 = 6;
/// Other little-endian IEEE encodings the reader accepts.
pub const LITTLE_ENDIAN_ENCODINGS: [i32; 4] = [6, 13, 16, 17];
/// Big-endian IEEE encodings the reader accepts (NETWORK, SUN, SGi, IBMRS, PPC, HP, NeXT, ARM_BIG).
pub const BIG_ENDIAN_ENCODINGS: [i32; 8] = [1, 2, 5, 7, 9, 11, 12, 18];

pub const NAME_LEN: usize = 256;
pub const COPYRIGHT_LEN: usize = 256;
pub const CDR_LEN: usize = 56 + COPYRIGHT_LEN;
pub const GDR_LEN: usize = 84;
pub const ADR_LEN: usize = 68 + NAME_LEN;
pub const AEDR_HEAD_LEN: usize = 56;
/// zVDR without dimension sizes, dimension variances and pad value.
pub const ZVDR_HEAD_LEN: usize = 88 + NAME_LEN;
pub const VXR_HEAD_LEN: usize = 28;
pub const VVR_HEAD_LEN: usize = 12;

// CDR fields.
pub const CDR_GDR_OFFSET: usize = 12;
pub const CDR_VERSION: usize = 20;
pub const CDR_ENCODING: usize = 28;
pub const CDR_FLAGS: usize = 32;

// GDR fields.
pub const GDR_ZVDR_HEAD: usize = 20;
pub const GDR_ADR_HEAD: usize = 28;
pub const GDR_EOF: usize = 36;
pub const GDR_NR_VARS: usize = 44;
pub const GDR_NUM_ATTR: usize = 48;
pub const GDR_NZ_VARS: usize = 60;
pub const GDR_LEAP_SECOND: usize = 76;

// ADR fields.
pub const ADR_NEXT: usize = 12;
pub const ADR_AGREDR_HEAD: usize = 20;
pub const ADR_SCOPE: usize = 28;
pub const ADR_NGR_ENTRIES: usize = 36;
pub const ADR_MAX_GR_ENTRY: usize = 40;
pub const ADR_AZEDR_HEAD: usize = 48;
pub const ADR_NZ_ENTRIES: usize = 56;
pub const ADR_MAX_Z_ENTRY: usize = 60;
pub const ADR_NAME: usize = 68;

pub const SCOPE_GLOBAL: i32 = 1;
pub const SCOPE_VARIABLE: i32 = 2;
pub const SCOPE_GLOBAL_ASSUMED: i32 = 3;
pub const SCOPE_VARIABLE_ASSUMED: i32 = 4;

// AEDR fields.
pub const AEDR_NEXT: usize = 12;
pub const AEDR_DATA_TYPE: usize = 24;
pub const AEDR_NUM: usize = 28;
pub const AEDR_NUM_ELEMS: usize = 32;

// zVDR fields.
pub const VDR_NEXT: usize = 12;
pub const VDR_DATA_TYPE: usize = 20;
pub const VDR_MAX_REC: usize = 24;
pub const VDR_VXR_HEAD: usize = 28;
pub const VDR_VXR_TAIL: usize = 36;
pub const VDR_FLAGS: usize = 44;
pub const VDR_NUM_ELEMS: usize = 64;
pub const VDR_NUM: usize = 68;
pub const VDR_NAME: usize = 84;
pub const VDR_Z_NUM_DIMS: usize = 340;

/// zVDR flags: bit 0 record variance, bit 1 pad value present, bit 2 compressed.
pub const VDR_RECORD_VARIES: i32 = 1;
pub const VDR_HAS_PAD: i32 = 2;
pub const VDR_COMPRESSED: i32 = 4;

// VXR fields.
pub const VXR_NEXT: usize = 12;
pub const VXR_N_ENTRIES: usize = 20;
pub const VXR_N_USED: usize = 24;
pub const VXR_FIRST: usize = 28;

/// CDR flags: bit 0 row majority, bit 1 single file.
pub const CDR_ROW_MAJOR_SINGLE_FILE: i32 = 3;

/// The default pad values of the CDF library.
pub const PAD_DOUBLE: f64 = -1.0e30;
pub const PAD_TT2000: i64 = -9_223_372_036_854_775_807;
