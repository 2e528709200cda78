//! File formats, chosen by extension.
//!
//! | kind | read | write |
//! |---|---|---|
//! | triangle surfaces | `.obj` (obj-rs), `.off`, `.ply` (ASCII, binary LE/BE), `.stl` (ASCII, binary) | the same; `.obj`/`.ply`/`.off` with per-vertex or per-face colours |
//! | volume meshes | `.vtk` (legacy ASCII/binary), `.mesh` (MEDIT) | `.vtk`, `.mesh` |
//! | images | `.png`, `.jpg`/`.jpeg`, `.tif`/`.tiff` (image crate) | `.png` (8/16-bit grey, RGB) |
//! | volumes | `.nii`, `.nii.gz` (NIfTI-1), `.mha`/`.mhd` (MetaImage), `.inr`, `.inr.gz` (INRIMAGE-4) | the same |
//!
//! Every parser works on bytes in memory and returns [`GeometryError::Parse`] with the line
//! (text) or byte offset (binary) of the problem. Every writer goes through
//! [`atomic::write_atomic`]: the output appears complete or not at all.

pub mod atomic;
pub mod image;
pub mod inr;
pub mod medit;
pub mod metaimage;
pub mod nifti;
pub mod obj;
pub mod off;
pub mod ply;
pub mod raw;
pub mod stl;
pub mod text;
pub mod vtk;

use std::path::Path;

use crate::cells::CellMesh;
use crate::error::{GeometryError, Result};
use crate::grid::Grid3;
use crate::trimesh::TriMesh;

/// Optional colours for a surface written for viewing (segmentations).
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Colours {
    /// No colours.
    #[default]
    None,
    /// One RGB colour per vertex, `#V`.
    PerVertex(Vec<[u8; 3]>),
    /// One RGB colour per triangle, `#F`.
    PerFace(Vec<[u8; 3]>),
}

/// Scalar storage type of a volume file, kept so that a volume is written back as it came.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScalarType {
    /// unsigned 8-bit
    U8,
    /// signed 8-bit
    I8,
    /// unsigned 16-bit
    U16,
    /// signed 16-bit
    I16,
    /// unsigned 32-bit
    U32,
    /// signed 32-bit
    I32,
    /// 32-bit float
    F32,
    /// 64-bit float
    F64,
}

impl ScalarType {
    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            ScalarType::U8 | ScalarType::I8 => 1,
            ScalarType::U16 | ScalarType::I16 => 2,
            ScalarType::U32 | ScalarType::I32 | ScalarType::F32 => 4,
            ScalarType::F64 => 8,
        }
    }
}

/// A scalar volume read from a file: values as f64 on the grid (spacing and origin kept) and
/// the type they were stored as.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume {
    /// The voxels, x fastest.
    pub grid: Grid3<f64>,
    /// Storage type in the file.
    pub scalar: ScalarType,
}

/// A raster image: one grid per channel (1 = grey, 3 = RGB; alpha is dropped), values in the
/// file's range (0–255 for 8-bit, 0–65535 for 16-bit).
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// One grid per channel, all the same size.
    pub channels: Vec<crate::grid::Grid2<f64>>,
    /// Bits per channel value in the file (8 or 16; 32 for float TIFF).
    pub bit_depth: u8,
}

/// Lower-case extension, with `.gz` folded in (`"nii.gz"`, `"inr.gz"`).
pub fn extension(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().to_lowercase()).unwrap_or_default();
    for double in ["nii.gz", "inr.gz"] {
        if name.ends_with(&format!(".{double}")) {
            return double.to_string();
        }
    }
    path.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default()
}

/// Reads a whole file, naming it in the error.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| GeometryError::Io { path: path.to_path_buf(), source })
}

