//! The paper's layer sizes (docs/design.md §2) and the dimensions they give for a frame size.
//!
//! The frame size is a parameter (198 in the paper); FC1's input size is derived
//! from it. A frame size for which some layer would get an empty input is refused
//! with the smallest size that works.

use super::conv::ConvGeometry;
use super::error::{ModelError, Result};
use crate::FRAMES_PER_STATE;

/// The paper's frame size (MDQN `proc_frame_size=198`).
pub const PAPER_FRAME_SIZE: usize = 198;

pub const C1_FILTERS: usize = 16;
pub const C1_KERNEL: usize = 9;
/// C1: stride 3, padding 1 (MDQN pads C1; the paper does not say).
pub const C1_GEOMETRY: ConvGeometry = ConvGeometry { stride: 3, padding: 1 };
pub const C2_FILTERS: usize = 32;
pub const C2_KERNEL: usize = 5;
pub const C3_FILTERS: usize = 32;
pub const C3_KERNEL: usize = 5;
/// C2 and C3: stride 1, no padding.
pub const C23_GEOMETRY: ConvGeometry = ConvGeometry { stride: 1, padding: 0 };
/// FC1 of a Qnet stream, and the image half of Pnet's FC1.
pub const FC1_UNITS: usize = 256;
/// Pnet's action-encoding stream AC1.
pub const AC1_UNITS: usize = 256;
/// Pnet's FC2.
pub const PNET_FC2_UNITS: usize = 128;

/// Side lengths through the convolutional trunk shared by a Qnet stream and Pnet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrunkDims {
    pub frame_size: usize,
    /// Output side of C1, S1, C2, S2, C3, S3.
    pub c1: usize,
    pub s1: usize,
    pub c2: usize,
    pub s2: usize,
    pub c3: usize,
    pub s3: usize,
}

impl TrunkDims {
    /// Dimensions at `frame_size`, or [`ModelError::FrameTooSmall`] naming the smallest size that works.
    pub fn new(frame_size: usize) -> Result<TrunkDims> {
        Self::try_new(frame_size).ok_or(ModelError::FrameTooSmall { frame_size, min: Self::min_frame_size() })
    }

    fn try_new(frame_size: usize) -> Option<TrunkDims> {
        // A 2x2 pool needs at least 2 cells.
        let pool = |x: usize| (x >= 2).then_some(x / 2);
        let c1 = C1_GEOMETRY.output_side(frame_size, C1_KERNEL)?;
        let s1 = pool(c1)?;
        let c2 = C23_GEOMETRY.output_side(s1, C2_KERNEL)?;
        let s2 = pool(c2)?;
        let c3 = C23_GEOMETRY.output_side(s2, C3_KERNEL)?;
        let s3 = pool(c3)?;
        Some(TrunkDims { frame_size, c1, s1, c2, s2, c3, s3 })
    }

    /// The smallest frame size the architecture accepts (100: S3 is then 1x1).
    pub fn min_frame_size() -> usize {
        (1..=PAPER_FRAME_SIZE).find(|&s| Self::try_new(s).is_some()).expect("the paper's size works")
    }

    /// Inputs of FC1: C3's filters times S3's area (32x5x5 = 800 at 198).
    pub fn flat(&self) -> usize {
        C3_FILTERS * self.s3 * self.s3
    }

    /// Shapes of the trunk's tensors, named `c1.weight`, `c1.bias`, ... under `prefix`.
    pub fn trunk_shapes(&self, prefix: &str) -> Vec<(String, Vec<usize>)> {
        vec![
            (format!("{prefix}c1.weight"), vec![C1_FILTERS, FRAMES_PER_STATE, C1_KERNEL, C1_KERNEL]),
            (format!("{prefix}c1.bias"), vec![C1_FILTERS]),
            (format!("{prefix}c2.weight"), vec![C2_FILTERS, C1_FILTERS, C2_KERNEL, C2_KERNEL]),
            (format!("{prefix}c2.bias"), vec![C2_FILTERS]),
            (format!("{prefix}c3.weight"), vec![C3_FILTERS, C2_FILTERS, C3_KERNEL, C3_KERNEL]),
            (format!("{prefix}c3.bias"), vec![C3_FILTERS]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_size_gives_32x5x5_before_fc1() {
        let d = TrunkDims::new(PAPER_FRAME_SIZE).unwrap();
        assert_eq!((d.c1, d.s1, d.c2, d.s2, d.c3, d.s3), (64, 32, 28, 14, 10, 5));
        assert_eq!(d.flat(), 800);
    }

    #[test]
    fn smallest_size_is_accepted_and_one_less_is_refused_naming_it() {
        let min = TrunkDims::min_frame_size();
        assert_eq!(min, 100);
        assert_eq!(TrunkDims::new(min).unwrap().s3, 1);
        let err = TrunkDims::new(min - 1).unwrap_err();
        assert!(matches!(err, ModelError::FrameTooSmall { frame_size: 99, min: 100 }));
        assert!(err.to_string().contains("smallest size that works is 100"), "{err}");
    }
}
