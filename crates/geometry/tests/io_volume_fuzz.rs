//! Robustness of the volume, volume-mesh and image readers: random bytes, truncations and
//! byte mutations of valid files must give `Ok` or `Err`, never a panic (or an allocation
//! driven by a corrupt count).

use geometry::io::{self, ScalarType, Volume};
use geometry::{CellMesh, Grid2, Grid3};
use proptest::prelude::*;

fn volume(scalar: ScalarType) -> Volume {
    let mut grid = Grid3::from_vec([4, 3, 2], (0..24).map(|i| i as f64).collect()).expect("grid");
    grid.spacing = [0.5, 1.0, 2.0];
    grid.origin = [1.0, -2.0, 3.0];
    Volume { grid, scalar }
}

fn mesh() -> CellMesh {
    let positions = (0..9).map(|i| [(i % 2) as f64, ((i / 2) % 2) as f64, (i / 4) as f64 * 0.5]).collect();
    CellMesh {
        positions,
        triangles: vec![[0, 1, 2]],
        triangle_labels: vec![1],
        quads: vec![[0, 1, 3, 2]],
        quad_labels: vec![2],
        tets: vec![[0, 1, 2, 8]],
        tet_labels: vec![3],
        hexes: vec![[0, 1, 3, 2, 4, 5, 7, 6]],
        hex_labels: vec![4],
    }
}

fn bytes_of(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut b = Vec::new();
    f(&mut b).expect("write");
    b
}

/// Valid files of every format, the seeds for mutation (built once per test process).
fn seeds() -> &'static [(&'static str, Vec<u8>)] {
    static SEEDS: std::sync::OnceLock<Vec<(&'static str, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(make_seeds)
}

fn make_seeds() -> Vec<(&'static str, Vec<u8>)> {
    let v = volume(ScalarType::I16);
    let m = mesh();
    let png = {
        let dir = std::env::temp_dir().join(format!("cvtmesh-io-volume-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let p = dir.join("seed.png");
        let g = Grid2::from_vec([5, 4], (0..20u16).map(|i| i * 999).collect()).expect("grid");
        io::image::write_png_gray16(&p, &g).expect("png");
        let b = std::fs::read(&p).expect("read png");
        let _ = std::fs::remove_dir_all(&dir);
        b
    };
    vec![
        ("nii", bytes_of(|w| io::nifti::write(w, &v, false))),
        ("nii.gz", bytes_of(|w| io::nifti::write(w, &v, true))),
        ("inr", bytes_of(|w| io::inr::write(w, &v, false))),
        ("inr.gz", bytes_of(|w| io::inr::write(w, &v, true))),
        ("mha", bytes_of(|w| io::metaimage::write_mha(w, &v))),
        ("vtk", bytes_of(|w| io::vtk::write(w, &m))),
        ("vtkb", bytes_of(|w| io::vtk::write_binary(w, &m))),
        ("mesh", bytes_of(|w| io::medit::write(w, &m))),
        ("png", png),
    ]
}

/// Runs every reader on `b`; only panics matter.
fn all_readers(b: &[u8]) {
    let _ = io::nifti::read(b);
    let _ = io::inr::read(b);
    let _ = io::metaimage::parse_header(b);
    let _ = io::metaimage::read(b, None);
    let _ = io::vtk::read(b);
    let _ = io::medit::read(b);
    let _ = io::image::read(b);
}

#[test]
fn seeds_are_valid() {
    for (name, b) in seeds() {
        let ok = match *name {
            "nii" | "nii.gz" => io::nifti::read(b).is_ok(),
            "inr" | "inr.gz" => io::inr::read(b).is_ok(),
            "mha" => io::metaimage::read(b, None).is_ok(),
            "vtk" | "vtkb" => io::vtk::read(b).is_ok(),
            "mesh" => io::medit::read(b).is_ok(),
            _ => io::image::read(b).is_ok(),
        };
        assert!(ok, "seed {name} must parse");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(b in proptest::collection::vec(any::<u8>(), 0..2048)) {
        all_readers(&b);
    }

    #[test]
    fn truncations_never_panic(seed in 0usize..9, frac in 0.0f64..1.0) {
        let (_, b) = &seeds()[seed];
        let cut = ((b.len() as f64) * frac) as usize;
        all_readers(&b[..cut]);
    }

    #[test]
    fn mutations_never_panic(
        seed in 0usize..9,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        let (_, b) = &seeds()[seed];
        let mut b = b.clone();
        for (at, byte) in edits {
            let i = at.index(b.len());
            b[i] = byte;
        }
        if let Some(c) = cut {
            b.truncate(c.index(b.len() + 1));
        }
        all_readers(&b);
    }

    #[test]
    fn text_header_digit_mutations_never_panic(seed in 0usize..9, at in any::<prop::sample::Index>(), digits in "[0-9]{1,20}") {
        // Replace a stretch of the file with a long number: corrupt counts and dimensions.
        let (_, b) = &seeds()[seed];
        let i = at.index(b.len().min(400));
        let mut m = b[..i].to_vec();
        m.extend_from_slice(digits.as_bytes());
        m.extend_from_slice(&b[(i + digits.len()).min(b.len())..]);
        all_readers(&m);
    }
}
