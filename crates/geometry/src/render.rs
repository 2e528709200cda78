//! A small software renderer for looking at results without a viewer: orthographic view of a
//! triangle mesh with per-face colours, flat Lambert shading and a z-buffer (no edge lines:
//! segments show as colour changes). Pictures for the docs and `--render`
//! options; not a general renderer.

use crate::grid::Grid2;
use crate::trimesh::TriMesh;
use crate::vec3::{cross, dot, norm, sub};

/// The view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Rotation about the vertical (y) axis, degrees.
    pub azimuth: f64,
    /// Rotation towards looking from above, degrees.
    pub elevation: f64,
    /// Image width and height in pixels.
    pub size: [usize; 2],
}

impl Default for View {
    fn default() -> Self {
        View { azimuth: 30.0, elevation: 25.0, size: [480, 480] }
    }
}

/// Renders `mesh` with one colour per face (same length as its faces).
pub fn render(mesh: &TriMesh, face_colours: &[[u8; 3]], view: &View) -> Grid2<[u8; 3]> {
    let [w, h] = view.size;
    let (a, e) = (view.azimuth.to_radians(), view.elevation.to_radians());
    // Camera frame: right, up, towards the viewer.
    let right = [a.cos(), 0.0, -a.sin()];
    let back = [a.sin() * e.cos(), e.sin(), a.cos() * e.cos()];
    let up = cross(back, right);
    let project = |p: [f64; 3]| [dot(p, right), dot(p, up), dot(p, back)];
    let cam: Vec<[f64; 3]> = mesh.positions.iter().map(|&p| project(p)).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for t in &mesh.triangles {
        for &v in t {
            let q = cam[v as usize];
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    let scale = 0.92 * (w.min(h) as f64) / span;
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let pix =
        |q: [f64; 3]| [0.5 * w as f64 + scale * (q[0] - centre[0]), 0.5 * h as f64 - scale * (q[1] - centre[1]), q[2]];
    let mut image = vec![[255u8; 3]; w * h];
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    let light = {
        let l = [0.3, 0.5, 1.0];
        let n = norm(l);
        l.map(|x| x / n)
    };
    for (f, t) in mesh.triangles.iter().enumerate() {
        let q = t.map(|v| pix(cam[v as usize]));
        let n = cross(sub(cam[t[1] as usize], cam[t[0] as usize]), sub(cam[t[2] as usize], cam[t[0] as usize]));
        let len = norm(n);
        if !(len > 0.0) {
            continue;
        }
        // Two-sided: shade by |n·l|, so inward faces of open parts still show.
        let shade = 0.35 + 0.65 * (dot(n, light) / len).abs();
        let base = face_colours.get(f).copied().unwrap_or([200, 200, 200]);
        let colour = base.map(|c| (f64::from(c) * shade).round().clamp(0.0, 255.0) as u8);
        let (x0, x1) = (
            q.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
            q.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max),
        );
        let (y0, y1) = (
            q.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min),
            q.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max),
        );
        let area = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]);
        if area.abs() < 1e-12 {
            continue;
        }
        let xa = x0.floor().max(0.0) as usize;
        let xb = (x1.ceil().max(0.0) as usize).min(w.saturating_sub(1));
        let ya = y0.floor().max(0.0) as usize;
        let yb = (y1.ceil().max(0.0) as usize).min(h.saturating_sub(1));
        for y in ya..=yb {
            for x in xa..=xb {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let b1 = ((px - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (py - q[0][1])) / area;
                let b2 = ((q[1][0] - q[0][0]) * (py - q[0][1]) - (px - q[0][0]) * (q[1][1] - q[0][1])) / area;
                let b0 = 1.0 - b1 - b2;
                if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                    continue;
                }
                let z = b0 * q[0][2] + b1 * q[1][2] + b2 * q[2][2];
                let i = y * w + x;
                if z > depth[i] {
                    depth[i] = z;
                    image[i] = colour;
                }
            }
        }
    }
    Grid2 { dims: [w, h], spacing: [1.0; 2], origin: [0.0; 2], data: image }
}

/// Pictures side by side on white, with a gap.
pub fn side_by_side(images: &[Grid2<[u8; 3]>]) -> Grid2<[u8; 3]> {
    let gap = 8;
    let h = images.iter().map(|i| i.dims[1]).max().unwrap_or(0);
    let w = images.iter().map(|i| i.dims[0]).sum::<usize>() + gap * images.len().saturating_sub(1);
    let mut data = vec![[255u8; 3]; w * h];
    let mut x0 = 0;
    for img in images {
        for y in 0..img.dims[1] {
            for x in 0..img.dims[0] {
                data[y * w + x0 + x] = img.data[y * img.dims[0] + x];
            }
        }
        x0 += img.dims[0] + gap;
    }
    Grid2 { dims: [w, h], spacing: [1.0; 2], origin: [0.0; 2], data }
}
