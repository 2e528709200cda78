//! The surface → hex pipeline on a mesh file, stage by stage.
//!
//! `cargo run --release -p hexmesh --example hex_pipeline -- MESH [HEXES] [PILLOW 0|1] [PASSES]
//! [SURFACE_ITERATIONS]`; with `RENDER=out.png` also a picture of the boundary quads coloured
//! by their scaled Jacobian; with `TMESH=tolerance` also the volumetric T-mesh, and with
//! `RENDER_TMESH=t.png` a picture of its boundary faces coloured by level; with
//! `RENDER_GAP=g.png` a picture of the input coloured by its distance to the hex boundary,
//! and `WORST=1` the ten worst hexes; `RENDER_CHARTS=c.png` the input coloured by polycube
//! chart (`RAW=1`: before the repairs), `CHARTS=1` how far each chart's normals turn from its axis; `ELEVATION=-40` views the pictures from below, `FOCUS=x,y,z,r` shows only what lies within r of a point; `EDGES_OF=c` prints chart c's polycube edges against their curves on the surface; `COVERAGE`, `COVERAGE_FLOOR`, `COVERAGE_HARD_FLOOR` and `COVERAGE_PASSES` override the
//! optimiser's; `DEFORM=k` meshes only the polycube of the copy deformed by k rounds
//! (`DEFORM_SMOOTH`, `DEFORM_STEP`, `DEFORM_L1=1` for the ℓ1 frame; `DEFORM_OUT=copy.off`
//! writes the copy), `DEFORM=0` only the input's own; unset, `hex_mesh`'s attempts.
//! `BOUNDARY_OUT=b.obj` (grid path) writes the hex boundary quads.

