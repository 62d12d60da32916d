//! Commands: exact bytes of every row of the command table, preconditions, round trips.

use proptest::prelude::*;

use super::strategies;
use crate::Axis;
use crate::protocol::command::COEFFICIENTS2_NAMES;
use crate::protocol::{
    AcquisitionMode, Command, CommandCode, CommandError, DateOrder, InstrumentTime, Precondition,
};

fn time() -> InstrumentTime {
    InstrumentTime::new(26, 12, 5, 7, 8, 9).expect("two digits")
}

#[test]
fn every_command_encodes_as_in_the_table() {
    let cases: Vec<(Command, Vec<u8>)> = vec![
        (Command::ReadConfig, vec![0x3D, 0x30, 0x00, 0x00]),
        (Command::ReadTime, vec![0x3D, 0x31]),
        // YY DD MM hh mm ss: 2026, day 05, month 12
        (
            Command::SetTime(time()),
            vec![0x3D, 0x32, 0x26, 0x05, 0x12, 0x07, 0x08, 0x09],
        ),
        (
            Command::SetAcquisitionMode(AcquisitionMode::Pc),
            vec![0x3D, 0x33, 0x00, 0x02],
        ),
        (Command::ReadCoefficients1, vec![0x3D, 0x34]),
        (Command::ReadCoefficients2, vec![0x3D, 0x36]),
        (Command::ReadGps, vec![0x3D, 0x37, 0x00, 0x00]),
        (Command::StopAcquisition, vec![0x3D, 0x38]),
        (Command::StartAcquisition, vec![0x3D, 0x39]),
        (Command::CheckFlash, vec![0x3D, 0x3A]),
        (
            Command::SetDac {
                axis: Axis::X,
                code: -2,
            },
            vec![0x3D, 0x3D, 0xFE, 0xFF],
        ),
        (
            Command::SetDac {
                axis: Axis::Y,
                code: 0x1234,
            },
            vec![0x3D, 0x3E, 0x34, 0x12],
        ),
        (
            Command::SetDac {
                axis: Axis::Z,
                code: i16::MIN,
            },
            vec![0x3D, 0x3F, 0x00, 0x80],
        ),
    ];
    for (command, bytes) in cases {
        assert_eq!(command.encode(), bytes, "{command:?}");
        assert_eq!(bytes.len(), command.code().request_len(), "{command:?}");
        assert_eq!(Command::decode(&bytes), Ok((command, bytes.len())));
    }
}

#[test]
fn set_time_in_year_month_day_order() {
    assert_eq!(
        Command::SetTime(time()).encode_with(DateOrder::YearMonthDay),
        vec![0x3D, 0x32, 0x26, 0x12, 0x05, 0x07, 0x08, 0x09]
    );
}

#[test]
fn set_coefficients_2_sends_twenty_floats_after_padding() {
    // The seed report's K1x, K2z and KVBAT in their protocol positions (9, 14, 19).
    let mut values = [0f32; 20];
    values[9] = 2.116_684;
    values[14] = 9.487_178e-5;
    values[19] = 1.232_751;
    let bytes = Command::SetCoefficients2(values).encode();
    assert_eq!(bytes.len(), 84);
    assert_eq!(bytes[..4], [0x3D, 0x35, 0x00, 0x00]);
    assert_eq!(bytes[4 + 9 * 4..4 + 10 * 4], 2.116_684f32.to_le_bytes());
    assert_eq!(bytes[4 + 14 * 4..4 + 15 * 4], 9.487_178e-5f32.to_le_bytes());
    assert_eq!(bytes[80..84], 1.232_751f32.to_le_bytes());
    assert_eq!(COEFFICIENTS2_NAMES[9], "K1x");
    assert_eq!(COEFFICIENTS2_NAMES[14], "K2z");
    assert_eq!(COEFFICIENTS2_NAMES[19], "KVBAT");
}

