//! Opus on the wire: the records decode, the packets decode with libopus
//! back to sound of the right length and timing, the sound comes before
//! the frames it goes with, and the bit rates (measured on the bytes the
//! server sent) are in the paper's range.

use facekit_opus::{Decoder, OPUS_CLOCK_HZ, parse_wav, resample};
use facekit_server::Limits;
use facekit_server::audio::opus_packets;
use facekit_server::stream::{TAG_AUDIO, TAG_END, TAG_FBA, TAG_META, TAG_OPUS, split_records};

use super::{espeak_plugin, get, post, start};

/// What a records stream with Opus held, taken apart and checked.
struct OpusStream {
    meta: serde_json::Value,
    end: serde_json::Value,
    fba: Vec<u8>,
    /// The decoded sound at the coding rate, the encoder's delay removed.
    sound: Vec<i16>,
    /// Bytes on the wire (record heads included) of the audio and FBA records.
    audio_wire: usize,
    fba_wire: usize,
}

fn take_apart(what: &str, body: &[u8]) -> OpusStream {
    let (records, rest) = split_records(body);
    assert!(
        rest.is_empty(),
        "{what}: {} bytes past the last record",
        rest.len()
    );
    assert_eq!(records.first().map(|r| r.0), Some(TAG_META), "{what}");
    assert_eq!(records.last().map(|r| r.0), Some(TAG_END), "{what}");
    let meta: serde_json::Value = serde_json::from_slice(records[0].1).unwrap();
    let end: serde_json::Value = serde_json::from_slice(records.last().unwrap().1).unwrap();
    assert_eq!(meta["audio"], "opus", "{what}: {meta}");
    let rate = meta["sample_rate"].as_u64().unwrap() as u32;
    let packet_us = meta["packet_us"].as_u64().unwrap();
    assert_eq!(packet_us, 20_000, "{what}");
    let per_packet = (u64::from(rate) * packet_us / 1_000_000) as usize;
    let fps = meta["fps"].as_f64().unwrap();
    let mut decoder = Decoder::new(rate).unwrap();
    let (mut fba, mut decoded) = (Vec::new(), Vec::new());
    let (mut audio_wire, mut fba_wire) = (0, 0);
    let mut next_packet = 0u32;
    for (tag, payload) in &records[1..records.len() - 1] {
        match *tag {
            TAG_OPUS => {
                audio_wire += 5 + payload.len();
                let (first, packets) = opus_packets(payload).expect("an O record that parses");
                assert_eq!(first, next_packet, "{what}: packets in order, none missing");
                for p in packets {
                    let samples = decoder.decode(p).expect("a packet libopus decodes");
                    assert_eq!(samples.len(), per_packet, "{what}: 20 ms a packet");
                    decoded.extend(samples);
                    next_packet += 1;
                }
            }
            TAG_FBA => {
                fba_wire += 5 + payload.len();
                fba.extend_from_slice(payload);
                // The sound of every frame that decodes now came before it
                // (the audio leads by half a second): no frame shows
                // before its sound has arrived.
                if let Some(prefix) = facekit_server::stream::decodable_prefix(&fba) {
                    let frames = fap_codec::fba::decode(&prefix).unwrap();
                    let shown_until = frames
                        .last()
                        .map_or(0.0, |f| f.time_us as f64 / 1e6 + 1.0 / fps);
                    let heard_until = f64::from(next_packet) * packet_us as f64 / 1e6;
                    let sound_s = meta["samples"].as_f64().unwrap() / f64::from(rate);
                    assert!(
                        heard_until >= shown_until.min(sound_s),
                        "{what}: frames to {shown_until:.3} s shown with sound to {heard_until:.3} s"
                    );
                }
            }
            TAG_AUDIO => panic!("{what}: WAV records in an Opus stream"),
            t => panic!("{what}: unexpected record {}", t as char),
        }
    }
    assert_eq!(
        u64::from(next_packet),
        meta["packets"].as_u64().unwrap(),
        "{what}"
    );
    let skip = meta["pre_skip"].as_u64().unwrap() as usize * rate as usize / OPUS_CLOCK_HZ as usize;
    let samples = meta["samples"].as_u64().unwrap() as usize;
    assert!(
        decoded.len() >= skip + samples && decoded.len() < skip + samples + per_packet,
        "{what}: {} samples decoded for {samples} (+{skip} delay)",
        decoded.len()
    );
    decoded.drain(..skip);
    decoded.truncate(samples);
    OpusStream {
        meta,
        end,
        fba,
        sound: decoded,
        audio_wire,
        fba_wire,
    }
}

