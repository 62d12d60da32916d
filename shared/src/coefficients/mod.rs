//! The 20 instrument coefficients of a LEMI-025 ("coefficients 2", commands 0x35/0x36) and
//! their vendor `.def` file.
//!
//! The instrument keeps them as float32; [`Coefficients`] holds f64 so that calibration
//! results keep full precision until they are sent ([`Coefficients::to_protocol_block`] rounds
//! to float32 exactly once, at the wire).

pub mod def;
mod diff;
mod key;
mod plausible;
mod vendor_number;

pub use def::{DefError, DefWriteError, check_def, parse_def, write_def};
pub use diff::CoefficientChange;
pub use key::{CoefficientKey, UnknownCoefficient};
pub use plausible::{Implausible, PlausibleRange};
pub use vendor_number::{format_vendor_number, parse_vendor_number};

use serde::{Deserialize, Serialize};

use crate::Axis;

/// The 20 coefficients, named as in the vendor `.def` file. JSON (serde) uses the `.def` names
/// as keys (`"K1x"`, `"KTF0"`, …) and refuses missing or unknown keys.
///
/// Field order is the order of the protocol's 20-float block. Positions 4–9 (Ax2..Az2,
/// Kxy..Kxz) are called Beta, Gamma, Xi, Exy, Eyz, Exz in the protocol sheet: see
/// [`CoefficientKey`] — the identity of these quantities is to be confirmed on an instrument.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coefficients {
    /// X DAC offset (protocol: Ax1).
    #[serde(rename = "Ax1")]
    pub ax1: f64,
    /// Y DAC offset (protocol: Ay1).
    #[serde(rename = "Ay1")]
    pub ay1: f64,
    /// Z DAC offset (protocol: Az1).
    #[serde(rename = "Az1")]
    pub az1: f64,
    /// X ADC offset (protocol position 4: Beta — to be confirmed on an instrument).
    #[serde(rename = "Ax2")]
    pub ax2: f64,
    /// Y ADC offset (protocol position 5: Gamma — to be confirmed on an instrument).
    #[serde(rename = "Ay2")]
    pub ay2: f64,
    /// Z ADC offset (protocol position 6: Xi — to be confirmed on an instrument).
    #[serde(rename = "Az2")]
    pub az2: f64,
    /// X–Y non-orthogonality, rad (protocol position 7: Exy — to be confirmed).
    #[serde(rename = "Kxy")]
    pub kxy: f64,
    /// Y–Z non-orthogonality, rad (protocol position 8: Eyz — to be confirmed).
    #[serde(rename = "Kyz")]
    pub kyz: f64,
    /// X–Z non-orthogonality, rad (protocol position 9: Exz — to be confirmed).
    #[serde(rename = "Kxz")]
    pub kxz: f64,
    /// X DAC slope, nT per code (sign set by the winding).
    #[serde(rename = "K1x")]
    pub k1x: f64,
    /// Y DAC slope, nT per code.
    #[serde(rename = "K1y")]
    pub k1y: f64,
    /// Z DAC slope, nT per code.
    #[serde(rename = "K1z")]
    pub k1z: f64,
    /// X ADC slope, nT per code.
    #[serde(rename = "K2x")]
    pub k2x: f64,
    /// Y ADC slope, nT per code.
    #[serde(rename = "K2y")]
    pub k2y: f64,
    /// Z ADC slope, nT per code.
    #[serde(rename = "K2z")]
    pub k2z: f64,
    /// Sensor thermometer slope, °C per code.
    #[serde(rename = "KTF")]
    pub ktf: f64,
    /// Electronics thermometer slope, °C per code.
    #[serde(rename = "KTE")]
    pub kte: f64,
    /// Sensor thermometer offset, °C.
    #[serde(rename = "KTF0")]
    pub ktf0: f64,
    /// Electronics thermometer offset, °C.
    #[serde(rename = "KTE0")]
    pub kte0: f64,
    /// Supply voltmeter scale.
    #[serde(rename = "KVBAT")]
    pub kvbat: f64,
}

