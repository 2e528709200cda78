//! Volume, volume-mesh and raster-image formats: round trips of every scalar type through
//! every volume format, VTK/MEDIT round trips of mixed meshes, and the shared fixtures
//! (real CGAL / MNI / BSDS data and the malformed files of `bad/`).

use std::path::PathBuf;

use geometry::io::{self, Raster, ScalarType, Volume};
use geometry::{CellMesh, GeometryError, Grid2, Grid3};

const ALL_TYPES: [ScalarType; 8] = [
    ScalarType::U8,
    ScalarType::I8,
    ScalarType::U16,
    ScalarType::I16,
    ScalarType::U32,
    ScalarType::I32,
    ScalarType::F32,
    ScalarType::F64,
];

/// The shared fixtures, or `None` (skip) when absent; a failure under `CI=true`.
fn fixtures() -> Option<PathBuf> {
    let dir = std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/fixtures")));
    if dir.is_dir() {
        Some(dir)
    } else if std::env::var("CI").as_deref() == Ok("true") {
        panic!("fixtures not found at {} (CI=true)", dir.display());
    } else {
        eprintln!("skipped: fixtures not found");
        None
    }
}

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!("cvtmesh-io-volume-{name}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }
    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Values spanning each type's range, exactly representable in it.
fn sample_volume(scalar: ScalarType) -> Volume {
    let dims = [5, 4, 3];
    let n = 60;
    let data: Vec<f64> = (0..n)
        .map(|i| {
            let i = i as f64;
            match scalar {
                ScalarType::U8 => (i * 4.3).floor().min(255.0),
                ScalarType::I8 => (i * 4.3 - 128.0).floor().min(127.0),
                ScalarType::U16 => (i * 1111.0).min(65535.0),
                ScalarType::I16 => (i * 1111.0 - 32768.0).min(32767.0),
                ScalarType::U32 => i * 71_582_788.0,
                ScalarType::I32 => i * 71_582_788.0 - 2_147_483_648.0,
                ScalarType::F32 => ((i - 30.0) * 0.37) as f32 as f64,
                ScalarType::F64 => (i - 30.0) / 7.0,
            }
        })
        .collect();
    let mut grid = Grid3::from_vec(dims, data).expect("grid");
    // f32-exact, since NIfTI stores spacing and origin as f32.
    grid.spacing = [0.5, 1.25, 2.75];
    grid.origin = [-10.5, 3.25, 100.0];
    Volume { grid, scalar }
}

#[test]
fn volume_round_trips_every_type_and_format() {
    let tmp = TempDir::new("roundtrip");
    for ext in ["nii", "nii.gz", "mha", "mhd", "inr", "inr.gz"] {
        for scalar in ALL_TYPES {
            let v = sample_volume(scalar);
            let path = tmp.path(&format!("v_{scalar:?}.{ext}"));
            io::write_volume(&path, &v).unwrap_or_else(|e| panic!("write {ext} {scalar:?}: {e}"));
            let r = io::read_volume(&path).unwrap_or_else(|e| panic!("read {ext} {scalar:?}: {e}"));
            assert_eq!(r.grid.dims, v.grid.dims, "{ext} {scalar:?}");
            assert_eq!(r.grid.spacing, v.grid.spacing, "{ext} {scalar:?}");
            assert_eq!(r.grid.origin, v.grid.origin, "{ext} {scalar:?}");
            assert_eq!(r.scalar, scalar, "{ext} {scalar:?}");
            assert_eq!(r.grid.data, v.grid.data, "{ext} {scalar:?}");
        }
    }
    // gz outputs are really compressed, .mhd has its .raw sibling.
    let gz = std::fs::read(tmp.path("v_U8.nii.gz")).expect("read back");
    assert_eq!(&gz[..2], &[0x1f, 0x8b]);
    assert!(tmp.path("v_U8.raw").is_file());
    assert!(std::fs::read_to_string(tmp.path("v_U8.mhd")).expect("mhd").contains("ElementDataFile = v_U8.raw"));
}

#[test]
fn mhd_missing_raw_is_an_io_error() {
    let tmp = TempDir::new("mhd-missing");
    let path = tmp.path("a.mhd");
    io::write_volume(&path, &sample_volume(ScalarType::U8)).expect("write");
    std::fs::remove_file(tmp.path("a.raw")).expect("rm raw");
    match io::read_volume(&path) {
        Err(GeometryError::Io { path, .. }) => assert!(path.ends_with("a.raw")),
        other => panic!("expected an I/O error naming a.raw, got {other:?}"),
    }
}

fn sample_cell_mesh() -> CellMesh {
    let mut positions = Vec::new();
    for z in 0..2 {
        for y in 0..2 {
            for x in 0..2 {
                positions.push([x as f64, y as f64 + 0.1, z as f64 / 3.0]);
            }
        }
    }
    positions.push([0.5, 0.5, -1.0 / 7.0]);
    // Cube corners: index = x + 2y + 4z.
    CellMesh {
        positions,
        triangles: vec![[0, 1, 3], [0, 3, 2]],
        triangle_labels: vec![1, -2],
        quads: vec![[4, 5, 7, 6]],
        quad_labels: vec![3],
        tets: vec![[0, 1, 2, 8], [1, 3, 2, 8]],
        tet_labels: vec![7, 8],
        hexes: vec![[0, 1, 3, 2, 4, 5, 7, 6]],
        hex_labels: vec![42],
    }
}

#[test]
fn cell_mesh_round_trips() {
    let mesh = sample_cell_mesh();
    assert!(mesh.hex_mesh().validate().is_ok(), "sample hex is valid");
    let tmp = TempDir::new("cells");
    for ext in ["vtk", "mesh"] {
        let path = tmp.path(&format!("m.{ext}"));
        io::write_cell_mesh(&path, &mesh).expect("write");
        let r = io::read_cell_mesh(&path).expect("read");
        assert_eq!(r, mesh, "{ext}");
    }
    let mut bin = Vec::new();
    io::vtk::write_binary(&mut bin, &mesh).expect("binary");
    assert_eq!(io::vtk::read(&bin).expect("read binary"), mesh);
    // Every truncation of the binary file is an error, never a panic.
    for cut in (0..bin.len()).step_by(7) {
        let _ = io::vtk::read(&bin[..cut]);
    }
}

#[test]
fn vtk_without_labels_reads_zero_and_skips_point_data() {
    let s =
        b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n\
CELLS 2 7\n4 0 1 2 3\n1 0\nCELL_TYPES 2\n10\n1\nPOINT_DATA 4\nSCALARS t float\nLOOKUP_TABLE default\n0.5 1 2 3\n\
VECTORS v double\n0 0 0 0 0 0 0 0 0 0 0 0\nCELL_DATA 2\nSCALARS q double 1\nLOOKUP_TABLE default\n1.5 2\n\
SCALARS material unsigned_char 1\nLOOKUP_TABLE default\n3 4\n";
    let m = io::vtk::read(s).expect("read");
    assert_eq!(m.tets, vec![[0, 1, 2, 3]]);
    // The first *integer* cell array is the label field; the vertex cell is skipped.
    assert_eq!(m.tet_labels, vec![3]);
    let s2 = b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n5\n";
    assert_eq!(io::vtk::read(s2).expect("read").triangle_labels, vec![0]);
}

#[test]
fn sphere_tet_mesh_fixture() {
    let Some(fx) = fixtures() else { return };
    let mesh = io::read_cell_mesh(&fx.join("meshes/tet/sphere_tet.mesh")).expect("read sphere_tet.mesh");
    assert_eq!(mesh.positions.len(), 757);
    assert_eq!(mesh.tets.len(), 3586);
    assert!(!mesh.triangles.is_empty());
    mesh.tet_mesh().validate().expect("every tetrahedron has positive volume");
    // And it survives a VTK round trip.
    let mut b = Vec::new();
    io::vtk::write(&mut b, &mesh).expect("vtk");
    assert_eq!(io::vtk::read(&b).expect("read"), mesh);
}

fn assert_same_voxels(a: &Volume, b: &Volume, what: &str) {
    assert_eq!(a.grid.dims, b.grid.dims, "{what}");
    for i in 0..3 {
        assert!(
            (a.grid.spacing[i] - b.grid.spacing[i]).abs() < 1e-5,
            "{what}: spacing {:?} vs {:?}",
            a.grid.spacing,
            b.grid.spacing
        );
    }
    assert!(a.grid.data == b.grid.data, "{what}: voxels differ");
}

#[test]
fn volume_fixtures() {
    let Some(fx) = fixtures() else { return };
    let dir = fx.join("volumes");
    let mut read = std::collections::BTreeMap::new();
    for entry in std::fs::read_dir(&dir).expect("volumes dir") {
        let path = entry.expect("entry").path();
        let v = io::read_volume(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(!v.grid.is_empty());
        read.insert(path.file_name().expect("name").to_string_lossy().into_owned(), v);
    }
    let liver = &read["liver.nii.gz"];
    assert_eq!(liver.grid.dims, [438, 353, 165]);
    for (s, e) in liver.grid.spacing.iter().zip([0.617, 0.617, 1.333]) {
        assert!((s - e).abs() < 1e-3, "liver spacing {:?}", liver.grid.spacing);
    }
    assert_same_voxels(&read["liver.inr.gz"], liver, "liver inr vs nii");
    assert_same_voxels(&read["sphere_3labels.inr"], &read["sphere_3labels.nii.gz"], "sphere inr vs nii");
    assert_eq!(read["sphere_3labels.inr"].grid.dims, [10, 10, 10]);
    assert_eq!(read["mni_phantom_truth_half.nii.gz"].grid.dims, [99, 117, 95]);
}

#[test]
fn mri_fixtures() {
    let Some(fx) = fixtures() else { return };
    let mut n = 0;
    for entry in std::fs::read_dir(fx.join("mri")).expect("mri dir") {
        let path = entry.expect("entry").path();
        if !path.to_string_lossy().ends_with(".nii.gz") {
            continue;
        }
        let v = io::read_volume(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(v.grid.dims, [197, 233, 189], "{}", path.display());
        if path.ends_with("mni_phantom_truth.nii.gz") {
            assert!(
                v.grid.data.iter().all(|&x| x == 0.0 || x == 1.0 || x == 2.0 || x == 3.0),
                "truth labels ⊂ {{0,1,2,3}}"
            );
            // sform_code 2 with an identity rotation: the origin is the srow translation.
            assert_eq!(v.grid.origin, [-98.0, -134.0, -72.0]);
            assert_eq!(v.scalar, ScalarType::U8);
        }
        n += 1;
    }
    assert!(n >= 6, "expected the six MRI volumes, read {n}");
}

#[test]
fn bad_fixtures_are_errors() {
    let Some(fx) = fixtures() else { return };
    let bad = fx.join("bad");
    for name in ["nifti_bad_magic.nii", "nifti_truncated.nii.gz", "mha_bad_header.mha"] {
        match io::read_volume(&bad.join(name)) {
            Err(GeometryError::Parse { .. }) => {}
            other => panic!("{name}: expected a parse error, got {other:?}"),
        }
    }
    match io::read_volume(&bad.join("mha_bad_header.mha")) {
        Err(GeometryError::Parse { location: geometry::Location::Line(3), .. }) => {}
        other => panic!("mha_bad_header.mha: expected an error at line 3, got {other:?}"),
    }
    for name in ["empty.png", "png_truncated.png"] {
        match io::read_image(&bad.join(name)) {
            Err(GeometryError::Parse { .. }) => {}
            other => panic!("{name}: expected a parse error, got {other:?}"),
        }
    }
}

fn is_integral(r: &Raster) -> bool {
    r.channels.iter().all(|c| c.data.iter().all(|v| v.fract() == 0.0))
}

#[test]
fn image_fixtures() {
    let Some(fx) = fixtures() else { return };
    let gt = io::read_image(&fx.join("images/bsds/14037-gt0.png")).expect("label png");
    assert_eq!(gt.channels.len(), 1);
    assert_eq!(gt.bit_depth, 16);
    assert!(is_integral(&gt));
    assert!(gt.channels[0].data.iter().any(|&v| v > 1.0), "several labels");
    let jpg = io::read_image(&fx.join("images/bsds/14037.jpg")).expect("jpeg");
    assert_eq!(jpg.channels.len(), 3);
    assert_eq!(jpg.bit_depth, 8);
    let [w, h] = jpg.channels[0].dims;
    assert_eq!((w.max(h), w.min(h)), (481, 321));
    let cam = io::read_image(&fx.join("images/plain/camera.png")).expect("camera");
    assert_eq!((cam.channels.len(), cam.bit_depth), (1, 8));
    assert!(cam.channels[0].data.iter().all(|&v| (0.0..=255.0).contains(&v)));
}

#[test]
fn png_writers_round_trip() {
    let tmp = TempDir::new("png");
    let g16 = Grid2::from_vec([7, 3], (0..21u16).map(|i| i * 3000 + 7).collect()).expect("grid");
    let p = tmp.path("g16.png");
    io::image::write_png_gray16(&p, &g16).expect("write16");
    let r = io::read_image(&p).expect("read16");
    assert_eq!((r.channels.len(), r.bit_depth), (1, 16));
    assert_eq!(r.channels[0].dims, [7, 3]);
    assert_eq!(r.channels[0].data, g16.data.iter().map(|&v| v as f64).collect::<Vec<_>>());

    let g8 = Grid2::from_vec([4, 2], vec![0u8, 1, 2, 3, 250, 251, 254, 255]).expect("grid");
    let p = tmp.path("g8.png");
    io::image::write_png_gray8(&p, &g8).expect("write8");
    let r = io::read_image(&p).expect("read8");
    assert_eq!((r.channels.len(), r.bit_depth), (1, 8));
    assert_eq!(r.channels[0].data, g8.data.iter().map(|&v| v as f64).collect::<Vec<_>>());

    let rgb = Grid2::from_vec([2, 2], vec![[255u8, 0, 0], [0, 255, 0], [0, 0, 255], [1, 2, 3]]).expect("grid");
    let p = tmp.path("rgb.png");
    io::image::write_png_rgb8(&p, &rgb).expect("write rgb");
    let r = io::read_image(&p).expect("read rgb");
    assert_eq!((r.channels.len(), r.bit_depth), (3, 8));
    for c in 0..3 {
        assert_eq!(r.channels[c].data, rgb.data.iter().map(|p| p[c] as f64).collect::<Vec<_>>());
    }
    assert!(io::image::read(&[]).is_err());
    assert!(matches!(io::image::read(b"not an image at all"), Err(GeometryError::Parse { .. })));
}

#[test]
fn written_nifti_header_fields() {
    // Fields other tools rely on (nibabel/ITK): sizeof_hdr, vox_offset, magic, qform/sform codes.
    let mut b = Vec::new();
    io::nifti::write(&mut b, &sample_volume(ScalarType::I16), false).expect("write");
    assert_eq!(i32::from_le_bytes([b[0], b[1], b[2], b[3]]), 348);
    assert_eq!(f32::from_le_bytes([b[108], b[109], b[110], b[111]]), 352.0);
    assert_eq!(&b[344..348], b"n+1\0");
    assert_eq!(i16::from_le_bytes([b[252], b[253]]), 1);
    assert_eq!(i16::from_le_bytes([b[254], b[255]]), 1);
    assert_eq!(b.len(), 352 + 60 * 2);
}

#[test]
fn reads_meshio_vtk51_ascii() {
    // Written by meshio 5.3.5 (`meshio.write(..., binary=False)`): the 5.1 OFFSETS /
    // CONNECTIVITY layout and labels in a FIELD array of CELL_DATA. (Its binary 5.1 and 4.2
    // outputs were checked to read identically while developing.)
    let s = "# vtk DataFile Version 5.1\nwritten by meshio v5.3.5\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 9 double\n\
0.0 0.0 0.0 1.0 0.0 0.0 0.0 1.0 0.0 1.0 1.0 0.0 0.0 0.0 1.0 1.0 0.0 1.0 0.0 1.0 1.0 1.0 1.0 1.0 0.5 0.5 -1.0\n\
CELLS 4 15\nOFFSETS vtktypeint64\n0\n3\n7\n15\nCONNECTIVITY vtktypeint64\n0\n1\n3\n0\n2\n1\n8\n0\n1\n3\n2\n4\n5\n7\n6\n\
CELL_TYPES 3\n5\n10\n12\nPOINT_DATA 9\nFIELD FieldData 1\nmedit:ref 1 9 vtktypeint64\n0 0 0 0 0 0 0 0 0\n\
CELL_DATA 3\nFIELD FieldData 1\nmedit:ref 1 3 vtktypeint64\n1 7 42\n";
    let m = io::vtk::read(s.as_bytes()).expect("read");
    assert_eq!(m.triangles, vec![[0, 1, 3]]);
    assert_eq!(m.tets, vec![[0, 2, 1, 8]]);
    assert_eq!(m.hexes, vec![[0, 1, 3, 2, 4, 5, 7, 6]]);
    assert_eq!((m.triangle_labels[0], m.tet_labels[0], m.hex_labels[0]), (1, 7, 42));
    assert!(m.hex_mesh().validate().is_ok());
}
