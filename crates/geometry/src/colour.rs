//! Colour-space conversion shared by segmentation and superpixels.
//!
//! CIELAB because perceptual colour differences are (roughly) Euclidean there: the thesis
//! measures colour in Lab (3.9), and SLIC's compactness m is stated in Lab units.

/// sRGB (components in [0, 1], gamma-encoded) → CIELAB (D65 white, L in [0, 100]).
pub fn srgb_to_lab(rgb: [f64; 3]) -> [f64; 3] {
    linear_to_lab(rgb.map(srgb_to_linear))
}

/// The sRGB transfer function inverted: a gamma-encoded component in [0, 1] → linear light.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// Linear-light sRGB → CIELAB (D65 white, L in [0, 100]). With [`srgb_to_linear`] tabulated
/// for 8-bit input this is the whole conversion at the cost of three cube roots.
#[inline]
pub fn linear_to_lab(lin: [f64; 3]) -> [f64; 3] {
    // IEC 61966-2-1 matrix, then normalised by the D65 white point.
    let x = (0.412_456_4 * lin[0] + 0.357_576_1 * lin[1] + 0.180_437_5 * lin[2]) / 0.950_47;
    let y = 0.212_672_9 * lin[0] + 0.715_152_2 * lin[1] + 0.072_175_0 * lin[2];
    let z = (0.019_333_9 * lin[0] + 0.119_192 * lin[1] + 0.950_304_1 * lin[2]) / 1.088_83;
    let f = |t: f64| {
        let d = 6.0 / 29.0;
        if t > d * d * d { cbrt(t) } else { t / (3.0 * d * d) + 4.0 / 29.0 }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Cube root of a positive normal number, relative error below 1e-14 (libm's to 2e-16).
///
/// libm's cube root costs several times this, and three of them per pixel were most of the
/// colour conversion of an 8-bit image. A guess from the exponent bits (the exponent divided
/// by three; relative error below 3.3 %) is refined by two Halley steps, each cubing the error
/// (2e-5, then 6e-15 measured over [0.008, 2]): Lab values to 1e-12, far below any colour
/// difference the methods resolve.
#[inline]
fn cbrt(x: f64) -> f64 {
    debug_assert!(x.is_normal() && x > 0.0);
    // 0x2a9f… = (1 - 1/3) × the bits of 1.0 with the mantissa shift tuned for the best guess.
    let mut y = f64::from_bits(x.to_bits() / 3 + 0x2a9f_7893_782d_a1ce);
    for _ in 0..2 {
        let t = y * y * y;
        y *= (t + 2.0 * x) / (2.0 * t + x);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_cube_root_agrees_with_libm_to_1e_14() {
        // The range linear_to_lab uses, (6/29)³ to a little over 1, and well beyond it.
        let mut x = 0.008_856;
        while x < 1e6 {
            let (got, want) = (cbrt(x), x.cbrt());
            assert!((got - want).abs() <= 1e-14 * want, "cbrt({x}) = {got}, libm {want}");
            x *= 1.000_37;
        }
    }

    #[test]
    fn white_and_black_map_to_the_lab_extremes() {
        let white = srgb_to_lab([1.0; 3]);
        assert!((white[0] - 100.0).abs() < 1e-3 && white[1].abs() < 1e-2 && white[2].abs() < 1e-2, "{white:?}");
        assert_eq!(srgb_to_lab([0.0; 3]), [0.0; 3]);
    }
}