impl Coefficients {
    /// All 20 values in block order.
    pub fn values(&self) -> [f64; 20] {
        CoefficientKey::ALL.map(|key| self.get(key))
    }

    /// Coefficients from 20 values in block order.
    pub fn from_values(values: [f64; 20]) -> Coefficients {
        let mut coefficients = Coefficients::zero();
        for (key, value) in CoefficientKey::ALL.into_iter().zip(values) {
            coefficients.set(key, value);
        }
        coefficients
    }

    /// Every coefficient zero: a starting point, not a usable instrument.
    pub const fn zero() -> Coefficients {
        Coefficients {
            ax1: 0.0,
            ay1: 0.0,
            az1: 0.0,
            ax2: 0.0,
            ay2: 0.0,
            az2: 0.0,
            kxy: 0.0,
            kyz: 0.0,
            kxz: 0.0,
            k1x: 0.0,
            k1y: 0.0,
            k1z: 0.0,
            k2x: 0.0,
            k2y: 0.0,
            k2z: 0.0,
            ktf: 0.0,
            kte: 0.0,
            ktf0: 0.0,
            kte0: 0.0,
            kvbat: 0.0,
        }
    }

    /// The coefficients of the instrument in the seed report (its example `.def`,
    /// [`def::SEED_EXAMPLE_DEF`]).
    ///
    /// Each value is the float32 the instrument holds; printed with the vendor's 15 digits it
    /// gives the report's number (see the tests), and [`parse_def`] of the report's text
    /// returns exactly these values.
    // The literals keep the report's 15 digits so they can be compared with it by eye.
    #[allow(clippy::excessive_precision)]
    pub const fn seed_example() -> Coefficients {
        Coefficients {
            ax1: 0.0,
            ay1: 0.0,
            az1: 0.0,
            ax2: 0.0,
            ay2: 0.0,
            az2: 0.0,
            kxy: 0.0,
            kyz: 0.0,
            kxz: 0.0,
            k1x: 2.116_683_959_960_94_f32 as f64,
            k1y: 2.177_900_791_168_21_f32 as f64,
            k1z: -2.149_644_613_265_99_f32 as f64,
            k2x: -9.332_699_846_709_15e-5_f32 as f64,
            k2y: -9.613_651_491_235_94e-5_f32 as f64,
            k2z: 9.487_177_885_603_16e-5_f32 as f64,
            ktf: 7.515_999_488_532_54e-3_f32 as f64,
            kte: 7.515_999_488_532_54e-3_f32 as f64,
            ktf0: -236.0,
            kte0: -237.0,
            kvbat: 1.232_751_011_848_45_f32 as f64,
        }
    }

    /// The value of one coefficient.
    pub const fn get(&self, key: CoefficientKey) -> f64 {
        match key {
            CoefficientKey::Ax1 => self.ax1,
            CoefficientKey::Ay1 => self.ay1,
            CoefficientKey::Az1 => self.az1,
            CoefficientKey::Ax2 => self.ax2,
            CoefficientKey::Ay2 => self.ay2,
            CoefficientKey::Az2 => self.az2,
            CoefficientKey::Kxy => self.kxy,
            CoefficientKey::Kyz => self.kyz,
            CoefficientKey::Kxz => self.kxz,
            CoefficientKey::K1x => self.k1x,
            CoefficientKey::K1y => self.k1y,
            CoefficientKey::K1z => self.k1z,
            CoefficientKey::K2x => self.k2x,
            CoefficientKey::K2y => self.k2y,
            CoefficientKey::K2z => self.k2z,
            CoefficientKey::Ktf => self.ktf,
            CoefficientKey::Kte => self.kte,
            CoefficientKey::Ktf0 => self.ktf0,
            CoefficientKey::Kte0 => self.kte0,
            CoefficientKey::Kvbat => self.kvbat,
        }
    }

    /// Sets one coefficient.
    pub fn set(&mut self, key: CoefficientKey, value: f64) {
        *self.slot(key) = value;
    }

