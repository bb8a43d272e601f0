//! The FMUs of a folder, loaded once per process: a Python session or a study worker runs
//! thousands of simulations on them, and unpacking and loading both FMUs costs far more than
//! a run. A rebuilt FMU (another size or modification time) is loaded again.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

use gimbal_sim::cosim::{Fmus, CONTROLLER_FMU, PLANT_FMU};

/// What identifies the files a load read: their paths, sizes and modification times.
type Stamp = Vec<(PathBuf, u64, Option<SystemTime>)>;

/// Loaded folders by canonical path, with the stamp of the files when they were loaded.
type Cache = HashMap<PathBuf, (Stamp, Arc<Fmus>)>;

static LOADED: Mutex<Option<Cache>> = Mutex::new(None);

fn stamp(dir: &Path) -> Stamp {
    [PLANT_FMU, CONTROLLER_FMU]
        .iter()
        .map(|name| {
            let path = dir.join(name);
            let meta = std::fs::metadata(&path).ok();
            let size = meta.as_ref().map_or(0, |m| m.len());
            (path, size, meta.and_then(|m| m.modified().ok()))
        })
        .collect()
}

/// Both FMUs of `dir`, from the cache while the files are unchanged.
pub fn closed_loop(dir: &Path) -> Result<Arc<Fmus>, String> {
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let now = stamp(dir);
    let mut guard = LOADED
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let cache = guard.get_or_insert_with(HashMap::new);
    if let Some((seen, fmus)) = cache.get(&key) {
        if *seen == now {
            return Ok(fmus.clone());
        }
    }
    let fmus = Arc::new(Fmus::load(dir, true).map_err(crate::said)?);
    cache.insert(key, (now, fmus.clone()));
    Ok(fmus)
}
