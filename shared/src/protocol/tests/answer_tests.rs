//! Answers: known bytes, every error, round trips.

use proptest::prelude::*;

use super::strategies;
use crate::protocol::{
    AcquisitionMode, Answer, AnswerError, CommandCode, DateOrder, GpsPosition, InstrumentTime,
    RecorderState, decode_answer, decode_answer_with,
};

#[test]
fn config_answer_with_either_code() {
    let bytes = [0x3F, 0x30, b'0', b'2', b'5', b' ', 0x17];
    assert_eq!(
        decode_answer(CommandCode::ReadConfig, &bytes),
        Ok((
            Answer::Config {
                serial_number: 0x17
            },
            7
        ))
    );
    // The sheet prints 0x37 as the answer code.
    let sheet = [0x3F, 0x37, b'0', b'2', b'5', b' ', 0x17];
    assert_eq!(
        decode_answer(CommandCode::ReadConfig, &sheet),
        Ok((
            Answer::Config {
                serial_number: 0x17
            },
            7
        ))
    );
    let wrong_model = [0x3F, 0x30, b'0', b'3', b'6', b' ', 1];
    assert_eq!(
        decode_answer(CommandCode::ReadConfig, &wrong_model),
        Err(AnswerError::InvalidField {
            offset: 3,
            field: "model \"025 \"",
            byte: b'3'
        })
    );
}

#[test]
fn time_answers_in_sheet_order() {
    let bytes = [0x3F, 0x31, 0x26, 0x05, 0x12, 0x07, 0x08, 0x09, 0xAA];
    let expected = InstrumentTime::new(26, 12, 5, 7, 8, 9).expect("two digits");
    assert_eq!(
        decode_answer(CommandCode::ReadTime, &bytes),
        Ok((Answer::Time(expected), 8))
    );
    let (answer, _) = decode_answer_with(CommandCode::ReadTime, &bytes, DateOrder::YearMonthDay)
        .expect("valid BCD");
    assert_eq!(
        answer,
        Answer::Time(InstrumentTime::new(26, 5, 12, 7, 8, 9).expect("two digits"))
    );
    let echo = [0x3F, 0x32, 0x26, 0x05, 0x12, 0x07, 0x08, 0x09];
    assert_eq!(
        decode_answer(CommandCode::SetTime, &echo),
        Ok((Answer::TimeSet(expected), 8))
    );
    let bad = [0x3F, 0x31, 0x26, 0x05, 0x12, 0x07, 0x6A, 0x09];
    assert_eq!(
        decode_answer(CommandCode::ReadTime, &bad),
        Err(AnswerError::InvalidBcd {
            offset: 6,
            byte: 0x6A
        })
    );
}

