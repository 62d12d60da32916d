//! A value for each of the three axes, addressed by [`Axis`].

use serde::{Deserialize, Serialize};

use crate::Axis;

/// One `T` per axis. Serialises as `{"x": …, "y": …, "z": …}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PerAxis<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T> PerAxis<T> {
    /// The value of each axis from `f(axis)`.
    pub fn from_fn(mut f: impl FnMut(Axis) -> T) -> Self {
        PerAxis {
            x: f(Axis::X),
            y: f(Axis::Y),
            z: f(Axis::Z),
        }
    }

    /// The value of `axis`.
    pub fn get(&self, axis: Axis) -> &T {
        match axis {
            Axis::X => &self.x,
            Axis::Y => &self.y,
            Axis::Z => &self.z,
        }
    }

    /// The value of `axis`, mutable.
    pub fn get_mut(&mut self, axis: Axis) -> &mut T {
        match axis {
            Axis::X => &mut self.x,
            Axis::Y => &mut self.y,
            Axis::Z => &mut self.z,
        }
    }

    /// Each value through `f`.
    pub fn map<U>(&self, mut f: impl FnMut(Axis, &T) -> U) -> PerAxis<U> {
        PerAxis::from_fn(|axis| f(axis, self.get(axis)))
    }
}

impl<T: Copy> PerAxis<T> {
    /// From an array in instrument order (X, Y, Z).
    pub fn from_array(values: [T; 3]) -> Self {
        PerAxis::from_fn(|axis| values[axis.index()])
    }

    /// As an array in instrument order (X, Y, Z).
    pub fn to_array(&self) -> [T; 3] {
        [self.x, self.y, self.z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_by_axis_in_instrument_order() {
        let mut p = PerAxis::from_array([1, 2, 3]);
        assert_eq!(*p.get(Axis::Z), 3);
        *p.get_mut(Axis::Y) = 20;
        assert_eq!(p.to_array(), [1, 20, 3]);
        assert_eq!(
            p.map(|axis, v| v * 10 + axis.index() as i32).to_array(),
            [10, 201, 32]
        );
    }
}
