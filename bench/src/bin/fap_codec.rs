//! The FBA codec's rate-distortion table and decode speed over the corpus.
//!
//! ```text
//! FACEKIT_CORPUS=/work/shared/corpus cargo run --release -p facekit-bench --bin fap_codec
//! ```
//!
//! For every .fap file in `$FACEKIT_CORPUS/fap` and `fap_quant` 0 (lossless),
//! 1, 2, 4, 8, 16, 31: the bitrate in kbit/s at the file's frame rate and the
//! RMS and maximum error in FAPU over the FAPs the file carries. Then two
//! viseme-only streams (FAP 1 alone) made from the phoneme timings in
//! `$FACEKIT_CORPUS/speech` (espeak-ng's IPA events and PocketSphinx's forced
//! phone alignment), coded every frame and only where the viseme changes
//! (skipped frames). Beside each, the figures of Pandzic 2002, Table 1: about
//! 2-6 kbit/s for low-level FAP streams, about 0.3 kbit/s for viseme-only
//! streams. Last, the decode speed in multiples of real time for the longest
//! streams (target: at least 10,000x), from the thread's CPU time and from
//! the wall clock, and, where valgrind is installed, the instructions a
//! decode and a frame take under callgrind (the same on a loaded machine).
//! `--decode-only FILE TIMES` only decodes FILE TIMES times, for profilers.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::time::Instant;

use fap_codec::fba::{CodecSummary, Decoder, Encoder, EncoderConfig, decode};
use fap_codec::text::read_fap_file;
use fat::{FapFrame, FapMask, Viseme};

