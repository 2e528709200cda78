//! End-to-end tests of the `cvtmesh` binary: exit codes, one-line errors, reports, and the
//! shared fixtures' truths (from their MANIFEST, not copied here).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cvtmesh"))
}

fn run(args: &[&str]) -> Output {
    exe().args(args).output().expect("spawn cvtmesh")
}

/// The shared fixtures, or `None` (skip) — except under CI, where their absence fails.
fn fixtures() -> Option<PathBuf> {
    let dir = std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")));
    if dir.join("MANIFEST.md").is_file() {
        Some(dir)
    } else if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("shared fixtures not found at {} (CI=true)", dir.display());
    } else {
        eprintln!("skipped: shared fixtures not found at {}", dir.display());
        None
    }
}

fn report(args: &[&str], dir: &Path) -> serde_json::Value {
    let path = dir.join("r.json");
    let mut full: Vec<&str> = args.to_vec();
    let p = path.to_str().expect("utf-8 temp path");
    full.extend(["--quiet", "--report", p]);
    let out = run(&full);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty(), "--quiet prints nothing");
    serde_json::from_str(&std::fs::read_to_string(&path).expect("report written")).expect("report is JSON")
}

fn assert_one_line_error(out: &Output, code: i32, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{what}: exit code; stderr: {err}");
    assert_eq!(err.lines().count(), 1, "{what}: one line on stderr, got: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
}

#[test]
fn demo_runs_and_writes_viewable_meshes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("demo");
    let r = report(&["demo", "--out", out.to_str().expect("utf-8")], dir.path());
    let hex = r["hexmesh"].clone();
    let steps = r["steps"].as_array().expect("steps");
    assert_eq!(steps[0]["info"]["genus"], 0);
    assert_eq!(steps[1]["info"]["genus"], 1);
    // The eigen step: the sphere's spectrum, isogeometric far better than cotangent.
    let (iga, cot) =
        (r["eigen"]["sphere_error"].as_f64().expect("error"), r["eigen"]["cotan_error"].as_f64().expect("error"));
    assert!(iga < 1e-3 && cot > 10.0 * iga, "{iga} {cot}");
    assert_eq!(r["eigen"]["torus_regions"], 4);
    // what demo wrote reads back with the same topology
    let r = report(&["mesh-info", out.join("torus.ply").to_str().expect("utf-8")], dir.path());
    assert_eq!((r["genus"].as_i64(), r["closed"].as_bool()), (Some(1), Some(true)));
    // The sphere's hex mesh: every cell of the legacy VTK file a VTK_HEXAHEDRON (type 12, read
    // here from the file's text as the format's spec lays it out), and read back by the
    // library's reader as that many hexes of positive Jacobian everywhere.
    let text = std::fs::read_to_string(out.join("sphere_hex.vtk")).expect("hex VTK written");
    let mut tokens = text.split_whitespace().skip_while(|&t| t != "CELL_TYPES").skip(1);
    let n: usize = tokens.next().expect("CELL_TYPES count").parse().expect("count");
    let types: Vec<&str> = tokens.take(n).collect();
    assert_eq!((n, types.len()), (hex["hexes"].as_u64().expect("hexes") as usize, n));
    assert!(types.iter().all(|&t| t == "12"), "every cell a VTK_HEXAHEDRON");
    let r = report(&["mesh-info", out.join("sphere_hex.vtk").to_str().expect("utf-8")], dir.path());
    assert_eq!(r["hexes"].as_u64(), Some(n as u64));
    assert_eq!(r["tets"].as_u64(), Some(0));
    assert_eq!(r["hex_quality"]["inverted"].as_u64(), Some(0));
    assert!(r["hex_quality"]["scaled_jacobian"]["min"].as_f64().expect("min SJ") > 0.3);
    // Its T-mesh: hexes again, levels as labels, the hanging nodes as cell and point data with
    // one value per cell and per point, and as many hanging nodes as the report says.
    let t = hex["tmesh"].clone();
    let n_t = t["hexes"].as_u64().expect("T-mesh hexes") as usize;
    let text = std::fs::read_to_string(out.join("sphere_tmesh.vtk")).expect("T-mesh VTK written");
    let after = |key: &str| -> Vec<&str> { text.split_whitespace().skip_while(|&w| w != key).skip(1).collect() };
    let points: usize = after("POINTS")[0].parse().expect("points");
    let types = after("CELL_TYPES");
    assert_eq!(types[0].parse::<usize>().expect("count"), n_t);
    assert!(types[1..=n_t].iter().all(|&t| t == "12"));
    let per_hex = after("hanging_nodes");
    assert_eq!(&per_hex[..3], ["int", "1", "LOOKUP_TABLE"]);
    let counts: Vec<u32> = per_hex[4..4 + n_t].iter().map(|c| c.parse().expect("count")).collect();
    assert!(counts.iter().all(|&c| c <= 18), "a hex has at most 12 edge and 6 face midpoints");
    let point_data = after("POINT_DATA");
    assert_eq!(point_data[0].parse::<usize>().expect("points"), points);
    let flags: Vec<u32> = point_data[7..7 + points].iter().map(|c| c.parse().expect("flag")).collect();
    let hanging = flags.iter().filter(|&&f| f == 1).count();
    assert!(flags.iter().all(|&f| f <= 1));
    assert_eq!(hanging as u64, t["hanging_nodes"].as_u64().expect("hanging"));
    let levels = t["per_level"].as_array().expect("levels");
    assert!(levels.len() == 3 && levels[1].as_u64().expect("level 1") > 0, "the sphere is refined: {levels:?}");
    assert!(hanging > 0 && counts.iter().any(|&c| c > 0));
    let r = report(&["mesh-info", out.join("sphere_tmesh.vtk").to_str().expect("utf-8")], dir.path());
    assert_eq!(r["hexes"].as_u64(), Some(n_t as u64));
    assert_eq!(r["hex_quality"]["inverted"].as_u64(), Some(0));
    // The torus by the grid-based mesher: read back as the hexes reported, none inverted.
    let g = hex["grid"].clone();
    let r = report(&["mesh-info", out.join("torus_grid_hex.vtk").to_str().expect("utf-8")], dir.path());
    assert_eq!(r["hexes"].as_u64(), g["hexes"].as_u64());
    assert_eq!(r["hex_quality"]["inverted"].as_u64(), Some(0));
    assert!(g["hausdorff_rel"].as_f64().expect("distance") < 0.01);
}

