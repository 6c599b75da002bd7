//! A batch's output directory: `hands.jsonl` and `summary.json` written to
//! temporaries and renamed at the end (`hands.jsonl` first, `summary.json`
//! last), whether a directory already holds a run's results (its summary's
//! digest and shard, and a `hands.jsonl` that matches it), and merging the
//! shards' directories.

use super::digest::{Checked, FileCheck};
use super::record::{BatchHand, BatchSummary, Head, Tally, spec_digest, write_line};
use super::spec::{BatchSpec, Shard};
use crate::error::GraspError;
use crate::io::files::{check_output, read};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub(super) const HANDS_FILE: &str = "hands.jsonl";
pub(super) const SUMMARY_FILE: &str = "summary.json";

/// Results being written into a directory: the temporaries, removed (with
/// any `hands.jsonl` already renamed in) unless [`Staged::commit`] finishes.
pub(super) struct Staged {
    dir: PathBuf,
    hands_tmp: PathBuf,
    summary_tmp: PathBuf,
    hands: Option<Checked<BufWriter<File>>>,
    /// `hands.jsonl` renamed in, `summary.json` not yet.
    placed: bool,
    committed: bool,
}

impl Staged {
    /// Starts writing into `dir` (made if missing).
    /// Both targets must be absent or regular files (a directory, link, FIFO
    /// or device there is refused before any work).
    pub(super) fn create(dir: &Path) -> Result<Staged, GraspError> {
        check_output(&dir.join(HANDS_FILE))?;
        check_output(&dir.join(SUMMARY_FILE))?;
        std::fs::create_dir_all(dir).map_err(|e| GraspError::io(dir, e))?;
        let tmp = |name: &str| dir.join(format!(".{name}.tmp{}", std::process::id()));
        let mut staged = Staged {
            dir: dir.to_path_buf(),
            hands_tmp: tmp(HANDS_FILE),
            summary_tmp: tmp(SUMMARY_FILE),
            hands: None,
            placed: false,
            committed: false,
        };
        let file = File::create(&staged.hands_tmp).map_err(|e| GraspError::io(&staged.hands_tmp, e))?;
        staged.hands = Some(Checked::new(BufWriter::new(file)));
        Ok(staged)
    }

    /// Appends the lines of `hands`.
    pub(super) fn write(&mut self, hands: &[BatchHand]) -> Result<(), GraspError> {
        let out = self.hands.as_mut().expect("hands are written before the commit");
        hands
            .iter()
            .try_for_each(|h| write_line(out, h))
            .map_err(|e| GraspError::io(&self.hands_tmp, e))
    }

    /// Appends lines already serialised (each ending in a newline).
    fn write_raw(&mut self, lines: &[&str]) -> Result<(), GraspError> {
        let out = self.hands.as_mut().expect("hands are written before the commit");
        lines
            .iter()
            .try_for_each(|l| out.write_all(l.as_bytes()))
            .map_err(|e| GraspError::io(&self.hands_tmp, e))
    }

    /// What the hands written so far make of `hands.jsonl`.
    pub(super) fn check(&self) -> FileCheck {
        self.hands
            .as_ref()
            .map(Checked::check)
            .expect("hands before the commit")
    }

    /// Finishes: the temporaries synced, the old summary removed (so the
    /// directory never pairs a summary with hands it does not describe),
    /// `hands.jsonl` renamed in, then `summary.json`.
    pub(super) fn commit(mut self, summary: &BatchSummary) -> Result<(), GraspError> {
        let hands = self.hands.take().expect("committed once");
        let io = |p: &Path| {
            let p = p.to_path_buf();
            move |e| GraspError::io(&p, e)
        };
        let file = hands.into_inner().into_inner().map_err(|e| e.into_error());
        file.and_then(|f| f.sync_all()).map_err(io(&self.hands_tmp))?;
        let text = serde_json::to_string_pretty(summary).expect("a summary serialises");
        let mut f = File::create(&self.summary_tmp).map_err(io(&self.summary_tmp))?;
        f.write_all(text.as_bytes())
            .and_then(|()| f.sync_all())
            .map_err(io(&self.summary_tmp))?;
        let summary_path = self.dir.join(SUMMARY_FILE);
        match std::fs::remove_file(&summary_path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(GraspError::io(&summary_path, e)),
            _ => {}
        }
        let hands_path = self.dir.join(HANDS_FILE);
        std::fs::rename(&self.hands_tmp, &hands_path).map_err(io(&hands_path))?;
        self.placed = true;
        std::fs::rename(&self.summary_tmp, &summary_path).map_err(io(&summary_path))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        drop(self.hands.take());
        let _ = std::fs::remove_file(&self.hands_tmp);
        let _ = std::fs::remove_file(&self.summary_tmp);
        if self.placed {
            let _ = std::fs::remove_file(self.dir.join(HANDS_FILE));
        }
    }
}

