//! Reading and writing files.
//!
//! Inputs are regular files (a symbolic link to one is followed) of at most
//! [`MAX_INPUT_BYTES`], checked before they are opened (opening a FIFO would
//! block) and read through a limit (a file that grows cannot pass it); their
//! text is UTF-8 (the first bad byte is reported as file:line:column), a
//! leading byte-order mark skipped.
//!
//! Outputs are written as a set ([`Outputs`]; [`write_atomic`] for one file):
//! every target is checked (absent, or a regular file: never a directory,
//! symbolic link, FIFO, socket or device), every file is written to a
//! temporary beside its target, and all are renamed at the end; on a failure
//! the temporaries, the files the set created and the directories it made
//! are removed, so a command leaves all its files or none new. Limits: a
//! rename that fails after others succeeded (the target changed in between,
//! or an I/O error) leaves the files already renamed over old ones in place
//! (whole, new); each temporary is flushed to disk (`fsync`) before it is
//! renamed, the directory is not, so after a power cut a target may hold its
//! old bytes; a process killed mid-write leaves its `.<name>.<pid>-<n>.tmp`.

use crate::error::GraspError;
use crate::knowledge::KnowledgeBase;
use crate::knowledge::postures::PostureLibrary;
use std::io::{ErrorKind, Read, Write};
use std::path::{Path, PathBuf};

/// The largest input file read, bytes (64 MiB).
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Reads a whole text file: a regular file of at most [`MAX_INPUT_BYTES`],
/// UTF-8 (a leading byte-order mark is skipped).
pub fn read(path: &Path) -> Result<String, GraspError> {
    read_named(path, &path.display().to_string())
}

/// [`read`], naming the file `shown` in errors (the path as a user wrote
/// it, when `path` is where it resolved to).
pub(crate) fn read_named(path: &Path, shown: &str) -> Result<String, GraspError> {
    let bytes = read_bytes(path, shown)?;
    let mut text = String::from_utf8(bytes).map_err(|e| utf8_error(shown, e.as_bytes(), e.utf8_error()))?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

/// The bytes of a regular file of at most [`MAX_INPUT_BYTES`].
fn read_bytes(path: &Path, shown: &str) -> Result<Vec<u8>, GraspError> {
    let io = |source| GraspError::Io {
        path: shown.to_string(),
        source,
    };
    // Checked before opening: opening a FIFO blocks until a writer comes.
    regular_input(&std::fs::metadata(path).map_err(io)?).map_err(io)?;
    let file = std::fs::File::open(path).map_err(io)?;
    // And again on what was opened, in case the path changed in between.
    let meta = file.metadata().map_err(io)?;
    regular_input(&meta).map_err(io)?;
    let mut bytes = Vec::with_capacity(meta.len().min(MAX_INPUT_BYTES) as usize);
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(io(too_large()));
    }
    Ok(bytes)
}

/// An input must be a regular file within the size limit.
fn regular_input(meta: &std::fs::Metadata) -> Result<(), std::io::Error> {
    if !meta.is_file() {
        return Err(std::io::Error::new(
            ErrorKind::InvalidInput,
            format!("is {}; an input must be a regular file", kind_of(&meta.file_type())),
        ));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_large());
    }
    Ok(())
}

fn too_large() -> std::io::Error {
    std::io::Error::new(
        ErrorKind::FileTooLarge,
        format!(
            "is larger than the input limit of {} MiB ({MAX_INPUT_BYTES} bytes)",
            MAX_INPUT_BYTES >> 20
        ),
    )
}

/// Text that is not UTF-8: file:line:column of the first bad byte (the
/// column counts characters, as RON's do).
fn utf8_error(shown: &str, bytes: &[u8], e: std::str::Utf8Error) -> GraspError {
    let good = std::str::from_utf8(&bytes[..e.valid_up_to()]).expect("valid up to the error");
    let line_start = good.rfind('\n').map_or(0, |k| k + 1);
    GraspError::Syntax {
        origin: shown.to_string(),
        line: 1 + good.matches('\n').count(),
        column: 1 + good[line_start..].chars().count(),
        message: format!(
            "invalid UTF-8 (byte 0x{:02x}); the file must be UTF-8 text",
            bytes[e.valid_up_to()]
        ),
    }
}