/// RMS in windows of `w` samples.
fn envelope(x: &[i16], w: usize) -> Vec<f64> {
    x.chunks(w)
        .map(|c| (c.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / c.len() as f64).sqrt())
        .collect()
}

/// The lag (in windows, within ±`reach`) where `b` best matches `a`, and
/// the correlation there.
fn best_lag(a: &[f64], b: &[f64], reach: i32) -> (i32, f64) {
    let mut best = (0, f64::MIN);
    for lag in -reach..=reach {
        let pairs: Vec<(f64, f64)> = (0..a.len() as i32)
            .filter_map(|i| {
                let j = i + lag;
                (j >= 0 && (j as usize) < b.len()).then(|| (a[i as usize], b[j as usize]))
            })
            .collect();
        let n = pairs.len() as f64;
        let ma = pairs.iter().map(|p| p.0).sum::<f64>() / n;
        let mb = pairs.iter().map(|p| p.1).sum::<f64>() / n;
        let cov: f64 = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum();
        let va: f64 = pairs.iter().map(|p| (p.0 - ma).powi(2)).sum();
        let vb: f64 = pairs.iter().map(|p| (p.1 - mb).powi(2)).sum();
        let c = cov / (va * vb).sqrt();
        if c > best.1 {
            best = (lag, c);
        }
    }
    best
}

/// Whether `sound` (at `rate`) is the WAV `wav`'s sound in time: the
/// envelopes in 5 ms windows match best within one window of lag 0.
fn assert_in_time(what: &str, sound: &[i16], rate: u32, wav: &[u8]) {
    let pcm = parse_wav(wav).unwrap();
    let reference = resample(&pcm.mono(), pcm.sample_rate, rate);
    let w = rate as usize / 200;
    let (lag, c) = best_lag(&envelope(&reference, w), &envelope(sound, w), 10);
    assert!(
        lag.abs() <= 1,
        "{what}: the Opus sound is {} ms off the WAV",
        lag * 5
    );
    assert!(c > 0.9, "{what}: envelope correlation {c:.3}");
}

fn kbit(bytes: usize, seconds: f64) -> f64 {
    bytes as f64 * 8.0 / seconds / 1000.0
}

#[test]
fn a_file_stream_sends_opus_that_decodes_in_time() {
    let s = start(Limits::default());
    let (status, body) = get(s.addr, "/streams/talk.fba");
    assert_eq!(status, 200);
    let o = take_apart("talk.fba", &body);
    // The WAV beside it: 2 s at 16 kHz.
    assert_eq!(o.meta["samples"], 32_000);
    assert_eq!(o.end["frames"], 60);
    let sent = fap_codec::fba::decode(&o.fba).unwrap().len();
    assert_eq!(o.end["frames_sent"].as_u64(), Some(sent as u64));
    let wav = std::fs::read(s._dir.path().join("faces/talk.wav")).unwrap();
    assert_in_time("talk.fba", &o.sound, 16_000, &wav);
    let audio_kbit = kbit(o.audio_wire, 2.0);
    assert!(audio_kbit < 32.0, "{audio_kbit:.1} kbit/s of audio");
    // Asked for by name, each coding; a coding not known is refused.
    let (status, body) = get(s.addr, "/streams/talk.fba?audio=opus");
    assert_eq!(status, 200);
    take_apart("talk.fba?audio=opus", &body);
    let (status, body) = get(s.addr, "/streams/talk.fba?audio=wav");
    assert_eq!(status, 200);
    let (records, _) = split_records(&body);
    assert!(records.iter().any(|r| r.0 == TAG_AUDIO) && !records.iter().any(|r| r.0 == TAG_OPUS));
    let (status, body) = get(s.addr, "/streams/talk.fba?audio=mp3");
    assert_eq!(status, 400);
    assert!(super::error_of(&body).contains("opus or wav"));
}