use hexmesh::{HexParams, OptimiseParams, Resolution, hex_mesh};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        return Err("usage: hex_pipeline MESH [HEXES] [PILLOW 0|1] [PASSES]".into());
    };
    let hexes: usize = args.get(2).map_or(Ok(30_000), |s| s.parse())?;
    let pillow = args.get(3).is_none_or(|s| s != "0");
    let passes: usize = args.get(4).map_or(Ok(OptimiseParams::default().passes), |s| s.parse())?;
    let surface_iterations: usize = args.get(5).map_or(Ok(HexParams::default().surface_iterations), |s| s.parse())?;
    let mesh = geometry::io::read_mesh(std::path::Path::new(path))?;
    let p = HexParams {
        resolution: Resolution::Hexes(hexes),
        pillow,
        pillow_depth: env_or("PILLOW_DEPTH", HexParams::default().pillow_depth)?,
        surface_iterations,
        optimise: OptimiseParams {
            passes,
            coverage: env_or("COVERAGE", OptimiseParams::default().coverage)?,
            coverage_floor: env_or("COVERAGE_FLOOR", OptimiseParams::default().coverage_floor)?,
            coverage_hard_floor: env_or("COVERAGE_HARD_FLOOR", OptimiseParams::default().coverage_hard_floor)?,
            coverage_passes: env_or("COVERAGE_PASSES", OptimiseParams::default().coverage_passes as f64)? as usize,
            ..Default::default()
        },
        tmesh: match std::env::var("TMESH") {
            Ok(t) => Some(hexmesh::TMeshParams { tolerance: t.parse()?, ..Default::default() }),
            Err(_) => None,
        },
        ..Default::default()
    };
    let t = std::time::Instant::now();
    // VOXEL=1: the grid-based mesher instead of a polycube (its shifts in turn, or only
    // GRID_SHIFT).
    if std::env::var("VOXEL").is_ok() {
        let out = match std::env::var("GRID_SHIFT") {
            Ok(s) => hexmesh::voxel_hex_mesh(&mesh, &HexParams { grid_shift: s.parse()?, ..p })?,
            Err(_) => hex_mesh(&mesh, &Default::default(), &HexParams { mesher: hexmesh::Mesher::Grid, ..p })?.1,
        };
        for a in &out.attempts {
            println!("  attempt: {a:?}");
        }
        return grid_summary(&mesh, &out, path, t);
    }
    // DEFORM=k: only the polycube of the copy deformed by k rounds (DEFORM_SMOOTH, DEFORM_STEP),
    // DEFORM=0 only the input's; unset: the default choice of hex_mesh.
    let (pc, out) = match std::env::var("DEFORM") {
        Ok(k) => {
            let d0 = polycube::deform::DeformParams::default();
            let deform = polycube::deform::DeformParams {
                iterations: k.parse()?,
                smoothing: env_or("DEFORM_SMOOTH", d0.smoothing as f64)? as usize,
                step: env_or("DEFORM_STEP", d0.step)?,
                frame: if std::env::var("DEFORM_L1").is_ok() {
                    polycube::deform::DeformFrame::L1
                } else {
                    polycube::deform::DeformFrame::Input
                },
            };
            if let Ok(out) = std::env::var("DEFORM_OUT") {
                let moved = geometry::TriMesh::new(polycube::deform::deform(&mesh, &deform)?, mesh.triangles.clone());
                geometry::io::write_mesh(std::path::Path::new(&out), &moved)?;
            }
            let given =
                HexParams { polycube_choice: hexmesh::PolycubeChoice::Given, mesher: hexmesh::Mesher::Polycube, ..p };
            hex_mesh(&mesh, &polycube::PolycubeParams { deform, ..Default::default() }, &given)?
        }
        Err(_) => hex_mesh(&mesh, &Default::default(), &p)?,
    };
    for a in &out.attempts {
        println!("  attempt: {a:?}");
    }
    let Some(pc) = pc else {
        println!("  kept the grid-based mesh");
        return grid_summary(&mesh, &out, path, t);
    };
    println!(
        "{path}: {} charts, {} corners; lattice {:?}, cell {:.4}",
        pc.charts,
        pc.corners.len(),
        out.lattice,
        out.cell
    );
    for (name, s) in &out.stages {
        println!("  {name:>10}: {} hexes, min SJ {:.4}, inverted {}", s.hexes, s.min_scaled_jacobian, s.inverted);
    }
    println!(
        "  mean SJ {:.3}, max condition {:.2}, Hausdorff {:.4} % of the diagonal",
        out.quality.scaled_jacobian.mean,
        out.quality.condition.max,
        100.0 * out.hausdorff.relative
    );
    println!("  surface {:?}", out.surface);
    if let Ok(path) = std::env::var("RENDER") {
        render_boundary(&out, &path)?;
    }
    if std::env::var("CHARTS").is_ok() {
        // How far each chart's faces turn from its polycube direction (area-weighted mean and
        // largest, degrees): a chart whose surface bends far from its axis is stretched flat.
        let normals = mesh.face_normals()?;
        let areas = mesh.face_areas();
        let frame = pc.segmentation.frame;
        let mut stats = vec![(0.0f64, 0.0f64, 0.0f64); pc.charts];
        let mut relabelled = vec![0.0f64; pc.charts];
        for (f, &c) in pc.chart_of_face.iter().enumerate() {
            let d = pc.chart_directions[c as usize] as usize;
            let axis = polycube::direction_vector(d as u32, &frame);
            let angle = geometry::vec3::dot(normals[f], axis).clamp(-1.0, 1.0).acos().to_degrees();
            let s = &mut stats[c as usize];
            s.0 += areas[f];
            s.1 += areas[f] * angle;
            s.2 = s.2.max(angle);
            if pc.segmentation.labels[f] as usize != d {
                relabelled[c as usize] += areas[f];
            }
        }
        for (c, s) in stats.iter().enumerate() {
            println!(
                "  chart {c}: direction {}, area {:.4}, turn mean {:.1}°, max {:.1}°, {:.0} % of it relabelled by the repairs",
                pc.chart_directions[c],
                s.0,
                s.1 / s.0,
                s.2,
                100.0 * relabelled[c] / s.0
            );
        }
    }
    if let (Ok(c), Some(st)) = (std::env::var("EDGES_OF"), pc.structure.as_ref()) {
        // The polycube edges of one chart: length on the polycube against the span of the
        // surface curve along the edge's axis (frame coordinates).
        let c: u32 = c.parse()?;
        let frame = pc.segmentation.frame;
        for e in st.edges.iter().filter(|e| e.charts.contains(&c)) {
            let [p, q] = e.corners.map(|v| st.corner_position[&v]);
            let [x, y] = e.corners.map(|v| mesh.positions[v as usize]);
            let span = geometry::vec3::dot(geometry::vec3::sub(y, x), frame[e.axis]);
            let length: f64 = e
                .path
                .windows(2)
                .map(|w| {
                    geometry::vec3::norm(geometry::vec3::sub(
                        mesh.positions[w[1] as usize],
                        mesh.positions[w[0] as usize],
                    ))
                })
                .sum();
            println!(
                "  edge {:?} axis {}: polycube {:.4}, surface span {span:.4}, curve length {length:.4}",
                e.charts,
                e.axis,
                q[e.axis] - p[e.axis]
            );
        }
        println!("  heights {:?}", st.heights.iter().map(|h| (h * 1e4).round() / 1e4).collect::<Vec<_>>());
    }
    if std::env::var("CHARTS").is_ok() {
        // The charts of the segmentation before the repairs: what was merged.
        let topo = geometry::Topology::new(&mesh)?;
        let raw = polycube::charts(&mesh, &topo, &pc.segmentation.labels);
        let normals = mesh.face_normals()?;
        let areas = mesh.face_areas();
        let frame = pc.segmentation.frame;
        let turns = raw.mean_turns(&normals, &frame, &areas);
        let turn_to = |c: usize, d: u32| turns[c][d as usize];
        for c in 0..raw.len() {
            if raw.neighbours[c].len() < 4 {
                let turns: Vec<(u32, f64)> = raw.neighbours[c]
                    .iter()
                    .map(|&(n, _)| {
                        (raw.direction[n as usize], (10.0 * turn_to(c, raw.direction[n as usize])).round() / 10.0)
                    })
                    .collect();
                println!(
                    "  raw chart {c} has too few neighbours: mean turn to its own direction {:.1}°, to theirs {turns:?}",
                    turn_to(c, raw.direction[c])
                );
            }
            println!(
                "  raw chart {c}: direction {}, area {:.4}, {} neighbours {:?}",
                raw.direction[c],
                raw.area[c],
                raw.neighbours[c].len(),
                raw.neighbours[c].iter().map(|&(n, l)| (n, (l * 1000.0).round() / 1000.0)).collect::<Vec<_>>()
            );
        }
    }
    if let Ok(path) = std::env::var("RENDER_CHARTS") {
        // RAW=1: the charts before the repairs.
        let of_face = if std::env::var("RAW").is_ok() {
            polycube::charts(&mesh, &geometry::Topology::new(&mesh)?, &pc.segmentation.labels).of_face
        } else {
            pc.chart_of_face.clone()
        };
        let colours: Vec<[u8; 3]> = of_face.iter().map(|&c| chart_colour(c)).collect();
        four_views(mesh.clone(), &colours, &path)?;
    }
    if std::env::var("WORST").is_ok() {
        let m = &out.mesh;
        let sj = worst_first(m);
        // Where the inverted hexes are: on the boundary (a face among the boundary quads) or
        // inside, and how many boundary quads are folded or slivers themselves.
        let b = &out.boundary;
        let mut on_boundary = std::collections::HashSet::new();
        for q in &b.cells {
            let mut k = *q;
            k.sort_unstable();
            on_boundary.insert(k);
        }
        let faces = [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];
        let (mut inv_b, mut inv_i, mut inv_touch) = (0, 0, 0);
        let bnodes: std::collections::HashSet<u32> = b.cells.iter().flatten().copied().collect();
        for &(_, e) in sj.iter().take_while(|x| x.0 <= 0.0) {
            let h = m.cells[e];
            let has_face = faces.iter().any(|f| {
                let mut k = f.map(|i| h[i]);
                k.sort_unstable();
                on_boundary.contains(&k)
            });
            if has_face {
                inv_b += 1;
            } else if h.iter().any(|v| bnodes.contains(v)) {
                inv_touch += 1;
            } else {
                inv_i += 1;
            }
        }
        let far = m.positions.iter().map(|p| geometry::vec3::norm(*p)).fold(0.0, f64::max);
        let bad = m.positions.iter().filter(|p| !p.iter().all(|c| c.is_finite())).count();
        println!("  largest |node| {far:.3e}, non-finite nodes {bad}");
        let quad_sj: Vec<f64> = b
            .cells
            .iter()
            .map(|q| geometry::quality::quad_scaled_jacobian(&q.map(|v| b.positions[v as usize])))
            .collect();
        println!(
            "  inverted: {inv_b} with a boundary face, {inv_touch} touching it, {inv_i} interior; boundary quads SJ<0: {}, <0.2: {}, min {:.3}",
            quad_sj.iter().filter(|&&s| s < 0.0).count(),
            quad_sj.iter().filter(|&&s| s < 0.2).count(),
            quad_sj.iter().copied().fold(f64::INFINITY, f64::min)
        );
        for &(s, e) in sj.iter().take(10) {
            let c = m.cells[e].map(|v| m.positions[v as usize]);
            let centre = [0, 1, 2].map(|k| c.iter().map(|p| p[k]).sum::<f64>() / 8.0);
            println!("  worst hex {e}: SJ {s:.3} at {centre:.3?}");
        }
    }
    if let Ok(path) = std::env::var("RENDER_GAP") {
        render_gap(&mesh, &out, &path)?;
    }
    println!("  optimise {:?}", out.optimise);
    if let Some(t) = &out.tmesh {
        let s = &t.stats;
        println!(
            "  T-mesh: {} hexes {:?} per level, {} hanging nodes, min SJ {:.3}, {} inverted, sampled distance {:.3} % → {:.3} %",
            s.hexes,
            s.per_level,
            s.hanging_nodes,
            s.quality.scaled_jacobian.min,
            s.quality.inverted,
            100.0 * s.max_distance_before,
            100.0 * s.max_distance_after
        );
        if let Ok(path) = std::env::var("RENDER_TMESH") {
            render_tmesh(t, &path)?;
        }
    }
    println!("  seconds {:?}, total {:.2}", out.seconds, t.elapsed().as_secs_f64());
    Ok(())
}

