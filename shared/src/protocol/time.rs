//! The instrument's clock reading: two-digit year and five more fields, each sent as one BCD
//! byte (the GPS time mark of a data frame, the answer to "read time", the "set time" command).

use chrono::{DateTime, NaiveDate, NaiveDateTime, Utc};
use thiserror::Error;

use super::bcd::{decode_bcd, encode_bcd};

/// Order of the six BCD bytes in the time *commands* (0x31 read time, 0x32 set time).
///
/// The data frame always sends year, month, day. The protocol sheet prints the time commands
/// as `YY DD MM hh mm ss` (day before month), which may be a typo: one open-source driver sends
/// year, month, day. Until this is confirmed on an instrument it is a setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DateOrder {
    /// `YY DD MM hh mm ss`, as printed in the protocol sheet.
    #[default]
    YearDayMonth,
    /// `YY MM DD hh mm ss`, as in the data frame.
    YearMonthDay,
}

impl DateOrder {
    /// Byte positions of (year, month, day) within the six time bytes.
    const fn date_positions(self) -> (usize, usize, usize) {
        match self {
            DateOrder::YearDayMonth => (0, 2, 1),
            DateOrder::YearMonthDay => (0, 1, 2),
        }
    }
}

/// Why a clock reading cannot be built, encoded or turned into a date.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TimeError {
    #[error("time byte {index} ({field}) is 0x{byte:02X}, not a BCD number")]
    InvalidBcd {
        index: usize,
        field: &'static str,
        byte: u8,
    },
    #[error("{field} {value} does not fit in two BCD digits")]
    TooLarge { field: &'static str, value: u32 },
    #[error("year {0} is outside 2000..=2099, the range of the instrument's two-digit year")]
    YearOutOfRange(i32),
    #[error(
        "20{year:02}-{month:02}-{day:02} {hour:02}:{minute:02}:{second:02} is not a valid UTC time"
    )]
    NotACalendarTime {
        year: u8,
        month: u8,
        day: u8,
        hour: u8,
        minute: u8,
        second: u8,
    },
    #[error("time out of the representable range")]
    OutOfRange,
}

/// Names of the six fields, in year-month-day order.
const FIELD_NAMES: [&str; 6] = ["year", "month", "day", "hour", "minute", "second"];

/// A clock reading as the instrument sends it: every field fits two decimal digits, but it
/// need not be a calendar date (an unset clock may read month 00); see [`Self::to_utc`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct InstrumentTime {
    year: u8,
    month: u8,
    day: u8,
    hour: u8,
    minute: u8,
    second: u8,
}

impl InstrumentTime {
    /// A reading from its fields; `year` counts from 2000 (0‥=99). Each field must fit two
    /// digits; whether it is a calendar date is checked by [`Self::to_utc`].
    pub fn new(
        year: u8,
        month: u8,
        day: u8,
        hour: u8,
        minute: u8,
        second: u8,
    ) -> Result<Self, TimeError> {
        let fields = [year, month, day, hour, minute, second];
        for (field, value) in FIELD_NAMES.iter().zip(fields) {
            if value > 99 {
                return Err(TimeError::TooLarge {
                    field,
                    value: u32::from(value),
                });
            }
        }
        Ok(Self::from_fields(fields))
    }

    /// The reading of a UTC time; sub-second parts are dropped (the instrument counts whole
    /// seconds). Years outside 2000‥=2099 are an error.
    pub fn from_naive(time: &NaiveDateTime) -> Result<Self, TimeError> {
        use chrono::{Datelike, Timelike};
        let year = time.year();
        if !(2000..=2099).contains(&year) {
            return Err(TimeError::YearOutOfRange(year));
        }
        // Every cast below is of a value already known to be below 100.
        Ok(Self::from_fields([
            (year - 2000) as u8,
            time.month() as u8,
            time.day() as u8,
            time.hour() as u8,
            time.minute() as u8,
            time.second() as u8,
        ]))
    }

    fn from_fields([year, month, day, hour, minute, second]: [u8; 6]) -> Self {
        Self {
            year,
            month,
            day,
            hour,
            minute,
            second,
        }
    }

    fn fields(&self) -> [u8; 6] {
        [
            self.year,
            self.month,
            self.day,
            self.hour,
            self.minute,
            self.second,
        ]
    }

    /// Years since 2000 (0‥=99).
    pub const fn year_of_century(&self) -> u8 {
        self.year
    }
    /// Full year, 2000‥=2099.
    pub const fn year(&self) -> u16 {
        2000 + self.year as u16
    }
    /// Month as sent (1‥=12 in a calendar time).
    pub const fn month(&self) -> u8 {
        self.month
    }
    /// Day of the month as sent.
    pub const fn day(&self) -> u8 {
        self.day
    }
    /// Hour as sent.
    pub const fn hour(&self) -> u8 {
        self.hour
    }
    /// Minute as sent.
    pub const fn minute(&self) -> u8 {
        self.minute
    }
    /// Second as sent.
    pub const fn second(&self) -> u8 {
        self.second
    }

    /// The six BCD bytes in the given order.
    pub fn encode_bcd(&self, order: DateOrder) -> [u8; 6] {
        let values = self.fields();
        let (y, m, d) = order.date_positions();
        let mut ordered = values;
        ordered[y] = values[0];
        ordered[m] = values[1];
        ordered[d] = values[2];
        // Every field is at most 99 (checked on construction), so encoding cannot fail.
        ordered.map(|value| encode_bcd(value).unwrap_or(0))
    }

