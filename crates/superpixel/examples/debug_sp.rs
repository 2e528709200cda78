use superpixel::*;
fn main() {
    let (w, h) = (128, 96);
    let lab = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if x < w / 2 { [50.0, 0.0, 0.0] } else { [50.0 + 30.0 * (x as f64 / 4.0).sin() * (y as f64 / 4.0).sin(), 10.0, 0.0] }
        })
        .collect();
    let img = LabImage::new([w, h], lab).unwrap();
    let mut p = AdaptiveParams { count: Some(100), ..Default::default() };
    p.quadtree.min_level = 1;
    let out = superpixels(&img, &p, true).unwrap();
    let st = out.stages.as_ref().unwrap();
    let right = st.cells.iter().filter(|c| c.x0 >= w / 2).count();
    println!("seeds {} right {} eps {:?} superpixels {} moved {:?} energy {:?}", out.seeds, right, out.epsilon, out.superpixels, out.moved, out.energy);
    let pr = st.plane.generators.iter().filter(|g| g[0] >= (w / 2) as f64).count();
    println!("plane gens right {pr} iters {}", out.plane_iterations);
}
