//! Speech synchronisation (fap-speech-sync), measured: accuracy per mode
//! and real-time factor on one core.
//!
//! 1. On `corpus/speech/pocketsphinx/librivox_0880.wav`: phone onset error
//!    (median, 90th percentile) against PocketSphinx's phone-forced
//!    alignment `librivox_0880.phones_forced.txt`. The hypothesis and the
//!    reference are paired by an edit-distance alignment of their viseme
//!    sequences (silences left out), and each pair's onsets compared.
//! 2. The same on espeak-ng-synthesised sentences said at 125 words a
//!    minute, whose phoneme times are known exactly (the align mode's own
//!    reference is said at 175).
//! 3. Agreement with Rhubarb Lip Sync's cues (`corpus/speech/rhubarb/
//!    librivox_0880.tsv`) every 10 ms after mapping both to Rhubarb's nine
//!    shapes ([`fap_speech_sync::cues::rhubarb_shape`]); the forced
//!    alignment's own agreement is the ceiling to read it against.
//! 4. Real-time factor of each mode on one core (the process pinned to
//!    CPU 0): recording length / (time to make the source + pull every
//!    frame), median of the runs. Goals: recogniser >= 10x, energy >= 500x.
//!
//! Run: `FACEKIT_CORPUS=/path/to/corpus cargo run --release -p facekit-bench --bin speech_sync`
//! (`-- --quick` for one run each). This binary links fap-speech-sync and
//! so libespeak-ng (GPL-3.0-or-later); it is a benchmark, never published.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fap_lipsync::{Alphabet, VisemeClass};
use fap_source::{FapSource, Pull};
use fap_speech_sync::cues::{self, Cue, rhubarb_shape, viseme_of_reference};
use fap_speech_sync::{AlignOptions, Config, Mode, Speech, SpeechSyncSource};

const SENTENCES: [&str; 4] = [
    "He was not an ill disposed young man.",
    "The family of Dashwood had long been settled in Sussex.",
    "Their estate was large, and their residence was at Norland Park.",
    "She was sensible and clever, but eager in everything.",
];

fn main() -> Result<()> {
    let quick = std::env::args().any(|a| a == "--quick");
    let corpus = PathBuf::from(
        std::env::var("FACEKIT_CORPUS").unwrap_or_else(|_| "../shared/corpus".into()),
    );
    let ps = corpus.join("speech/pocketsphinx");
    let wav = ps.join("librivox_0880.wav");
    if !wav.is_file() {
        bail!("{} not found: set FACEKIT_CORPUS", wav.display());
    }
    pin_to_cpu0()?;
    let transcript = "he was not an ill disposed young man";
    let reference = read_forced(&ps.join("librivox_0880.phones_forced.txt"))?;
    let rhubarb = read_rhubarb(&corpus.join("speech/rhubarb/librivox_0880.tsv"))?;
    let speech = Speech::read(&wav)?;
    let seconds = speech.samples.len() as f64 / 16_000.0;
    println!(
        "librivox_0880.wav: {seconds:.2} s; reference: {} phones",
        reference.len()
    );
    println!();
    println!(
        "| mode | LibriVox onset error median / p90 (ms), pairs | espeak-ng sentences median / p90 (ms), pairs | Rhubarb agreement | real time on one core |"
    );
    println!("|---|---|---|---|---|");
    let runs = if quick { 1 } else { 5 };
    for mode in Mode::ALL {
        let text = (mode != Mode::Energy).then_some(transcript);
        let row = (|| -> Result<String> {
            let (hyp, rtf) = run_mode(mode, &wav, &speech, text, runs)?;
            let lib = onset_errors(&reference, &hyp);
            let agree = agreement(&hyp, &rhubarb, speech_duration_us(&speech));
            let mut synth_errors = Vec::new();
            for s in SENTENCES {
                let (recording, truth) = fap_speech_sync::synthesize_reference(
                    s,
                    &AlignOptions {
                        rate: 125,
                        ..AlignOptions::default()
                    },
                )?;
                let path = std::env::temp_dir()
                    .join(format!("speech-sync-bench-{}.wav", std::process::id()));
                write_wav(&path, &recording.samples)?;
                let (h, _) = run_mode(
                    mode,
                    &path,
                    &recording,
                    (mode != Mode::Energy).then_some(s),
                    1,
                )?;
                let truth: Vec<Cue> = cues::cues_of_timing(&fap_speech_sync::Timing {
                    alphabet: Alphabet::Ipa,
                    phonemes: truth,
                });
                synth_errors.extend(onset_errors(&truth, &h));
                std::fs::remove_file(&path).ok();
            }
            Ok(format!(
                "| {} | {} | {} | {:.1} % | {:.0}x |",
                mode,
                summary(&lib),
                summary(&synth_errors),
                agree * 100.0,
                rtf
            ))
        })();
        match row {
            Ok(r) => println!("{r}"),
            Err(e) => println!("| {mode} | n/a: {e:#} | | | |"),
        }
    }
    let forced: Vec<Cue> = reference.clone();
    println!(
        "| (PocketSphinx forced alignment itself) | 0 / 0 | | {:.1} % | |",
        agreement(&forced, &rhubarb, speech_duration_us(&speech)) * 100.0
    );
    Ok(())
}