    /// Reads six BCD bytes in the given order. Only the BCD digits are checked, not the
    /// calendar (see [`Self::to_utc`]); the error's `index` is the position in `bytes`.
    pub fn decode_bcd(bytes: &[u8; 6], order: DateOrder) -> Result<Self, TimeError> {
        let (y, m, d) = order.date_positions();
        let positions = [y, m, d, 3, 4, 5];
        let mut fields = [0u8; 6];
        for (slot, (field, index)) in fields.iter_mut().zip(FIELD_NAMES.iter().zip(positions)) {
            let byte = bytes[index];
            *slot = decode_bcd(byte).ok_or(TimeError::InvalidBcd { index, field, byte })?;
        }
        Ok(Self::from_fields(fields))
    }

    /// The reading as a UTC time, or an error if it is not a calendar date and time of day
    /// (month 13, 30 February, hour 24, second 60...).
    pub fn to_naive(&self) -> Result<NaiveDateTime, TimeError> {
        NaiveDate::from_ymd_opt(
            i32::from(self.year()),
            u32::from(self.month),
            u32::from(self.day),
        )
        .and_then(|date| {
            date.and_hms_opt(
                u32::from(self.hour),
                u32::from(self.minute),
                u32::from(self.second),
            )
        })
        .ok_or(TimeError::NotACalendarTime {
            year: self.year,
            month: self.month,
            day: self.day,
            hour: self.hour,
            minute: self.minute,
            second: self.second,
        })
    }

    /// [`Self::to_naive`] as a `DateTime<Utc>`: the instrument's clock keeps GPS-disciplined UTC.
    pub fn to_utc(&self) -> Result<DateTime<Utc>, TimeError> {
        self.to_naive().map(|naive| naive.and_utc())
    }

    /// Whether the reading is a calendar date and time of day.
    pub fn is_calendar_time(&self) -> bool {
        self.to_naive().is_ok()
    }
}

impl std::fmt::Display for InstrumentTime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "20{:02}-{:02}-{:02} {:02}:{:02}:{:02}",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn time(fields: [u8; 6]) -> InstrumentTime {
        let [y, mo, d, h, mi, s] = fields;
        InstrumentTime::new(y, mo, d, h, mi, s).expect("two-digit fields")
    }

    #[test]
    fn sheet_order_puts_day_before_month() {
        let t = time([26, 12, 5, 7, 8, 9]);
        assert_eq!(
            t.encode_bcd(DateOrder::YearDayMonth),
            [0x26, 0x05, 0x12, 0x07, 0x08, 0x09]
        );
        assert_eq!(
            t.encode_bcd(DateOrder::YearMonthDay),
            [0x26, 0x12, 0x05, 0x07, 0x08, 0x09]
        );
        let back = InstrumentTime::decode_bcd(
            &[0x26, 0x05, 0x12, 0x07, 0x08, 0x09],
            DateOrder::YearDayMonth,
        )
        .expect("valid BCD");
        assert_eq!(back, t);
        assert_eq!(back.month(), 12);
        assert_eq!(back.day(), 5);
    }

    #[test]
    fn invalid_bcd_names_the_byte_position() {
        let err = InstrumentTime::decode_bcd(
            &[0x26, 0x05, 0x1A, 0x07, 0x08, 0x09],
            DateOrder::YearDayMonth,
        )
        .expect_err("0x1A is not BCD");
        assert_eq!(
            err,
            TimeError::InvalidBcd {
                index: 2,
                field: "month",
                byte: 0x1A
            }
        );
    }

    #[test]
    fn calendar_checks() {
        assert!(time([24, 2, 29, 23, 59, 59]).is_calendar_time()); // 2024 is a leap year
        assert!(!time([25, 2, 29, 0, 0, 0]).is_calendar_time());
        assert!(!time([26, 0, 1, 0, 0, 0]).is_calendar_time());
        assert!(!time([26, 13, 1, 0, 0, 0]).is_calendar_time());
        assert!(!time([26, 1, 1, 24, 0, 0]).is_calendar_time());
        assert!(!time([26, 1, 1, 0, 60, 0]).is_calendar_time());
        assert!(!time([26, 1, 1, 0, 0, 60]).is_calendar_time());
        assert_eq!(
            time([26, 12, 12, 5, 25, 55])
                .to_utc()
                .expect("valid")
                .to_rfc3339(),
            "2026-12-12T05:25:55+00:00"
        );
    }

    #[test]
    fn fields_above_99_are_refused() {
        assert_eq!(
            InstrumentTime::new(100, 1, 1, 0, 0, 0),
            Err(TimeError::TooLarge {
                field: "year",
                value: 100
            })
        );
        assert_eq!(
            InstrumentTime::new(1, 1, 1, 0, 0, 200),
            Err(TimeError::TooLarge {
                field: "second",
                value: 200
            })
        );
    }

    #[test]
    fn from_naive_checks_the_century() {
        let t = NaiveDate::from_ymd_opt(2099, 12, 31)
            .and_then(|d| d.and_hms_milli_opt(23, 59, 58, 900))
            .expect("valid");
        let reading = InstrumentTime::from_naive(&t).expect("in range");
        assert_eq!(reading.to_string(), "2099-12-31 23:59:58");
        let t = NaiveDate::from_ymd_opt(2100, 1, 1)
            .and_then(|d| d.and_hms_opt(0, 0, 0))
            .expect("valid");
        assert_eq!(
            InstrumentTime::from_naive(&t),
            Err(TimeError::YearOutOfRange(2100))
        );
    }

    proptest! {
        #[test]
        fn bcd_round_trip_in_both_orders(fields in proptest::array::uniform6(0u8..=99)) {
            let t = time(fields);
            for order in [DateOrder::YearDayMonth, DateOrder::YearMonthDay] {
                let bytes = t.encode_bcd(order);
                prop_assert_eq!(InstrumentTime::decode_bcd(&bytes, order), Ok(t));
            }
        }
    }
}