const QUANTS: [u8; 7] = [0, 1, 2, 4, 8, 16, 31];
const PAPER_LOW_LEVEL_KBPS: (f64, f64) = (2.0, 6.0);
const PAPER_VISEME_KBPS: f64 = 0.3;
const TARGET_SPEED: f64 = 10_000.0;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let corpus = std::env::var_os("FACEKIT_CORPUS")
        .map(PathBuf::from)
        .filter(|p| p.is_dir())
        .ok_or("set FACEKIT_CORPUS to the shared corpus folder (e.g. /work/shared/corpus)")?;
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [mode, file, times] = &args[..]
        && mode == "--decode-only"
    {
        return decode_only(&corpus.join("fap").join(file), times.parse()?);
    }
    let files = fap_files(&corpus.join("fap"));
    if files.is_empty() {
        return Err(format!("no .fap files under {}", corpus.join("fap").display()).into());
    }

    println!(
        "FBA codec rate-distortion over {} corpus .fap files",
        files.len()
    );
    println!("(bitrate at the file's frame rate; error in FAPU over the FAPs each file carries)\n");
    println!(
        "{:<34} {:>6} {:>5} {:>5} | {}",
        "file",
        "frames",
        "fps",
        "FAPs",
        QUANTS
            .map(|q| format!("{:^22}", format!("fap_quant {q}")))
            .join(" ")
    );
    println!(
        "{:<34} {:>6} {:>5} {:>5} | {}",
        "",
        "",
        "",
        "",
        QUANTS
            .map(|_| format!("{:>7} {:>6} {:>7}", "kbit/s", "RMS", "max"))
            .join(" ")
    );
    let mut totals = vec![(0usize, 0.0f64, 0.0f64, 0.0f64, 0usize); QUANTS.len()];
    let mut longest: Vec<(String, f64, Vec<FapFrame>, f64)> = Vec::new();
    for path in &files {
        let (h, frames) = read_fap_file(path)?;
        let name = path
            .strip_prefix(corpus.join("fap"))
            .unwrap_or(path)
            .display()
            .to_string();
        let faps = frames.first().map_or(0, |f| f.mask.iter().count());
        let mut cells = Vec::new();
        for (i, &q) in QUANTS.iter().enumerate() {
            let enc = encoder(q, h.fps)?.encode_full(&frames)?;
            let dec = decode(&enc.bytes)?;
            assert_eq!(dec, enc.reconstruction, "{name} at fap_quant {q}");
            let s = CodecSummary::compare(&frames, &dec, enc.bytes.len(), h.fps);
            cells.push(format!(
                "{:>7.2} {:>6.1} {:>7.1}",
                s.bitrate_kbps, s.rms_error, s.max_error
            ));
            // Totals over the multi-frame files (a one-frame file is all intra frame).
            if frames.len() > 1 {
                let t = &mut totals[i];
                t.0 += enc.bytes.len();
                t.1 += s.duration_s;
                t.2 += s.rms_error * s.rms_error * s.values as f64;
                t.3 = t.3.max(s.max_error);
                t.4 += s.values;
            }
            if q == 1 {
                longest.push((name.clone(), s.duration_s, frames.clone(), h.fps));
            }
        }
        println!(
            "{:<34} {:>6} {:>5} {:>5} | {}",
            name,
            frames.len(),
            h.fps,
            faps,
            cells.join(" ")
        );
    }
    println!(
        "{:<34} {:>6} {:>5} {:>5} | {}",
        "all multi-frame files",
        "",
        "",
        "",
        totals
            .iter()
            .map(|t| format!(
                "{:>7.2} {:>6.1} {:>7.1}",
                t.0 as f64 * 8.0 / t.1 / 1000.0,
                (t.2 / t.4.max(1) as f64).sqrt(),
                t.3
            ))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let q1 = totals[1].0 as f64 * 8.0 / totals[1].1 / 1000.0;
    let xface_q1 = rate_of(&files, &corpus, "xface", 1)?;
    println!(
        "\nlow-level FAP streams: Pandzic 2002 Table 1 reports {}-{} kbit/s; facekit: {:.2} kbit/s over all \
         multi-frame files at fap_quant 1 (ratio {:.2} to the paper's upper figure), {:.2} kbit/s for the \
         25 fps Xface streams (ratio {:.2})",
        PAPER_LOW_LEVEL_KBPS.0,
        PAPER_LOW_LEVEL_KBPS.1,
        q1,
        q1 / PAPER_LOW_LEVEL_KBPS.1,
        xface_q1,
        xface_q1 / PAPER_LOW_LEVEL_KBPS.1,
    );

    // Viseme-only streams from phoneme timings.
    println!("\nviseme-only streams (FAP 1 alone, 25 fps) from corpus/speech phoneme timings");
    println!(
        "{:<52} {:>7} {:>7} {:>9} {:>9} {:>7}",
        "stream", "frames", "sent", "seconds", "kbit/s", "ratio"
    );
    let speech = corpus.join("speech");
    let sources = [
        (
            "espeak-ng IPA events",
            phones_espeak(&speech.join("espeak-ng/events_en-us_ipa.tsv"))?,
        ),
        (
            "PocketSphinx forced phones (LibriVox 0880)",
            phones_pocketsphinx(&speech.join("pocketsphinx/librivox_0880.phones_forced.txt"))?,
        ),
    ];
    for (label, phones) in &sources {
        let frames = viseme_stream(phones, 25.0);
        for (mode, stream) in [
            ("every frame", frames.clone()),
            ("on change only", changes_only(&frames)),
        ] {
            let enc = encoder(1, 25.0)?.encode_full(&stream)?;
            let dec = decode(&enc.bytes)?;
            assert_eq!(dec, enc.reconstruction);
            let duration = frames.len() as f64 / 25.0;
            let kbps = enc.bytes.len() as f64 * 8.0 / duration / 1000.0;
            println!(
                "{:<52} {:>7} {:>7} {:>9.2} {:>9.3} {:>7.2}",
                format!("{label}, {mode}"),
                frames.len(),
                stream.len(),
                duration,
                kbps,
                kbps / PAPER_VISEME_KBPS
            );
        }
    }
    println!(
        "(ratio: to Pandzic 2002 Table 1's {PAPER_VISEME_KBPS} kbit/s for viseme-only streams)"
    );

    // Decode speed.
    println!(
        "\ndecode speed (fap_quant 1, the whole stream decoded again and again for 1 s; the speed is from the CPU time)"
    );
    longest.sort_by(|a, b| b.1.total_cmp(&a.1));
    let by_frames = longest.iter().max_by_key(|l| l.2.len()).cloned();
    let mut picks = vec![longest[0].clone()];
    if let Some(b) = by_frames
        && b.0 != picks[0].0
    {
        picks.push(b);
    }
    for (name, duration, frames, fps) in picks {
        let bytes = encoder(1, fps)?.encode(&frames)?;
        report_speed(
            &name,
            frames.len(),
            duration,
            bytes.len(),
            &time_decodes(&bytes)?,
        );
        match callgrind_instructions(&name) {
            Some(per_decode) => println!(
                "  {name} under callgrind: {per_decode:.0} instructions a decode, {:.0} a frame",
                per_decode / frames.len() as f64
            ),
            None => println!("  (valgrind not found: no instruction counts)"),
        }
    }
    // A long stream: the Xface files one after the other (about 40 s).
    let mut long = Vec::new();
    let mut t0 = 0i64;
    for path in files
        .iter()
        .filter(|p| p.to_string_lossy().contains("xface"))
    {
        let (_, frames) = read_fap_file(path)?;
        for f in &frames {
            long.push(FapFrame {
                time_us: t0 + f.time_us,
                ..*f
            });
        }
        t0 = long.last().map_or(0, |f| f.time_us + 40_000);
    }
    let bytes = encoder(1, 25.0)?.encode(&long)?;
    let duration = long.len() as f64 / 25.0;
    report_speed(
        "all Xface files in a row",
        long.len(),
        duration,
        bytes.len(),
        &time_decodes(&bytes)?,
    );
    Ok(())
}