/// The hex mesh's boundary quads as a Wavefront OBJ, for a look in another tool.
fn write_boundary_obj(out: &hexmesh::HexOutput, path: &str) -> Result<(), Box<dyn std::error::Error>> {
    use std::fmt::Write as _;
    let b = &out.boundary;
    let mut text = String::new();
    for p in &b.positions {
        writeln!(text, "v {} {} {}", p[0], p[1], p[2])?;
    }
    for q in &b.cells {
        writeln!(text, "f {} {} {} {}", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1)?;
    }
    std::fs::write(path, text)?;
    Ok(())
}

/// A number from the environment, or the default.
fn env_or(name: &str, default: f64) -> Result<f64, Box<dyn std::error::Error>> {
    Ok(std::env::var(name).map_or(Ok(default), |s| s.parse())?)
}

/// The boundary quads coloured by their scaled Jacobian (red < 0.3, yellow < 0.5, grey
/// above), each quad's shade varied so the quads can be told apart; four views.
fn render_boundary(out: &hexmesh::HexOutput, path: &str) -> Result<(), Box<dyn std::error::Error>> {
    let b = &out.boundary;
    let tris: Vec<[u32; 3]> = b.cells.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    let colours: Vec<[u8; 3]> = b
        .cells
        .iter()
        .enumerate()
        .flat_map(|(i, q)| {
            let sj = geometry::quality::quad_scaled_jacobian(&q.map(|v| b.positions[v as usize]));
            let shade = 20 * ((i * 7919) % 5) as u8;
            let c = if sj < 0.3 {
                [230, 30 + shade, 30]
            } else if sj < 0.5 {
                [230, 200, 40 + shade]
            } else {
                [150 + shade, 150 + shade, 170 + shade]
            };
            [c, c]
        })
        .collect();
    four_views(geometry::TriMesh::new(b.positions.clone(), tris), &colours, path)
}