/// Whether a directory holds the results of a run.
#[derive(Debug)]
pub enum Finished {
    /// Its summary is of this spec, program and shard, and its `hands.jsonl`
    /// has the lines, bytes and checksum the summary records.
    Done(Box<BatchSummary>),
    /// It has no `summary.json`.
    Absent,
    /// It has one, but not of this run, or its `hands.jsonl` does not match
    /// it: why.
    Stale(String),
}

/// Whether `dir` holds the results of `spec`'s `shard` run by this program.
pub fn finished(dir: &Path, spec: &BatchSpec, shard: Shard) -> Finished {
    let summary_path = dir.join(SUMMARY_FILE);
    if std::fs::symlink_metadata(&summary_path).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound) {
        return Finished::Absent;
    }
    // Read as any input is: a regular file within the size limit (a FIFO
    // there would block).
    let text = match read(&summary_path) {
        Ok(t) => t,
        Err(e) => return Finished::Stale(format!("{SUMMARY_FILE} cannot be read ({e})")),
    };
    let s: BatchSummary = match serde_json::from_str(&text) {
        Ok(s) => s,
        Err(e) => return Finished::Stale(format!("{SUMMARY_FILE} is not a summary of this version ({e})")),
    };
    let expected = shard.len(spec.count);
    let stale = if s.spec_digest != spec_digest(spec) {
        format!(
            "{SUMMARY_FILE} is of another spec or program version ({}, now {})",
            s.spec_digest,
            spec_digest(spec)
        )
    } else if s.shard != shard {
        format!("{SUMMARY_FILE} is of shard {}/{}", s.shard.index, s.shard.count)
    } else if s.hands as u64 != expected || s.hands_jsonl.lines != expected {
        format!("{SUMMARY_FILE} counts {} hands, the shard has {expected}", s.hands)
    } else {
        let hands_path = dir.join(HANDS_FILE);
        match check_output(&hands_path)
            .and_then(|()| FileCheck::of_file(&hands_path).map_err(|e| GraspError::io(&hands_path, e)))
        {
            Ok(c) if c == s.hands_jsonl => return Finished::Done(Box::new(s)),
            Ok(c) => format!("{HANDS_FILE} holds {c}, {SUMMARY_FILE} records {}", s.hands_jsonl),
            Err(e) => format!("{HANDS_FILE} cannot be read ({e})"),
        }
    };
    Finished::Stale(stale)
}

/// One shard's output, verified: its summary and the lines of its
/// `hands.jsonl`, each with its hand.
struct ShardOutput {
    summary: BatchSummary,
    text: String,
    hands: Vec<BatchHand>,
}

