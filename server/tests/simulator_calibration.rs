//! A whole calibration against the simulator, through the wire: part 1 (K1 of each axis from
//! the parallel/antiparallel nulls and the reference F) and part 2 (K from ±1700-code DAC
//! steps, K2 written and checked), with the shared crate's math. The simulator is faithful
//! enough when the calibration finds its truth.

use crate::support;

use std::time::Duration;

use support::{Bench, Client};
use taratura_server::simulator::SimControl;
use taratura_server::simulator::orientation::OrientationPreset;
use taratura_server::simulator::truth::{OrientationTruth, Truth};
use taratura_shared::Axis;
use taratura_shared::math::k1::{K1Measurement, k1_refined};
use taratura_shared::math::k2::{k_signed, k2_new};
use taratura_shared::math::null::one_step_null;
use taratura_shared::protocol::{Answer, Command, CommandCode, DataFrame};

/// Frames averaged for a reading (60 s, the procedure's default window).
const WINDOW_FRAMES: usize = 60;
/// Seconds excluded after a DAC change or a rotation (the procedure's default).
const SETTLING_S: i64 = 10;

fn mark(frame: &DataFrame) -> i64 {
    frame.time_mark.to_utc().expect("calendar time").timestamp()
}

/// The operator at the PC, with the control interface as their hands.
struct Operator {
    client: Client,
    control: SimControl,
    last_mark: i64,
    changed_at_mark: i64,
}

/// Mean readings over a window and the marks it covers.
struct Window {
    mean_nt: [f64; 3],
    marks: Vec<i64>,
    dac: [i16; 3],
}

impl Operator {
    async fn frame(&mut self) -> DataFrame {
        let frame = self.client.next_frame().await;
        self.last_mark = mark(&frame);
        frame
    }

    async fn send(&mut self, command: Command) {
        self.client.send(command).await;
        self.changed_at_mark = self.last_mark;
    }

    fn turned(&mut self) {
        self.changed_at_mark = self.last_mark;
    }

    /// Waits out the settling time after the last change, then averages a window.
    async fn window(&mut self, frames: usize) -> Window {
        // A change made after frame S takes effect at S + 0.7 s at the latest.
        let first = self.changed_at_mark + 1 + SETTLING_S;
        let mut frame = self.frame().await;
        while mark(&frame) < first {
            frame = self.frame().await;
        }
        let mut sum = [0.0; 3];
        let mut marks = Vec::new();
        let dac = frame.dac_codes;
        for k in 0..frames {
            if k > 0 {
                frame = self.frame().await;
            }
            assert_eq!(frame.dac_codes, dac, "DAC changed inside a window");
            marks.push(mark(&frame));
            for reading in frame.variations_nt() {
                for (s, v) in sum.iter_mut().zip(reading) {
                    *s += v;
                }
            }
        }
        Window {
            mean_nt: sum.map(|s| s / (frames * 10) as f64),
            marks,
            dac,
        }
    }

    /// The reference magnetometer's mean over the seconds of a window (its GSM-90 lines).
    fn reference_mean(&self, marks: &[i64]) -> f64 {
        let shared = self.control.shared();
        let sum: f64 = marks
            .iter()
            .map(|&second| {
                let line = shared.reference_line(second);
                line.split(' ')
                    .nth(1)
                    .expect("F field")
                    .parse::<f64>()
                    .expect("F")
            })
            .sum();
        sum / marks.len() as f64
    }

    /// Nulls an axis within ±1 nT with the one-step rule; returns the window at the null.
    /// `expected_nt` is the field the operator expects along the axis (±F): a saturated
    /// reading is first brought into range with `DAC = −expected/K1`.
    async fn null(&mut self, axis: Axis, k1: f64, expected_nt: f64) -> Window {
        for _ in 0..6 {
            let window = self.window(5).await;
            let reading = window.mean_nt[axis.index()];
            if reading.abs() <= 1.0 {
                return self.window(WINDOW_FRAMES).await;
            }
            let code = if reading.abs() >= 3990.0 {
                (-expected_nt / k1).round() as i32
            } else {
                let dac = i32::from(window.dac[axis.index()]);
                one_step_null(dac, reading, k1, 4000.0)
                    .expect("null step")
                    .dac
            };
            let code = i16::try_from(code).expect("int16 code");
            self.send(Command::SetDac { axis, code }).await;
        }
        panic!("axis {axis} did not null");
    }

    async fn stop(&mut self) {
        self.client.send(Command::StopAcquisition).await;
        self.client.drain(Duration::from_millis(300)).await;
    }

    async fn start(&mut self) {
        self.client.send(Command::StartAcquisition).await;
        assert_eq!(
            self.client.answer(CommandCode::StartAcquisition).await,
            Answer::Started
        );
        self.frame().await;
        self.changed_at_mark = self.last_mark;
    }

    async fn read_coefficients(&mut self) -> [f32; 20] {
        self.client.send(Command::ReadCoefficients2).await;
        match self.client.answer(CommandCode::ReadCoefficients2).await {
            Answer::Coefficients2(block) => block,
            other => panic!("{other:?}"),
        }
    }

    async fn write_coefficients(&mut self, block: [f32; 20]) {
        self.client.send(Command::SetCoefficients2(block)).await;
        assert_eq!(
            self.client.answer(CommandCode::SetCoefficients2).await,
            Answer::Coefficients2Set
        );
        assert_eq!(self.read_coefficients().await, block);
    }