/// What a file is, for messages: "a directory", "a FIFO", ...
fn kind_of(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_char_device() {
            return "a character device";
        }
    }
    if t.is_dir() {
        "a directory"
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// Reads a knowledge base file.
pub fn load_knowledge(path: &Path) -> Result<KnowledgeBase, GraspError> {
    KnowledgeBase::from_ron(&read(path)?, &path.display().to_string())
}

/// Reads a posture library file.
pub fn load_postures(path: &Path) -> Result<PostureLibrary, GraspError> {
    PostureLibrary::from_ron(&read(path)?, &path.display().to_string())
}

/// Checks that `path` may be written: absent (its nearest existing ancestor
/// a directory) or a regular file, which is replaced. A directory, symbolic
/// link, FIFO, socket or device is refused (writing would follow the link or
/// replace the node, `/dev/null` say, with a file).
pub fn check_output(path: &Path) -> Result<(), GraspError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => return Ok(()),
        Ok(m) => {
            return Err(GraspError::io(
                path,
                std::io::Error::new(
                    ErrorKind::AlreadyExists,
                    format!(
                        "is {}; an output must be a regular file or absent, so it is not replaced",
                        kind_of(&m.file_type())
                    ),
                ),
            ));
        }
        Err(e) if matches!(e.kind(), ErrorKind::NotFound | ErrorKind::NotADirectory) => {}
        Err(e) => return Err(GraspError::io(path, e)),
    }
    for dir in path.ancestors().skip(1) {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        match std::fs::metadata(dir) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(m) => {
                return Err(GraspError::io(
                    dir,
                    std::io::Error::new(
                        ErrorKind::NotADirectory,
                        format!(
                            "is {}, not a directory: {} cannot be written in it",
                            kind_of(&m.file_type()),
                            path.display()
                        ),
                    ),
                ));
            }
            Err(e) if matches!(e.kind(), ErrorKind::NotFound | ErrorKind::NotADirectory) => {}
            Err(e) => return Err(GraspError::io(dir, e)),
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: checked as [`check_output`], a
/// temporary file beside it, then rename (a set of one [`Outputs`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), GraspError> {
    let mut out = Outputs::new();
    out.add(path, bytes)?;
    out.commit()
}

/// The files one command writes, all or none new: [`Outputs::add`] each
/// (checked, and written to a temporary beside its target at once, so only
/// one file's bytes need be in memory), then [`Outputs::commit`] renames them
/// all. Dropped without a commit, or on a failure, it removes its
/// temporaries, the files it created and the directories it made.
#[derive(Debug, Default)]
pub struct Outputs {
    /// (target, its temporary), in the order added; the temporary is None
    /// once renamed.
    files: Vec<(PathBuf, Option<PathBuf>)>,
    /// Targets that did not exist before and now hold a renamed file.
    created: Vec<PathBuf>,
    /// Directories made, outermost first.
    dirs: Vec<PathBuf>,
    committed: bool,
}

impl Outputs {
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Adds the file `path` holding `bytes`: checks the target
    /// ([`check_output`], and not added before), makes the directories
    /// missing and writes a temporary beside it.
    pub fn add(&mut self, path: impl Into<PathBuf>, bytes: impl AsRef<[u8]>) -> Result<&mut Outputs, GraspError> {
        let path = path.into();
        if self.files.iter().any(|(p, _)| *p == path) {
            return Err(GraspError::Output(format!(
                "{}: written twice by one command",
                path.display()
            )));
        }
        check_output(&path)?;
        self.make_dirs(path.parent().unwrap_or(Path::new("")))?;
        let tmp = self.write_temporary(&path, bytes.as_ref())?;
        self.files.push((path, Some(tmp)));
        Ok(self)
    }

