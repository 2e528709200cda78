//! The density ρ of the adaptive CVT (thesis 3.3.1–3.3.2): the Sobel gradient magnitude.
//!
//! The thesis takes "the Sobel operator result" as ρ and leaves its scale open. Ours:
//! 1. Gaussian blur of each Lab channel (σ, default 1 pixel) so single noisy pixels do not
//!    read as edges;
//! 2. Sobel in x and y per channel (borders replicated), g = √Σ_c (gx_c² + gy_c²) / 8 — the
//!    /8 makes g the colour change per pixel of a linear ramp;
//! 3. ρ = floor + g / ḡ with ḡ the mean of g, then divided by its mean so that mean ρ = 1.
//!
//! The floor (default 1) keeps flat regions from having density 0 — with ρ = 0 there a CVT
//! cell could grow without bound — and bounds the size contrast: a 2D CVT's cells have
//! diameter ∝ ρ^(-1/4), so ρ spanning [1, 1 + max g/ḡ] shrinks cells on strong edges by a
//! factor of a few, not by orders. Mean ρ = 1 keeps N_s of (3.9) meaning what it says.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{SuperpixelError, invalid};
use crate::lab_image::LabImage;

/// Density parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DensityParams {
    /// Gaussian σ in pixels before the Sobel operator (0 = none).
    pub sigma: f64,
    /// The constant added to g/ḡ.
    pub floor: f64,
}

impl Default for DensityParams {
    fn default() -> Self {
        DensityParams { sigma: 1.0, floor: 1.0 }
    }
}

/// ρ per pixel, x fastest, mean 1.
pub fn density(img: &LabImage, p: &DensityParams) -> Result<Vec<f64>, SuperpixelError> {
    if !(p.sigma >= 0.0) || !p.sigma.is_finite() || p.sigma > 50.0 {
        return Err(invalid("sigma", format!("{} (must be in [0, 50])", p.sigma)));
    }
    if !(p.floor > 0.0) || !p.floor.is_finite() {
        return Err(invalid("density floor", format!("{} (must be positive)", p.floor)));
    }
    let g = gradient_magnitude(img, p.sigma);
    let mean = g.iter().sum::<f64>() / g.len() as f64;
    let mut rho: Vec<f64> =
        if mean > 0.0 { g.iter().map(|v| p.floor + v / mean).collect() } else { vec![1.0; g.len()] };
    let m = rho.iter().sum::<f64>() / rho.len() as f64;
    rho.iter_mut().for_each(|r| *r /= m);
    Ok(rho)
}

/// √Σ_c Sobel² of the (blurred) Lab channels, per pixel (rows in parallel).
pub fn gradient_magnitude(img: &LabImage, sigma: f64) -> Vec<f64> {
    let [w, h] = img.dims;
    let chans: Vec<Vec<f64>> = (0..3)
        .into_par_iter()
        .map(|c| {
            let ch: Vec<f64> = img.lab.iter().map(|p| p[c]).collect();
            if sigma > 0.0 { blur(&ch, img.dims, sigma) } else { ch }
        })
        .collect();
    let mut g = vec![0.0; w * h];
    g.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        // Rows above and below clamped at the border; each row padded by one replicated pixel
        // on either side so that the inner loop has no branches.
        let (ym, yp) = (y.saturating_sub(1), (y + 1).min(h - 1));
        let mut pad = [vec![0.0; w + 2], vec![0.0; w + 2], vec![0.0; w + 2]];
        for ch in &chans {
            for (p, yy) in pad.iter_mut().zip([ym, y, yp]) {
                let src = &ch[yy * w..(yy + 1) * w];
                p[1..=w].copy_from_slice(src);
                p[0] = src[0];
                p[w + 1] = src[w - 1];
            }
            let [a, b, c] = &pad;
            for (x, out) in row.iter_mut().enumerate() {
                // Columns x, x+1, x+2 of the padded rows are x-1, x, x+1 of the image.
                let gx = (a[x + 2] + 2.0 * b[x + 2] + c[x + 2]) - (a[x] + 2.0 * b[x] + c[x]);
                let gy = (c[x] + 2.0 * c[x + 1] + c[x + 2]) - (a[x] + 2.0 * a[x + 1] + a[x + 2]);
                *out += (gx * gx + gy * gy) / 64.0;
            }
        }
        row.iter_mut().for_each(|v| *v = v.sqrt());
    });
    g
}

