//! The recognise mode: PocketSphinx (through `fap-pocketsphinx`) finds
//! ARPAbet phones in the recording, by phone forced alignment when the
//! transcript is known and by phone recognition (allphone) when it is not;
//! they play through `fap-lipsync`'s ARPAbet table. Phone recognition
//! uses context-independent phone models ([`AllphoneOptions::fast`]).
//!
//! One [`Recogniser`] per set of models is kept for the process: its
//! decoders (the acoustic model) and the pronouncing dictionary load once,
//! and a later recording is decoded with them (each utterance starts from
//! the same state, so results do not depend on what was decoded before).

use std::sync::Mutex;

use fap_lipsync::{Alphabet, TimedPhoneme};
use fap_pocketsphinx::{AllphoneOptions, Models, Recogniser, TimedPhone};

use crate::{Config, Speech, SpeechSyncError, Timing};

/// The recogniser of the models last asked for.
static RECOGNISER: Mutex<Option<Recogniser>> = Mutex::new(None);

/// The models `config` names (`hmm`, `dict`, `phone_lm`).
pub fn models(config: &Config) -> Models {
    Models {
        acoustic_model: config.hmm.clone(),
        phone_lm: config.phone_lm.clone(),
        dictionary: config.dict.clone(),
    }
}

/// The recording's samples as the 16-bit PCM PocketSphinx decodes
/// (`Speech` holds ±1 floats at 16 kHz; a 16 kHz mono file comes back
/// sample for sample).
pub fn pcm_of(speech: &Speech) -> Vec<i16> {
    speech
        .samples
        .iter()
        .map(|&s| (s * 32768.0).round().clamp(-32768.0, 32767.0) as i16)
        .collect()
}

/// The phones of `speech`: aligned to `transcript` when it is given, else
/// recognised. Times in µs of the recording; silence is `SIL`, unlabelled
/// speech `+SPN+` (the ARPAbet table shows it as a half-open mouth).
pub fn phonemes(
    config: &Config,
    speech: &Speech,
    transcript: Option<&str>,
) -> Result<Timing, SpeechSyncError> {
    let models = models(config);
    let pcm = pcm_of(speech);
    let mut cached = RECOGNISER.lock().unwrap_or_else(|e| e.into_inner());
    if cached.as_ref().is_none_or(|r| *r.models() != models) {
        *cached = None;
        // Context-independent phone recognition: over 10x faster than real
        // time on one core, where the triphone search is slower than real
        // time, for onsets as close (bench/src/bin/recogniser.rs, and
        // docs/speech-sync.md's recogniser table).
        let options = AllphoneOptions::fast();
        *cached = Some(Recogniser::with_options(models, options).map_err(recogniser_error)?);
    }
    let recogniser = cached.as_mut().expect("made above");
    let phones = match transcript {
        Some(text) => recogniser.align(&pcm, text),
        None => recogniser.recognise(&pcm),
    }
    .map_err(recogniser_error)?;
    Ok(Timing {
        alphabet: Alphabet::Arpabet,
        phonemes: phones.iter().map(to_phoneme).collect(),
    })
}

fn to_phoneme(p: &TimedPhone) -> TimedPhoneme {
    TimedPhoneme::new(
        i64::from(p.start_ms) * 1000,
        i64::from(p.end_ms) * 1000,
        p.name.clone(),
    )
}

fn recogniser_error(e: fap_pocketsphinx::RecogniserError) -> SpeechSyncError {
    SpeechSyncError::Recogniser(e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Mode, SpeechSyncSource};
    use fap_plugin::{FapSource, Pull};

    const TEXT: &str = "He was not an ill disposed young man.";

    fn librivox(test: &str) -> Option<(Config, Speech)> {
        let root = facekit_test_support::corpus::root(test)?;
        let wav =
            facekit_test_support::corpus::path(&root, "speech/pocketsphinx/librivox_0880.wav");
        let speech = Speech::read(&wav).expect("reads the clip");
        let mut config = Config::new(wav);
        config.mode = Some(Mode::Recognise);
        Some((config, speech))
    }

    /// With the transcript: the phones of PocketSphinx's phone forced
    /// alignment (`phones_forced.txt`: hh iy w ah z ...), in ARPAbet, each
    /// known to the lip-sync table; the source plays them as visemes.
    #[test]
    fn with_a_transcript_the_mode_plays_the_forced_alignment() {
        let Some((mut config, speech)) = librivox("recognise_with_a_transcript") else {
            return;
        };
        config.transcript = Some(TEXT.into());
        let mut source = SpeechSyncSource::new(&config, &speech).expect("aligns");
        let timing = source.timing().expect("a phoneme mode").clone();
        assert_eq!(timing.alphabet, Alphabet::Arpabet);
        let speech_phones: Vec<&str> = timing
            .phonemes
            .iter()
            .map(|p| p.phoneme.as_str())
            .filter(|p| *p != "SIL")
            .collect();
        assert_eq!(
            speech_phones.join(" "),
            "HH IY W AH Z N AA T AH N IH L D IH S P OW Z D Y AH NG M AE N"
        );
        // hh_ at 0.230 s in the reference.
        assert_eq!(timing.phonemes[1].start_us, 230_000);
        let mut visemes = std::collections::BTreeSet::new();
        while let Pull::Frame(f) = source.pull().expect("plays") {
            visemes.insert(f.viseme.select1);
        }
        // Silence, and at least the lips' closure (m, p), aa, and more.
        assert!(visemes.len() >= 5, "{visemes:?}");
    }

    /// Without text: allphone phones, every one known to the ARPAbet table.
    #[test]
    fn without_text_the_mode_recognises_phones() {
        let Some((config, speech)) = librivox("recognise_without_text") else {
            return;
        };
        let timing = phonemes(&config, &speech, None).expect("recognises");
        assert!(timing.phonemes.len() >= 20, "{:?}", timing.phonemes);
        for p in &timing.phonemes {
            fap_lipsync::articulation_of(Alphabet::Arpabet, &p.phoneme).expect("a known phone");
        }
        assert!(
            timing
                .phonemes
                .windows(2)
                .all(|w| w[0].end_us <= w[1].start_us)
        );
    }

    #[test]
    fn an_unknown_word_is_named() {
        let Some((mut config, speech)) = librivox("recognise_unknown_word") else {
            return;
        };
        config.transcript = Some("he was zqxwv".into());
        let e = phonemes(&config, &speech, Some("he was zqxwv")).unwrap_err();
        assert!(matches!(e, SpeechSyncError::Recogniser(_)), "{e}");
        assert!(e.to_string().contains("\"zqxwv\""), "{e}");
        let mut bad = config.clone();
        bad.hmm = "/nonexistent/hmm".into();
        let e = phonemes(&bad, &speech, Some(TEXT)).unwrap_err();
        assert!(e.to_string().contains("pocketsphinx-en-us"), "{e}");
    }
}
