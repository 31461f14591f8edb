//! `facekit convert-stream IN OUT`: any FAP stream written the other way,
//! as ARKit blendshape weights, so MPEG-4 content drives ARKit rigs (Unreal,
//! Unity, three.js): a Live Link Face CSV take (`.csv`) or ARKit-named JSON
//! (`.json`).
//!
//! The stream is resampled by `player::Timeline` (masked-off FAPs hold
//! their value, as when playing), and each output frame's low-level FAPs
//! are inverted by fap-tracking's `ArkitMapping::unmap` (a bounded
//! least-squares fit of the 52 weights) and `unmap_angles` (head and eye
//! angles). The writers are fap-livelink's `export`. Visemes and
//! expressions (FAPs 1 and 2) have no ARKit shape: they are counted and
//! left out. The output is written whole or not at all.

use std::path::{Path, PathBuf};

use fap_source::FapFrame;
use fap_tracking::arkit::ArkitMapping;
use livelink::export::{ArkitFrame, ArkitJsonWriter, LiveLinkCsvWriter};
use player::{OutputFrame, RecordLimits, Timeline, TimelineError};

use crate::fail::{self, Kind, Result};

/// `facekit convert-stream`.
#[derive(clap::Args, Debug)]
pub struct ConvertStreamArgs {
    /// The FAP stream: a .fap or .fba file (or `demo`, or a plugin name with --config).
    pub input: String,
    /// OUT.csv (a Live Link Face take) or OUT.json (ARKit-named JSON).
    pub output: String,
    /// Output frame rate (default: the stream's own).
    #[arg(long)]
    pub fps: Option<f64>,
    /// Stop after this many seconds (needed for a live source).
    #[arg(long)]
    pub duration: Option<f64>,
    /// The CSV's first timecode, HH:MM:SS:FF[.fff] with FF counted at 60 fps.
    #[arg(long, default_value = "00:00:00:00")]
    pub timecode: String,
    /// The ARKit -> FAP mapping to invert (a file in fap-tracking's arkit.toml format;
    /// default: the shipped one).
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// A plugin source's configuration, JSON.
    #[arg(long)]
    pub config: Option<String>,
}

enum Format {
    Csv,
    Json,
}

/// An error while converting: the timeline's (the source), or the writer's.
enum ConvertError {
    Timeline(TimelineError),
    Write(std::io::Error),
    /// The stream gave no frames: nothing is written.
    Empty,
}

impl From<std::io::Error> for ConvertError {
    fn from(e: std::io::Error) -> Self {
        ConvertError::Write(e)
    }
}

/// The output being written, of either kind.
// One writer per run, on the stack: boxing the CSV writer's column order
// would buy nothing.
#[allow(clippy::large_enum_variant)]
enum Writer<'a> {
    Csv(LiveLinkCsvWriter<&'a mut dyn std::io::Write>),
    Json(ArkitJsonWriter<&'a mut dyn std::io::Write>),
}

impl Writer<'_> {
    fn write_frame(&mut self, frame: &ArkitFrame) -> Result<(), ConvertError> {
        match self {
            Writer::Csv(w) => w.write_frame(frame)?,
            Writer::Json(w) => w.write_frame(frame)?,
        }
        Ok(())
    }

    fn finish(self) -> Result<(), ConvertError> {
        match self {
            Writer::Csv(w) => w.finish().map(drop)?,
            Writer::Json(w) => w.finish().map(drop)?,
        }
        Ok(())
    }
}

impl From<TimelineError> for ConvertError {
    fn from(e: TimelineError) -> Self {
        ConvertError::Timeline(e)
    }
}

/// The ARKit frame of one output frame: its FAPs inverted.
fn arkit_frame(mapping: &ArkitMapping, f: &OutputFrame) -> ArkitFrame {
    let mut faps = FapFrame {
        time_us: f.time_us,
        ..FapFrame::default()
    };
    for n in 3..=fap_source::FapFrame::default().values.len() {
        // Every low-level FAP, as the state holds it (0 when never sent).
        faps.mask.set(n, true);
        faps.values[n - 1] = f.state.low[n - 1];
    }
    let (head, eyes) = mapping.unmap_angles(&faps);
    ArkitFrame {
        time_s: f.time_us as f64 * 1e-6,
        weights: mapping.unmap(&faps),
        head,
        eyes,
    }
}

