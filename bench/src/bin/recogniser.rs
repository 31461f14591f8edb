//! The recogniser mode of fap-speech-sync (PocketSphinx through
//! `fap-pocketsphinx`), measured: phone onset error and speed.
//!
//! 1. `corpus/speech/pocketsphinx/librivox_0880.wav` (real speech): the
//!    mode with the transcript (phone forced alignment) and without
//!    (allphone, with the triphone search of the corpus reference and with
//!    context-independent phones), against PocketSphinx's phone forced
//!    alignment `phones_forced.txt`.
//! 2. Sentences synthesised by espeak-ng, whose phoneme onsets are known
//!    exactly (its phoneme events; 22,050 Hz audio resampled to 16 kHz by
//!    fap-speech-sync's resampler, as the plugin reads a WAV).
//!
//! Onset error: the hypothesis' speech phones (silence dropped) are matched
//! to the reference's by an edit-distance alignment (equal phones for the
//! LibriVox reference, which is ARPAbet too; equal MPEG-4 viseme classes
//! for espeak-ng's IPA); each matched pair gives |onset difference|. The
//! table gives how many reference phones were matched, the median and the
//! 90th percentile.
//!
//! Speed: the real-time factor (audio seconds per CPU second of the
//! decoding thread, `CLOCK_THREAD_CPUTIME_ID`; PocketSphinx is
//! single-threaded and the process is pinned to CPU 0), median over the
//! runs after a first call that loads the models (given apart). CPU time,
//! not wall time: this machine is shared, and wall time there measures the
//! other processes.
//!
//! Run: `FACEKIT_CORPUS=/work/shared/corpus cargo run --release -p facekit-bench
//! --bin recogniser` (`-- --quick`: one run each; `-- --phones`: the LibriVox
//! phones of each variant). It links fap-speech-sync and fap-espeak,
//! GPL-3.0-or-later; the benchmark crate is not published.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use fap_espeak::espeak::{EventKind, Flow, PhonemeNames, SynthOptions, synthesize};
use fap_lipsync::{Alphabet, viseme_of};
use fap_pocketsphinx::{AllphoneOptions, Models, Recogniser, TimedPhone};
use fap_speech_sync::Speech;

/// The LibriVox clip's words.
const LIBRIVOX_TEXT: &str = "he was not an ill disposed young man";

/// Sentences for espeak-ng (every word in CMUdict).
const SENTENCES: [&str; 5] = [
    "He was not an ill disposed young man.",
    "The quick brown fox jumps over the lazy dog.",
    "She sells sea shells by the sea shore.",
    "Peter Piper picked a peck of pickled peppers.",
    "We will meet at the old library tomorrow morning.",
];

/// A phone onset: ms and the key it is matched by.
type Onset<K> = (u32, K);