#[test]
fn usage_and_missing_files_exit_2_with_one_line() {
    assert_one_line_error(&run(&["mesh-info", "/definitely/not/here.off"]), 2, "missing file");
    assert_one_line_error(&run(&["image-info", "/definitely/not/here.png"]), 2, "missing image");
    assert_eq!(run(&["mesh-info"]).status.code(), Some(2));
    assert_eq!(run(&["no-such-command"]).status.code(), Some(2));
    assert_one_line_error(&run(&["--threads", "0", "demo"]), 2, "zero threads");
    let dir = tempfile::tempdir().expect("temp dir");
    let f = dir.path().join("x.xyz");
    std::fs::write(&f, "1 2 3").expect("write");
    assert_one_line_error(&run(&["mesh-info", f.to_str().expect("utf-8")]), 2, "unknown extension");
    assert!(run(&["--help"]).status.success());
}

#[test]
fn convert_round_trip_keeps_the_mesh() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    report(&["demo", "--out", d.to_str().expect("utf-8")], d);
    let mut prev = d.join("sphere.ply");
    for ext in ["obj", "off", "stl", "ply"] {
        let next = d.join(format!("sphere_c.{ext}"));
        report(&["convert", prev.to_str().expect("utf-8"), next.to_str().expect("utf-8")], d);
        let r = report(&["mesh-info", next.to_str().expect("utf-8")], d);
        assert_eq!((r["vertices"].as_u64(), r["faces"].as_u64()), (Some(642), Some(1280)), "{ext}");
        assert_eq!(r["genus"], 0, "{ext}");
        prev = next;
    }
}