    /// Part 2's K of one axis with K1 as stored: ±1700 codes about DAC0.
    async fn measure_k(&mut self, axis: Axis, k1_stored: f64) -> f64 {
        let a = axis.index();
        let dac0 = self.window(1).await.dac[a];
        self.send(Command::SetDac {
            axis,
            code: dac0 + 1700,
        })
        .await;
        let plus = self.window(WINDOW_FRAMES).await;
        self.send(Command::SetDac {
            axis,
            code: dac0 - 1700,
        })
        .await;
        let minus = self.window(WINDOW_FRAMES).await;
        self.send(Command::SetDac { axis, code: dac0 }).await;
        k_signed(
            k1_stored,
            i32::from(dac0) + 1700,
            i32::from(dac0) - 1700,
            plus.mean_nt[a],
            minus.mean_nt[a],
        )
        .expect("K")
    }
}

#[tokio::test(start_paused = true)]
async fn a_calibration_against_the_simulator_finds_its_true_k1_and_k2() {
    let truth = Truth {
        orientation: OrientationTruth {
            initial: OrientationPreset::Meridian,
            hand_error_arcmin: 0.0,
        },
        ..Truth::default()
    };
    let bench = Bench::with_truth(truth.clone());
    let mut op = Operator {
        client: bench.client,
        control: bench.control.clone(),
        last_mark: 0,
        changed_at_mark: 0,
    };
    op.frame().await;
    let stored = op.control.state().stored_coefficients;
    let delta_f = truth.reference.site_difference_nt;

    // Part 1, Z then X then Y, as in the report.
    let mut k1_found = [0.0; 3];
    for axis in [Axis::Z, Axis::X, Axis::Y] {
        let a = axis.index();
        let (parallel, antiparallel) = match axis {
            Axis::X => (
                OrientationPreset::XParallel,
                OrientationPreset::XAntiparallel,
            ),
            Axis::Y => (
                OrientationPreset::YParallel,
                OrientationPreset::YAntiparallel,
            ),
            Axis::Z => (
                OrientationPreset::ZParallel,
                OrientationPreset::ZAntiparallel,
            ),
        };
        for other in axis.transverse() {
            op.send(Command::SetDac {
                axis: other,
                code: 0,
            })
            .await;
        }
        let mut dac = [0i32; 2];
        let mut residual = [0.0; 2];
        let mut f = [0.0; 2];
        let mut transverse = [[0.0; 2]; 2];
        for (position, preset) in [parallel, antiparallel].into_iter().enumerate() {
            op.control.set_orientation(preset, None).expect("preset");
            op.turned();
            let f_now = op.reference_mean(&[op.last_mark]) - delta_f;
            let expected = if position == 0 { f_now } else { -f_now };
            let window = op.null(axis, stored.k1(axis), expected).await;
            for (slot, t) in transverse[position].iter_mut().zip(axis.transverse()) {
                *slot = window.mean_nt[t.index()];
                assert!(slot.abs() <= 100.0, "transverse {t}: {slot}");
            }
            dac[position] = i32::from(window.dac[a]);
            residual[position] = window.mean_nt[a];
            f[position] = op.reference_mean(&window.marks);
        }
        let mut measurement = K1Measurement::plain(f[0], f[1], dac[0], dac[1]);
        measurement.residual_nt = Some(residual);
        measurement.site_difference_nt = Some(delta_f);
        measurement.transverse_nt = Some(transverse);
        let result = k1_refined(&measurement).expect("K1");
        let k1_true = truth.instrument.k1_true[a];
        let refined_ppm = (result.k1 / k1_true - 1.0) * 1e6;
        let report_ppm = (result.k1_report / k1_true - 1.0) * 1e6;
        // The refined K1 is the truth to a few ppm; the report's formula misses the site
        // difference (2·1.5 nT of ≈ 93 000 nT ≈ 32 ppm).
        assert!(refined_ppm.abs() < 3.0, "{axis}: refined {refined_ppm} ppm");
        assert!(report_ppm.abs() > 20.0, "{axis}: report {report_ppm} ppm");
        k1_found[a] = result.k1;
    }

    // Write the three K1 (stop → write → start).
    op.stop().await;
    let mut block = op.read_coefficients().await;
    for axis in Axis::ALL {
        block[9 + axis.index()] = k1_found[axis.index()] as f32;
    }
    op.write_coefficients(block).await;

    // Part 2: magnetic meridian, level; the start auto-compensates.
    op.control
        .set_orientation(OrientationPreset::Meridian, None)
        .expect("preset");
    op.start().await;
    let at_dac0 = op.window(5).await;
    for v in at_dac0.mean_nt {
        assert!(v.abs() <= 100.0, "{:?}", at_dac0.mean_nt);
    }
    for iteration in 0..2 {
        for axis in [Axis::X, Axis::Y, Axis::Z] {
            let a = axis.index();
            let k1_stored = f64::from(block[9 + a]);
            let k = op.measure_k(axis, k1_stored).await;
            let k2_old = f64::from(block[12 + a]);
            let k2 = k2_new(k2_old, k).expect("K2");
            let k2_true = truth.instrument.k2_true[a];
            if iteration == 0 {
                // K corrects the stored 0.08 % error…
                assert!((k - 1.0).abs() > 5e-4, "{axis}: K = {k}");
                assert!(
                    (k2 / k2_true - 1.0).abs() < 1e-5,
                    "{axis}: K2 {k2} vs {k2_true}"
                );
                block[12 + a] = k2 as f32;
            } else {
                // …and after writing it the next K is 1 within the report's tolerance.
                assert!((k - 1.0).abs() < 1e-5, "{axis}: K = {k} after calibration");
            }
        }
        if iteration == 0 {
            op.stop().await;
            op.write_coefficients(block).await;
            op.start().await;
        }
    }
    let state = op.control.state();
    for axis in Axis::ALL {
        assert!((state.display_gain[axis.index()] - 1.0).abs() < 1e-5);
        assert!(state.k1_stored_error[axis.index()].abs() < 3e-6);
    }
}
