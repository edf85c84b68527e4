//! Camera frames to the model's square frames, the way the author's code
//! did: `image.scale(x, 198, 198, 'bilinear')` on the whole 320x240 frame
//! (MDQN `DataGeneration-Phase/environment.lua` L33-34), so the picture is
//! stretched, not cropped. Sample positions follow OpenCV's INTER_LINEAR
//! (pixel centres at +0.5), which is what a Python driver would use to
//! resize on its side; the two are not bit-exact with Torch's.

/// Resizes one `width x height` u8 frame to `side x side`, bilinearly.
pub fn resize_bilinear(frame: &[u8], width: usize, height: usize, side: usize) -> Vec<u8> {
    assert_eq!(frame.len(), width * height, "a {width}x{height} frame");
    if width == side && height == side {
        return frame.to_vec();
    }
    // Per output column/row: the two source indices and the weight of the second.
    let taps = |src: usize| -> Vec<(usize, usize, f32)> {
        let scale = src as f32 / side as f32;
        (0..side)
            .map(|o| {
                let x = ((o as f32 + 0.5) * scale - 0.5).max(0.0);
                let x0 = (x.floor() as usize).min(src - 1);
                let x1 = (x0 + 1).min(src - 1);
                (x0, x1, x - x0 as f32)
            })
            .collect()
    };
    let (cols, rows) = (taps(width), taps(height));
    let mut out = Vec::with_capacity(side * side);
    for &(y0, y1, fy) in &rows {
        let (r0, r1) = (&frame[y0 * width..(y0 + 1) * width], &frame[y1 * width..(y1 + 1) * width]);
        for &(x0, x1, fx) in &cols {
            let top = r0[x0] as f32 * (1.0 - fx) + r0[x1] as f32 * fx;
            let bottom = r1[x0] as f32 * (1.0 - fx) + r1[x1] as f32 * fx;
            out.push((top * (1.0 - fy) + bottom * fy).round().clamp(0.0, 255.0) as u8);
        }
    }
    out
}

/// Resizes every frame of a plane of `frames` frames.
pub fn resize_plane(plane: &[u8], width: usize, height: usize, side: usize) -> Vec<u8> {
    plane.chunks_exact(width * height).flat_map(|f| resize_bilinear(f, width, height, side)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_frame_stays_flat_and_a_ramp_stays_a_ramp() {
        let flat = vec![90u8; 320 * 240];
        assert!(resize_bilinear(&flat, 320, 240, 100).iter().all(|&v| v == 90));
        // A horizontal ramp 0..=255 over 320 columns: the output is monotonic,
        // spans nearly the whole range and is the same on every row.
        let ramp: Vec<u8> = (0..240).flat_map(|_| (0..320).map(|x| (x * 255 / 319) as u8)).collect();
        let out = resize_bilinear(&ramp, 320, 240, 100);
        let row = &out[..100];
        assert!(row.windows(2).all(|w| w[0] <= w[1]), "{row:?}");
        assert!(row[0] <= 2 && row[99] >= 253, "{} {}", row[0], row[99]);
        assert!(out.chunks(100).all(|r| r == row));
    }

    #[test]
    fn upscaling_interpolates_between_pixels() {
        // The protocol's smallest side is 16; the function takes any.
        let out = resize_bilinear(&[0, 200, 0, 200], 2, 2, 4);
        assert_eq!(&out[..4], &[0, 50, 150, 200]);
        assert_eq!(resize_plane(&[1; 2 * 16 * 16], 16, 16, 16), vec![1; 2 * 16 * 16]);
    }
}