/// The input coloured by each vertex's distance to the hex boundary (grey under 0.5 % of the
/// diagonal, yellow under 1 %, red above) — where the Hausdorff distance comes from; the worst
/// vertices are printed.
fn render_gap(
    mesh: &geometry::TriMesh,
    out: &hexmesh::HexOutput,
    path: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let b = &out.boundary;
    let tris: Vec<[u32; 3]> = b.cells.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    let bvh = geometry::closest::TriangleBvh::new(&geometry::TriMesh::new(b.positions.clone(), tris));
    let diag = mesh.bounding_box().diagonal();
    let d: Vec<f64> = mesh.positions.iter().map(|&p| bvh.nearest(p).map_or(0.0, |r| r.0) / diag).collect();
    let mut order: Vec<usize> = (0..d.len()).collect();
    order.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
    for &v in order.iter().take(8) {
        println!("  gap {:.3} % at vertex {v} {:?}", 100.0 * d[v], mesh.positions[v]);
    }
    let colours: Vec<[u8; 3]> = mesh
        .triangles
        .iter()
        .map(|t| {
            let m = t.iter().map(|&v| d[v as usize]).fold(0.0, f64::max);
            if m > 0.01 {
                [230, 30, 30]
            } else if m > 0.005 {
                [230, 200, 40]
            } else {
                [160, 160, 175]
            }
        })
        .collect();
    four_views(mesh.clone(), &colours, path)
}

