//! Files written whole or not at all: every command writes its outputs through
//! [`write_atomically`], so a refusal, an error half-way or a crash never leaves a partial file
//! where the output should be (nor replaces a good one with it); and an interrupted command
//! removes the temporary file it was writing ([`remove_partial_files`], for a Ctrl-C handler).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files being written now.
static PARTIAL: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Remove every temporary file still being written: what an interrupted command calls before it
/// exits, so that Ctrl-C leaves no partial file either.
pub fn remove_partial_files() {
    let partial = PARTIAL.lock().unwrap_or_else(|e| e.into_inner());
    for path in partial.iter() {
        let _ = std::fs::remove_file(path);
    }
}

/// A hidden file beside `path` with the same extension (plotters picks the image format from
/// it), unique to this process.
fn partial_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!(".{stem}.partial-{}{ext}", std::process::id()))
}

/// Have `write` write the file at a temporary path beside `path`, then move it into place; on
/// an error the temporary file is removed and `path` is left as it was.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let partial = partial_path(path);
    let registry = || PARTIAL.lock().unwrap_or_else(|e| e.into_inner());
    registry().push(partial.clone());
    let outcome = write(&partial).and_then(|()| {
        std::fs::rename(&partial, path).map_err(|e| format!("{}: {e}", path.display()))
    });
    if outcome.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    registry().retain(|p| p != &partial);
    outcome
}

/// Write `bytes` to `path`, whole or not at all.
pub fn write_file(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), String> {
    write_atomically(path, |partial| {
        std::fs::write(partial, bytes.as_ref()).map_err(|e| format!("{}: {e}", path.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_nothing_and_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        write_file(&path, "good").unwrap();
        let e = write_atomically(&path, |partial| {
            std::fs::write(partial, "half").unwrap();
            Err("refused".into())
        });
        assert_eq!(e, Err("refused".to_string()));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "good");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(write_file(&dir.path().join("missing/out.csv"), "x").is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