#[test]
fn preconditions_and_answers_follow_the_table() {
    for code in CommandCode::ALL {
        let recording_only = matches!(code.byte(), 0x34 | 0x38 | 0x3D | 0x3E | 0x3F);
        let expected = if recording_only {
            Precondition::Recording
        } else {
            Precondition::Stopped
        };
        assert_eq!(code.precondition(), expected, "{code}");
        let silent = matches!(code.byte(), 0x38 | 0x3D | 0x3E | 0x3F);
        assert_eq!(code.expects_answer(), !silent, "{code}");
        assert_eq!(CommandCode::from_byte(code.byte()), Some(code));
    }
    assert_eq!(CommandCode::from_byte(0x3B), None);
    assert_eq!(CommandCode::from_byte(0x3C), None);
    let lengths: Vec<_> = CommandCode::ALL.iter().map(|c| c.answer_len()).collect();
    assert_eq!(
        lengths,
        vec![
            Some(7),
            Some(8),
            Some(8),
            Some(4),
            Some(6),
            Some(2),
            Some(84),
            Some(16),
            None,
            Some(2),
            Some(5),
            None,
            None,
            None
        ]
    );
}

#[test]
fn decode_errors_are_typed() {
    assert_eq!(Command::decode(&[]), Err(CommandError::Empty));
    assert_eq!(
        Command::decode(&[0x3F, 0x30]),
        Err(CommandError::WrongLeadingByte { found: 0x3F })
    );
    assert_eq!(
        Command::decode(&[0x3D, 0x3B]),
        Err(CommandError::UnknownCode { found: 0x3B })
    );
    assert_eq!(
        Command::decode(&[0x3D, 0x35, 0, 0, 1, 2]),
        Err(CommandError::Incomplete {
            code: CommandCode::SetCoefficients2,
            expected: 84,
            got: 6
        })
    );
    assert_eq!(
        Command::decode(&[0x3D, 0x33, 0, 9]),
        Err(CommandError::BadMode(9))
    );
    let err = Command::decode(&[0x3D, 0x32, 0x26, 0x05, 0x1F, 0x07, 0x08, 0x09])
        .expect_err("0x1F is not BCD");
    assert!(
        matches!(err, CommandError::Time { offset: 4, .. }),
        "{err:?}"
    );
    assert!(err.to_string().starts_with("byte 4:"), "{err}");
}

fn command() -> impl Strategy<Value = Command> {
    let axis = prop_oneof![Just(Axis::X), Just(Axis::Y), Just(Axis::Z)];
    prop_oneof![
        Just(Command::ReadConfig),
        Just(Command::ReadTime),
        proptest::array::uniform6(0u8..=99).prop_map(|[y, mo, d, h, mi, s]| {
            Command::SetTime(InstrumentTime::new(y, mo, d, h, mi, s).expect("two digits"))
        }),
        strategies::acquisition_mode().prop_map(Command::SetAcquisitionMode),
        Just(Command::ReadCoefficients1),
        proptest::collection::vec(any::<u32>(), 20).prop_map(|bits| {
            let mut values = [0f32; 20];
            for (value, bits) in values.iter_mut().zip(bits) {
                *value = f32::from_bits(bits);
            }
            Command::SetCoefficients2(values)
        }),
        Just(Command::ReadCoefficients2),
        Just(Command::ReadGps),
        Just(Command::StopAcquisition),
        Just(Command::StartAcquisition),
        Just(Command::CheckFlash),
        (axis, any::<i16>()).prop_map(|(axis, code)| Command::SetDac { axis, code }),
    ]
}

proptest! {
    #[test]
    fn command_round_trip(command in command(), trailing in proptest::collection::vec(any::<u8>(), 0..8)) {
        for order in [DateOrder::YearDayMonth, DateOrder::YearMonthDay] {
            let mut bytes = command.encode_with(order);
            let len = bytes.len();
            prop_assert_eq!(len, command.code().request_len());
            bytes.extend_from_slice(&trailing);
            let (back, consumed) = Command::decode_with(&bytes, order).expect("valid command");
            prop_assert_eq!(consumed, len);
            // Compare encodings: bit-exact floats, NaN payloads included.
            prop_assert_eq!(back.encode_with(order), command.encode_with(order));
        }
    }
}
