//! Reading and writing files: inputs read whole, outputs written to a
//! temporary name beside the target and renamed, so a file is whole or absent.

use crate::error::GraspError;
use crate::knowledge::KnowledgeBase;
use crate::knowledge::postures::PostureLibrary;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file beside it, then rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), GraspError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(d) = dir {
        std::fs::create_dir_all(d).map_err(|e| GraspError::io(d, e))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| GraspError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        GraspError::io(path, e)
    })
}

/// Reads a whole text file.
pub fn read(path: &Path) -> Result<String, GraspError> {
    std::fs::read_to_string(path).map_err(|e| GraspError::io(path, e))
}

/// Reads a knowledge base file.
pub fn load_knowledge(path: &Path) -> Result<KnowledgeBase, GraspError> {
    KnowledgeBase::from_ron(&read(path)?, &path.display().to_string())
}

/// Reads a posture library file.
pub fn load_postures(path: &Path) -> Result<PostureLibrary, GraspError> {
    PostureLibrary::from_ron(&read(path)?, &path.display().to_string())
}