#[test]
fn coefficients_answers() {
    assert_eq!(
        decode_answer(CommandCode::SetCoefficients1, &[0x3F, 0x33, 0x00, 0x02]),
        Ok((Answer::AcquisitionModeSet(AcquisitionMode::Pc), 4))
    );
    assert_eq!(
        decode_answer(
            CommandCode::ReadCoefficients1,
            &[0x3F, 0x34, 0x00, 0x03, 123, 0x01]
        ),
        Ok((
            Answer::Coefficients1 {
                mode: AcquisitionMode::FlashAndPc,
                supply_raw: 123,
                state: RecorderState::Recording
            },
            6
        ))
    );
    assert_eq!(
        decode_answer(
            CommandCode::ReadCoefficients1,
            &[0x3F, 0x34, 0x00, 0x03, 123, 0x02]
        ),
        Err(AnswerError::InvalidField {
            offset: 5,
            field: "mode1 (0 menu, 1 recording)",
            byte: 2
        })
    );
    assert_eq!(
        decode_answer(CommandCode::SetCoefficients1, &[0x3F, 0x33, 0x00, 0x07]),
        Err(AnswerError::InvalidField {
            offset: 3,
            field: "mode (1 FLASH, 2 PC, 3 FLASH+PC)",
            byte: 7
        })
    );
    assert_eq!(
        decode_answer(CommandCode::SetCoefficients2, &[0x3F, 0x35]),
        Ok((Answer::Coefficients2Set, 2))
    );

    // Read coefficients 2: the seed report's .def values (as f32) in protocol order.
    let seed: [f32; 20] = [
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        2.116_684,
        2.177_900_8,
        -2.149_644_6,
        -9.332_7e-5,
        -9.613_651_5e-5,
        9.487_178e-5,
        7.515_999_5e-3,
        7.515_999_5e-3,
        -236.0,
        -237.0,
        1.232_751,
    ];
    let mut bytes = vec![0x3F, 0x36, 0xFF, 0xEE]; // don't-care padding
    for value in seed {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    let (answer, consumed) =
        decode_answer(CommandCode::ReadCoefficients2, &bytes).expect("complete");
    assert_eq!(consumed, 84);
    let Answer::Coefficients2(values) = answer else {
        panic!("expected coefficients 2, got {answer:?}");
    };
    assert_eq!(values, seed);
    assert_eq!(values[9], 2.116_684); // K1x
    assert_eq!(values[17], -236.0); // KTF0
}

#[test]
fn gps_start_and_flash_answers() {
    let bytes = [
        0x3F, 0x37, 0x45, 0x30, 0x12, 0x34, 0x56, 0x01, 0x10, 0x20, 0x30, 0x40, 0x50, 0x00, 0x12,
        0x34,
    ];
    let (answer, consumed) = decode_answer(CommandCode::ReadGps, &bytes).expect("complete");
    assert_eq!(consumed, 16);
    let Answer::Gps(position) = answer else {
        panic!("expected GPS, got {answer:?}");
    };
    assert_eq!(position.latitude_digits(), "4530123456");
    assert_eq!(position.longitude_digits(), "011020304050");
    assert_eq!(position.altitude_digits(), "001234");
    let mut bad = bytes;
    bad[9] = 0x2C;
    assert_eq!(
        decode_answer(CommandCode::ReadGps, &bad),
        Err(AnswerError::InvalidBcd {
            offset: 9,
            byte: 0x2C
        })
    );
    assert_eq!(
        decode_answer(CommandCode::StartAcquisition, &[0x3F, 0x39, b'L', b'0']),
        Ok((Answer::Started, 2))
    );
    assert_eq!(
        decode_answer(CommandCode::CheckFlash, &[0x3F, 0x3A, 0x00, 0x08, 90]),
        Ok((
            Answer::Flash {
                size_mb: 2048,
                free: 90
            },
            5
        ))
    );
}

#[test]
fn framing_errors() {
    assert_eq!(
        decode_answer(CommandCode::ReadTime, &[0x4C, 0x30]),
        Err(AnswerError::WrongLeadingByte { found: 0x4C })
    );
    assert_eq!(
        decode_answer(CommandCode::ReadTime, &[0x3F, 0x36, 0, 0]),
        Err(AnswerError::UnexpectedCode {
            expected: CommandCode::ReadTime,
            found: 0x36
        })
    );
    // 0x37 is only accepted in place of 0x30, not elsewhere.
    assert!(matches!(
        decode_answer(CommandCode::ReadTime, &[0x3F, 0x37]),
        Err(AnswerError::UnexpectedCode { .. })
    ));
    for code in [
        CommandCode::StopAcquisition,
        CommandCode::SetDacX,
        CommandCode::SetDacY,
        CommandCode::SetDacZ,
    ] {
        assert_eq!(
            decode_answer(code, &[0x3F, code.byte()]),
            Err(AnswerError::NoAnswer(code))
        );
    }
    let full = [0x3F, 0x3A, 0x00, 0x08, 90];
    for got in 0..full.len() {
        assert_eq!(
            decode_answer(CommandCode::CheckFlash, &full[..got]),
            Err(AnswerError::Incomplete {
                expected_command: CommandCode::CheckFlash,
                expected: 5,
                got
            })
        );
    }
    let message = decode_answer(CommandCode::CheckFlash, &full[..3])
        .expect_err("short")
        .to_string();
    assert_eq!(
        message,
        "truncated answer to check FLASH (0x3A): expected 5 bytes, got 3"
    );
}

fn bcd_bytes<const N: usize>() -> impl Strategy<Value = [u8; N]> {
    proptest::collection::vec(0u8..=99, N).prop_map(|values| {
        let mut bytes = [0u8; N];
        for (byte, value) in bytes.iter_mut().zip(values) {
            *byte = ((value / 10) << 4) | (value % 10);
        }
        bytes
    })
}

fn answer() -> impl Strategy<Value = Answer> {
    let time = proptest::array::uniform6(0u8..=99).prop_map(|[y, mo, d, h, mi, s]| {
        InstrumentTime::new(y, mo, d, h, mi, s).expect("two digits")
    });
    let state = prop_oneof![Just(RecorderState::Menu), Just(RecorderState::Recording)];
    prop_oneof![
        any::<u8>().prop_map(|serial_number| Answer::Config { serial_number }),
        time.clone().prop_map(Answer::Time),
        time.prop_map(Answer::TimeSet),
        strategies::acquisition_mode().prop_map(Answer::AcquisitionModeSet),
        (strategies::acquisition_mode(), any::<u8>(), state).prop_map(
            |(mode, supply_raw, state)| {
                Answer::Coefficients1 {
                    mode,
                    supply_raw,
                    state,
                }
            }
        ),
        Just(Answer::Coefficients2Set),
        proptest::collection::vec(any::<u32>(), 20).prop_map(|bits| {
            let mut values = [0f32; 20];
            for (value, bits) in values.iter_mut().zip(bits) {
                *value = f32::from_bits(bits);
            }
            Answer::Coefficients2(values)
        }),
        (bcd_bytes::<5>(), bcd_bytes::<6>(), bcd_bytes::<3>()).prop_map(|(lat, lon, alt)| {
            Answer::Gps(GpsPosition::from_bcd(lat, lon, alt).expect("valid BCD"))
        }),
        Just(Answer::Started),
        (any::<u16>(), any::<u8>()).prop_map(|(size_mb, free)| Answer::Flash { size_mb, free }),
    ]
}

proptest! {
    #[test]
    fn answer_round_trip(
        answer in answer(),
        trailing in proptest::collection::vec(any::<u8>(), 0..160),
    ) {
        for order in [DateOrder::YearDayMonth, DateOrder::YearMonthDay] {
            let mut bytes = answer.encode_with(order);
            let len = bytes.len();
            prop_assert_eq!(Some(len), answer.code().answer_len());
            // Answers share the line with frames: whatever follows is not consumed.
            bytes.extend_from_slice(&trailing);
            let (back, consumed) = decode_answer_with(answer.code(), &bytes, order)
                .expect("valid answer");
            prop_assert_eq!(consumed, len);
            prop_assert_eq!(back.encode_with(order), answer.encode_with(order));
            if !matches!(answer, Answer::Coefficients2(_)) {
                prop_assert_eq!(back, answer);
            }
            // Any strict prefix asks for more bytes.
            for got in 0..len {
                let incomplete = matches!(
                    decode_answer_with(answer.code(), &bytes[..got], order),
                    Err(AnswerError::Incomplete { expected, got: g, .. }) if expected == len && g == got
                );
                prop_assert!(incomplete);
            }
        }
    }
}
