//! [`EspeakSource`]: text in, FAP frames and speech out, streaming.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::thread::JoinHandle;

use fap_lipsync::{LipSyncOptions, OnUnknown, PhonemeTrackSource, TimedPhoneme, UnknownPhoneme};
use fap_plugin::{Audio, FapSource, Pull, SourceError, StreamInfo};

use crate::espeak::{self, EspeakError, Event, EventKind, Flow, PhonemeNames, SynthOptions};
use fap_behaviour::expression::{ExpressionCue, expression_at, expression_of_mark};
use fap_behaviour::{IdleLife, LifeParams};

/// What an [`EspeakSource`] says and how.
#[derive(Clone, Debug, PartialEq)]
pub struct Utterance {
    /// The text, or SSML when `ssml` is set.
    pub text: String,
    /// The text is SSML: `<mark name="joy"/>` (any MPEG-4 expression name,
    /// or `neutral`) starts an expression, `<prosody>` changes rate, pitch
    /// and volume, as espeak-ng reads them.
    pub ssml: bool,
    /// An installed espeak-ng voice (`en-us`, `it`, ...).
    pub voice: String,
    /// Words a minute, 80..=450.
    pub rate: u32,
    /// Base pitch, 0..=100.
    pub pitch: u32,
    /// Frames a second.
    pub fps: f64,
    /// Cohen-Massaro coarticulation (`true`) or plain keyframe blending.
    pub coarticulation: bool,
    /// Blinks.
    pub blinks: bool,
    /// Small head motion.
    pub head_motion: bool,
    /// The seed of blinks and head motion.
    pub seed: u64,
}

impl Default for Utterance {
    fn default() -> Self {
        Utterance {
            text: String::new(),
            ssml: false,
            voice: "en-us".into(),
            rate: espeak::DEFAULT_RATE,
            pitch: espeak::DEFAULT_PITCH,
            fps: 25.0,
            coarticulation: true,
            blinks: true,
            head_motion: true,
            seed: 0,
        }
    }
}

/// The longest text one source speaks, in bytes: about twenty minutes of
/// speech, whose audio (22,050 samples a second) is then about 50 MB.
pub const MAX_TEXT_BYTES: usize = 20_000;

/// What the synthesis thread sends.
enum Message {
    Chunk {
        samples: Vec<i16>,
        events: Vec<Event>,
    },
    Done(Result<espeak::Synthesis, EspeakError>),
}

/// A [`FapSource`] that speaks a text with espeak-ng.
///
/// espeak-ng synthesises on a thread of its own (many times faster than
/// real time) and hands over audio and phoneme events as it goes; each
/// phoneme is pushed into a [`PhonemeTrackSource`] as soon as the next one
/// starts, so frames come out (and `pull` answers [`Pull::Pending`] until
/// they can) long before the whole sentence has been synthesised. FAP 1
/// (visemes) comes from the lip-sync track; FAP 2 from SSML marks named
/// after expressions; FAPs 19-22 (blinks) and 48-50 (head) from a seeded
/// [`IdleLife`]. [`audio`](FapSource::audio) gives the speech, 16-bit mono PCM
/// at espeak-ng's rate (22,050 Hz), whose sample 0 is the time of frame 0.
///
/// espeak-ng's synthesis depends slightly on what it synthesised before in
/// the same process (state that libespeak-ng 1.51 keeps in statics and
/// offers no way to reset: a pitch-flutter phase, and after an utterance of
/// several sentences a shift growing along the next one): the first
/// utterance of a process is the same on every run, later ones may differ
/// by up to about 2% of their length (31 ms in 2 s, measured). The audio
/// and the frames of one utterance always agree.
pub struct EspeakSource {
    track: PhonemeTrackSource,
    messages: Receiver<Message>,
    worker: Option<JoinHandle<()>>,
    stop: Arc<AtomicBool>,
    /// The last phoneme started (its start in µs and its name), pushed when
    /// the next one starts.
    open: Option<(i64, String)>,
    samples: Vec<i16>,
    sample_rate: u32,
    /// Synthesis is over (successfully, stopped or failed).
    done: bool,
    failure: Option<SourceError>,
    events: Vec<Event>,
    phonemes: Vec<TimedPhoneme>,
    cues: Vec<ExpressionCue>,
    life: IdleLife,
    stopped: bool,
}

