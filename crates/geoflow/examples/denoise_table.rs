//! The denoising sweep behind `docs/geoflow.md`: every smoother over its parameter sweep on
//! one case, one JSON line per setting (normal error, volume change, distances, smallest
//! angle, seconds). A case is a noisy/clean pair, or a clean mesh and a noise level:
//!
//! `cargo run --release -p geoflow --example denoise_table -- NOISY CLEAN [GHO_STEPS]`
//! `cargo run --release -p geoflow --example denoise_table -- --noise 0.2 CLEAN [GHO_STEPS]`
//!
//! The GHO flows are run once to the largest step count and measured at checkpoints on the way;
//! `GHO=gho-aniso` (a comma-separated list) runs only the GHO configurations named.

use geoflow::bilateral::BilateralParams;
use geoflow::gho::{GhoParams, GhoRun};
use geoflow::mcf::McfParams;
use geoflow::metrics::Metrics;
use geoflow::umbrella::UmbrellaParams;
use geoflow::weight::{Placement, Weight};
use geoflow::{Flow, SmoothParams, smooth};
use geometry::TriMesh;

fn line(case: &str, flow: &str, setting: String, m: &Metrics, seconds: f64) {
    let f = |x: Option<f64>| x.map_or("null".to_string(), |v| format!("{v:.6e}"));
    println!(
        "{{\"case\":\"{case}\",\"flow\":\"{flow}\",\"setting\":\"{setting}\",\"normal_error_deg\":{},\"volume_change_rel\":{},\"mean_dist_rel\":{},\"max_dist_rel\":{},\"min_angle_deg\":{:.4},\"seconds\":{seconds:.3}}}",
        f(m.normal_error_deg),
        f(m.volume_change_rel),
        f(m.mean_dist_rel),
        f(m.max_dist_rel),
        m.min_angle_deg
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (noisy, clean, case, rest) = if args[0] == "--noise" {
        let s: f64 = args[1].parse().expect("noise level");
        let clean = geometry::io::read_mesh(args[2].as_ref()).expect("clean mesh");
        let mut noisy = clean.clone();
        geometry::generate::add_normal_noise(&mut noisy, s, 1);
        let name =
            std::path::Path::new(&args[2]).file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        (noisy, clean, format!("{name}@{s}"), &args[3..])
    } else {
        let noisy = geometry::io::read_mesh(args[0].as_ref()).expect("noisy mesh");
        let clean = geometry::io::read_mesh(args[1].as_ref()).expect("clean mesh");
        let name = std::path::Path::new(&args[0])
            .parent()
            .and_then(|p| p.file_name())
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        (noisy, clean, name, &args[2..])
    };
    let gho_steps: Vec<usize> = match rest.first() {
        Some(s) => s.split(',').map(|x| x.parse().expect("steps")).collect(),
        None => vec![25, 50, 100, 200],
    };
    let run = |flow: Flow, p: SmoothParams, label: &str, setting: String| {
        let t = std::time::Instant::now();
        match smooth(&noisy, None, &SmoothParams { flow, ..p }) {
            Ok(out) => {
                line(&case, label, setting, &Metrics::of(&noisy, &out.mesh, Some(&clean)), t.elapsed().as_secs_f64())
            }
            Err(e) => eprintln!("{case} {label} {setting}: {e}"),
        }
    };
    line(&case, "noisy", String::new(), &Metrics::of(&noisy, &noisy, Some(&clean)), 0.0);
    let d = SmoothParams::default();
    for steps in [1, 2, 3, 5, 10, 20, 50] {
        let p = SmoothParams { umbrella: UmbrellaParams { steps, ..d.umbrella }, ..d };
        run(Flow::Laplacian, p, "laplacian", format!("steps={steps}"));
        run(Flow::Taubin, p, "taubin", format!("pairs={steps}"));
    }
    for dt in [0.05, 0.1, 0.2, 0.5, 1.0] {
        for steps in [1, 3, 10] {
            let p = SmoothParams { mcf: McfParams { steps, dt, ..d.mcf }, ..d };
            run(Flow::Mcf, p, "mcf", format!("dt={dt},steps={steps}"));
        }
    }
    for sigma_s in [0.2, 0.35, 0.5] {
        for normal_iterations in [5, 10, 20, 40] {
            let p = SmoothParams { bilateral: BilateralParams { sigma_s, normal_iterations, ..d.bilateral }, ..d };
            run(Flow::Bilateral, p, "bilateral", format!("sigma_s={sigma_s},iters={normal_iterations}"));
        }
    }
    let last = *gho_steps.iter().max().unwrap_or(&100);
    // The defaults, and the thesis' weight and T read off the surface itself. `FIT=1` fits
    // control points whose limit interpolates the noisy mesh instead of taking it as the
    // control mesh (the default, as the thesis does).
    let control_mesh = !std::env::var("FIT").is_ok_and(|v| v == "1");
    let g = GhoParams { steps: last, control_mesh, ..Default::default() };
    let thesis = GhoParams {
        threshold: 0.01,
        weight: Weight::Thesis,
        placement: Placement::Outside,
        creases: None,
        chi_scale: 0.0,
        floor: 0.0,
        ..g
    };
    // `GHO=gho-aniso,…` runs only the GHO configurations named (all three by default).
    let only = std::env::var("GHO").ok();
    for (label, aniso, p) in [("gho-iso", false, g), ("gho-aniso", true, g), ("gho-aniso-thesis", true, thesis)] {
        if only.as_ref().is_some_and(|o| !o.split(',').any(|x| x == label)) {
            continue;
        }
        let threshold = p.threshold;
        let t = std::time::Instant::now();
        let mut r = match GhoRun::new(&noisy, None, aniso, &p) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{case} {label}: {e}");
                break;
            }
        };
        let mut done = 0;
        for &target in &gho_steps {
            let mut failed = false;
            while r.time() < (target as f64 * p.dt) * (1.0 - 1e-9) && !r.done() {
                if let Err(e) = r.step() {
                    eprintln!("{case} {label} T={threshold}: {e}");
                    failed = true;
                    break;
                }
            }
            if failed {
                break;
            }
            // Checkpoints by time (target · Δt): halved steps add steps, not time.
            let out: TriMesh = r.output();
            let setting = if aniso { format!("T={threshold},steps={target}") } else { format!("steps={target}") };
            line(&case, label, setting, &Metrics::of(&noisy, &out, Some(&clean)), t.elapsed().as_secs_f64());
            done = target;
        }
        let _ = done;
    }
}