/// Reads and verifies `dir`'s output: a summary of this version, a
/// `hands.jsonl` with the lines, bytes and checksum it records, each line a
/// hand of the summary's shard, in id order.
fn read_shard(dir: &Path) -> Result<ShardOutput, GraspError> {
    let summary_path = dir.join(SUMMARY_FILE);
    let text = read(&summary_path)?;
    let origin = summary_path.display().to_string();
    let summary: BatchSummary = serde_json::from_str(&text).map_err(|e| {
        GraspError::invalid(
            &origin,
            "summary",
            format!("is not a batch summary of this version ({e}); run the shard again"),
        )
    })?;
    let shard = summary.shard;
    if shard.count == 0 || shard.index >= shard.count {
        return Err(GraspError::invalid(
            &origin,
            "shard",
            format!("needs 0 <= index < count, got {}/{}", shard.index, shard.count),
        ));
    }
    let hands_path = dir.join(HANDS_FILE);
    check_output(&hands_path)?;
    let bytes = std::fs::read(&hands_path).map_err(|e| GraspError::io(&hands_path, e))?;
    let origin = hands_path.display().to_string();
    let check = FileCheck::of(&bytes);
    if check != summary.hands_jsonl || check.lines != summary.hands as u64 {
        return Err(GraspError::invalid(
            &origin,
            "checksum",
            format!(
                "holds {check}, but {SUMMARY_FILE} records {} ({} hands): the shard's output is truncated or corrupt; run the shard again",
                summary.hands_jsonl, summary.hands
            ),
        ));
    }
    let text = String::from_utf8(bytes).map_err(|e| GraspError::invalid(&origin, "text", e.to_string()))?;
    let hands = shard_hands(&text, shard, &origin)?;
    if hands.len() != summary.hands {
        return Err(GraspError::invalid(
            &origin,
            "hands",
            format!("holds {} hands, {SUMMARY_FILE} counts {}", hands.len(), summary.hands),
        ));
    }
    Ok(ShardOutput { summary, text, hands })
}

/// The hands of a verified `hands.jsonl` of `shard`: each of the shard,
/// after the one before.
fn shard_hands(text: &str, shard: Shard, origin: &str) -> Result<Vec<BatchHand>, GraspError> {
    let mut hands: Vec<BatchHand> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let field = || format!("line {}", k + 1);
        let h: BatchHand =
            serde_json::from_str(line).map_err(|e| GraspError::invalid(origin, field(), e.to_string()))?;
        if !shard.takes(h.id) || hands.last().is_some_and(|p| p.id >= h.id) {
            return Err(GraspError::invalid(
                origin,
                field(),
                format!(
                    "hand {} is out of order or not of shard {}/{}",
                    h.id, shard.index, shard.count
                ),
            ));
        }
        hands.push(h);
    }
    Ok(hands)
}

/// Joins shard outputs: every DIR/hands.jsonl, verified against its
/// summary, by id (an id twice is an error; every shard of the same spec and
/// program), and a summary of them all, into OUT.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<BatchSummary, GraspError> {
    let shards = dirs.iter().map(|d| read_shard(d)).collect::<Result<Vec<_>, _>>()?;
    let first = &shards.first().expect("merge has at least one directory").summary;
    for (dir, s) in dirs.iter().zip(&shards).skip(1) {
        let s = &s.summary;
        if s.spec_digest != first.spec_digest {
            return Err(GraspError::invalid(
                &dir.join(SUMMARY_FILE).display().to_string(),
                "spec_digest",
                format!(
                    "is of batch {:?} seed {} ({}, grasp {}), not of {}'s {:?} seed {} ({}, grasp {})",
                    s.name,
                    s.seed,
                    s.spec_digest,
                    s.grasp_version,
                    dirs[0].display(),
                    first.name,
                    first.seed,
                    first.spec_digest,
                    first.grasp_version
                ),
            ));
        }
    }
    let mut lines: Vec<(&BatchHand, &str)> = shards
        .iter()
        .flat_map(|s| s.hands.iter().zip(s.text.split_inclusive('\n')))
        .collect();
    lines.sort_by_key(|(h, _)| h.id);
    if let Some(w) = lines.windows(2).find(|w| w[0].0.id == w[1].0.id) {
        return Err(GraspError::invalid(
            "merge",
            "hands",
            format!("hand {} is in two shards", w[0].0.id),
        ));
    }
    let mut tally = Tally::default();
    lines.iter().for_each(|(h, _)| tally.add(h));
    tally.ticks = shards.iter().map(|s| s.summary.ticks).sum();
    let wall_s = shards.iter().map(|s| s.summary.wall_s).sum();
    let mut staged = Staged::create(out)?;
    staged.write_raw(&lines.iter().map(|(_, l)| *l).collect::<Vec<_>>())?;
    let summary = tally.summary_of(Head::of(first), Shard::ALL, staged.check(), wall_s);
    staged.commit(&summary)?;
    Ok(summary)
}