    /// Renames every temporary onto its target, each checked again just
    /// before; a failure undoes what was done (the files replaced stay
    /// replaced: see the module doc).
    pub fn commit(mut self) -> Result<(), GraspError> {
        for k in 0..self.files.len() {
            let (path, tmp) = &self.files[k];
            check_output(path)?;
            let existed = std::fs::symlink_metadata(path).is_ok();
            let tmp = tmp.as_ref().expect("renamed once");
            std::fs::rename(tmp, path).map_err(|e| GraspError::io(path, e))?;
            if !existed {
                self.created.push(path.clone());
            }
            self.files[k].1 = None;
        }
        self.committed = true;
        Ok(())
    }

    /// Makes `dir` and the ancestors of it that are missing.
    fn make_dirs(&mut self, dir: &Path) -> Result<(), GraspError> {
        let mut missing = Vec::new();
        for d in dir.ancestors().filter(|d| !d.as_os_str().is_empty()) {
            match std::fs::metadata(d) {
                Ok(_) => break,
                Err(e) if e.kind() == ErrorKind::NotFound => missing.push(d),
                Err(e) => return Err(GraspError::io(d, e)),
            }
        }
        for d in missing.into_iter().rev() {
            match std::fs::create_dir(d) {
                Ok(()) => self.dirs.push(d.to_path_buf()),
                Err(e) if e.kind() == ErrorKind::AlreadyExists && d.is_dir() => {}
                Err(e) => return Err(GraspError::io(d, e)),
            }
        }
        Ok(())
    }

