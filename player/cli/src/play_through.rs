//! `say` and `sync` are `play` with a plugin source: their arguments become
//! a `play` line, parsed like the user's own, so that every default and
//! check of `play` holds for them too and both take play's one path.

use crate::fail::{self, Result};

/// A `play` line for a plugin source: what `say` and `sync` pass on.
pub struct PlayLine<'a> {
    /// The command asking (`say`, `sync`): its usage errors are named so.
    pub command: &'a str,
    /// The face (a face model file or `demo`).
    pub model: &'a str,
    /// The plugin's name on the search path.
    pub source: &'a str,
    /// The plugin's JSON configuration.
    pub config: &'a str,
    /// `--fps`, `--out`, `--size` and `--supersampling` as the user gave them.
    pub fps: f64,
    /// See [`PlayLine::fps`].
    pub out: &'a str,
    /// See [`PlayLine::fps`].
    pub size: &'a str,
    /// See [`PlayLine::fps`].
    pub supersampling: u32,
    /// A GLB's compaction (`--quantize`, `--meshopt`, `--compact`), passed on
    /// as given.
    pub compact: &'a crate::compact::CompactArgs,
}

/// Runs `facekit play MODEL --source SOURCE --config CONFIG --fps --out
/// --size --supersampling [--quantize --meshopt --compact]` from `line`.
pub fn play_through(line: &PlayLine) -> Result<()> {
    let fps = line.fps.to_string();
    let supersampling = line.supersampling.to_string();
    let mut argv = vec![
        "facekit",
        "play",
        line.model,
        "--source",
        line.source,
        "--config",
        line.config,
        "--fps",
        &fps,
        "--out",
        line.out,
        "--size",
        line.size,
        "--supersampling",
        &supersampling,
    ];
    argv.extend(line.compact.args());
    let cli = <crate::Cli as clap::Parser>::try_parse_from(argv)
        .map_err(|e| fail::usage(format!("{}: {e}", line.command)))?;
    crate::commands::run(cli.command)
}