    fn slot(&mut self, key: CoefficientKey) -> &mut f64 {
        match key {
            CoefficientKey::Ax1 => &mut self.ax1,
            CoefficientKey::Ay1 => &mut self.ay1,
            CoefficientKey::Az1 => &mut self.az1,
            CoefficientKey::Ax2 => &mut self.ax2,
            CoefficientKey::Ay2 => &mut self.ay2,
            CoefficientKey::Az2 => &mut self.az2,
            CoefficientKey::Kxy => &mut self.kxy,
            CoefficientKey::Kyz => &mut self.kyz,
            CoefficientKey::Kxz => &mut self.kxz,
            CoefficientKey::K1x => &mut self.k1x,
            CoefficientKey::K1y => &mut self.k1y,
            CoefficientKey::K1z => &mut self.k1z,
            CoefficientKey::K2x => &mut self.k2x,
            CoefficientKey::K2y => &mut self.k2y,
            CoefficientKey::K2z => &mut self.k2z,
            CoefficientKey::Ktf => &mut self.ktf,
            CoefficientKey::Kte => &mut self.kte,
            CoefficientKey::Ktf0 => &mut self.ktf0,
            CoefficientKey::Kte0 => &mut self.kte0,
            CoefficientKey::Kvbat => &mut self.kvbat,
        }
    }

    /// K1 of an axis: DAC slope, nT per code.
    pub const fn k1(&self, axis: Axis) -> f64 {
        self.get(CoefficientKey::k1(axis))
    }

    /// K2 of an axis: ADC slope, nT per code.
    pub const fn k2(&self, axis: Axis) -> f64 {
        self.get(CoefficientKey::k2(axis))
    }

    /// Sets K1 of an axis.
    pub fn set_k1(&mut self, axis: Axis, nt_per_code: f64) {
        self.set(CoefficientKey::k1(axis), nt_per_code);
    }

    /// Sets K2 of an axis.
    pub fn set_k2(&mut self, axis: Axis, nt_per_code: f64) {
        self.set(CoefficientKey::k2(axis), nt_per_code);
    }

    /// The 20 float32 of the set-coefficients command (0x35), in block order. Each value is
    /// rounded to the nearest float32 (values beyond the float32 range become ±infinity:
    /// check [`check_plausible`](Self::check_plausible) before sending).
    pub fn to_protocol_block(&self) -> [f32; 20] {
        // Rounding to float32 is the point here: the instrument stores float32.
        self.values().map(|value| value as f32)
    }

