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
pub fn linear_to_lab(lin: [f64; 3]) -> [f64; 3] {
    // IEC 61966-2-1 matrix, then normalised by the D65 white point.
    let x = (0.412_456_4 * lin[0] + 0.357_576_1 * lin[1] + 0.180_437_5 * lin[2]) / 0.950_47;
    let y = 0.212_672_9 * lin[0] + 0.715_152_2 * lin[1] + 0.072_175_0 * lin[2];
    let z = (0.019_333_9 * lin[0] + 0.119_192 * lin[1] + 0.950_304_1 * lin[2]) / 1.088_83;
    let f = |t: f64| {
        let d = 6.0 / 29.0;
        if t > d * d * d { t.cbrt() } else { t / (3.0 * d * d) + 4.0 / 29.0 }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}
