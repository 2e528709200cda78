//! Every smoother on the noisy cube (normal noise of 0.2 × the mean edge on a 2×2×2 cube of
//! 16×16 squares per face): face-normal error against the clean cube, volume change, smallest
//! angle. `cargo run --release -p geoflow --example denoise_cube [-- T STEPS DT]`.

use geoflow::metrics::Metrics;
use geoflow::{Flow, SmoothParams, smooth};
use geometry::generate::{box_mesh, noisy_cube};

fn main() {
    let arg = |i: usize, d: f64| std::env::args().nth(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let clean = box_mesh([2.0, 2.0, 2.0], 16);
    let noisy = noisy_cube(1);
    let m0 = Metrics::of(&noisy, &noisy, Some(&clean));
    println!("noisy: normal error {:.2}°, smallest angle {:.1}°", m0.normal_error_deg.unwrap_or(0.0), m0.min_angle_deg);
    println!("{:<10} {:>10} {:>12} {:>10} {:>8}", "flow", "normal °", "volume %", "min ∠ °", "s");
    for flow in [Flow::GhoAniso, Flow::GhoIso, Flow::Laplacian, Flow::Taubin, Flow::Mcf, Flow::Bilateral] {
        let mut p = SmoothParams { flow, ..Default::default() };
        p.gho.threshold = arg(1, p.gho.threshold);
        p.gho.steps = arg(2, p.gho.steps as f64) as usize;
        p.gho.dt = arg(3, p.gho.dt);
        let t = std::time::Instant::now();
        match smooth(&noisy, None, &p) {
            Ok(out) => {
                let m = Metrics::of(&noisy, &out.mesh, Some(&clean));
                println!(
                    "{:<10} {:>10.2} {:>12.4} {:>10.1} {:>8.2}",
                    format!("{flow:?}"),
                    m.normal_error_deg.unwrap_or(f64::NAN),
                    100.0 * m.volume_change_rel.unwrap_or(f64::NAN),
                    m.min_angle_deg,
                    t.elapsed().as_secs_f64()
                );
            }
            Err(e) => println!("{flow:?}: {e}"),
        }
    }
}