    /// Writes `bytes` to a new temporary beside `path`
    /// (`.<name>.<pid>-<n>.tmp`, created exclusively: never an existing file
    /// or a link), removed again if the write fails.
    fn write_temporary(&mut self, path: &Path, bytes: &[u8]) -> Result<PathBuf, GraspError> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let name: String = path
            .file_name()
            .map(|n| n.to_string_lossy().chars().take(48).collect())
            .unwrap_or_default();
        loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let tmp = path.with_file_name(format!(".{name}.{}-{n}.tmp", std::process::id()));
            let mut file = match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
                Ok(f) => f,
                Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(GraspError::io(&tmp, e)),
            };
            // Flushed to disk before it is renamed in: after a power cut the
            // target holds the old bytes or the new, never an empty file.
            return match file.write_all(bytes).and_then(|()| file.sync_all()) {
                Ok(()) => Ok(tmp),
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp);
                    Err(GraspError::io(&tmp, e))
                }
            };
        }
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let temporaries = self.files.iter().filter_map(|(_, t)| t.as_ref());
        for p in temporaries.chain(&self.created) {
            let _ = std::fs::remove_file(p);
        }
        for d in self.dirs.iter().rev() {
            let _ = std::fs::remove_dir(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("grasp-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_set_writes_every_file_and_replaces_regular_ones() {
        let d = scratch("set");
        std::fs::write(d.join("a.txt"), "old").unwrap();
        let mut out = Outputs::new();
        out.add(d.join("a.txt"), "A")
            .unwrap()
            .add(d.join("sub/deeper/b.txt"), b"B")
            .unwrap();
        assert_eq!(
            std::fs::read_to_string(d.join("a.txt")).unwrap(),
            "old",
            "not before the commit"
        );
        assert!(!d.join("sub/deeper/b.txt").exists());
        out.commit().unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "A");
        assert_eq!(std::fs::read_to_string(d.join("sub/deeper/b.txt")).unwrap(), "B");
        assert_eq!(listing(&d), ["a.txt", "sub"]);
        assert_eq!(listing(&d.join("sub/deeper")), ["b.txt"]);
    }

    #[test]
    fn a_set_with_one_bad_target_writes_nothing_and_makes_no_directory() {
        let d = scratch("bad");
        std::fs::create_dir(d.join("c.txt")).unwrap();
        std::fs::write(d.join("a.txt"), "old").unwrap();
        let mut out = Outputs::new();
        out.add(d.join("new/b.txt"), "B")
            .unwrap()
            .add(d.join("a.txt"), "A")
            .unwrap();
        let e = out.add(d.join("c.txt"), "C").unwrap_err().to_string();
        assert!(e.contains("c.txt: is a directory"), "{e}");
        drop(out);
        assert_eq!(listing(&d), ["a.txt", "c.txt"]);
        assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "old");
    }

    #[test]
    fn a_failed_commit_removes_the_temporaries_the_new_files_and_the_directories_made() {
        let d = scratch("undo");
        let mut out = Outputs::new();
        out.add(d.join("x/y/a.txt"), "A")
            .unwrap()
            .add(d.join("x/b.txt"), "B")
            .unwrap();
        // b.txt's target turns into a directory after it was checked.
        std::fs::create_dir(d.join("x/b.txt")).unwrap();
        let e = out.commit().unwrap_err().to_string();
        assert!(e.contains("b.txt: is a directory"), "{e}");
        assert_eq!(listing(&d), ["x"]);
        assert_eq!(
            listing(&d.join("x")),
            ["b.txt"],
            "a.txt, its directory y and the temporaries gone"
        );
    }

    #[test]
    fn a_path_added_twice_is_refused() {
        let d = scratch("twice");
        let mut out = Outputs::new();
        out.add(d.join("a"), "1").unwrap();
        assert!(
            out.add(d.join("a"), "2")
                .unwrap_err()
                .to_string()
                .contains("written twice")
        );
        drop(out);
        assert!(listing(&d).is_empty());
    }

    #[test]
    fn special_files_are_refused_as_outputs_without_touching_them() {
        let e = check_output(Path::new("/dev/null")).unwrap_err().to_string();
        assert_eq!(
            e,
            "/dev/null: is a character device; an output must be a regular file or absent, so it is not replaced"
        );
        let d = scratch("special");
        std::os::unix::fs::symlink("/proc/self/fd/1", d.join("link")).unwrap();
        let e = check_output(&d.join("link")).unwrap_err().to_string();
        assert!(
            e.ends_with("link: is a symbolic link; an output must be a regular file or absent, so it is not replaced"),
            "{e}"
        );
        std::fs::write(d.join("file"), "").unwrap();
        let e = check_output(&d.join("file/x")).unwrap_err().to_string();
        assert!(e.contains("file: is a regular file, not a directory"), "{e}");
        check_output(&d.join("absent/deeper/x")).unwrap();
    }

    #[test]
    fn utf8_errors_and_the_byte_order_mark() {
        let d = scratch("utf8");
        std::fs::write(d.join("bad.ron"), b"(\n  name: \"a\xc3\xa9b\xff\",\n)").unwrap();
        let e = read(&d.join("bad.ron")).unwrap_err().to_string();
        assert!(
            e.ends_with("bad.ron:2:13: invalid UTF-8 (byte 0xff); the file must be UTF-8 text"),
            "{e}"
        );
        std::fs::write(d.join("bom.ron"), b"\xef\xbb\xbf(a)").unwrap();
        assert_eq!(read(&d.join("bom.ron")).unwrap(), "(a)");
    }

    #[test]
    fn inputs_must_be_regular_files_within_the_limit() {
        let e = read(Path::new("/dev/zero")).unwrap_err().to_string();
        assert_eq!(e, "/dev/zero: is a character device; an input must be a regular file");
        let d = scratch("inputs");
        let e = read(&d).unwrap_err().to_string();
        assert!(e.ends_with("is a directory; an input must be a regular file"), "{e}");
        let big = std::fs::File::create(d.join("big")).unwrap();
        big.set_len(MAX_INPUT_BYTES + 1).unwrap();
        let e = read(&d.join("big")).unwrap_err().to_string();
        assert!(
            e.ends_with("big: is larger than the input limit of 64 MiB (67108864 bytes)"),
            "{e}"
        );
        big.set_len(MAX_INPUT_BYTES).unwrap();
        assert_eq!(read(&d.join("big")).unwrap().len() as u64, MAX_INPUT_BYTES);
    }
}