#[test]
fn same_output_for_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("temp dir");
    let a = report(&["--threads", "1", "demo"], dir.path());
    let b = report(&["--threads", "2", "demo"], dir.path());
    assert_eq!(a, b);
}

/// Rows of the MANIFEST's mesh table: (path, faces, genus).
fn manifest_meshes(dir: &Path) -> Vec<(String, u64, Option<i64>)> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.md")).expect("MANIFEST.md");
    let mut rows = Vec::new();
    let mut in_meshes = false;
    for line in text.lines() {
        if line.starts_with("## ") {
            in_meshes = line.starts_with("## meshes/");
            continue;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if !in_meshes || cells.len() < 4 || !cells[1].ends_with(".off") {
            continue;
        }
        let faces = cells[2].split_whitespace().next().and_then(|n| n.parse().ok());
        if let Some(faces) = faces {
            rows.push((format!("meshes/{}", cells[1]), faces, cells[3].parse().ok()));
        }
    }
    rows
}

#[test]
fn shared_meshes_report_manifest_counts_and_genus() {
    let Some(fx) = fixtures() else { return };
    let rows = manifest_meshes(&fx);
    assert!(rows.len() >= 16, "MANIFEST lists the meshes ({} found)", rows.len());
    let dir = tempfile::tempdir().expect("temp dir");
    for (rel, faces, genus) in rows {
        let r = report(&["mesh-info", fx.join(&rel).to_str().expect("utf-8")], dir.path());
        assert_eq!(r["faces"].as_u64(), Some(faces), "{rel} faces");
        assert_eq!(r["genus"].as_i64(), genus, "{rel} genus");
        assert_eq!(r["closed"], true, "{rel} closed");
        assert_eq!(r["manifold"], true, "{rel} manifold");
        assert_eq!(r["euler"].as_i64(), genus.map(|g| 2 - 2 * g), "{rel} χ");
    }
}

#[test]
fn bad_fixtures_exit_2_with_one_line() {
    let Some(fx) = fixtures() else { return };
    let mut n = 0;
    for e in std::fs::read_dir(fx.join("bad")).expect("bad/") {
        let p = e.expect("entry").path();
        let name = p.to_string_lossy().to_string();
        let cmd = if geometry::io::is_image_path(&p) || geometry::io::is_volume_path(&p) {
            "image-info"
        } else {
            "mesh-info"
        };
        assert_one_line_error(&run(&[cmd, &name]), 2, &name);
        n += 1;
    }
    assert!(n >= 17, "all bad fixtures visited ({n})");
}

#[test]
fn hard_fixtures_are_read_and_reported_truthfully() {
    let Some(fx) = fixtures() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let info = |f: &str| report(&["mesh-info", fx.join("hard").join(f).to_str().expect("utf-8")], dir.path());
    let r = info("bowtie_vertex.off");
    assert_eq!(
        (r["manifold"].as_bool(), r["nonmanifold_vertices"].as_u64(), r["closed"].as_bool()),
        (Some(false), Some(1), Some(true))
    );
    assert!(r["genus"].is_null());
    let r = info("nonmanifold_edge.obj");
    assert_eq!((r["manifold"].as_bool(), r["nonmanifold_edges"].as_u64()), (Some(false), Some(1)));
    let r = info("degenerate_triangles.obj");
    assert_eq!(r["degenerate_faces"], 1);
    let r = info("inconsistent_orientation.obj");
    assert_eq!(
        (r["oriented"].as_bool(), r["orientable"].as_bool(), r["closed"].as_bool()),
        (Some(false), Some(true), Some(true))
    );
    let r = info("open_single_triangle.obj");
    assert_eq!(
        (r["closed"].as_bool(), r["boundary_loops"].as_u64(), r["genus"].as_i64()),
        (Some(false), Some(1), Some(0))
    );
    let r = info("cheese_genus133.off");
    assert_eq!((r["genus"].as_i64(), r["closed"].as_bool()), (Some(133), Some(true)));
    for f in ["dragon_nonmanifold.ply", "bunny_open_nonmanifold.ply"] {
        let r = info(f);
        assert_eq!(r["manifold"], false, "{f}");
        assert!(r["genus"].is_null(), "{f}");
    }
    let r = info("bunny_open_nonmanifold.ply");
    assert_eq!(r["closed"], false);
}