impl EspeakSource {
    /// Starts speaking `utterance`: checks the voice and the parameters,
    /// then starts synthesis on its own thread.
    pub fn new(utterance: &Utterance) -> Result<EspeakSource, SourceError> {
        if utterance.text.len() > MAX_TEXT_BYTES {
            return Err(SourceError::InvalidConfig(format!(
                "the text has {} bytes; at most {MAX_TEXT_BYTES} are spoken at once",
                utterance.text.len()
            )));
        }
        let options = SynthOptions {
            voice: utterance.voice.clone(),
            rate: utterance.rate,
            pitch: utterance.pitch,
            ssml: utterance.ssml,
            names: PhonemeNames::Ipa,
        };
        // Checked here, so that a wrong voice is a configuration error
        // rather than a failure while playing.
        check_options(&options)?;
        let mut lipsync = LipSyncOptions {
            on_unknown: OnUnknown::Collect,
            ..LipSyncOptions::at_fps(utterance.fps)
        };
        if !utterance.coarticulation {
            lipsync = lipsync.keyframe();
        }
        let track = PhonemeTrackSource::new(fap_lipsync::Alphabet::Ipa, lipsync)?;
        let (send, messages) = std::sync::mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let worker = {
            let stop = Arc::clone(&stop);
            let text = utterance.text.clone();
            std::thread::Builder::new()
                .name("fap-espeak synthesis".into())
                .spawn(move || {
                    let result = espeak::synthesize(&text, &options, &mut |samples, events| {
                        let chunk = Message::Chunk {
                            samples: samples.to_vec(),
                            events: events.to_vec(),
                        };
                        if send.send(chunk).is_err() || stop.load(Ordering::Relaxed) {
                            Flow::Stop
                        } else {
                            Flow::Continue
                        }
                    });
                    let _ = send.send(Message::Done(result));
                })
                .map_err(SourceError::Io)?
        };
        Ok(EspeakSource {
            track,
            messages,
            worker: Some(worker),
            stop,
            open: None,
            samples: Vec::new(),
            sample_rate: 22_050,
            done: false,
            failure: None,
            events: Vec::new(),
            phonemes: Vec::new(),
            cues: Vec::new(),
            life: IdleLife::new(LifeParams::speaking(
                utterance.seed,
                utterance.blinks,
                utterance.head_motion,
            )),
            stopped: false,
        })
    }

    /// Interrupts the utterance: synthesis stops, and the mouth returns to
    /// neutral within the lip-sync track's release time, then the source
    /// ends. The audio keeps what was synthesised.
    pub fn stop(&mut self) {
        self.stopped = true;
        self.stop.store(true, Ordering::Relaxed);
        self.track.stop();
    }

    /// The espeak-ng events received so far (all of them once synthesis is
    /// over: see [`wait`](Self::wait)).
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The phonemes pushed into the lip-sync track so far, with their
    /// intervals.
    pub fn phonemes(&self) -> &[TimedPhoneme] {
        &self.phonemes
    }

    /// Phonemes espeak-ng named that the lip-sync tables do not know: they
    /// were kept as transparent (their neighbours show), and are listed
    /// here rather than dropped.
    pub fn unknown_phonemes(&self) -> &[UnknownPhoneme] {
        self.track.unknowns()
    }

    /// The expression cues (SSML marks) so far.
    pub fn expression_cues(&self) -> &[ExpressionCue] {
        &self.cues
    }

    /// Whether synthesis is over.
    pub fn is_synthesised(&self) -> bool {
        self.done
    }

    /// Waits until synthesis is over.
    pub fn wait(&mut self) -> Result<(), SourceError> {
        while !self.done {
            match self.messages.recv() {
                Ok(m) => self.take(m),
                Err(_) => self.lost(),
            }
        }
        self.check()
    }

    /// Takes whatever the synthesis thread has sent.
    fn drain(&mut self) {
        while !self.done {
            match self.messages.try_recv() {
                Ok(m) => self.take(m),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => self.lost(),
            }
        }
    }

    fn lost(&mut self) {
        // The thread ended without saying so: it panicked.
        self.done = true;
        self.failure.get_or_insert(SourceError::failed(
            "the espeak-ng synthesis thread ended without finishing",
        ));
        self.track.stop();
    }

    fn take(&mut self, message: Message) {
        match message {
            Message::Chunk { samples, events } => {
                self.samples.extend_from_slice(&samples);
                for e in events {
                    self.event(&e);
                    self.events.push(e);
                }
            }
            Message::Done(result) => {
                self.done = true;
                match result {
                    Ok(s) => {
                        self.sample_rate = s.sample_rate;
                        let end_us = self.samples.len() as i64 * 1_000_000
                            / i64::from(self.sample_rate.max(1));
                        self.close_phoneme(end_us);
                        self.track.finish();
                    }
                    Err(e) => {
                        self.failure.get_or_insert(SourceError::failed(e));
                        self.track.stop();
                    }
                }
            }
        }
    }