fn encoder(fap_quant: u8, fps: f64) -> Result<Encoder> {
    Ok(Encoder::new(EncoderConfig {
        fap_quant,
        fps,
        ..EncoderConfig::default()
    })?)
}

fn rate_of(files: &[PathBuf], corpus: &Path, folder: &str, q: u8) -> Result<f64> {
    let (mut bytes, mut secs) = (0usize, 0.0f64);
    for path in files
        .iter()
        .filter(|p| p.starts_with(corpus.join("fap").join(folder)))
    {
        let (h, frames) = read_fap_file(path)?;
        let b = encoder(q, h.fps)?.encode(&frames)?;
        bytes += b.len();
        secs += frames.len() as f64 / h.fps;
    }
    Ok(bytes as f64 * 8.0 / secs / 1000.0)
}

/// Nanoseconds this thread has run on a CPU (Linux `schedstat`), so that
/// the speed does not depend on how many other processes share the cores.
fn cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// A timing: seconds per full decode on the CPU (wall clock where the CPU
/// time is not available), in wall-clock time, and how many decodes.
struct Timing {
    cpu: f64,
    wall: f64,
    decodes: usize,
}

fn time_decodes(bytes: &[u8]) -> Result<Timing> {
    let start = Instant::now();
    let cpu0 = cpu_ns();
    let mut n = 0usize;
    let mut frames = 0usize;
    while start.elapsed().as_secs_f64() < 1.0 {
        for f in Decoder::new(bytes)? {
            std::hint::black_box(f?);
            frames += 1;
        }
        n += 1;
    }
    std::hint::black_box(frames);
    let wall = start.elapsed().as_secs_f64() / n as f64;
    let cpu = match (cpu0, cpu_ns()) {
        (Some(a), Some(b)) if b > a => (b - a) as f64 * 1e-9 / n as f64,
        _ => wall,
    };
    Ok(Timing {
        cpu,
        wall,
        decodes: n,
    })
}

/// Instructions one decode of FILE takes (fap_quant 1), counted by
/// callgrind: the difference between 11 decodes and 1 (so reading and
/// encoding the file are left out). Deterministic, unlike the timings on a
/// shared machine. `None` without valgrind.
fn callgrind_instructions(file: &str) -> Option<f64> {
    let exe = std::env::current_exe().ok()?;
    let count = |times: u32| -> Option<f64> {
        let out = std::process::Command::new("valgrind")
            .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
            .arg(&exe)
            .args(["--decode-only", file, &times.to_string()])
            .output()
            .ok()?;
        if !out.status.success() {
            return None;
        }
        let err = String::from_utf8_lossy(&out.stderr);
        let line = err.lines().find(|l| l.contains("Collected :"))?;
        line.rsplit(':').next()?.trim().parse().ok()
    };
    Some((count(11)? - count(1)?) / 10.0)
}