#[test]
fn real_speech_beside_a_stream_file_comes_back_in_time() {
    let Some(root) =
        facekit_test_support::corpus::root("real_speech_beside_a_stream_file_comes_back_in_time")
    else {
        return;
    };
    // espeak-ng's sentence of the corpus (22,050 Hz) beside a stream file.
    let wav = facekit_test_support::corpus::read(&root, "speech/espeak-ng/espeak_en-us_22050.wav");
    let s = start(Limits::default());
    let faces = s._dir.path().join("faces");
    std::fs::write(faces.join("speech.wav"), &wav).unwrap();
    std::fs::copy(faces.join("talk.fba"), faces.join("speech.fba")).unwrap();
    let (status, body) = get(s.addr, "/streams/speech.fba");
    assert_eq!(status, 200);
    let o = take_apart("speech.fba", &body);
    let pcm = parse_wav(&wav).unwrap();
    // The voice at 16 kHz: as long as the file, to the sample.
    let at_16k = pcm.frames() as f64 * 16_000.0 / 22_050.0;
    assert!(
        (o.meta["samples"].as_f64().unwrap() - at_16k).abs() <= 1.0,
        "{}",
        o.meta
    );
    assert_in_time("speech.fba", &o.sound, 16_000, &wav);
    let audio_kbit = kbit(o.audio_wire, pcm.duration_s());
    facekit_test_support::note(&format!(
        "corpus espeak-ng sentence as Opus records: {audio_kbit:.2} kbit/s"
    ));
    assert!(
        audio_kbit > 4.0 && audio_kbit < 32.0,
        "{audio_kbit:.2} kbit/s"
    );
}

#[test]
fn say_sends_opus_in_time_with_the_frames_at_the_papers_rates() {
    espeak_plugin();
    let s = start(Limits::default());
    let text = "Hello there, how are you today? I am a talking face.";
    let ask = |extra: &str| {
        let body = format!(r#"{{"text": "{text}", "voice": "en-us", "seed": 5{extra}}}"#);
        let (status, out) = post(s.addr, "/say", "application/json", &body);
        assert_eq!(status, 200, "{}", String::from_utf8_lossy(&out));
        out
    };
    let body = ask("");
    let o = take_apart("say", &body);
    let rate = o.meta["sample_rate"].as_u64().unwrap() as u32;
    let sound_s = o.meta["samples"].as_f64().unwrap() / f64::from(rate);
    let fps = o.meta["fps"].as_f64().unwrap();
    let duration = o.end["duration_s"].as_f64().unwrap();
    // The frames run as long as the sound (espeak-ng's stream goes on a
    // little past it, to the mouth at rest).
    assert!(
        sound_s <= duration + 1.0 / fps && sound_s > duration - 1.0,
        "sound {sound_s:.3} s, frames {duration:.3} s"
    );
    let frames = fap_codec::fba::decode(&o.fba).unwrap();
    assert_eq!(o.end["frames_sent"].as_u64(), Some(frames.len() as u64));
    let audio_kbit = kbit(o.audio_wire, sound_s);
    let fap_kbit = kbit(o.fba_wire, duration);
    let all_kbit = kbit(body.len(), duration);
    facekit_test_support::note(&format!(
        "say on the wire: audio (Opus records) {audio_kbit:.2} kbit/s, FAPs (FBA records) {fap_kbit:.2} kbit/s, all records {all_kbit:.2} kbit/s over {duration:.2} s"
    ));
    // Generous bounds: the paper's 13 kbit/s audio and 0.3-6 kbit/s FAPs.
    assert!(
        audio_kbit > 4.0 && audio_kbit < 32.0,
        "{audio_kbit:.2} kbit/s of audio"
    );
    assert!(fap_kbit < 6.0, "{fap_kbit:.2} kbit/s of FAPs");
    // WAV asked for in the body instead.
    let body = ask(r#", "audio": "wav""#);
    let (records, _) = split_records(&body);
    let meta: serde_json::Value = serde_json::from_slice(records[0].1).unwrap();
    assert_eq!(meta["audio"], "wav");
    let wav_wire: usize = records
        .iter()
        .filter(|r| r.0 == TAG_AUDIO)
        .map(|r| 5 + r.1.len())
        .sum();
    // Opus is at least ten times smaller than the PCM.
    assert!(
        o.audio_wire * 10 < wav_wire,
        "{} vs {wav_wire} bytes",
        o.audio_wire
    );
}