/// Reads a triangle surface (`.obj`, `.off`, `.ply`, `.stl`). The mesh is not validated
/// beyond index ranges and finite coordinates, so hard topology is still readable.
pub fn read_mesh(path: &Path) -> Result<TriMesh> {
    let bytes = read_bytes(path)?;
    let mesh = match extension(path).as_str() {
        "obj" => obj::read(&bytes)?,
        "off" => off::read(&bytes)?,
        "ply" => ply::read(&bytes)?,
        "stl" => stl::read(&bytes)?,
        other => {
            return Err(GeometryError::Unsupported(format!(
                "surface mesh extension '.{other}' (use .obj, .off, .ply, .stl)"
            )));
        }
    };
    mesh.check_indices()?;
    Ok(mesh)
}

/// Writes a triangle surface by extension, without colours.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    write_mesh_coloured(path, mesh, &Colours::None)
}

/// Writes a triangle surface by extension with colours (`.obj` writes a sibling `.mtl` for
/// per-face colours; `.stl` cannot hold colours and refuses them).
pub fn write_mesh_coloured(path: &Path, mesh: &TriMesh, colours: &Colours) -> Result<()> {
    check_colours(mesh, colours)?;
    match extension(path).as_str() {
        "obj" => obj::write_file(path, mesh, colours),
        "off" => atomic::write_atomic(path, |w| off::write(w, mesh, colours)),
        "ply" => atomic::write_atomic(path, |w| ply::write(w, mesh, colours)),
        "stl" => {
            if *colours != Colours::None {
                return Err(GeometryError::Unsupported("STL cannot store colours; use .ply or .obj".into()));
            }
            atomic::write_atomic(path, |w| stl::write(w, mesh))
        }
        other => {
            Err(GeometryError::Unsupported(format!("surface mesh extension '.{other}' (use .obj, .off, .ply, .stl)")))
        }
    }
}

/// Writes a binary PLY with colours and extra per-vertex scalar properties (e.g. the modes of
/// an operator, `mode_1 … mode_k`), which viewers such as ParaView and MeshLab can show.
pub fn write_ply_with_scalars(
    path: &Path,
    mesh: &TriMesh,
    colours: &Colours,
    scalars: &[(String, Vec<f64>)],
) -> Result<()> {
    check_colours(mesh, colours)?;
    if extension(path) != "ply" {
        return Err(GeometryError::Unsupported(format!(
            "per-vertex scalars need a .ply file, not '{}'",
            path.display()
        )));
    }
    for (name, values) in scalars {
        if name.is_empty() || name.contains(char::is_whitespace) {
            return Err(GeometryError::Unsupported(format!("PLY property name '{name}'")));
        }
        if values.len() != mesh.num_vertices() {
            return Err(GeometryError::SizeMismatch {
                what: "vertex scalars",
                expected: mesh.num_vertices(),
                got: values.len(),
            });
        }
    }
    atomic::write_atomic(path, |w| ply::write_with_scalars(w, mesh, colours, scalars))
}

fn check_colours(mesh: &TriMesh, colours: &Colours) -> Result<()> {
    match colours {
        Colours::None => Ok(()),
        Colours::PerVertex(c) if c.len() != mesh.num_vertices() => {
            Err(GeometryError::SizeMismatch { what: "vertex colours", expected: mesh.num_vertices(), got: c.len() })
        }
        Colours::PerFace(c) if c.len() != mesh.num_faces() => {
            Err(GeometryError::SizeMismatch { what: "face colours", expected: mesh.num_faces(), got: c.len() })
        }
        _ => Ok(()),
    }
}

/// True when the extension names a volume-mesh format (`.vtk`, `.mesh`).
pub fn is_cell_mesh_path(path: &Path) -> bool {
    matches!(extension(path).as_str(), "vtk" | "mesh")
}

/// Reads a mesh of any element kind: `.vtk` and `.mesh` natively, surface formats as triangles.
pub fn read_cell_mesh(path: &Path) -> Result<CellMesh> {
    let mesh = match extension(path).as_str() {
        "vtk" => vtk::read(&read_bytes(path)?)?,
        "mesh" => medit::read(&read_bytes(path)?)?,
        _ => CellMesh::from(read_mesh(path)?),
    };
    mesh.validate_structure()?;
    Ok(mesh)
}