/// `--decode-only FILE TIMES`: encodes FILE (under `$FACEKIT_CORPUS/fap`) at
/// `fap_quant` 1 and decodes it TIMES times, for counting instructions
/// under callgrind (the difference of two counts is the decoding alone).
fn decode_only(path: &Path, times: usize) -> Result<()> {
    let (h, frames) = read_fap_file(path)?;
    let bytes = encoder(1, h.fps)?.encode(&frames)?;
    let mut n = 0usize;
    for _ in 0..times {
        for f in Decoder::new(&bytes[..])? {
            std::hint::black_box(f?);
            n += 1;
        }
    }
    std::hint::black_box(n);
    Ok(())
}

fn report_speed(label: &str, frames: usize, duration: f64, bytes: usize, t: &Timing) {
    let speed = duration / t.cpu;
    println!(
        "{label}: {frames} frames, {duration:.2} s, {bytes} bytes: {:.1} µs a decode on the CPU ({:.1} µs wall, {} decodes), {:.0}x real time (wall clock: {:.0}x); target {TARGET_SPEED}x, ratio {:.1}",
        t.cpu * 1e6,
        t.wall * 1e6,
        t.decodes,
        speed,
        duration / t.wall,
        speed / TARGET_SPEED
    );
}

fn fap_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "fap") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A phone: start and end in seconds and the MPEG-4 visemes it shows (two
/// for a diphthong, split at 60 % of its time).
struct Phone {
    start: f64,
    end: f64,
    visemes: Vec<u8>,
}

/// espeak-ng phoneme events (IPA): a phoneme lasts until the next event.
fn phones_espeak(path: &Path) -> Result<Vec<Phone>> {
    let text = std::fs::read_to_string(path)?;
    let mut events = Vec::new();
    for line in text.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        if cols.len() >= 4 && cols[1] == "phoneme" {
            events.push((cols[0].parse::<f64>()? / 1000.0, cols[3].to_owned()));
        }
    }
    let mut phones = Vec::new();
    for (i, (t, name)) in events.iter().enumerate() {
        let end = events.get(i + 1).map_or(t + 0.08, |e| e.0);
        phones.push(Phone {
            start: *t,
            end,
            visemes: ipa_visemes(name),
        });
    }
    resolve_h(&mut phones);
    Ok(phones)
}

/// PocketSphinx `-time` lines: `phone_ start end score`.
fn phones_pocketsphinx(path: &Path) -> Result<Vec<Phone>> {
    let text = std::fs::read_to_string(path)?;
    let mut phones = Vec::new();
    for line in text.lines() {
        let cols: Vec<&str> = line.split_whitespace().collect();
        if cols.len() == 4
            && let (Ok(s), Ok(e)) = (cols[1].parse::<f64>(), cols[2].parse::<f64>())
        {
            phones.push(Phone {
                start: s,
                end: e + 0.01,
                visemes: arpabet_visemes(cols[0].trim_end_matches('_')),
            });
        }
    }
    resolve_h(&mut phones);
    Ok(phones)
}

/// `h` has no shape of its own: it takes the next phone's first viseme
/// (marked 255 until resolved).
fn resolve_h(phones: &mut [Phone]) {
    for i in (0..phones.len()).rev() {
        if phones[i].visemes == [255] {
            let next = phones.get(i + 1).map_or(0, |p| p.visemes[0]);
            phones[i].visemes = vec![next];
        }
    }
}