fn write_labels_png(path: &Path, dims: [usize; 2], labels: &[u16]) {
    let img = geometry::Grid2 { dims, spacing: [1.0; 2], origin: [0.0; 2], data: labels.to_vec() };
    geometry::io::image::write_png_gray16(path, &img).expect("write label png");
}

#[test]
fn eval_superpixels_reports_hand_computed_metrics_and_rejects_other_sizes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let s = |p: &Path| p.to_str().expect("utf-8").to_string();
    // the metrics module's 4×4 case: truth halves; superpixels two squares, a 3×2 block
    // straddling the truth boundary and a 1×2 column
    let (labels, truth, flipped, small) = (d.join("sp.png"), d.join("gt0.png"), d.join("gt1.png"), d.join("gt3x3.png"));
    write_labels_png(&labels, [4, 4], &[0, 0, 1, 1, 0, 0, 1, 1, 2, 2, 2, 3, 2, 2, 2, 3]);
    write_labels_png(&truth, [4, 4], &[7, 7, 9, 9, 7, 7, 9, 9, 7, 7, 9, 9, 7, 7, 9, 9]);
    write_labels_png(&flipped, [4, 4], &[9, 9, 7, 7, 9, 9, 7, 7, 9, 9, 7, 7, 9, 9, 7, 7]);
    write_labels_png(&small, [3, 3], &[0; 9]);
    let r = report(&["eval-superpixels", &s(&labels), "--truth", &s(&truth), &s(&flipped), "--tolerance", "0"], d);
    let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
    assert!((f("ue") - 6.0 / 16.0).abs() < 1e-12, "{r}");
    assert!((f("ue_np") - 4.0 / 16.0).abs() < 1e-12, "{r}");
    assert!((f("asa") - 14.0 / 16.0).abs() < 1e-12, "{r}");
    assert!((f("br") - 0.5).abs() < 1e-12, "{r}");
    assert!(f("co") > 0.0 && f("co") <= std::f64::consts::FRAC_PI_4, "{r}");
    assert_eq!((r["superpixels"].as_u64(), r["truths"].as_u64(), r["tolerance"].as_u64()), (Some(4), Some(2), Some(0)));
    let per = r["per_truth"].as_array().expect("per_truth");
    assert_eq!(per.len(), 2);
    assert_eq!(per[0]["ue"], r["ue"]);
    assert_eq!(per[1]["truth"].as_str(), Some(s(&flipped).as_str()));
    // a truth of another size: exit 2, one line naming it
    let out = run(&["eval-superpixels", &s(&labels), "--truth", &s(&truth), &s(&small)]);
    assert_one_line_error(&out, 2, "truth of another size");
    assert!(String::from_utf8_lossy(&out.stderr).contains("gt3x3.png"));
    assert_eq!(run(&["eval-superpixels", &s(&labels)]).status.code(), Some(2), "--truth is required");
}

#[test]
fn eval_superpixels_of_a_bsds_truth_against_itself_is_perfect() {
    let Some(fx) = fixtures() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let bsds = fx.join("images/bsds");
    let gt: Vec<String> =
        (0..5).map(|k| bsds.join(format!("14037-gt{k}.png")).to_str().expect("utf-8").to_string()).collect();
    let r = report(&["eval-superpixels", &gt[0], "--truth", &gt[0]], dir.path());
    assert_eq!(
        (r["ue"].as_f64(), r["ue_np"].as_f64(), r["asa"].as_f64(), r["br"].as_f64()),
        (Some(0.0), Some(0.0), Some(1.0), Some(1.0))
    );
    // against all five: the other annotators disagree a little
    let mut args = vec!["eval-superpixels", gt[0].as_str(), "--truth"];
    args.extend(gt.iter().map(String::as_str));
    let r = report(&args, dir.path());
    assert_eq!(r["truths"], 5);
    let asa = r["asa"].as_f64().expect("asa");
    assert!(asa > 0.5 && asa < 1.0, "{r}");
}

