//! `facekit sync ... --plot timeline.png`: a picture of what each mode
//! found in a recording, for a person to read: the waveform, the reference
//! phones when given (`--reference`, PocketSphinx's `-time` output such as
//! the corpus's `phones_forced.txt`), and one row of visemes per mode, each
//! cue a box in its viseme's colour with the viseme's name, on one time
//! axis, with a legend.
//!
//! The modes run through the `fap-speech-sync` plugin, as `sync` does, each
//! writing its cue list to a temporary file that is read back and removed.
//! Labels are drawn with DejaVu Sans Mono (Debian's `fonts-dejavu-core`),
//! read at run time; the picture is written whole or not at all.

use std::path::{Path, PathBuf};

use ab_glyph::{Font, FontVec, PxScale, ScaleFont};
use facekit_render::Image;
use fap_lipsync::{Alphabet, VisemeClass, viseme_of};

use crate::fail::{self, Result};
use crate::sync::SyncArgs;

/// Where Debian puts the font the labels are drawn with.
pub const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf";

const WIDTH: u32 = 1800;
const LEFT: u32 = 190;
const RIGHT: u32 = 20;
const ROW: u32 = 46;
const WAVE: u32 = 120;
const BACKGROUND: [u8; 3] = [250, 250, 247];
const INK: [u8; 3] = [30, 30, 30];

/// One row of the timeline: a label and its timed visemes (seconds).
struct Row {
    label: String,
    cues: Vec<(f64, f64, VisemeClass)>,
}

/// A colour per viseme class, far apart for neighbours in the table.
fn colour(v: VisemeClass) -> [u8; 3] {
    const COLOURS: [[u8; 3]; 15] = [
        [225, 225, 225], // silence
        [214, 39, 40],   // PP
        [255, 127, 14],  // FF
        [188, 189, 34],  // TH
        [140, 86, 75],   // DD
        [127, 127, 127], // kk
        [227, 119, 194], // CH
        [148, 103, 189], // SS
        [23, 190, 207],  // nn
        [44, 160, 44],   // RR
        [31, 119, 180],  // aa
        [152, 223, 138], // E
        [255, 187, 120], // I
        [174, 199, 232], // O
        [197, 176, 213], // U
    ];
    COLOURS[usize::from(v.number())]
}

/// Short viseme names for the boxes (`aa`, `PP`, `sil`).
fn short(v: VisemeClass) -> &'static str {
    match v {
        VisemeClass::Silence => "sil",
        other => other.name().trim_start_matches("viseme_"),
    }
}

/// The recording's samples (mono, mixed) and rate, for the waveform.
fn read_wav(path: &Path) -> Result<(Vec<f32>, u32)> {
    let reader = hound::WavReader::open(path)
        .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", path.display())))?;
    let spec = reader.spec();
    let channels = usize::from(spec.channels.max(1));
    let scale = match spec.sample_format {
        hound::SampleFormat::Int => 1.0 / (1u64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f32,
        hound::SampleFormat::Float => 1.0,
    };
    let samples: Vec<f32> = match spec.sample_format {
        hound::SampleFormat::Int => reader
            .into_samples::<i32>()
            .map(|s| s.map(|v| v as f32 * scale))
            .collect::<std::result::Result<_, _>>(),
        hound::SampleFormat::Float => reader.into_samples::<f32>().collect(),
    }
    .map_err(|e| fail::invalid(anyhow::anyhow!("{}: {e}", path.display())))?;
    let mono = samples
        .chunks(channels)
        .map(|c| c.iter().sum::<f32>() / c.len() as f32)
        .collect();
    Ok((mono, spec.sample_rate.max(1)))
}

/// The reference phones of a PocketSphinx `-time` file, as visemes.
fn read_reference(path: &Path) -> Result<Row> {
    let bytes = fail::read_file(path)?;
    let name = path.display().to_string();
    let mut cues = Vec::new();
    for seg in fap_lipsync::readers::PocketSphinxReader::new(&bytes[..], &name) {
        let seg = seg
            .map_err(|e| fail::invalid(anyhow::anyhow!("{e}")))?
            .value;
        let phone = seg.to_phoneme();
        let v = viseme_of(Alphabet::Arpabet, &phone.phoneme).unwrap_or(VisemeClass::Silence);
        cues.push((seg.start_us as f64 / 1e6, seg.end_us as f64 / 1e6, v));
    }
    Ok(Row {
        label: "reference".to_owned(),
        cues,
    })
}

/// The cues of one mode, through the plugin and a temporary cue list.
fn mode_row(args: &SyncArgs, mode: &str, scratch: &Path) -> Result<Row> {
    let tsv = scratch.join(format!("{mode}.tsv"));
    let mut args_for_mode = args.clone();
    args_for_mode.mode = Some(mode.to_owned());
    let config = crate::sync::config(&args_for_mode, Some(&tsv))?;
    crate::load::source(crate::sync::SPEECH_SYNC_PLUGIN, Some(&config))?;
    let text = String::from_utf8_lossy(&fail::read_file(&tsv)?).into_owned();
    let mut cues = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split('\t').collect();
        let parsed = (f.len() >= 4)
            .then(|| {
                let v = if f[3] == "sil" {
                    Some(VisemeClass::Silence)
                } else {
                    VisemeClass::ALL
                        .iter()
                        .copied()
                        .find(|v| v.name() == f[3] || short(*v) == f[3])
                };
                Some((f[0].parse::<f64>().ok()?, f[1].parse::<f64>().ok()?, v?))
            })
            .flatten();
        let cue = parsed.ok_or_else(|| {
            fail::runtime(format!(
                "{}:{}: the plugin's cue line is not `start end phoneme viseme shape`: {line:?}",
                tsv.display(),
                n + 1
            ))
        })?;
        cues.push(cue);
    }
    Ok(Row {
        label: mode.to_owned(),
        cues,
    })
}