fn main() -> Result<()> {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 1 } else { 3 };
    pin_to_cpu0()?;
    let corpus = std::env::var_os("FACEKIT_CORPUS")
        .map(PathBuf::from)
        .context("FACEKIT_CORPUS must name the corpus folder")?;
    let dir = corpus.join("speech/pocketsphinx");
    let wav = dir.join("librivox_0880.wav");
    let speech = Speech::read(&wav).with_context(|| wav.display().to_string())?;
    let pcm = pcm_of(&speech);
    let reference = read_reference(&std::fs::read_to_string(
        dir.join("librivox_0880.phones_forced.txt"),
    )?);
    let audio_s = pcm.len() as f64 / 16_000.0;

    println!(
        "## LibriVox 0880 ({audio_s:.2} s) against phones_forced.txt ({} phones)\n",
        reference.len()
    );
    println!(
        "| recogniser mode | matched | onset median ms | onset p90 ms | first call CPU s | RTF (CPU, 1 core) |"
    );
    println!("|---|---|---|---|---|---|");
    let by_name = |p: &[TimedPhone]| -> Vec<Onset<String>> {
        speech_phones(p)
            .map(|p| (p.start_ms, p.name.clone()))
            .collect()
    };
    let ref_onsets = by_name(&reference);
    let variants: [(&str, Option<AllphoneOptions>); 3] = [
        ("with text (phone forced alignment)", None),
        (
            "without text, allphone triphones (reference beams)",
            Some(AllphoneOptions::default()),
        ),
        (
            "without text, allphone context-independent (`AllphoneOptions::fast`)",
            Some(AllphoneOptions::fast()),
        ),
    ];
    let mut rows = Vec::new();
    for (label, allphone) in &variants {
        let mut r =
            Recogniser::with_options(Models::debian(), allphone.clone().unwrap_or_default())?;
        let decode = |r: &mut Recogniser, pcm: &[i16]| match allphone {
            None => r.align(pcm, LIBRIVOX_TEXT),
            Some(_) => r.recognise(pcm),
        };
        let (first, phones) = cpu_time(|| decode(&mut r, &pcm));
        let phones = phones?;
        let mut times = Vec::new();
        for _ in 0..runs {
            let (t, again) = cpu_time(|| decode(&mut r, &pcm));
            if again? != phones {
                bail!("{label}: a second run gave other phones");
            }
            times.push(t);
        }
        let (matched, errors) = onset_errors(&ref_onsets, &by_name(&phones));
        println!(
            "| {label} | {matched}/{} | {} | {} | {first:.2} | {:.1}x |",
            ref_onsets.len(),
            median(&errors),
            percentile(&errors, 0.9),
            audio_s / median_f(&mut times)
        );
        rows.push(phones);
    }

    println!("\n## espeak-ng en-us sentences (onsets known exactly; matched by viseme class)\n");
    println!(
        "| recogniser mode | sentences | matched | onset median ms | onset p90 ms | RTF (CPU, 1 core) |"
    );
    println!("|---|---|---|---|---|---|");
    let mut synth = Vec::new();
    for text in SENTENCES {
        synth.push(synthesise(text)?);
    }
    let viseme_key = |alphabet: Alphabet, name: &str| viseme_of(alphabet, name).ok();
    for (label, allphone) in &variants {
        let mut r =
            Recogniser::with_options(Models::debian(), allphone.clone().unwrap_or_default())?;
        let (mut all_errors, mut matched, mut total) = (Vec::new(), 0, 0);
        let (mut cpu, mut audio) = (0.0, 0.0);
        for (text, (pcm, onsets)) in SENTENCES.iter().zip(&synth) {
            let decode = |r: &mut Recogniser| match allphone {
                None => r.align(pcm, text),
                Some(_) => r.recognise(pcm),
            };
            let _ = decode(&mut r); // loads the models
            let (t, phones) = cpu_time(|| decode(&mut r));
            cpu += t;
            audio += pcm.len() as f64 / 16_000.0;
            let hyp: Vec<Onset<_>> = speech_phones(&phones?)
                .map(|p| (p.start_ms, viseme_key(Alphabet::Arpabet, &p.name)))
                .collect();
            let reference: Vec<Onset<_>> = onsets
                .iter()
                .map(|(ms, name)| (*ms, viseme_key(Alphabet::Ipa, name)))
                .collect();
            let (m, e) = onset_errors(&reference, &hyp);
            matched += m;
            total += reference.len();
            all_errors.extend(e);
        }
        println!(
            "| {label} | {} | {matched}/{total} | {} | {} | {:.1}x |",
            SENTENCES.len(),
            median(&all_errors),
            percentile(&all_errors, 0.9),
            audio / cpu
        );
    }
    if std::env::args().any(|a| a == "--phones") {
        for (p, (label, _)) in rows.iter().zip(&variants) {
            let names: Vec<&str> = speech_phones(p).map(|p| p.name.as_str()).collect();
            println!("{label}: {}", names.join(" "));
        }
    }
    Ok(())
}

/// The mode's conversion of `Speech` (±1 floats, 16 kHz) to 16-bit PCM.
fn pcm_of(speech: &Speech) -> Vec<i16> {
    speech
        .samples
        .iter()
        .map(|&s| (s * 32768.0).round().clamp(-32768.0, 32767.0) as i16)
        .collect()
}

fn speech_phones(p: &[TimedPhone]) -> impl Iterator<Item = &TimedPhone> {
    p.iter().filter(|p| !p.is_silence())
}

