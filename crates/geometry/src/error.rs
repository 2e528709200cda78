//! The one error type of the geometry crate.
//!
//! User-input problems (bad files, invalid meshes) and I/O failures are distinct variants so the
//! CLI can map them to exit code 2 versus 1. Every variant names the problem and where it is.

use std::path::PathBuf;

/// Where in a file a parse error sits: a 1-based line for text formats, a byte offset for
/// binary ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number.
    Line(usize),
    /// 0-based byte offset.
    Byte(u64),
    /// The file as a whole (e.g. empty, or a count that does not match).
    File,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::File => write!(f, "file"),
        }
    }
}

/// " at line n" / " at byte n", or nothing when the problem is the file as a whole.
fn at(location: &Location) -> String {
    match location {
        Location::File => String::new(),
        other => format!(" at {other}"),
    }
}

/// Errors of the geometry crate.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// An operating-system I/O failure (missing file, permission, disk full).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A malformed file: the format, where, and what is wrong.
    #[error("{format} parse error{}: {message}", at(location))]
    Parse {
        /// Format name, e.g. "OFF".
        format: &'static str,
        /// Line or byte offset.
        location: Location,
        /// What is wrong.
        message: String,
    },
    /// A file extension (or feature of a format) this crate does not read or write.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The mesh, image or volume has no elements.
    #[error("empty {0}")]
    Empty(&'static str),
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// Vertex index (0-based).
        vertex: usize,
    },
    /// An element references a vertex that does not exist.
    #[error("{element} {index} references vertex {vertex}, but there are only {vertices} vertices")]
    IndexOutOfRange {
        /// Element kind ("triangle", "tetrahedron", …).
        element: &'static str,
        /// Element index (0-based).
        index: usize,
        /// The offending vertex index.
        vertex: u64,
        /// Number of vertices.
        vertices: usize,
    },
    /// A triangle with a repeated vertex or zero area.
    #[error("triangle {face} is degenerate ({reason})")]
    Degenerate {
        /// Triangle index.
        face: usize,
        /// "repeated vertex" or "zero area".
        reason: &'static str,
    },
    /// Two triangles on the same three vertices.
    #[error("triangles {first} and {second} use the same three vertices")]
    DuplicateFace {
        /// First triangle.
        first: usize,
        /// Second triangle.
        second: usize,
    },
    /// An edge shared by more than two triangles.
    #[error("edge ({a}, {b}) is shared by {faces} triangles (non-manifold)")]
    NonManifoldEdge {
        /// Edge endpoint.
        a: u32,
        /// Edge endpoint.
        b: u32,
        /// Number of incident triangles.
        faces: usize,
    },
    /// A vertex whose triangle fan is not a single disk or half-disk (a bow-tie).
    #[error("vertex {vertex} is non-manifold (its triangles form {fans} separate fans)")]
    NonManifoldVertex {
        /// Vertex index.
        vertex: u32,
        /// Number of separate fans around it.
        fans: usize,
    },
    /// Two adjacent triangles traverse their shared edge in the same direction.
    #[error("triangles {first} and {second} have inconsistent orientation across edge ({a}, {b})")]
    InconsistentOrientation {
        /// First triangle.
        first: usize,
        /// Second triangle.
        second: usize,
        /// Edge endpoint.
        a: u32,
        /// Edge endpoint.
        b: u32,
    },
    /// A closed surface was required but the mesh has boundary edges.
    #[error("surface is open: {loops} boundary loop(s), e.g. at edge ({a}, {b}); a closed surface is required")]
    OpenBoundary {
        /// Number of boundary loops.
        loops: usize,
        /// An edge on the boundary.
        a: u32,
        /// An edge on the boundary.
        b: u32,
    },
    /// An element with non-positive volume where a valid one is required.
    #[error("{element} {index} is inverted or degenerate (signed measure {measure:e})")]
    Inverted {
        /// Element kind.
        element: &'static str,
        /// Element index.
        index: usize,
        /// Signed volume or Jacobian.
        measure: f64,
    },
    /// Lengths of parallel arrays disagree (labels vs elements, data vs dims).
    #[error("{what}: expected {expected}, got {got}")]
    SizeMismatch {
        /// What was compared.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A parameter outside its valid range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why it is invalid.
        message: String,
    },
}

impl GeometryError {
    /// True for errors caused by the input (bad file, invalid mesh, bad parameter), as opposed
    /// to the environment (I/O failure). The CLI maps these to exit code 2.
    pub fn is_input_error(&self) -> bool {
        match self {
            GeometryError::Io { source, .. } => matches!(
                source.kind(),
                std::io::ErrorKind::NotFound
                    | std::io::ErrorKind::InvalidData
                    | std::io::ErrorKind::UnexpectedEof
                    | std::io::ErrorKind::PermissionDenied
            ),
            _ => true,
        }
    }

    /// Where a parse error sits; `None` for every other error.
    pub fn location(&self) -> Option<Location> {
        match self {
            GeometryError::Parse { location, .. } => Some(*location),
            _ => None,
        }
    }

    /// A parse error at a location.
    pub fn parse(format: &'static str, location: Location, message: impl Into<String>) -> Self {
        GeometryError::Parse { format, location, message: message.into() }
    }
}

/// Result alias of the geometry crate.
pub type Result<T, E = GeometryError> = std::result::Result<T, E>;