/// `facekit convert-stream`.
pub fn run(args: &ConvertStreamArgs) -> Result<()> {
    let out = Path::new(&args.output);
    let format = match facekit_io::extension(out).as_deref() {
        Some("csv") => Format::Csv,
        Some("json") => Format::Json,
        _ => {
            return Err(fail::usage(format!(
                "{}: write a .csv (Live Link Face take) or a .json (ARKit-named JSON)",
                args.output
            )));
        }
    };
    let start_s = fap_tracking::blendshapes::timecode_seconds(&args.timecode).ok_or_else(|| {
        fail::usage(format!(
            "--timecode {}: expected HH:MM:SS:FF or HH:MM:SS:FF.fff (FF at 60 fps)",
            args.timecode
        ))
    })?;
    let mapping = match &args.mapping {
        None => ArkitMapping::default(),
        Some(path) => {
            crate::load::note_input(path);
            ArkitMapping::from_file(path).map_err(|e| {
                let kind = match e {
                    fap_tracking::mapping::MappingError::Io { .. } => Kind::Missing,
                    _ => Kind::Invalid,
                };
                fail::Failure::new(kind, e)
            })?
        }
    };
    let opened = crate::load::source(&args.input, args.config.as_deref())?;
    let label = opened.label.clone();
    let info = opened.source.info();
    let mut timeline = match args.fps {
        Some(fps) => {
            let (n, d) = fap_source::StreamInfo::fps_fraction(fps)
                .filter(|_| fps <= 1000.0)
                .ok_or_else(|| fail::usage(format!("--fps {fps:?}: give a rate in (0, 1000]")))?;
            Timeline::new(opened.source, n, d)
        }
        None => Timeline::at_source_rate(opened.source),
    }
    .map_err(|e| fail::runtime(format!("{label}: {e}")))?;
    let duration_s = match (args.duration, info.duration_us) {
        (Some(d), _) if d > 0.0 && d.is_finite() => Some(d),
        (Some(d), _) => {
            return Err(fail::usage(format!(
                "--duration {d}: give a positive number of seconds"
            )));
        }
        (None, Some(_)) => None,
        (None, None) => {
            return Err(fail::usage(format!(
                "{label} does not say how long it is: give --duration"
            )));
        }
    };
    let limits = RecordLimits {
        duration_s,
        ..RecordLimits::default()
    };
    let fps = timeline.info().fps();
    let inputs = crate::load::inputs();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    facekit_io::refuse_input_as_output(out, &inputs).map_err(crate::load::io_failure)?;
    if crate::commands::options().parents {
        facekit_io::create_parents(out).map_err(crate::load::io_failure)?;
    }
    let mut high_level = 0u64;
    let written = facekit_io::write_atomically_with(out, |w| {
        let mut count = |f: &OutputFrame| {
            if f.state.viseme_active() || f.state.expression_active() {
                high_level += 1;
            }
        };
        let mut writer = match format {
            Format::Csv => Writer::Csv(LiveLinkCsvWriter::new(w, start_s)?),
            Format::Json => Writer::Json(ArkitJsonWriter::new(w, fps)?),
        };
        let n = timeline.play(&limits, &mut |f: OutputFrame| {
            count(&f);
            writer.write_frame(&arkit_frame(&mapping, &f))
        })?;
        writer.finish()?;
        if n == 0 {
            Err(ConvertError::Empty)
        } else {
            Ok(n)
        }
    })
    .map_err(crate::load::io_failure)?;
    let frames = match written {
        Ok(n) => n,
        Err(ConvertError::Empty) => {
            return Err(fail::Failure::new(
                Kind::Invalid,
                anyhow::anyhow!("{label} gave no frames"),
            ));
        }
        Err(ConvertError::Timeline(TimelineError::Source(e))) => {
            return Err(crate::load::source_error(&label, e));
        }
        Err(ConvertError::Timeline(e)) => {
            return Err(fail::Failure::new(
                Kind::Invalid,
                anyhow::anyhow!("{label}: {e}"),
            ));
        }
        Err(ConvertError::Write(e)) => {
            return Err(fail::runtime(format!("writing {}: {e}", args.output)));
        }
    };
    if high_level > 0 {
        eprintln!(
            "note: {high_level} of {frames} frames carry visemes or expressions (FAPs 1-2), which \
             have no ARKit blendshape; only their low-level FAPs are written"
        );
    }
    say!(
        "wrote {}: {frames} frames at {fps:.3} fps, ARKit's 52 blendshapes and the head and eye angles",
        args.output
    );
    Ok(())
}