/// `phones_forced.txt` as phones (`hh_` -> `HH`, fillers -> `SIL`).
fn read_reference(text: &str) -> Vec<TimedPhone> {
    let ms = |s: &str| (s.parse::<f64>().unwrap_or(0.0) * 1000.0).round() as u32;
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() == 4).then(|| {
                let base = f[0].trim_end_matches('_');
                let name = if base.starts_with('<') {
                    "SIL".into()
                } else {
                    base.to_uppercase()
                };
                TimedPhone {
                    start_ms: ms(f[1]),
                    end_ms: ms(f[2]) + 10,
                    name,
                }
            })
        })
        .collect()
}

/// espeak-ng's en-us audio of `text` at 16 kHz and its phoneme onsets (IPA;
/// pauses, which have no name, left out).
fn synthesise(text: &str) -> Result<(Vec<i16>, Vec<Onset<String>>)> {
    let options = SynthOptions {
        names: PhonemeNames::Ipa,
        ..SynthOptions::default()
    };
    let (mut samples, mut onsets) = (Vec::new(), Vec::new());
    let mut sink = |chunk: &[i16], events: &[fap_espeak::espeak::Event]| {
        samples.extend_from_slice(chunk);
        for e in events {
            if let EventKind::Phoneme(name) = &e.kind
                && !name.is_empty()
            {
                onsets.push((e.audio_ms, name.clone()));
            }
        }
        Flow::Continue
    };
    let synthesis = synthesize(text, &options, &mut sink)?;
    let speech = Speech::from_pcm(
        synthesis.sample_rate,
        1,
        samples,
        std::path::Path::new("espeak-ng"),
    )?;
    Ok((pcm_of(&speech), onsets))
}

/// Edit-distance alignment of `hyp` onto `reference` (substitution,
/// insertion, deletion cost 1; equal keys 0); returns the number of
/// reference phones matched to an equal key and |onset difference| of
/// every matched pair.
fn onset_errors<K: PartialEq>(reference: &[Onset<K>], hyp: &[Onset<K>]) -> (usize, Vec<u32>) {
    let (n, m) = (reference.len(), hyp.len());
    let mut d = vec![vec![0u32; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i as u32;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j as u32;
    }
    for i in 1..=n {
        for j in 1..=m {
            let sub = u32::from(reference[i - 1].1 != hyp[j - 1].1);
            d[i][j] = (d[i - 1][j - 1] + sub)
                .min(d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1);
        }
    }
    let (mut i, mut j, mut errors) = (n, m, Vec::new());
    while i > 0 && j > 0 {
        let same = reference[i - 1].1 == hyp[j - 1].1;
        if d[i][j] == d[i - 1][j - 1] + u32::from(!same) && same {
            errors.push(reference[i - 1].0.abs_diff(hyp[j - 1].0));
            i -= 1;
            j -= 1;
        } else if d[i][j] == d[i - 1][j - 1] + 1 {
            i -= 1;
            j -= 1;
        } else if d[i][j] == d[i - 1][j] + 1 {
            i -= 1;
        } else {
            j -= 1;
        }
    }
    (errors.len(), errors)
}

fn median(v: &[u32]) -> String {
    percentile(v, 0.5)
}

fn percentile(v: &[u32], q: f64) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let mut s = v.to_vec();
    s.sort_unstable();
    let k = ((s.len() - 1) as f64 * q).round() as usize;
    s[k].to_string()
}

fn median_f(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs `f` and gives the CPU seconds this thread spent in it.
fn cpu_time<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let before = thread_cpu_s();
    let out = f();
    (thread_cpu_s() - before, out)
}

#[allow(unsafe_code)]
fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; the clock id is a constant Linux
    // knows.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

#[allow(unsafe_code)]
fn pin_to_cpu0() -> Result<()> {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes inside it
    // for index 0; sched_setaffinity reads it (pid 0: this thread, and the
    // threads started later inherit it).
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(0, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            bail!("sched_setaffinity: {}", std::io::Error::last_os_error());
        }
    }
    Ok(())
}