    fn event(&mut self, e: &Event) {
        let t = i64::from(e.audio_ms) * 1000;
        match &e.kind {
            EventKind::Phoneme(name) => {
                self.close_phoneme(t);
                self.open = Some((t, name.clone()));
            }
            EventKind::Mark(name) => {
                if let Some(expression) = expression_of_mark(name) {
                    self.cues.push(ExpressionCue {
                        time_us: t,
                        expression,
                    });
                }
            }
            _ => {}
        }
    }

    /// Pushes the open phoneme, which ends at `end_us`.
    fn close_phoneme(&mut self, end_us: i64) {
        let Some((start, name)) = self.open.take() else {
            return;
        };
        let phoneme = TimedPhoneme::new(start, end_us.max(start), lipsync_name(name));
        if self.stopped {
            return;
        }
        // Unknown phonemes are collected by the track (transparent, listed
        // in `unknown_phonemes`); what else it refuses is a failure.
        match self.track.push(phoneme.clone()) {
            Ok(()) => self.phonemes.push(phoneme),
            Err(e) => {
                self.failure.get_or_insert(SourceError::failed(e));
            }
        }
    }

    fn check(&mut self) -> Result<(), SourceError> {
        match self.failure.take() {
            None => Ok(()),
            Some(e) => Err(e),
        }
    }
}

/// The name the lip-sync tables know a phoneme by. espeak-ng writes a
/// geminate (a long consonant: Italian `discussione`, `ss`) as its symbol
/// twice, which the IPA table does not list; it looks like the single
/// consonant, held longer, and the event's interval already holds the
/// length.
fn lipsync_name(name: String) -> String {
    if fap_lipsync::articulation_of(fap_lipsync::Alphabet::Ipa, &name).is_ok() {
        return name;
    }
    let half = name.len() / 2;
    if name.len().is_multiple_of(2)
        && name.is_char_boundary(half)
        && name[..half] == name[half..]
        && fap_lipsync::articulation_of(fap_lipsync::Alphabet::Ipa, &name[..half]).is_ok()
    {
        return name[..half].to_owned();
    }
    name
}

/// Checks the voice and the parameters under the engine's lock.
fn check_options(options: &SynthOptions) -> Result<(), SourceError> {
    let voices = espeak::voices().map_err(SourceError::failed)?;
    if !voices.iter().any(|v| v.answers_to(&options.voice)) {
        return Err(SourceError::InvalidConfig(
            EspeakError::UnknownVoice {
                voice: options.voice.clone(),
                installed: espeak::installed_names(&voices),
            }
            .to_string(),
        ));
    }
    for (name, value, range) in [
        ("rate", options.rate, espeak::RATES),
        ("pitch", options.pitch, espeak::PITCHES),
    ] {
        if !range.contains(&value) {
            return Err(SourceError::InvalidConfig(format!(
                "`{name}` {value} is out of range {}..={}",
                range.start(),
                range.end()
            )));
        }
    }
    Ok(())
}

impl FapSource for EspeakSource {
    fn info(&self) -> StreamInfo {
        self.track.info()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.drain();
        self.check()?;
        match self.track.pull()? {
            Pull::Frame(mut frame) => {
                if let Some(e) = expression_at(&self.cues, frame.time_us) {
                    frame.expression = e;
                    frame.mask.set(2, true);
                }
                self.life.apply(&mut frame);
                Ok(Pull::Frame(frame))
            }
            other => Ok(other),
        }
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        // The speech is whole only once synthesis is over; frames usually
        // are too by the time a player asks.
        self.wait()?;
        Ok(Some(Audio::Pcm {
            sample_rate: self.sample_rate,
            channels: 1,
            samples: self.samples.clone(),
        }))
    }
}

impl Drop for EspeakSource {
    fn drop(&mut self) {
        // Synthesis stops at its next chunk (a few ms), then the thread ends.
        self.stop.store(true, Ordering::Relaxed);
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn geminates_are_looked_up_as_their_consonant() {
        assert_eq!(super::lipsync_name("ss".into()), "s");
        assert_eq!(super::lipsync_name("tʃtʃ".into()), "tʃ");
        assert_eq!(super::lipsync_name("oʊ".into()), "oʊ");
        assert_eq!(super::lipsync_name("ʘʘ".into()), "ʘʘ");
    }
}
