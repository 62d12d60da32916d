//! Binary-coded decimal, as the LEMI-025 sends its clock and GPS fields: two decimal digits per
//! byte, tens in the high nibble (`0x59` is 59).

/// Value (0‥=99) of a BCD byte, or `None` when a nibble is not a decimal digit.
pub const fn decode_bcd(byte: u8) -> Option<u8> {
    let tens = byte >> 4;
    let units = byte & 0x0F;
    if tens > 9 || units > 9 {
        None
    } else {
        Some(tens * 10 + units)
    }
}

/// BCD byte of `value`, or `None` when it needs more than two digits.
pub const fn encode_bcd(value: u8) -> Option<u8> {
    if value > 99 {
        None
    } else {
        Some(((value / 10) << 4) | (value % 10))
    }
}

/// Position (index into `bytes`) and value of the first byte that is not valid BCD.
pub fn first_invalid_bcd(bytes: &[u8]) -> Option<(usize, u8)> {
    bytes
        .iter()
        .enumerate()
        .find(|(_, byte)| decode_bcd(**byte).is_none())
        .map(|(index, byte)| (index, *byte))
}

/// The decimal digits of a run of BCD bytes, most significant first (`[0x45, 0x07]` is
/// `"4507"`), or `None` if a byte is not valid BCD.
pub fn bcd_digits(bytes: &[u8]) -> Option<String> {
    let mut digits = String::with_capacity(bytes.len() * 2);
    for &byte in bytes {
        let value = decode_bcd(byte)?;
        digits.push(char::from(b'0' + value / 10));
        digits.push(char::from(b'0' + value % 10));
    }
    Some(digits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn known_values() {
        assert_eq!(decode_bcd(0x00), Some(0));
        assert_eq!(decode_bcd(0x09), Some(9));
        assert_eq!(decode_bcd(0x10), Some(10));
        assert_eq!(decode_bcd(0x59), Some(59));
        assert_eq!(decode_bcd(0x99), Some(99));
        assert_eq!(encode_bcd(26), Some(0x26));
        assert_eq!(encode_bcd(0), Some(0x00));
        assert_eq!(encode_bcd(99), Some(0x99));
    }

    #[test]
    fn nibbles_above_nine_are_rejected() {
        for byte in [0x0A, 0x0F, 0xA0, 0xF0, 0x9A, 0xA9, 0xFF, 0x4C] {
            assert_eq!(decode_bcd(byte), None, "byte {byte:#04x}");
        }
    }

    #[test]
    fn values_above_99_cannot_be_encoded() {
        assert_eq!(encode_bcd(100), None);
        assert_eq!(encode_bcd(255), None);
    }

    #[test]
    fn every_two_digit_value_round_trips() {
        for value in 0..=99u8 {
            let byte = encode_bcd(value).expect("two digits");
            assert_eq!(decode_bcd(byte), Some(value));
            // The hex spelling of a BCD byte is its decimal spelling.
            assert_eq!(format!("{byte:02x}"), format!("{value:02}"));
        }
    }

    #[test]
    fn digits_and_first_invalid() {
        assert_eq!(bcd_digits(&[0x45, 0x07, 0x12]).as_deref(), Some("450712"));
        assert_eq!(bcd_digits(&[]).as_deref(), Some(""));
        assert_eq!(bcd_digits(&[0x45, 0x7A]), None);
        assert_eq!(
            first_invalid_bcd(&[0x12, 0x34, 0xB0, 0xC0]),
            Some((2, 0xB0))
        );
        assert_eq!(first_invalid_bcd(&[0x12, 0x34]), None);
    }

    proptest! {
        #[test]
        fn decode_accepts_exactly_the_decimal_nibbles(byte in any::<u8>()) {
            let valid = (byte >> 4) <= 9 && (byte & 0x0F) <= 9;
            prop_assert_eq!(decode_bcd(byte).is_some(), valid);
            if let Some(value) = decode_bcd(byte) {
                prop_assert_eq!(encode_bcd(value), Some(byte));
            }
        }
    }
}