/// Writes a mesh of any element kind: `.vtk`, `.mesh`, or a surface format when it holds
/// only triangles.
pub fn write_cell_mesh(path: &Path, mesh: &CellMesh) -> Result<()> {
    match extension(path).as_str() {
        "vtk" => atomic::write_atomic(path, |w| vtk::write(w, mesh)),
        "mesh" => atomic::write_atomic(path, |w| medit::write(w, mesh)),
        _ => {
            if !(mesh.quads.is_empty() && mesh.tets.is_empty() && mesh.hexes.is_empty()) {
                return Err(GeometryError::Unsupported(format!(
                    "'{}' is a surface format; it cannot hold tetrahedra, hexahedra or quads (use .vtk or .mesh)",
                    path.display()
                )));
            }
            write_mesh(path, &mesh.tri_mesh())
        }
    }
}

/// Writes a cell mesh as legacy VTK (ASCII) with more integer arrays per cell (after the
/// labels) and per point; nothing is left at `path` on failure.
pub fn write_vtk_with_arrays(
    path: &Path,
    mesh: &CellMesh,
    cells: &[vtk::IntArray],
    points: &[vtk::IntArray],
) -> Result<()> {
    atomic::write_atomic(path, |w| vtk::write_with_arrays(w, mesh, cells, points))
}

/// True when the extension names a volume format.
pub fn is_volume_path(path: &Path) -> bool {
    matches!(extension(path).as_str(), "nii" | "nii.gz" | "mha" | "mhd" | "inr" | "inr.gz")
}

/// Reads a scalar volume (`.nii`, `.nii.gz`, `.mha`, `.mhd`, `.inr`, `.inr.gz`), keeping spacing.
pub fn read_volume(path: &Path) -> Result<Volume> {
    match extension(path).as_str() {
        "nii" | "nii.gz" => nifti::read(&read_bytes(path)?),
        "mha" | "mhd" => metaimage::read_file(path),
        "inr" | "inr.gz" => inr::read(&read_bytes(path)?),
        other => Err(GeometryError::Unsupported(format!(
            "volume extension '.{other}' (use .nii, .nii.gz, .mha, .mhd, .inr, .inr.gz)"
        ))),
    }
}

/// Writes a scalar volume by extension (`.nii.gz` and `.inr.gz` gzip-compressed).
pub fn write_volume(path: &Path, volume: &Volume) -> Result<()> {
    match extension(path).as_str() {
        "nii" => atomic::write_atomic(path, |w| nifti::write(w, volume, false)),
        "nii.gz" => atomic::write_atomic(path, |w| nifti::write(w, volume, true)),
        "mha" => atomic::write_atomic(path, |w| metaimage::write_mha(w, volume)),
        "mhd" => metaimage::write_mhd(path, volume),
        "inr" => atomic::write_atomic(path, |w| inr::write(w, volume, false)),
        "inr.gz" => atomic::write_atomic(path, |w| inr::write(w, volume, true)),
        other => Err(GeometryError::Unsupported(format!(
            "volume extension '.{other}' (use .nii, .nii.gz, .mha, .mhd, .inr, .inr.gz)"
        ))),
    }
}

/// True when the extension names a raster image format.
pub fn is_image_path(path: &Path) -> bool {
    matches!(extension(path).as_str(), "png" | "jpg" | "jpeg" | "tif" | "tiff")
}

/// Reads a 2D raster image (`.png`, `.jpg`, `.jpeg`, `.tif`, `.tiff`).
pub fn read_image(path: &Path) -> Result<Raster> {
    if !is_image_path(path) {
        return Err(GeometryError::Unsupported(format!(
            "image extension '.{}' (use .png, .jpg, .tif)",
            extension(path)
        )));
    }
    image::read(&read_bytes(path)?)
}
