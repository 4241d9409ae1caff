//! What the CLI test binaries share.

use std::path::PathBuf;

/// A generated fixture (`$CADTO3D_FIXTURES/name`), or `None`, saying why, when the folder or the
/// file is missing (the test then skips).
pub fn fixture(name: &str) -> Option<PathBuf> {
    let Some(dir) = std::env::var_os("CADTO3D_FIXTURES") else {
        eprintln!("skipped: CADTO3D_FIXTURES is not set");
        return None;
    };
    let path = PathBuf::from(dir).join(name);
    if !path.is_file() {
        eprintln!("skipped: {} is missing", path.display());
        return None;
    }
    Some(path)
}