/// The T-mesh's boundary faces coloured by their leaf's level (grey, blue, green, orange, red);
/// four views.
fn render_tmesh(t: &hexmesh::TMesh, path: &str) -> Result<(), Box<dyn std::error::Error>> {
    const LEVEL: [[u8; 3]; 7] =
        [[170, 170, 180], [70, 120, 220], [60, 180, 90], [240, 160, 40], [220, 50, 50], [160, 60, 200], [40, 40, 40]];
    // Each boundary face's leaf: the leaf holding all four corners at the finest level.
    let mut level_of = std::collections::HashMap::new();
    for (h, &l) in t.mesh.cells.iter().zip(&t.level) {
        for f in [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]] {
            let mut k = f.map(|i| h[i]);
            k.sort_unstable();
            level_of.insert(k, l);
        }
    }
    let mut tris = Vec::new();
    let mut colours = Vec::new();
    for (i, q) in t.boundary.iter().enumerate() {
        let mut k = *q;
        k.sort_unstable();
        let l = level_of.get(&k).copied().unwrap_or(0) as usize;
        let shade = (10 * ((i * 7919) % 3)) as u8;
        let c = LEVEL[l.min(6)].map(|x| x.saturating_sub(shade));
        tris.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
        colours.extend([c, c]);
    }
    four_views(geometry::TriMesh::new(t.mesh.positions.clone(), tris), &colours, path)
}

/// A colour per chart, neighbours told apart by a hash of the index.
fn chart_colour(c: u32) -> [u8; 3] {
    let h = c.wrapping_mul(2_654_435_761);
    [60 + (h % 190) as u8, 60 + ((h >> 8) % 190) as u8, 60 + ((h >> 16) % 190) as u8]
}

/// Four views of a coloured surface, side by side, as a PNG.
fn four_views(mesh: geometry::TriMesh, colours: &[[u8; 3]], path: &str) -> Result<(), Box<dyn std::error::Error>> {
    use geometry::render::{View, render, side_by_side};
    // FOCUS=x,y,z,r: only the triangles within r of the point (a close-up).
    let (mesh, colours) = match std::env::var("FOCUS") {
        Ok(f) => {
            let v: Vec<f64> = f.split(',').map(str::parse).collect::<Result<_, _>>()?;
            let [x, y, z, r] = v[..] else { return Err("FOCUS=x,y,z,r".into()) };
            let near = |i: u32| geometry::vec3::norm(geometry::vec3::sub(mesh.positions[i as usize], [x, y, z])) <= r;
            let keep: Vec<usize> =
                (0..mesh.triangles.len()).filter(|&t| mesh.triangles[t].iter().all(|&i| near(i))).collect();
            let tris = keep.iter().map(|&t| mesh.triangles[t]).collect();
            (geometry::TriMesh::new(mesh.positions.clone(), tris), keep.iter().map(|&t| colours[t]).collect())
        }
        Err(_) => (mesh, colours.to_vec()),
    };
    let colours = &colours;
    let views: Vec<_> = [30.0, 120.0, 210.0, 300.0]
        .iter()
        .map(|&azimuth| {
            let elevation =
                std::env::var("ELEVATION").ok().and_then(|e| e.parse().ok()).unwrap_or(View::default().elevation);
            render(&mesh, colours, &View { azimuth, elevation, size: [600, 600] })
        })
        .collect();
    geometry::io::image::write_png_rgb8(std::path::Path::new(path), &side_by_side(&views))?;
    Ok(())
}

