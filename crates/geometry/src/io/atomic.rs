//! Writes that leave no partial output: write to a temporary sibling, then rename.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{GeometryError, Result};

/// Runs `body` on a buffered writer to a temporary file beside `path`, then renames it onto
/// `path`. On any error the temporary file is removed and `path` is untouched.
pub fn write_atomic<F>(path: &Path, body: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let tmp = temp_sibling(path);
    let io_err = |source| GeometryError::Io { path: path.to_path_buf(), source };
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        body(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io_err)
}

fn temp_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}
