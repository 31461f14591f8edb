//! Cue lists: what was found, as a table of timed mouth shapes.
//!
//! The TSV (`facekit sync --out cues.tsv`, or the plugin's `cues_tsv` key)
//! has one line per cue and no header: `start`, `end` (seconds, three
//! decimals), `phoneme` (the phoneme mode's name, `-` in energy mode),
//! `viseme` (the MPEG-4 viseme name, `sil` for silence) and `shape`, the
//! cue's Rhubarb Lip Sync mouth shape (`A`-`H`, `X`). Rhubarb's own TSV is
//! `start` and `shape`: its users read the first and the last column.

use std::io::Write;
use std::path::Path;

use fap_lipsync::{Alphabet, VisemeClass, viseme_of};
use fap_plugin::{FapSource, Pull};

use crate::{SpeechSyncError, Timing};

/// One timed mouth shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Cue {
    /// Start, microseconds.
    pub start_us: i64,
    /// End, microseconds.
    pub end_us: i64,
    /// The phoneme (phoneme modes).
    pub phoneme: Option<String>,
    /// Its viseme.
    pub viseme: VisemeClass,
}

/// Rhubarb Lip Sync's shape for an MPEG-4 viseme (Rhubarb's README: A
/// closed for p b m, B slightly open for most consonants and ee, C open for
/// e and ae, D wide open for aa, E slightly rounded for ao and er, F
/// puckered for uw, ow, w, G f and v, H the tongue raised for l, X idle).
pub fn rhubarb_shape(v: VisemeClass) -> char {
    match v {
        VisemeClass::Silence => 'X',
        VisemeClass::Pp => 'A',
        VisemeClass::Ff => 'G',
        VisemeClass::Th | VisemeClass::Dd | VisemeClass::Kk | VisemeClass::Ch => 'B',
        VisemeClass::Ss | VisemeClass::I => 'B',
        VisemeClass::Nn => 'H',
        VisemeClass::E => 'C',
        VisemeClass::Aa => 'D',
        VisemeClass::Rr | VisemeClass::O => 'E',
        VisemeClass::U => 'F',
    }
}

/// The cues of phonemes: one per phoneme (a name in no table shows as
/// silence).
pub fn cues_of_timing(timing: &Timing) -> Vec<Cue> {
    timing
        .phonemes
        .iter()
        .map(|p| Cue {
            start_us: p.start_us,
            end_us: p.end_us,
            phoneme: Some(p.phoneme.clone()),
            viseme: viseme_of(timing.alphabet, &p.phoneme).unwrap_or(VisemeClass::Silence),
        })
        .collect()
}

/// The cues of a frame stream: runs of the viseme shown most (FAP 1's
/// `select1` when its blend is at least half, else `select2`).
pub fn cues_of_frames(source: &mut dyn FapSource) -> Result<Vec<Cue>, SpeechSyncError> {
    let info = source.info();
    let frame_us = (1_000_000.0 / info.fps()).round() as i64;
    let mut cues: Vec<Cue> = Vec::new();
    loop {
        let frame = match source.pull() {
            Ok(Pull::Frame(f)) => f,
            Ok(Pull::End) | Ok(Pull::Pending) => break,
            Err(e) => return Err(SpeechSyncError::Play(e.to_string())),
        };
        let v = frame.viseme;
        let n = if v.blend >= 32 { v.select1 } else { v.select2 };
        let viseme = VisemeClass::from_number(n).unwrap_or(VisemeClass::Silence);
        match cues.last_mut() {
            Some(c) if c.viseme == viseme => c.end_us = frame.time_us + frame_us,
            _ => cues.push(Cue {
                start_us: frame.time_us,
                end_us: frame.time_us + frame_us,
                phoneme: None,
                viseme,
            }),
        }
    }
    Ok(cues)
}

/// The TSV text of `cues`.
pub fn tsv(cues: &[Cue]) -> String {
    let mut out = String::new();
    for c in cues {
        let name = if c.viseme == VisemeClass::Silence {
            "sil"
        } else {
            c.viseme.name()
        };
        out += &format!(
            "{:.3}\t{:.3}\t{}\t{}\t{}\n",
            c.start_us as f64 / 1e6,
            c.end_us as f64 / 1e6,
            c.phoneme
                .as_deref()
                .filter(|p| !p.is_empty())
                .unwrap_or("-"),
            name,
            rhubarb_shape(c.viseme)
        );
    }
    out
}

/// Writes `text` to `path` whole or not at all, by the rules of facekit's
/// outputs (`facekit_io::write_atomically`, which a plugin does not link):
/// - a symbolic link is followed: its target is written, the link stays;
/// - a character device or a FIFO (`/dev/null`, a pipe) is written in place
///   (replacing it by a renamed file would destroy it);
/// - a folder, a block device or a socket is refused;
/// - otherwise a temporary file beside the target, flushed, given the old
///   file's permissions, is renamed over it.
pub fn write_atomically(path: &Path, text: &str) -> Result<(), SpeechSyncError> {
    use std::os::unix::fs::FileTypeExt;
    let io = |e| SpeechSyncError::Io(path.into(), e);
    if path.file_name().is_none() {
        return Err(SpeechSyncError::Config(format!(
            "{}: a file name was expected",
            path.display()
        )));
    }
    let target = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(real) => real,
            // A dangling link names the new file it points to.
            Err(_) => match std::fs::read_link(path) {
                Ok(to) if to.is_absolute() => to,
                Ok(to) => path.parent().unwrap_or(Path::new(".")).join(to),
                Err(e) => return Err(io(e)),
            },
        },
        _ => path.to_owned(),
    };
    let existing = std::fs::metadata(&target).ok();
    if let Some(meta) = &existing {
        let kind = meta.file_type();
        if kind.is_char_device() || kind.is_fifo() {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(io)?;
            return f.write_all(text.as_bytes()).map_err(io);
        }
        if !kind.is_file() {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a regular file (a folder, a block device or a socket)",
            )));
        }
    }
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = target.file_name().unwrap_or_default();
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        if let Some(meta) = &existing {
            f.set_permissions(meta.permissions())?;
        }
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, &target)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Reads `name` in `alphabet` as a viseme, for reference phone lists
/// (PocketSphinx writes ARPAbet with a trailing `_` in phone-as-word
/// alignments; `<sil>` and fillers are silence).
pub fn viseme_of_reference(alphabet: Alphabet, name: &str) -> VisemeClass {
    let name = name.trim_end_matches('_');
    viseme_of(alphabet, name).unwrap_or(VisemeClass::Silence)
}