fn speech_duration_us(s: &Speech) -> i64 {
    s.duration_us()
}

/// The cues a mode finds on `wav` and its real-time factor (median of `runs`).
fn run_mode(
    mode: Mode,
    wav: &Path,
    speech: &Speech,
    text: Option<&str>,
    runs: usize,
) -> Result<(Vec<Cue>, f64)> {
    let mut config = Config::new(wav);
    config.mode = Some(mode);
    config.transcript = text.map(str::to_owned);
    let mut times = Vec::new();
    let mut found = Vec::new();
    for _ in 0..runs.max(1) {
        let t0 = Instant::now();
        let read = Speech::read(wav)?;
        let mut source = SpeechSyncSource::new(&config, &read)?;
        let mut frames = 0u64;
        while let Pull::Frame(_) = source.pull()? {
            frames += 1;
        }
        times.push(t0.elapsed().as_secs_f64());
        anyhow::ensure!(frames > 0, "{mode}: no frames");
        found = match source.timing() {
            Some(t) => cues::cues_of_timing(t),
            None => {
                let mut c = config.clone();
                c.fps = 100.0;
                let mut again = SpeechSyncSource::new(&c, speech)?;
                cues::cues_of_frames(&mut again)?
            }
        };
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    Ok((found, speech.duration_us() as f64 / 1e6 / median))
}

/// Onset errors (ms) of hypothesis cues paired with reference cues by an
/// edit-distance alignment of their viseme sequences, silences left out.
fn onset_errors(reference: &[Cue], hyp: &[Cue]) -> Vec<f64> {
    let r: Vec<&Cue> = reference
        .iter()
        .filter(|c| c.viseme != VisemeClass::Silence)
        .collect();
    let h: Vec<&Cue> = hyp
        .iter()
        .filter(|c| c.viseme != VisemeClass::Silence)
        .collect();
    let (n, m) = (r.len(), h.len());
    if n == 0 || m == 0 {
        return Vec::new();
    }
    // Cost: substitution 1 (0 for the same viseme) plus a time term, so that
    // among equal edit costs the pairing nearest in time wins.
    let sub = |i: usize, j: usize| -> f64 {
        let same = if r[i].viseme == h[j].viseme { 0.0 } else { 1.0 };
        same + ((r[i].start_us - h[j].start_us).abs() as f64 / 1e6).min(1.0)
    };
    let mut d = vec![vec![0f64; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i as f64;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j as f64;
    }
    for i in 1..=n {
        for j in 1..=m {
            d[i][j] = (d[i - 1][j - 1] + sub(i - 1, j - 1))
                .min(d[i - 1][j] + 1.0)
                .min(d[i][j - 1] + 1.0);
        }
    }
    let (mut i, mut j) = (n, m);
    let mut errors = Vec::new();
    while i > 0 && j > 0 {
        if (d[i][j] - (d[i - 1][j - 1] + sub(i - 1, j - 1))).abs() < 1e-9 {
            errors.push((h[j - 1].start_us - r[i - 1].start_us).abs() as f64 / 1000.0);
            i -= 1;
            j -= 1;
        } else if (d[i][j] - (d[i - 1][j] + 1.0)).abs() < 1e-9 {
            i -= 1;
        } else {
            j -= 1;
        }
    }
    errors
}

fn summary(errors: &[f64]) -> String {
    if errors.is_empty() {
        return "n/a".into();
    }
    let mut e = errors.to_vec();
    e.sort_by(f64::total_cmp);
    let q = |p: f64| e[((e.len() - 1) as f64 * p).round() as usize];
    format!("{:.0} / {:.0}, {}", q(0.5), q(0.9), e.len())
}

/// The share of 10 ms steps where the two cue lists show the same Rhubarb shape.
fn agreement(hyp: &[Cue], rhubarb: &[(i64, char)], duration_us: i64) -> f64 {
    let shape_at = |t: i64| -> char {
        hyp.iter()
            .find(|c| c.start_us <= t && t < c.end_us)
            .map_or('X', |c| rhubarb_shape(c.viseme))
    };
    let rhubarb_at = |t: i64| -> char {
        rhubarb
            .iter()
            .take_while(|(s, _)| *s <= t)
            .last()
            .map_or('X', |(_, c)| *c)
    };
    let steps = (duration_us / 10_000).max(1);
    let same = (0..steps)
        .filter(|k| shape_at(k * 10_000) == rhubarb_at(k * 10_000))
        .count();
    same as f64 / steps as f64
}

fn read_forced(path: &Path) -> Result<Vec<Cue>> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split_whitespace().collect();
        // `name start end score`; the first line is the phone string.
        if f.len() != 4 {
            continue;
        }
        let (Ok(s), Ok(e)) = (f[1].parse::<f64>(), f[2].parse::<f64>()) else {
            bail!(
                "{}:{}: start and end seconds were expected",
                path.display(),
                n + 1
            );
        };
        out.push(Cue {
            start_us: (s * 1e6).round() as i64,
            end_us: ((e + 0.01) * 1e6).round() as i64,
            phoneme: Some(f[0].into()),
            viseme: viseme_of_reference(Alphabet::Arpabet, f[0]),
        });
    }
    Ok(out)
}

fn read_rhubarb(path: &Path) -> Result<Vec<(i64, char)>> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(n, l)| {
            let (t, s) = l
                .split_once('\t')
                .with_context(|| format!("{}:{}", path.display(), n + 1))?;
            let t: f64 = t
                .trim()
                .parse()
                .with_context(|| format!("{}:{}", path.display(), n + 1))?;
            Ok((
                (t * 1e6).round() as i64,
                s.trim().chars().next().unwrap_or('X'),
            ))
        })
        .collect()
}

fn write_wav(path: &Path, samples: &[f32]) -> Result<()> {
    let pcm: Vec<i16> = samples
        .iter()
        .map(|s| (s.clamp(-1.0, 1.0) * 32767.0) as i16)
        .collect();
    std::fs::write(path, facekit_io::video::wav_bytes(16_000, 1, &pcm))?;
    Ok(())
}

#[allow(unsafe_code)]
fn pin_to_cpu0() -> Result<()> {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes inside it
    // for index 0; sched_setaffinity reads it (pid 0: this thread; threads
    // started later inherit it).
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(0, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            bail!("sched_setaffinity: {}", std::io::Error::last_os_error());
        }
    }
    Ok(())
}
