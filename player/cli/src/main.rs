//! The `facekit` command: plays MPEG-4 facial animation on faces and writes
//! PNG frames, contact sheets and GLB files; imports, converts and inspects
//! face models; encodes and decodes FAP streams.
//!
//! Everything it does is library code (`fat`, `player`, `facekit-io`,
//! `facekit-render`, `facekit-gltf`, `fap-codec`, `fap-plugin-host`); this
//! binary parses the command line, shows progress and turns errors into exit
//! codes (see [`fail::Kind`]).

// Unsafe code only in `huge_pages` (the global allocator, which cannot be
// written without it).
#![deny(unsafe_code)]

/// `println!` that treats a closed stdout (`facekit info m.wrl | head`) as
/// the reader's choice: the run ends quietly instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::fail::write_stdout_line(format_args!($($arg)*))
    };
}

mod check;
mod clone;
mod commands;
mod compact;
mod compose;
mod convert_stream;
mod fail;
#[allow(unsafe_code)]
mod huge_pages;
mod load;
mod mix;
mod morphs;
mod output;
mod play_through;
mod say;
mod scene;
mod serve;
mod sync;
mod sync_plot;

use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  runtime error (an output could not be written, a plugin failed while playing)
  2  usage error (bad arguments, unknown output kind, bad --config JSON)
  3  an input file is malformed (the message says file:line:column)
  4  an input file or plugin does not exist or cannot be opened

MODEL is a facekit face model file (.wrl, .wrl.gz), a CANDIDE-3 .wfm, or `demo` (the built-in face); a .wrl that is not a face model is imported as a plain VRML97 scene (meshes only, no FDP); `convert SCENE.wrl OUT.glb` exports such a scene whole (every geometry node, materials, hierarchy, cameras, lights, animations), and `convert --batch IN_DIR OUT_DIR` a folder tree.
OUT decides what is written: a folder (ending in /) of PNG frames, a .png contact sheet, or a .glb.";

/// Plays MPEG-4 facial animation (FAP streams) on faces.
#[derive(Parser, Debug)]
#[command(name = "facekit", version, about, after_help = EXIT_CODES)]
pub struct Cli {
    /// Create the missing folders of an output (otherwise a missing folder is an error).
    #[arg(long, global = true)]
    pub parents: bool,
    /// Also let a model's urls (textures) name files in DIR (repeatable); by default they
    /// are confined to the model's own folder.
    #[arg(long = "allow-path", value_name = "DIR", global = true)]
    pub allow_path: Vec<std::path::PathBuf>,
    /// Do not print the warnings of loading (what lenient reading read past).
    #[arg(long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Show what a face model holds: meshes, transforms, FDP, FAPU, FATs.
    Info {
        /// The face model (a .wrl / .wrl.gz face model file, a .wfm, or `demo`).
        model: String,
    },
    /// Play a FAP source on a face and write frames, a contact sheet or a GLB.
    Play(PlayArgs),
    /// Say a text with a face: espeak-ng speech (the fap-espeak plugin, loaded at run time)
    /// and the visemes, expressions, blinks and head motion that go with it.
    Say(say::SayArgs),
    /// Make a face follow a recorded voice (the fap-speech-sync plugin, loaded at run time):
    /// MP4 with the recording's sound, GLB, frames, or a cue TSV.
    Sync(sync::SyncArgs),
    /// Serve the web player, a folder's face models and FAP/FBA streams, `POST /say` and a
    /// `/live` WebSocket over HTTP (loopback unless --bind).
    Serve(serve::ServeArgs),
    /// Render one still of a face (neutral, or with the FAPs given) to a PNG.
    Render(RenderArgs),
    /// Write a face model as GLB (morph targets, nodes) or as a face model file (.wrl, .wrl.gz).
    Convert {
        model: String,
        /// OUT.glb, OUT.wrl, OUT.wrl.gz, or OUT.vrm (a VRM 1.0 avatar: the Oculus visemes, the
        /// MPEG-4 expressions and the ARKit shapes bound to VRM expressions, on a minimal
        /// humanoid skeleton).
        out: String,
        /// Convert every VRML file under the folder MODEL to a GLB under the folder OUT.
        #[arg(long)]
        batch: bool,
        /// The GLB's morph targets: mpeg4 (one per FAT interval), arkit (the 52 ARKit
        /// blendshapes), oculus (the 15 OVR visemes, viseme_sil all zero) or all; baked from
        /// the FATs. arkit and oculus weights are not FAP-driven: a GLB animation (play
        /// --out x.glb) drives only the mpeg4 targets, and none is written with arkit/oculus.
        #[arg(long, default_value = "mpeg4", value_parser = morphs::CHOICES)]
        morphs: String,
        #[command(flatten)]
        compact: compact::CompactArgs,
        #[command(flatten)]
        scene: scene::SceneArgs,
    },
    /// Write a FAP stream (.fap, .fba) as ARKit blendshape weights: a Live Link Face CSV take
    /// (OUT.csv) or ARKit-named JSON (OUT.json), for ARKit rigs in Unreal, Unity, three.js.
    ConvertStream(convert_stream::ConvertStreamArgs),
    /// Import a face made elsewhere into a facekit face model file.
    Import(ImportArgs),
    /// Copy every FAT of a SOURCE face onto a TARGET face (Facial Motion Cloning), or make
    /// the cloning grid of several faces (--grid).
    Clone(clone::CloneArgs),
    /// Feature points (FDP): `fdp suggest` proposes them from a face's geometry.
    Fdp {
        #[command(subcommand)]
        command: clone::FdpCommand,
    },
    /// Compose a neutral face and morph target files (FAPs, visemes, expressions) into a face
    /// model with FATs.
    Compose(compose::ComposeArgs),
    /// Content-source plugins.
    Plugins {
        #[command(subcommand)]
        command: PluginsCommand,
    },
    /// Encode a .fap text file as an FBA bitstream (.fba).
    Encode {
        input: String,
        output: String,
        /// fap_quant, 0..=31: the quantiser step is QP x fap_quant; 0 is lossless.
        #[arg(long, default_value_t = 1)]
        quant: u8,
        /// Start an intra frame at least every N frames (0: only where needed).
        #[arg(long, default_value_t = 0)]
        intra_period: u32,
    },
    /// Decode an FBA bitstream (.fba) to a .fap text file.
    Decode { input: String, output: String },
    /// Check VRML97 / X3D classic files: every warning and error as file:line:column with
    /// the source line (lenient reading, as info/convert/import load; --strict: by the standard).
    Check(check::CheckArgs),
    /// The main job on the built-in default: the demo face played by the
    /// demo sequence, written as a GLB, PNG frames and a contact sheet.
    Demo {
        /// The folder to write into.
        #[arg(long, default_value = "facekit-demo")]
        out: String,
        /// Frame width and height in pixels.
        #[arg(long, default_value_t = 384)]
        size: u32,
    },
}