/// `eigen` on a generated sphere: certified modes with small residuals, a PLY whose
/// `mode_k` properties read back with one value per vertex and a constant first mode, the JSON
/// form, and one-line refusals of bad input (no partial output).
#[test]
fn eigen_writes_modes_and_refuses_bad_input() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sphere = dir.path().join("s.off");
    geometry::io::write_mesh(&sphere, &geometry::generate::icosphere(3)).expect("write");
    let s = sphere.to_str().expect("utf-8");
    let ply = dir.path().join("m.ply");
    let r = report(&["eigen", s, "--modes", "4", "--output", ply.to_str().expect("utf-8")], dir.path());
    assert_eq!((r["dofs"].as_u64(), r["certified"].as_bool()), (Some(642), Some(true)));
    let values: Vec<f64> = r["eigenvalues"].as_array().expect("array").iter().filter_map(|v| v.as_f64()).collect();
    assert!(values[0].abs() < 1e-9 && (values[1] - 2.0).abs() < 1e-3 && (values[3] - 2.0).abs() < 1e-3, "{values:?}");
    assert!(r["max_residual"].as_f64().expect("residual") < 1e-8);
    let (_, _, props) = geometry::io::ply::read_with_scalars(&std::fs::read(&ply).expect("ply")).expect("parse");
    assert_eq!(props.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["mode_1", "mode_2", "mode_3", "mode_4"]);
    let c = &props[0].1;
    assert!(c.len() == 642 && c.iter().all(|x| (x - c[0]).abs() < 1e-9), "the first mode is constant");
    let json = dir.path().join("m.json");
    report(&["eigen", s, "--operator", "cotan", "--modes", "3", "--output", json.to_str().expect("utf-8")], dir.path());
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
    assert_eq!(m["modes"].as_array().map(|a| a.len()), Some(3));
    let bad = dir.path().join("bad.ply");
    let b = bad.to_str().expect("utf-8");
    let mut open = geometry::generate::icosphere(1);
    open.triangles.pop();
    let open_path = dir.path().join("open.off");
    geometry::io::write_mesh(&open_path, &open).expect("write");
    let mut lonely = geometry::generate::icosphere(1);
    lonely.positions.push([3.0; 3]);
    let lonely_path = dir.path().join("lonely.off");
    geometry::io::write_mesh(&lonely_path, &lonely).expect("write");
    for (args, what) in [
        (vec!["eigen", open_path.to_str().expect("utf-8"), "--output", b], "open"),
        (vec!["eigen", lonely_path.to_str().expect("utf-8"), "--output", b], "isolated vertex"),
        (vec!["eigen", s, "--modes", "642", "--output", b], "modes ≥ unknowns"),
        (vec!["eigen", s, "--output", dir.path().join("m.txt").to_str().expect("utf-8")], "output format"),
    ] {
        assert_one_line_error(&run(&args), 2, what);
        assert!(!bad.exists(), "{what}: no partial output");
    }
}