/// The IPA → viseme table of content-sources.md §1.4.
fn ipa_visemes(p: &str) -> Vec<u8> {
    let v: &[u8] = match p {
        "" | "_" | "_:" | "_!" | "_|" | "_::" | "_;_" => &[0],
        "p" | "b" | "m" => &[1],
        "f" | "v" => &[2],
        "θ" | "ð" => &[3],
        "t" | "d" | "ɾ" | "ʔ" => &[4],
        "k" | "ɡ" | "g" | "ŋ" | "x" => &[5],
        "tʃ" | "dʒ" | "ʃ" | "ʒ" => &[6],
        "s" | "z" => &[7],
        "n" | "n̩" | "l" => &[8],
        "ɹ" | "r" | "ɚ" => &[9],
        "ɑː" | "a" | "æ" | "ʌ" | "ɐ" | "ɑ" => &[10],
        "ɛ" | "e" | "ə" | "ɜː" | "eə" => &[11],
        "ɪ" | "i" | "iː" | "iə" => &[12],
        "ɒ" | "ɔ" | "ɔː" => &[13],
        "ʊ" | "u" | "uː" | "ʊə" => &[14],
        "w" => &[14],
        "j" => &[12],
        "h" => &[255],
        "aɪ" => &[10, 12],
        "aʊ" => &[10, 14],
        "ɔɪ" => &[13, 12],
        "eɪ" => &[11, 12],
        "oʊ" => &[13, 14],
        "əʊ" => &[11, 14],
        "ɑːɹ" => &[10, 9],
        "ɛɹ" => &[11, 9],
        "ɪɹ" => &[12, 9],
        "ɔːɹ" | "oːɹ" => &[13, 9],
        "ʊɹ" => &[14, 9],
        "əl" => &[11, 8],
        _ => &[0],
    };
    v.to_vec()
}

/// ARPAbet (CMU, as PocketSphinx writes it) → visemes, the same classes.
fn arpabet_visemes(p: &str) -> Vec<u8> {
    let v: &[u8] = match p.to_ascii_lowercase().as_str() {
        "p" | "b" | "m" => &[1],
        "f" | "v" => &[2],
        "th" | "dh" => &[3],
        "t" | "d" | "dx" => &[4],
        "k" | "g" | "ng" => &[5],
        "ch" | "jh" | "sh" | "zh" => &[6],
        "s" | "z" => &[7],
        "n" | "l" => &[8],
        "r" | "er" => &[9],
        "aa" | "ae" | "ah" => &[10],
        "eh" => &[11],
        "ih" | "iy" | "y" => &[12],
        "ao" => &[13],
        "uh" | "uw" | "w" => &[14],
        "ay" => &[10, 12],
        "aw" => &[10, 14],
        "ey" => &[11, 12],
        "ow" => &[13, 14],
        "oy" => &[13, 12],
        "hh" => &[255],
        _ => &[0],
    };
    v.to_vec()
}

/// The viseme shown at time `t`: a phone's visemes in turn (a diphthong
/// moves to its second viseme at 60 %).
fn viseme_at(phones: &[Phone], t: f64) -> u8 {
    let Some(p) = phones.iter().find(|p| p.start <= t && t < p.end) else {
        return 0;
    };
    if p.visemes.len() > 1 && t >= p.start + 0.6 * (p.end - p.start) {
        p.visemes[1]
    } else {
        p.visemes[0]
    }
}

/// A visual-TTS stream: at each frame, the current viseme blending towards
/// the one of the next frame period (blend 63 = all current).
fn viseme_stream(phones: &[Phone], fps: f64) -> Vec<FapFrame> {
    let end = phones.last().map_or(0.0, |p| p.end);
    let n = (end * fps).ceil() as usize;
    let mut mask = FapMask::default();
    mask.set(1, true);
    (0..n)
        .map(|i| {
            let t = i as f64 / fps;
            let now = viseme_at(phones, t);
            let next = viseme_at(phones, t + 1.0 / fps);
            FapFrame {
                time_us: (t * 1e6).round() as i64,
                mask,
                viseme: Viseme {
                    select1: now,
                    select2: next,
                    blend: if now == next { 63 } else { 42 },
                    def: false,
                },
                ..FapFrame::default()
            }
        })
        .collect()
}

/// Only the frames whose viseme differs from the frame before (the decoder
/// holds FAP 1 between them; the stream codes the gaps as skipped frames).
fn changes_only(frames: &[FapFrame]) -> Vec<FapFrame> {
    let mut out: Vec<FapFrame> = Vec::new();
    for f in frames {
        if out.last().is_none_or(|l| l.viseme != f.viseme) {
            out.push(*f);
        }
    }
    out
}
