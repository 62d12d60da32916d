//! The command table, applied to the model.

use super::*;
use crate::simulator::orientation::OrientationPreset;
use taratura_shared::Axis;

/// 2026-01-01 12:00 UT.
const T0: f64 = 1_767_268_800.0;

fn powered_on() -> (Firmware, InstrumentModel) {
    let truth = Truth::default();
    let mut model = InstrumentModel::new(&truth, 4, T0);
    let firmware = Firmware::power_on(&truth, &mut model, T0);
    (firmware, model)
}

#[test]
fn power_on_records_and_auto_compensates() {
    let (firmware, model) = powered_on();
    assert!(firmware.is_recording());
    assert_eq!(firmware.mode(), AcquisitionMode::FlashAndPc);
    let reading = model.display_noise_free_nt(T0 + 30.0);
    assert!(
        reading[0].abs() <= 4.0 && reading[2].abs() <= 4.0,
        "{reading:?}"
    );
}

#[test]
fn dac_commands_apply_only_while_recording() {
    let (mut fw, mut model) = powered_on();
    let dac = Command::SetDac {
        axis: Axis::Y,
        code: 1234,
    };
    assert_eq!(fw.handle(dac, &mut model, T0 + 1.0), None);
    assert_eq!(model.dac_codes()[1], 1234);
    assert_eq!(
        fw.handle(Command::StopAcquisition, &mut model, T0 + 2.0),
        None
    );
    assert!(!fw.is_recording());
    let dac = Command::SetDac {
        axis: Axis::Y,
        code: -5,
    };
    assert_eq!(fw.handle(dac, &mut model, T0 + 3.0), None);
    assert_eq!(model.dac_codes()[1], 1234);
    let counters = fw.counters();
    assert_eq!((counters.dac_applied, counters.dac_ignored), (1, 1));
    assert_eq!(counters.commands, 3);
    assert_eq!(counters.ignored, 1);
    let fates: Vec<CommandFate> = fw.log().map(|entry| entry.fate).collect();
    assert_eq!(
        fates,
        vec![
            CommandFate::Applied,
            CommandFate::Applied,
            CommandFate::IgnoredNotRecording
        ]
    );
    // Stop while stopped is ignored too.
    assert_eq!(
        fw.handle(Command::StopAcquisition, &mut model, T0 + 4.0),
        None
    );
    assert_eq!(fw.counters().ignored, 2);
}

#[test]
fn coefficients_are_read_and_written_only_while_stopped() {
    let (mut fw, mut model) = powered_on();
    let stored = model.stored().to_protocol_block();
    assert_eq!(fw.handle(Command::ReadCoefficients2, &mut model, T0), None);
    let mut new = stored;
    new[12] *= 1.001;
    assert_eq!(
        fw.handle(Command::SetCoefficients2(new), &mut model, T0),
        None
    );
    assert_eq!(model.stored().to_protocol_block(), stored);

    fw.handle(Command::StopAcquisition, &mut model, T0);
    assert_eq!(
        fw.handle(Command::ReadCoefficients2, &mut model, T0),
        Some(Answer::Coefficients2(stored))
    );
    assert_eq!(
        fw.handle(Command::SetCoefficients2(new), &mut model, T0),
        Some(Answer::Coefficients2Set)
    );
    assert_eq!(
        fw.handle(Command::ReadCoefficients2, &mut model, T0),
        Some(Answer::Coefficients2(new))
    );
    assert_eq!(fw.counters().coefficient_writes, 1);
}

#[test]
fn start_answers_and_recompensates_after_a_rotation() {
    let (mut fw, mut model) = powered_on();
    fw.handle(Command::StopAcquisition, &mut model, T0 + 1.0);
    // Start while stopped is the only way back; coefficients 1 needs recording.
    assert_eq!(
        fw.handle(Command::ReadCoefficients1, &mut model, T0 + 1.5),
        None
    );
    model.set_preset(OrientationPreset::ZParallel, Some(0.0));
    assert!(model.display_noise_free_nt(T0 + 2.0)[2].abs() > 3000.0);
    assert_eq!(
        fw.handle(Command::StartAcquisition, &mut model, T0 + 2.0),
        Some(Answer::Started)
    );
    assert!(fw.is_recording());
    let reading = model.display_noise_free_nt(T0 + 40.0);
    // X had been compensated for H (now ≈ 0 along X): it saturated and was re-nulled; Z was
    // nulled from F; Y reads its offset.
    assert!(reading.iter().all(|v| v.abs() <= 4.0), "{reading:?}");
    assert_eq!(
        fw.handle(Command::ReadCoefficients1, &mut model, T0 + 41.0),
        Some(Answer::Coefficients1 {
            mode: AcquisitionMode::FlashAndPc,
            supply_raw: 124,
            state: RecorderState::Recording
        })
    );
    // Starting again while recording is ignored.
    assert_eq!(
        fw.handle(Command::StartAcquisition, &mut model, T0 + 42.0),
        None
    );
}

#[test]
fn clock_config_mode_gps_and_flash_answers() {
    let (mut fw, mut model) = powered_on();
    fw.handle(Command::StopAcquisition, &mut model, T0);
    let now = fw.clock_time(T0 + 5.4).expect("in range");
    assert_eq!(now.to_string(), "2026-01-01 12:00:05");
    assert_eq!(
        fw.handle(Command::ReadTime, &mut model, T0 + 5.4),
        Some(Answer::Time(now))
    );
    let set = InstrumentTime::new(25, 6, 30, 23, 59, 50).expect("valid");
    assert_eq!(
        fw.handle(Command::SetTime(set), &mut model, T0 + 10.0),
        Some(Answer::TimeSet(set))
    );
    // 15 s later the instrument clock reads 15 s after the set time.
    let later = fw.clock_time(T0 + 25.0).expect("in range");
    assert_eq!(later.to_string(), "2025-07-01 00:00:05");
    assert_eq!(
        fw.handle(Command::ReadConfig, &mut model, T0),
        Some(Answer::Config { serial_number: 22 })
    );
    assert_eq!(
        fw.handle(
            Command::SetAcquisitionMode(AcquisitionMode::Pc),
            &mut model,
            T0
        ),
        Some(Answer::AcquisitionModeSet(AcquisitionMode::Pc))
    );
    assert_eq!(fw.mode(), AcquisitionMode::Pc);
    assert_eq!(
        fw.handle(Command::CheckFlash, &mut model, T0),
        Some(Answer::Flash {
            size_mb: 2048,
            free: 87
        })
    );
    let Some(Answer::Gps(position)) = fw.handle(Command::ReadGps, &mut model, T0) else {
        panic!("GPS answer expected");
    };
    // 42.3833° = 42° 22.998', 13.3167° = 13° 19.002', 682 m.
    assert_eq!(position.latitude_digits(), "4222998000");
    assert_eq!(position.longitude_digits(), "013190020000");
    assert_eq!(position.altitude_digits(), "006820");
}