/// `segment-mesh` of a generated torus in its first SLO modes: the requested clusters, a PLY
/// with per-face colours and per-vertex `cluster`, feature lines as OBJ polylines, the same
/// result on one and two threads, and refusals of a bad mode list.
#[test]
fn segment_mesh_writes_segments_and_feature_lines() {
    let dir = tempfile::tempdir().expect("temp dir");
    let torus = dir.path().join("t.off");
    geometry::io::write_mesh(&torus, &geometry::generate::torus(2.0, 0.7, 32, 16)).expect("write");
    let t = torus.to_str().expect("utf-8");
    let (seg, lines) = (dir.path().join("seg.ply"), dir.path().join("lines.obj"));
    let args = [
        "segment-mesh",
        t,
        "--modes",
        "1-2",
        "--clusters",
        "4",
        "--operator",
        "lbo",
        "--output",
        seg.to_str().expect("utf-8"),
        "--features",
        lines.to_str().expect("utf-8"),
    ];
    let r = report(&args, dir.path());
    assert_eq!(r["cluster_sizes"].as_array().map(|a| a.len()), Some(4));
    assert!(r["feature_edges"].as_u64().expect("edges") > 0 && r["converged"].as_bool() == Some(true));
    let (_, colours, props) = geometry::io::ply::read_with_scalars(&std::fs::read(&seg).expect("ply")).expect("parse");
    assert!(matches!(colours, geometry::io::Colours::PerFace(_)));
    assert_eq!(props[0].0, "cluster");
    let obj = std::fs::read_to_string(&lines).expect("obj");
    assert!(obj.lines().any(|l| l.starts_with("l ")));
    let again = dir.path().join("again");
    std::fs::create_dir_all(&again).expect("dir");
    let mut two = args.to_vec();
    two.extend(["--threads", "1"]);
    let r1 = report(&two, &again);
    assert_eq!(r["energy"], r1["energy"]);
    assert_eq!(r["cluster_sizes"], r1["cluster_sizes"]);
    let out = run(&["segment-mesh", t, "--modes", "0-2", "--output", seg.to_str().expect("utf-8")]);
    assert_one_line_error(&out, 2, "mode 0");
}

/// `smooth --noise` on a generated cube: every flow writes a mesh with the input's triangles and
/// reports the metrics against the clean cube; the GHO flow keeps the volume and lowers the
/// normal error; an open surface (GHO), a non-positive --dt and a bad output format are
/// refused in one line, with no partial output.
#[test]
fn smooth_reports_metrics_and_refuses_bad_input() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cube = dir.path().join("cube.off");
    geometry::io::write_mesh(&cube, &geometry::generate::box_mesh([2.0, 2.0, 2.0], 16)).expect("write");
    let c = cube.to_str().expect("utf-8");
    let out = dir.path().join("s.obj");
    let o = out.to_str().expect("utf-8");
    for flow in ["gho-aniso", "gho-iso", "laplacian", "mcf", "taubin", "bilateral"] {
        let mut args = vec!["smooth", c, "--flow", flow, "--noise", "0.2", "-o", o];
        if flow.starts_with("gho") {
            args.extend(["--steps", "10", "--threshold", "1"]);
        }
        let r = report(&args, dir.path());
        for key in
            ["volume_change_rel", "mean_dist_rel", "max_dist_rel", "normal_error_deg", "min_angle_deg", "seconds"]
        {
            assert!(r[key].is_number(), "{flow}: {key} in {r}");
        }
        let before = r["input"]["normal_error_deg"].as_f64().expect("input error");
        assert!(r["normal_error_deg"].as_f64().expect("error") < before, "{flow}: {r}");
        if flow.starts_with("gho") {
            assert!(r["volume_change_rel"].as_f64().expect("volume").abs() < 1e-6, "{r}");
            assert!(r["gho"]["steps"].as_u64().expect("steps") >= 10, "{r}");
        }
        let m = geometry::io::read_mesh(&out).expect("read");
        assert_eq!(m.num_faces(), 16 * 16 * 12);
    }
    let mut open = geometry::generate::icosphere(2);
    open.triangles.pop();
    let open_path = dir.path().join("open.off");
    geometry::io::write_mesh(&open_path, &open).expect("write");
    let bad = dir.path().join("bad.obj");
    let b = bad.to_str().expect("utf-8");
    for (args, what) in [
        (vec!["smooth", open_path.to_str().expect("utf-8"), "-o", b], "open surface"),
        (vec!["smooth", c, "--dt", "0", "-o", b], "dt 0"),
        (vec!["smooth", c, "--dt=-1", "-o", b], "dt < 0"),
        (vec!["smooth", c, "-o", dir.path().join("s.txt").to_str().expect("utf-8")], "output format"),
    ] {
        assert_one_line_error(&run(&args), 2, what);
        assert!(!bad.exists(), "{what}: no partial output");
    }
}
