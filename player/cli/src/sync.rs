//! `facekit sync`: a face that follows a recorded voice, through the
//! `fap-speech-sync` plugin (loaded at run time, never linked: it links
//! libespeak-ng, GPL-3.0-or-later).
//!
//! A video, a GLB or frames are `play --source fap-speech-sync` with a
//! configuration made from the arguments, as `say` is; a cue list
//! (`--out cues.tsv`) is written by the plugin itself (its `cues_tsv` key:
//! a temporary file renamed over the output, so whole or not at all),
//! because only the plugin knows the phonemes behind the frames.

use std::path::{Path, PathBuf};

use crate::fail::{self, Result};

/// The plugin `sync` loads (`libfap_speech_sync.so` on the plugin path).
pub const SPEECH_SYNC_PLUGIN: &str = "fap-speech-sync";

/// `facekit sync`.
#[derive(clap::Args, Clone, Debug)]
pub struct SyncArgs {
    /// The recording (WAV, any rate and channel count).
    pub wav: PathBuf,
    /// What is said (for the align and recognise modes).
    #[arg(long, conflicts_with = "text_file")]
    pub text: Option<String>,
    /// A UTF-8 file holding what is said.
    #[arg(long)]
    pub text_file: Option<PathBuf>,
    /// recognise (PocketSphinx), align (espeak-ng + DTW, needs the text) or energy (no text,
    /// real time). Default: align with a text, else energy.
    #[arg(long, value_parser = ["recognise", "align", "energy"])]
    pub mode: Option<String>,
    /// The face (a face model file or `demo`); not needed for --out cues.tsv.
    #[arg(long)]
    pub model: Option<String>,
    /// Where to write: talk.mp4 (with the recording's sound), talk.glb (and talk.wav beside
    /// it), frames/, or cues.tsv (start, end, phoneme, viseme, Rhubarb shape).
    #[arg(long)]
    pub out: String,
    /// The espeak-ng voice the align mode says the text with.
    #[arg(long, default_value = "en-us")]
    pub voice: String,
    /// The energy mode's lookahead in milliseconds.
    #[arg(long, default_value_t = 20)]
    pub lookahead_ms: u32,
    /// Frames a second.
    #[arg(long, default_value_t = 25.0)]
    pub fps: f64,
    /// Frame width and height in pixels (WIDTH or WIDTHxHEIGHT).
    #[arg(long, default_value = "384")]
    pub size: String,
    /// Samples per pixel along each axis (1 = no anti-aliasing).
    #[arg(long, default_value_t = 2)]
    pub supersampling: u32,
    /// Also draw a timeline PNG: the waveform, the --reference phones, and the visemes each
    /// mode finds (align and recognise with a text, energy always).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Reference phones for the timeline: PocketSphinx `-time` output (e.g. a phone forced
    /// alignment).
    #[arg(long, requires = "plot")]
    pub reference: Option<PathBuf>,
}

/// The plugin configuration of `args`, with `cues_tsv` if given.
pub(crate) fn config(args: &SyncArgs, cues_tsv: Option<&Path>) -> Result<String> {
    let absolute = |p: &Path| {
        std::path::absolute(p)
            .map(|p| json_string(&p.to_string_lossy()))
            .map_err(|e| fail::usage(format!("{}: {e}", p.display())))
    };
    let mut config = format!(
        "{{\"wav\": {}, \"voice\": {}, \"fps\": {}, \"lookahead_ms\": {}",
        absolute(&args.wav)?,
        json_string(&args.voice),
        args.fps,
        args.lookahead_ms
    );
    if let Some(mode) = &args.mode {
        config += &format!(", \"mode\": {}", json_string(mode));
    }
    if let Some(text) = &args.text {
        config += &format!(", \"transcript\": {}", json_string(text));
    }
    if let Some(file) = &args.text_file {
        config += &format!(", \"transcript_file\": {}", absolute(file)?);
    }
    if let Some(path) = cues_tsv {
        config += &format!(", \"cues_tsv\": {}", absolute(path)?);
    }
    config.push('}');
    Ok(config)
}

/// `s` as a JSON string literal.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn is_tsv(out: &str) -> bool {
    facekit_io::extension(Path::new(out)).as_deref() == Some("tsv")
}

/// Runs `sync`.
pub fn run(args: &SyncArgs) -> Result<()> {
    let plot = match &args.plot {
        Some(p) => {
            let mut inputs = vec![args.wav.as_path()];
            inputs.extend(args.reference.as_deref());
            inputs.extend(args.text_file.as_deref());
            Some(crate::sync_plot::check_out(p, &inputs)?)
        }
        None => None,
    };
    run_output(args)?;
    if let Some(p) = plot {
        crate::sync_plot::write(args, &p, args.reference.as_deref())?;
    }
    Ok(())
}

/// The main output of `sync`.
fn run_output(args: &SyncArgs) -> Result<()> {
    if is_tsv(&args.out) {
        return write_cues(args);
    }
    let Some(model) = &args.model else {
        return Err(fail::usage(format!(
            "sync --out {}: --model is needed for a video, a GLB or frames (or write cues.tsv)",
            args.out
        )));
    };
    crate::play_through::play_through(&crate::play_through::PlayLine {
        command: "sync",
        model,
        source: SPEECH_SYNC_PLUGIN,
        config: &config(args, None)?,
        fps: args.fps,
        out: &args.out,
        size: &args.size,
        supersampling: args.supersampling,
        compact: &crate::compact::CompactArgs::default(),
    })
}

/// `--out cues.tsv`: the plugin writes the cues as it is made.
fn write_cues(args: &SyncArgs) -> Result<()> {
    let out = PathBuf::from(&args.out);
    // The transcript is an input too: cues written over it would destroy it.
    let mut inputs = vec![args.wav.as_path()];
    inputs.extend(args.text_file.as_deref());
    facekit_io::refuse_input_as_output(&out, &inputs).map_err(crate::load::io_failure)?;
    if crate::commands::options().parents {
        facekit_io::create_parents(&out).map_err(crate::load::io_failure)?;
    }
    // The plugin writes its cues into a scratch folder of ours (which an
    // interrupted run removes), and the cues reach the output by the same
    // rules as every other output: links followed, devices and FIFOs
    // written in place, permissions kept, nothing half-written.
    // The output's rules are checked before the plugin runs.
    let scratch = facekit_io::ScratchDir::new().map_err(crate::load::io_failure)?;
    let cues = scratch.path().join("cues.tsv");
    let config = config(args, Some(&cues))?;
    let (opened, lines) = facekit_io::write_atomically_with(&out, |w| -> Result<_> {
        let opened = crate::load::source(SPEECH_SYNC_PLUGIN, Some(&config))?;
        let bytes = fail::read_file(&cues)?;
        w.write_all(&bytes)
            .map_err(|e| fail::runtime(format!("cannot write {}: {e}", out.display())))?;
        Ok((opened, bytes.iter().filter(|&&b| b == b'\n').count()))
    })
    .map_err(crate::load::io_failure)??;
    say!(
        "wrote {} ({lines} cues from {})",
        out.display(),
        opened.label
    );
    Ok(())
}
