//! The frame's last byte is a check sum whose algorithm no source states. The candidates below
//! are the usual ones for 8-bit instruments; [`ChecksumPolicy`] makes verification a setting so
//! that the right one can be picked on a real instrument without a code change.

use thiserror::Error;

use super::frame::{CHECKSUM_OFFSET, FRAME_LEN, STATION_OFFSET};

/// A candidate check-sum algorithm over the first 152 bytes of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ChecksumAlgorithm {
    /// Sum of bytes 0‥=151 (tag included), modulo 256.
    #[default]
    Sum8,
    /// Sum of bytes 4‥=151 (after the `L025` tag), modulo 256.
    Sum8FromStation,
    /// Exclusive-or of bytes 0‥=151.
    Xor8,
    /// Exclusive-or of bytes 4‥=151.
    Xor8FromStation,
    /// Two's complement of the sum of bytes 0‥=151, so that all 153 bytes sum to zero.
    NegatedSum8,
}

impl ChecksumAlgorithm {
    /// Every candidate, for trying each against a recording.
    pub const ALL: [ChecksumAlgorithm; 5] = [
        ChecksumAlgorithm::Sum8,
        ChecksumAlgorithm::Sum8FromStation,
        ChecksumAlgorithm::Xor8,
        ChecksumAlgorithm::Xor8FromStation,
        ChecksumAlgorithm::NegatedSum8,
    ];

    /// The check byte this algorithm gives for a frame (byte 152 itself is not read).
    pub fn compute(self, frame: &[u8; FRAME_LEN]) -> u8 {
        let covered = &frame[..CHECKSUM_OFFSET];
        let after_tag = &frame[STATION_OFFSET..CHECKSUM_OFFSET];
        let sum = |bytes: &[u8]| bytes.iter().fold(0u8, |acc, &b| acc.wrapping_add(b));
        let xor = |bytes: &[u8]| bytes.iter().fold(0u8, |acc, &b| acc ^ b);
        match self {
            ChecksumAlgorithm::Sum8 => sum(covered),
            ChecksumAlgorithm::Sum8FromStation => sum(after_tag),
            ChecksumAlgorithm::Xor8 => xor(covered),
            ChecksumAlgorithm::Xor8FromStation => xor(after_tag),
            ChecksumAlgorithm::NegatedSum8 => sum(covered).wrapping_neg(),
        }
    }

    /// Whether byte 152 of `frame` is what this algorithm gives.
    pub fn matches(self, frame: &[u8; FRAME_LEN]) -> bool {
        self.compute(frame) == frame[CHECKSUM_OFFSET]
    }

    /// Name used on the command line and in settings.
    pub const fn name(self) -> &'static str {
        match self {
            ChecksumAlgorithm::Sum8 => "sum8",
            ChecksumAlgorithm::Sum8FromStation => "sum8-station",
            ChecksumAlgorithm::Xor8 => "xor8",
            ChecksumAlgorithm::Xor8FromStation => "xor8-station",
            ChecksumAlgorithm::NegatedSum8 => "neg-sum8",
        }
    }
}

impl std::fmt::Display for ChecksumAlgorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A check-sum setting name that is not known.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "unknown check-sum setting {given:?}: expected ignore, sum8, sum8-station, xor8, xor8-station or neg-sum8"
)]
pub struct UnknownChecksum {
    /// What was given.
    pub given: String,
}

impl std::str::FromStr for ChecksumAlgorithm {
    type Err = UnknownChecksum;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|algorithm| algorithm.name() == s)
            .ok_or_else(|| UnknownChecksum { given: s.into() })
    }
}

/// What the decoder does with the check byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ChecksumPolicy {
    /// Do not look at it (the default while the algorithm is unknown); no mismatch is counted.
    #[default]
    Ignore,
    /// Compare it with this algorithm and count mismatches; [`MismatchAction`] says whether a
    /// mismatching frame is still delivered.
    Verify(ChecksumAlgorithm),
}

impl std::str::FromStr for ChecksumPolicy {
    type Err = UnknownChecksum;
    /// `ignore` or an algorithm name (`sum8`, ...).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "ignore" {
            Ok(ChecksumPolicy::Ignore)
        } else {
            s.parse().map(ChecksumPolicy::Verify)
        }
    }
}

/// What happens to a frame whose check byte does not match under [`ChecksumPolicy::Verify`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MismatchAction {
    /// Count it and do not deliver it: the decoder treats it like an implausible frame (one-byte
    /// advance, its bytes counted as skipped). The default, because verifying means trusting
    /// the algorithm.
    #[default]
    Drop,
    /// Count it and deliver it anyway: for trying a candidate algorithm on live data.
    Keep,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame that is all zeros except the tag: easy to sum by hand.
    fn tag_only_frame() -> [u8; FRAME_LEN] {
        let mut frame = [0u8; FRAME_LEN];
        frame[..4].copy_from_slice(b"L025");
        frame
    }

    #[test]
    fn hand_computed_values() {
        let mut frame = tag_only_frame();
        // 0x4C + 0x30 + 0x32 + 0x35 = 0xE3; 0x4C ^ 0x30 ^ 0x32 ^ 0x35 = 0x7B.
        assert_eq!(ChecksumAlgorithm::Sum8.compute(&frame), 0xE3);
        assert_eq!(ChecksumAlgorithm::Xor8.compute(&frame), 0x7B);
        assert_eq!(ChecksumAlgorithm::NegatedSum8.compute(&frame), 0x1D);
        assert_eq!(ChecksumAlgorithm::Sum8FromStation.compute(&frame), 0);
        assert_eq!(ChecksumAlgorithm::Xor8FromStation.compute(&frame), 0);
        frame[4] = 0x20; // station
        frame[151] = b'A'; // 0x41
        frame[152] = 0xFF; // the check byte itself is never summed
        assert_eq!(ChecksumAlgorithm::Sum8.compute(&frame), 0x44); // 0xE3+0x20+0x41 = 0x144
        assert_eq!(ChecksumAlgorithm::Sum8FromStation.compute(&frame), 0x61);
        assert_eq!(ChecksumAlgorithm::Xor8.compute(&frame), 0x7B ^ 0x20 ^ 0x41);
        assert_eq!(ChecksumAlgorithm::Xor8FromStation.compute(&frame), 0x61);
        assert_eq!(ChecksumAlgorithm::NegatedSum8.compute(&frame), 0xBC);
    }

    #[test]
    fn negated_sum_makes_the_whole_frame_sum_to_zero() {
        let mut frame = tag_only_frame();
        for (i, byte) in frame.iter_mut().enumerate().skip(4).take(148) {
            *byte = (i * 7 % 256) as u8;
        }
        frame[152] = ChecksumAlgorithm::NegatedSum8.compute(&frame);
        assert_eq!(frame.iter().fold(0u8, |a, &b| a.wrapping_add(b)), 0);
        assert!(ChecksumAlgorithm::NegatedSum8.matches(&frame));
    }

    #[test]
    fn names_parse_back() {
        for algorithm in ChecksumAlgorithm::ALL {
            assert_eq!(algorithm.name().parse::<ChecksumAlgorithm>(), Ok(algorithm));
            assert_eq!(
                algorithm.name().parse::<ChecksumPolicy>(),
                Ok(ChecksumPolicy::Verify(algorithm))
            );
        }
        assert_eq!(
            "ignore".parse::<ChecksumPolicy>(),
            Ok(ChecksumPolicy::Ignore)
        );
        let err = "crc16".parse::<ChecksumPolicy>().expect_err("unknown");
        assert!(err.to_string().contains("\"crc16\""), "{err}");
    }
}
