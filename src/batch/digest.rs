//! Checksums for batch outputs: FNV-1a (64-bit), which sees any change to
//! the bytes it is given (not a defence against tampering), and what a
//! `hands.jsonl` holds (lines, bytes, checksum) as `summary.json` records it.

use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

/// The FNV-1a 64-bit hash, fed bytes as they come.
#[derive(Clone, Copy, Debug)]
pub(super) struct Fnv1a64(u64);

impl Fnv1a64 {
    pub(super) fn new() -> Fnv1a64 {
        Fnv1a64(0xcbf2_9ce4_8422_2325)
    }

    pub(super) fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash so far, as `summary.json` writes it: `fnv1a64:` and 16 hex digits.
    pub(super) fn hex(self) -> String {
        format!("fnv1a64:{:016x}", self.0)
    }
}

/// What a `hands.jsonl` holds: its line count, its length in bytes and
/// the FNV-1a checksum of its bytes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileCheck {
    pub lines: u64,
    pub bytes: u64,
    pub checksum: String,
}

impl FileCheck {
    /// The check of `bytes`.
    pub fn of(bytes: &[u8]) -> FileCheck {
        let mut c = Checked::new(std::io::sink());
        c.write_all(bytes).expect("a sink takes every byte");
        c.check()
    }

    /// The check of the file at `path`, read in pieces.
    pub fn of_file(path: &Path) -> std::io::Result<FileCheck> {
        let mut file = std::fs::File::open(path)?;
        let mut c = Checked::new(std::io::sink());
        let mut buf = vec![0u8; 1 << 16];
        loop {
            let n = file.read(&mut buf)?;
            if n == 0 {
                return Ok(c.check());
            }
            c.write_all(&buf[..n])?;
        }
    }
}

impl std::fmt::Display for FileCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} lines, {} bytes, {}", self.lines, self.bytes, self.checksum)
    }
}

/// A writer that passes its bytes on and keeps their [`FileCheck`].
pub(super) struct Checked<W> {
    inner: W,
    hash: Fnv1a64,
    lines: u64,
    bytes: u64,
}

impl<W: Write> Checked<W> {
    pub(super) fn new(inner: W) -> Checked<W> {
        Checked {
            inner,
            hash: Fnv1a64::new(),
            lines: 0,
            bytes: 0,
        }
    }

    /// What has been written so far.
    pub(super) fn check(&self) -> FileCheck {
        FileCheck {
            lines: self.lines,
            bytes: self.bytes,
            checksum: self.hash.hex(),
        }
    }

    pub(super) fn into_inner(self) -> W {
        self.inner
    }
}

impl<W: Write> Write for Checked<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        let written = &buf[..n];
        self.hash.update(written);
        self.bytes += n as u64;
        self.lines += written.iter().filter(|&&b| b == b'\n').count() as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference (Fowler, Noll, Vo): "" and "a" and "foobar".
        for (text, hash) in [
            ("", 0xcbf2_9ce4_8422_2325u64),
            ("a", 0xaf63_dc4c_8601_ec8c),
            ("foobar", 0x8594_4171_f739_67e8),
        ] {
            let mut h = Fnv1a64::new();
            h.update(text.as_bytes());
            assert_eq!(h.hex(), format!("fnv1a64:{hash:016x}"), "{text:?}");
        }
    }

    #[test]
    fn a_check_counts_lines_and_bytes_and_sees_one_changed_byte() {
        let text = b"{\"id\":0}\n{\"id\":1}\n";
        let c = FileCheck::of(text);
        assert_eq!((c.lines, c.bytes), (2, text.len() as u64));
        let mut changed = text.to_vec();
        changed[7] = b'2';
        let d = FileCheck::of(&changed);
        assert_eq!((d.lines, d.bytes), (c.lines, c.bytes));
        assert_ne!(d.checksum, c.checksum);
    }
}
