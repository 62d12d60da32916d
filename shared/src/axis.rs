//! The three measuring axes of the LEMI-025 sensor.

use serde::{Deserialize, Serialize};

/// One axis of the fluxgate sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// All axes in instrument order (X, Y, Z): the order of every per-axis array on the wire.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// Position of this axis in per-axis arrays.
    pub const fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The two other axes, in instrument order: the ones that must read near zero while this
    /// one is aligned with the field.
    pub const fn transverse(self) -> [Axis; 2] {
        match self {
            Axis::X => [Axis::Y, Axis::Z],
            Axis::Y => [Axis::X, Axis::Z],
            Axis::Z => [Axis::X, Axis::Y],
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Axis::X => "X",
            Axis::Y => "Y",
            Axis::Z => "Z",
        }
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "x" | "X" => Ok(Axis::X),
            "y" | "Y" => Ok(Axis::Y),
            "z" | "Z" => Ok(Axis::Z),
            other => Err(format!("unknown axis {other:?}: expected X, Y or Z")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transverse_axes_exclude_the_axis_itself() {
        for axis in Axis::ALL {
            let t = axis.transverse();
            assert!(!t.contains(&axis));
            assert_ne!(t[0], t[1]);
        }
    }

    #[test]
    fn parses_either_case() {
        assert_eq!("z".parse::<Axis>(), Ok(Axis::Z));
        assert_eq!("X".parse::<Axis>(), Ok(Axis::X));
        assert!("w".parse::<Axis>().is_err());
    }
}