    /// Coefficients from the 20 float32 of the read-coefficients answer (0x36). Exact: every
    /// float32 is an f64.
    pub fn from_protocol_block(block: [f32; 20]) -> Coefficients {
        Coefficients::from_values(block.map(f64::from))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn get_and_set_address_the_named_field() {
        let mut c = Coefficients::zero();
        for (i, key) in CoefficientKey::ALL.into_iter().enumerate() {
            c.set(key, i as f64 + 0.5);
        }
        assert_eq!(c.ax1, 0.5);
        assert_eq!(c.ax2, 3.5);
        assert_eq!(c.kxz, 8.5);
        assert_eq!(c.k1x, 9.5);
        assert_eq!(c.k2z, 14.5);
        assert_eq!(c.ktf, 15.5);
        assert_eq!(c.kte0, 18.5);
        assert_eq!(c.kvbat, 19.5);
        let expected: Vec<f64> = (0..20).map(|i| i as f64 + 0.5).collect();
        assert_eq!(c.values().to_vec(), expected);
        assert_eq!(Coefficients::from_values(c.values()), c);
    }

    #[test]
    fn per_axis_accessors() {
        let mut c = Coefficients::seed_example();
        assert_eq!(c.k1(Axis::X), 2.116_683_959_960_937_5);
        assert_eq!(c.k1(Axis::Z), c.k1z);
        assert_eq!(c.k2(Axis::Y), c.k2y);
        c.set_k1(Axis::Y, 2.2);
        c.set_k2(Axis::Z, 9.5e-5);
        assert_eq!(c.k1y, 2.2);
        assert_eq!(c.k2z, 9.5e-5);
        // Only the addressed fields changed.
        let mut expected = Coefficients::seed_example();
        expected.k1y = 2.2;
        expected.k2z = 9.5e-5;
        assert_eq!(c, expected);
    }

    #[test]
    fn protocol_block_is_in_block_order() {
        let seed = Coefficients::seed_example();
        let block = seed.to_protocol_block();
        assert_eq!(block[9], 2.116_684_f32);
        assert_eq!(block[11], -2.149_644_6_f32);
        assert_eq!(block[17], -236.0_f32);
        assert_eq!(block[19], 1.232_751_f32);
        // The seed values are float32: the block holds them exactly.
        assert_eq!(Coefficients::from_protocol_block(block), seed);
    }

    #[test]
    fn protocol_block_rounds_to_the_nearest_float32() {
        let mut c = Coefficients::seed_example();
        c.k1x = 2.116_684_0;
        let block = c.to_protocol_block();
        assert_eq!(block[9], 2.116_684_f32);
        let back = Coefficients::from_protocol_block(block);
        assert!((back.k1x - 2.116_684).abs() <= 2.116_684 * 6e-8);
        assert_ne!(back.k1x, 2.116_684);
    }

    /// Printed with the vendor's 15 digits, each seed value gives the report's number.
    #[test]
    fn seed_values_print_as_the_report() {
        let report = [
            ("K1x", " 2.11668395996094E+0000"),
            ("K1y", " 2.17790079116821E+0000"),
            ("K1z", "-2.14964461326599E+0000"),
            ("K2x", "-9.33269984670915E-0005"),
            ("K2y", "-9.61365149123594E-0005"),
            ("K2z", " 9.48717788560316E-0005"),
            ("KTF", " 7.51599948853254E-0003"),
            ("KTE", " 7.51599948853254E-0003"),
            ("KTF0", "-2.36000000000000E+0002"),
            ("KTE0", "-2.37000000000000E+0002"),
            ("KVBAT", " 1.23275101184845E+0000"),
            ("Ax1", " 0.00000000000000E+0000"),
            ("Kxz", " 0.00000000000000E+0000"),
        ];
        let seed = Coefficients::seed_example();
        for (name, text) in report {
            let key = CoefficientKey::from_def_name(name).expect("a .def name");
            assert_eq!(
                format_vendor_number(seed.get(key)).as_deref(),
                Some(text),
                "{name}"
            );
        }
    }

    #[test]
    fn json_uses_def_names_and_refuses_unknown_or_missing_keys() {
        let seed = Coefficients::seed_example();
        let json = serde_json::to_value(seed).expect("serialise");
        let object = json.as_object().expect("object");
        assert_eq!(object.len(), 20);
        for key in CoefficientKey::ALL {
            assert_eq!(
                object[key.def_name()].as_f64(),
                Some(seed.get(key)),
                "{key}"
            );
        }
        let back: Coefficients = serde_json::from_value(json.clone()).expect("deserialise");
        assert_eq!(back, seed);

        let mut extra = json.clone();
        extra["Beta"] = serde_json::json!(0.0);
        let err = serde_json::from_value::<Coefficients>(extra).expect_err("extra key");
        assert!(err.to_string().contains("Beta"), "{err}");

        let mut missing = json;
        missing.as_object_mut().expect("object").remove("KTE0");
        let err = serde_json::from_value::<Coefficients>(missing).expect_err("missing key");
        assert!(err.to_string().contains("KTE0"), "{err}");
    }

    proptest::proptest! {
        /// JSON (the API and `taratura def show`) carries every f64 bit for bit; this needs
        /// serde_json's `float_roundtrip` feature (its default parser can be off by an ulp).
        #[test]
        fn json_round_trip_is_bit_identical(bits in proptest::array::uniform20(proptest::prelude::any::<u64>())) {
            let values = bits.map(|b| {
                let v = f64::from_bits(b);
                if v.is_finite() { v } else { f64::from_bits(b & 0x800f_ffff_ffff_ffff) }
            });
            let c = Coefficients::from_values(values);
            let text = serde_json::to_string(&c).expect("serialise");
            let back: Coefficients = serde_json::from_str(&text).expect("deserialise");
            proptest::prop_assert_eq!(back.values().map(f64::to_bits), values.map(f64::to_bits));
        }
    }
}