#[derive(Subcommand, Debug)]
pub enum PluginsCommand {
    /// List the plugins on the search path (FACEKIT_PLUGIN_PATH, then the build's own folders).
    List,
}

#[derive(Args, Debug)]
pub struct Look {
    /// Frame width and height in pixels (WIDTH or WIDTHxHEIGHT).
    #[arg(long, default_value = "384")]
    pub size: String,
    /// Samples per pixel along each axis (1 = no anti-aliasing).
    #[arg(long, default_value_t = 2)]
    pub supersampling: u32,
}

#[derive(Args, Debug)]
pub struct PlayArgs {
    pub model: String,
    /// `demo`, a .fap / .fba file, or a plugin name or path.
    #[arg(long)]
    pub source: String,
    /// The plugin's configuration, JSON.
    #[arg(long)]
    pub config: Option<String>,
    /// Output frame rate (default: the source's).
    #[arg(long)]
    pub fps: Option<f64>,
    /// Stop after this many seconds (needed for endless live sources).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Frames on a contact sheet.
    #[arg(long, default_value_t = 16)]
    pub sheet_frames: usize,
    /// The most frames a GLB animation or an MP4 video may hold (both are
    /// made from a recording of the whole play); a longer play is an error
    /// that says so. Frames and contact sheets stream and take any length.
    #[arg(long, default_value_t = 100_000)]
    pub max_frames: u64,
    /// Where to write: a folder/ of PNG frames, a .png contact sheet, a .glb, or a .mp4 video
    /// (H.264, with the source's sound as AAC; through ffmpeg).
    #[arg(long)]
    pub out: String,
    #[command(flatten)]
    pub look: Look,
    // --quantize, --meshopt, --compact for --out x.glb.
    #[command(flatten)]
    pub compact: compact::CompactArgs,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    pub model: String,
    /// Low-level FAP values, e.g. `--fap 3=400 --fap open_jaw=400`.
    #[arg(long = "fap", value_name = "FAP=VALUE")]
    pub faps: Vec<String>,
    /// A viseme at full weight (1..=14 or its name, e.g. viseme_aa).
    #[arg(long)]
    pub viseme: Option<String>,
    /// An expression at full intensity (1..=6 or its name, e.g. joy).
    #[arg(long)]
    pub expression: Option<String>,
    /// The PNG to write.
    #[arg(long)]
    pub out: String,
    #[command(flatten)]
    pub look: Look,
}

#[derive(Args, Debug)]
pub struct ImportArgs {
    #[command(subcommand)]
    pub kind: ImportKind,
}

#[derive(Subcommand, Debug)]
pub enum ImportKind {
    /// A CANDIDE-3 .wfm file.
    Candide3 {
        wfm: String,
        /// OUT.wrl, OUT.wrl.gz (or OUT.glb).
        #[arg(long)]
        out: String,
    },
    /// OBJ meshes, optionally with an FDP (a visage text .fdp or an Xface XML .fdp).
    Obj {
        /// The OBJ files (for an Xface FDP, named as its submeshes).
        #[arg(required = true)]
        objs: Vec<String>,
        /// The FDP file.
        #[arg(long)]
        fdp: Option<String>,
        #[arg(long)]
        out: String,
    },
    /// A plain VRML97 scene (.wrl, .wrl.gz): its IndexedFaceSet Shapes as meshes.
    Vrml {
        wrl: String,
        /// OUT.wrl, OUT.wrl.gz (or OUT.glb).
        #[arg(long)]
        out: String,
    },
    /// A Wild Magic MorphFaces folder (M0BasePosNor.txt, SharedTexTri.txt, ...).
    Morphfaces {
        dir: String,
        #[arg(long)]
        out: String,
    },
}

fn main() -> ExitCode {
    huge_pages::return_freed_blocks();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with 0; usage errors exit with 2.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() {
                fail::Kind::Usage.code()
            } else {
                0
            });
        }
    };
    // An interrupted run leaves no temporary file or folder behind: the
    // outputs are only ever replaced whole, so removing what is unfinished
    // is all there is to clean.
    let _ = ctrlc::set_handler(|| {
        facekit_io::remove_unfinished_outputs();
        std::process::exit(130);
    });
    check::set_quiet(cli.quiet);
    commands::set_options(commands::Options {
        parents: cli.parents,
        allow: cli.allow_path.clone(),
    });
    match commands::run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("{failure}");
            failure.exit_code()
        }
    }
}