/// What the grid-based mesher gave: stages, quality, the worst hexes (RENDER, RENDER_GAP too).
fn grid_summary(
    mesh: &geometry::TriMesh,
    out: &hexmesh::HexOutput,
    path: &str,
    t: std::time::Instant,
) -> Result<(), Box<dyn std::error::Error>> {
    println!("{path}: grid {:?}, cell {:.4}, {:?}", out.lattice, out.cell, out.grid);
    for (name, s) in &out.stages {
        println!("  {name:>9}: {} hexes, min SJ {:.4}, inverted {}", s.hexes, s.min_scaled_jacobian, s.inverted);
    }
    let diag = mesh.bounding_box().diagonal();
    println!(
        "  mean SJ {:.3}, max condition {:.2}, Hausdorff {:.4} % of the diagonal (hex → input {:.3} %, input → hex {:.3} %)",
        out.quality.scaled_jacobian.mean,
        out.quality.condition.max,
        100.0 * out.hausdorff.relative,
        100.0 * out.hausdorff.hex_to_input / diag,
        100.0 * out.hausdorff.input_to_hex / diag
    );
    if let Ok(path) = std::env::var("RENDER") {
        render_boundary(out, &path)?;
    }
    if let Ok(path) = std::env::var("BOUNDARY_OUT") {
        write_boundary_obj(out, &path)?;
    }
    if let Ok(path) = std::env::var("RENDER_GAP") {
        render_gap(mesh, out, &path)?;
        // The other side: boundary quads whose centres are far from the input.
        let bvh = geometry::closest::TriangleBvh::new(mesh);
        let diag = mesh.bounding_box().diagonal();
        let b = &out.boundary;
        let mut far: Vec<(f64, usize, [f64; 3])> = b
            .cells
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let c = [0, 1, 2].map(|k| q.iter().map(|&v| b.positions[v as usize][k]).sum::<f64>() / 4.0);
                (bvh.nearest(c).map_or(0.0, |r| r.0) / diag, i, c)
            })
            .collect();
        far.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (d, i, c) in far.iter().take(5) {
            println!("  quad {i} centre {:.3} % from the input at {c:.2?}", 100.0 * d);
        }
    }
    let m = &out.mesh;
    let on: std::collections::HashSet<u32> = out.boundary.cells.iter().flatten().copied().collect();
    let sj = worst_first(m);
    let below = |x: f64| sj.iter().filter(|s| s.0 < x).count();
    println!("  hexes with SJ < 0.1 / 0.2 / 0.3: {} / {} / {}", below(0.1), below(0.2), below(0.3));
    let b = &out.boundary;
    let quad_sj: Vec<f64> =
        b.cells.iter().map(|q| geometry::quality::quad_scaled_jacobian(&q.map(|v| b.positions[v as usize]))).collect();
    println!(
        "  boundary quads SJ < 0.1 / 0.2 / 0.3: {} / {} / {}, min {:.3}",
        quad_sj.iter().filter(|&&s| s < 0.1).count(),
        quad_sj.iter().filter(|&&s| s < 0.2).count(),
        quad_sj.iter().filter(|&&s| s < 0.3).count(),
        quad_sj.iter().copied().fold(f64::INFINITY, f64::min)
    );
    for &(s, e) in sj.iter().take(8) {
        let h = m.cells[e];
        let c = h.map(|v| m.positions[v as usize]);
        let centre = [0, 1, 2].map(|k| c.iter().map(|p| p[k]).sum::<f64>() / 8.0);
        let nb = h.iter().filter(|v| on.contains(v)).count();
        println!("  worst hex {e}: SJ {s:.3} at {centre:.3?}, {nb} boundary nodes");
    }
    println!("  optimise {:?}", out.optimise);
    println!("  seconds {:?}, total {:.2}", out.seconds, t.elapsed().as_secs_f64());
    Ok(())
}

/// Every hex's smallest scaled Jacobian with its index, the worst first.
fn worst_first(m: &geometry::HexMesh) -> Vec<(f64, usize)> {
    let mut sj: Vec<(f64, usize)> = m
        .cells
        .iter()
        .enumerate()
        .map(|(e, h)| {
            let c = h.map(|v| m.positions[v as usize]);
            (geometry::quality::hex_scaled_jacobians(&c).into_iter().fold(f64::INFINITY, f64::min), e)
        })
        .collect();
    sj.sort_by(|a, b| a.0.total_cmp(&b.0));
    sj
}
