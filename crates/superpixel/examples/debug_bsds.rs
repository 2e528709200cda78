use std::time::Instant;
use superpixel::*;
fn main() {
    let dir = std::path::PathBuf::from(std::env::var("CVTMESH_FIXTURES").unwrap_or("/work/shared/fixtures".into())).join("images/bsds");
    let args: Vec<String> = std::env::args().collect();
    let k: usize = args.get(1).map_or(400, |a| a.parse().unwrap());
    let lambda: f64 = args.get(2).map_or(0.01, |a| a.parse().unwrap());
    let nc: f64 = args.get(3).map_or(15.0, |a| a.parse().unwrap());
    let minl: u32 = args.get(4).map_or(3, |a| a.parse().unwrap());
    let methods: Vec<String> = std::env::var("M").map(|m| m.split(',').map(String::from).collect()).unwrap_or(vec!["uniform".into(), "adaptive".into()]);
    let mut tot = [0.0f64; 5];
    for method in methods.iter().map(|s| s.as_str()) {
        let mut acc = [0.0f64; 6];
        let mut secs = 0.0;
        for id in ["14037", "143090", "147091", "3096"] {
            let bytes = std::fs::read(dir.join(format!("{id}.jpg"))).unwrap();
            let r = geometry::io::image::read(&bytes).unwrap();
            let img = LabImage::from_raster(&r).unwrap();
            let truths: Vec<Vec<u32>> = (0..5).map(|t| {
                let b = std::fs::read(dir.join(format!("{id}-gt{t}.png"))).unwrap();
                geometry::io::image::read(&b).unwrap().channels[0].data.iter().map(|&v| v as u32).collect()
            }).collect();
            let t0 = Instant::now();
            let labels = match method {
                
                m => {
                    let mut p = AdaptiveParams { mode: if m == "uniform" { Mode::Uniform } else { Mode::Adaptive }, count: Some(k), ..Default::default() };
                    p.local.lambda = lambda; if let Ok(v) = std::env::var("SW") { p.local.sweeps = v.parse().unwrap(); } if let Ok(v) = std::env::var("IT") { p.local.max_iterations = v.parse().unwrap(); } if let Ok(v) = std::env::var("LIT") { p.lloyd.max_iterations = v.parse().unwrap(); } if let Ok(v) = std::env::var("TOL") { p.lloyd.tolerance = v.parse().unwrap(); } p.local.nc = nc; p.quadtree.min_level = minl;
                    let o = superpixels(&img, &p, false).unwrap();
                    for (t, v) in tot.iter_mut().zip(o.stage_seconds) { *t += v; }
                    if id == "14037" && std::env::var("V").is_ok() { eprintln!("{m} plane it {} t {:?} it {} moved {:?} E {:?}", o.plane_iterations, o.stage_seconds, o.iterations, &o.moved, o.energy.iter().map(|e| (e/o.energy[0]*1e4).round()/1e4).collect::<Vec<_>>()); }
                    o.labels
                }
            };
            secs += t0.elapsed().as_secs_f64();
            let (m, _) = evaluate_many(&labels, &truths, img.dims, 2).unwrap();
            for (a, v) in acc.iter_mut().zip([m.ue, m.ue_np, m.br, m.asa, m.co, m.superpixels as f64]) { *a += v / 4.0; }
        }
        eprintln!("stage seconds {:?}", tot.map(|t| (t * 1000.0).round()));
        println!("{method:9} K {k}: count {:.0} ASA {:.4} UE {:.4} UE_NP {:.4} BR {:.4} CO {:.3}  {:.0} ms/img", acc[5], acc[3], acc[0], acc[1], acc[2], acc[4], secs * 250.0);
    }
}