struct Canvas {
    image: Image,
    font: FontVec,
}

impl Canvas {
    fn fill(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, rgb: [u8; 3]) {
        let (w, h) = (self.image.width as i64, self.image.height as i64);
        for y in y0.max(0)..y1.min(h) {
            for x in x0.max(0)..x1.min(w) {
                let i = ((y * w + x) * 3) as usize;
                self.image.rgb[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }

    /// Text with its top-left corner at (x, y), `px` high; returns its width.
    fn text(&mut self, x: f32, y: f32, px: f32, s: &str, rgb: [u8; 3]) -> f32 {
        let scale = PxScale::from(px);
        let font = self.font.as_scaled(scale);
        let mut caret = x;
        let (w, h) = (self.image.width as i64, self.image.height as i64);
        for c in s.chars() {
            let id = font.glyph_id(c);
            let glyph =
                id.with_scale_and_position(scale, ab_glyph::point(caret, y + font.ascent()));
            caret += font.h_advance(id);
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            outline.draw(|gx, gy, cov| {
                let (px, py) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
                if px < 0 || py < 0 || px >= w || py >= h {
                    return;
                }
                let i = ((py * w + px) * 3) as usize;
                for (px, &ink) in self.image.rgb[i..i + 3].iter_mut().zip(&rgb) {
                    let old = f32::from(*px);
                    *px = (old + (f32::from(ink) - old) * cov.min(1.0)) as u8;
                }
            });
        }
        caret - x
    }

    fn text_width(&self, px: f32, s: &str) -> f32 {
        let font = self.font.as_scaled(PxScale::from(px));
        s.chars().map(|c| font.h_advance(font.glyph_id(c))).sum()
    }
}

/// Writes the timeline of `args`'s recording to `out`.
pub fn write(args: &SyncArgs, out: &Path, reference: Option<&Path>) -> Result<()> {
    let font_bytes = std::fs::read(FONT).map_err(|e| {
        fail::runtime(format!(
            "--plot: the labels need {FONT} (Debian package fonts-dejavu-core): {e}"
        ))
    })?;
    let font = FontVec::try_from_vec(font_bytes)
        .map_err(|e| fail::runtime(format!("--plot: {FONT}: {e}")))?;
    let (samples, rate) = read_wav(&args.wav)?;
    let duration = (samples.len() as f64 / f64::from(rate)).max(1e-3);

    let mut rows = Vec::new();
    if let Some(r) = reference {
        rows.push(read_reference(r)?);
    }
    let scratch = std::env::temp_dir().join(format!("facekit-sync-plot-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)
        .map_err(|e| fail::runtime(format!("{}: {e}", scratch.display())))?;
    let has_text = args.text.is_some() || args.text_file.is_some();
    let modes: &[&str] = if has_text {
        &["align", "recognise", "energy"]
    } else {
        &["recognise", "energy"]
    };
    let made: Result<Vec<Row>> = modes.iter().map(|m| mode_row(args, m, &scratch)).collect();
    let _ = std::fs::remove_dir_all(&scratch);
    rows.extend(made?);

    let legend_rows = 2u32;
    let height = 60 + WAVE + 30 + ROW * rows.len() as u32 + 30 + 28 * legend_rows + 20;
    let mut c = Canvas {
        image: Image::filled(WIDTH, height, BACKGROUND),
        font,
    };
    let plot_w = (WIDTH - LEFT - RIGHT) as f64;
    let x_of = |t: f64| LEFT as f64 + t / duration * plot_w;
    let title = format!(
        "{}  ({:.2} s, {} Hz){}",
        args.wav.file_name().unwrap_or_default().to_string_lossy(),
        duration,
        rate,
        args.text
            .as_deref()
            .map(|t| format!("  \"{t}\""))
            .unwrap_or_default()
    );
    c.text(12.0, 14.0, 22.0, &title, INK);

    // The waveform: min/max per pixel column.
    let top = 60i64;
    let mid = top + i64::from(WAVE) / 2;
    c.text(12.0, mid as f32 - 10.0, 16.0, "waveform", INK);
    // Scaled to the loudest sample, so a quiet recording still shows.
    let peak = samples.iter().fold(1e-6f32, |m, s| m.max(s.abs()));
    let per_px = samples.len() as f64 / plot_w;
    for px in 0..plot_w as usize {
        let a = (px as f64 * per_px) as usize;
        let b = (((px + 1) as f64 * per_px) as usize).clamp(a + 1, samples.len().max(a + 1));
        let window = &samples[a.min(samples.len())..b.min(samples.len())];
        let (lo, hi) = window.iter().fold((0.0f32, 0.0f32), |(l, h), &s| {
            (l.min(s / peak), h.max(s / peak))
        });
        let half = f32::from(WAVE as u16) / 2.0 - 2.0;
        let x = LEFT as i64 + px as i64;
        c.fill(
            x,
            mid - (hi.clamp(-1.0, 1.0) * half) as i64,
            x + 1,
            mid - (lo.clamp(-1.0, 1.0) * half) as i64 + 1,
            [70, 90, 120],
        );
    }
    // The time axis, a tick each half second (each second past 20 s).
    let axis = top + i64::from(WAVE) + 4;
    c.fill(LEFT as i64, axis, (WIDTH - RIGHT) as i64, axis + 1, INK);
    let step = if duration > 20.0 { 1.0 } else { 0.5 };
    let mut t = 0.0;
    while t <= duration + 1e-9 {
        let x = x_of(t) as i64;
        c.fill(x, axis, x + 1, axis + 6, INK);
        c.text(
            x as f32 + 2.0,
            axis as f32 + 6.0,
            14.0,
            &format!("{t:.1}s"),
            INK,
        );
        t += step;
    }

    // The rows.
    let mut y = axis + 30;
    for row in &rows {
        c.text(12.0, y as f32 + 12.0, 16.0, &row.label, INK);
        for &(s, e, v) in &row.cues {
            let (x0, x1) = (x_of(s) as i64, (x_of(e) as i64).max(x_of(s) as i64 + 1));
            c.fill(x0, y + 4, x1, y + i64::from(ROW) - 4, colour(v));
            c.fill(x0, y + 4, x0 + 1, y + i64::from(ROW) - 4, [255, 255, 255]);
            let name = short(v);
            if (x1 - x0) as f32 > c.text_width(13.0, name) + 4.0 {
                c.text(x0 as f32 + 2.0, y as f32 + 14.0, 13.0, name, INK);
            }
        }
        y += i64::from(ROW);
    }

    // The legend.
    y += 14;
    let mut x = LEFT as f32;
    for (k, v) in VisemeClass::ALL.iter().enumerate() {
        if k == 8 {
            x = LEFT as f32;
            y += 28;
        }
        c.fill(x as i64, y, x as i64 + 22, y + 18, colour(*v));
        let w = c.text(x + 28.0, y as f32 + 1.0, 15.0, v.name(), INK);
        x += 28.0 + w + 26.0;
    }

    let png = c
        .image
        .to_png()
        .map_err(|e| fail::runtime(format!("--plot: {e}")))?;
    facekit_io::write_atomically(out, &png).map_err(crate::load::io_failure)?;
    say!(
        "wrote {} ({} rows: {})",
        out.display(),
        rows.len(),
        rows.iter()
            .map(|r| r.label.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// The `--plot` path checked before any work: a .png that is not an input.
pub fn check_out(out: &Path, inputs: &[&Path]) -> Result<PathBuf> {
    if facekit_io::extension(out).as_deref() != Some("png") {
        return Err(fail::usage(format!(
            "--plot {}: the timeline is a .png",
            out.display()
        )));
    }
    facekit_io::refuse_input_as_output(out, inputs).map_err(crate::load::io_failure)?;
    Ok(out.to_owned())
}