/// Separable Gaussian blur with replicated borders, kernel truncated at 3σ; rows in parallel.
fn blur(v: &[f64], dims: [usize; 2], sigma: f64) -> Vec<f64> {
    let [w, h] = dims;
    let r = (3.0 * sigma).ceil() as usize;
    let k: Vec<f64> = (0..=2 * r).map(|i| (-((i as f64 - r as f64).powi(2)) / (2.0 * sigma * sigma)).exp()).collect();
    let ks: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|x| x / ks).collect();
    let mut tmp = vec![0.0; w * h];
    tmp.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let src = &v[y * w..(y + 1) * w];
        let mut pad = vec![src[0]; w + 2 * r];
        pad[r..r + w].copy_from_slice(src);
        pad[r + w..].fill(src[w - 1]);
        for (i, &ki) in k.iter().enumerate() {
            for (o, &p) in row.iter_mut().zip(&pad[i..i + w]) {
                *o += ki * p;
            }
        }
    });
    let mut out = vec![0.0; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (i, &ki) in k.iter().enumerate() {
            let yy = (y + i).saturating_sub(r).min(h - 1);
            for (o, &t) in row.iter_mut().zip(&tmp[yy * w..(yy + 1) * w]) {
                *o += ki * t;
            }
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_has_unit_gradient_per_lab_unit() {
        let (w, h) = (20, 10);
        let img = LabImage::new([w, h], (0..w * h).map(|i| [(i % w) as f64 * 3.0, 0.0, 0.0]).collect()).unwrap();
        let g = gradient_magnitude(&img, 0.0);
        // Interior pixels of a ramp of 3 L per pixel read 3.
        assert!((g[5 * w + 10] - 3.0).abs() < 1e-12, "{}", g[5 * w + 10]);
    }

    #[test]
    fn density_is_highest_on_the_edge_and_has_mean_one() {
        let (w, h) = (30, 12);
        let img = LabImage::new(
            [w, h],
            (0..w * h).map(|i| if i % w < 15 { [10.0, 0.0, 0.0] } else { [90.0, 0.0, 0.0] }).collect(),
        )
        .unwrap();
        let rho = density(&img, &DensityParams::default()).unwrap();
        let mean = rho.iter().sum::<f64>() / rho.len() as f64;
        assert!((mean - 1.0).abs() < 1e-12);
        let row = &rho[6 * w..7 * w];
        let peak = row.iter().cloned().fold(0.0, f64::max);
        assert!(row[14] == peak || row[15] == peak);
        assert!(row[0] < row[14] && row[0] > 0.0);
    }

    #[test]
    fn constant_image_has_uniform_density() {
        let img = LabImage::new([5, 4], vec![[50.0, 1.0, 2.0]; 20]).unwrap();
        let rho = density(&img, &DensityParams::default()).unwrap();
        assert!(rho.iter().all(|&r| (r - 1.0).abs() < 1e-12));
        assert!(density(&img, &DensityParams { sigma: -1.0, ..Default::default() }).is_err());
    }

    /// The padded loops against the definition: a 2D Gaussian sum with clamped coordinates.
    #[test]
    fn blur_matches_the_clamped_definition_at_the_borders() {
        let (w, h, sigma) = (9usize, 5usize, 1.3);
        let v: Vec<f64> = (0..w * h).map(|i| ((i * 37) % 11) as f64).collect();
        let got = blur(&v, [w, h], sigma);
        let r = (3.0 * sigma).ceil() as isize;
        let wt = |i: isize| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp();
        let norm: f64 = (-r..=r).map(wt).sum();
        for y in 0..h as isize {
            for x in 0..w as isize {
                let mut want = 0.0;
                for j in -r..=r {
                    for i in -r..=r {
                        let (xx, yy) = ((x + i).clamp(0, w as isize - 1), (y + j).clamp(0, h as isize - 1));
                        want += wt(i) * wt(j) / (norm * norm) * v[yy as usize * w + xx as usize];
                    }
                }
                let at = y as usize * w + x as usize;
                assert!((got[at] - want).abs() < 1e-12, "({x}, {y}): {} vs {want}", got[at]);
            }
        }
    }
}
