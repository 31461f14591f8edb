//! facekit-opus against the real libopus: the corpus's speech coded and
//! decoded back, its length, its timing (the encoder's delay accounted
//! for), its envelope, and its bit rate.

use facekit_opus::{Decoder, OPUS_CLOCK_HZ, Pcm, VoiceConfig, VoiceEncoder, parse_wav, resample};
use facekit_test_support::corpus;

/// RMS of `x` in windows of `w` samples.
fn envelope(x: &[i16], w: usize) -> Vec<f64> {
    x.chunks(w)
        .map(|c| (c.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / c.len() as f64).sqrt())
        .collect()
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let ma = a.iter().sum::<f64>() / n as f64;
    let mb = b.iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma).powi(2);
        sbb += (b[i] - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

/// Codes `pcm`, decodes it, and checks what holds for any speech.
fn round_trip(name: &str, pcm: &Pcm) -> (f64, usize) {
    let config = VoiceConfig::default();
    let mut enc = VoiceEncoder::new(pcm, &config).expect("libopus loads (install libopus0)");
    let mut dec = Decoder::new(config.sample_rate).unwrap();
    let mut decoded = Vec::new();
    let mut bytes = 0;
    let mut packets = 0;
    while let Some(p) = enc.next_packet().unwrap() {
        assert!(!p.is_empty() && p.len() <= facekit_opus::MAX_PACKET_BYTES);
        bytes += p.len();
        packets += 1;
        let samples = dec.decode(&p).unwrap();
        assert_eq!(samples.len(), 320, "{name}: a packet decodes to 20 ms");
        decoded.extend(samples);
    }
    assert_eq!(packets, enc.packets());
    // The decoder's first pre-skip samples are the encoder's delay.
    let skip = enc.pre_skip() as usize * config.sample_rate as usize / OPUS_CLOCK_HZ as usize;
    assert!(skip > 0 && skip < 320, "{name}: lookahead {skip} samples");
    let decoded = &decoded[skip..];
    let reference = resample(&pcm.mono(), pcm.sample_rate, config.sample_rate);
    assert!(
        decoded.len() >= reference.len() && decoded.len() < reference.len() + 320,
        "{name}: {} samples decoded for {}",
        decoded.len(),
        reference.len()
    );
    // Timing: the envelopes (5 ms windows) line up best at lag 0 (within
    // one window), and closely (the sound is the speech, not noise).
    let w = 80;
    let (er, ed) = (
        envelope(&reference, w),
        envelope(&decoded[..reference.len()], w),
    );
    let mut best = (0i32, f64::MIN);
    for lag in -8i32..=8 {
        let (a, b) = if lag >= 0 {
            (&er[..er.len() - lag as usize], &ed[lag as usize..])
        } else {
            (&er[(-lag) as usize..], &ed[..ed.len() - (-lag) as usize])
        };
        let c = correlation(a, b);
        if c > best.1 {
            best = (lag, c);
        }
    }
    assert!(
        best.0.abs() <= 1,
        "{name}: the decoded sound is {} ms off",
        best.0 * 5
    );
    assert!(best.1 > 0.9, "{name}: envelope correlation {:.3}", best.1);
    let kbit = bytes as f64 * 8.0 / pcm.duration_s() / 1000.0;
    (kbit, packets)
}

#[test]
fn corpus_speech_codes_at_about_the_papers_rate() {
    let Some(root) = corpus::root("corpus_speech_codes_at_about_the_papers_rate") else {
        return;
    };
    for rel in [
        "speech/espeak-ng/espeak_en-us_22050.wav",
        "speech/pocketsphinx/librivox_0880.wav",
    ] {
        let pcm = parse_wav(&corpus::read(&root, rel)).unwrap();
        let (kbit, packets) = round_trip(rel, &pcm);
        eprintln!("{rel}: {packets} packets, {kbit:.2} kbit/s of Opus payload");
        // 12 kbit/s asked (variable rate); generous bounds either side.
        assert!(kbit > 4.0 && kbit < 20.0, "{rel}: {kbit:.2} kbit/s");
    }
}

#[test]
fn stereo_at_48k_is_mixed_and_kept_in_time() {
    // A gliding tone burst, silence, a burst: stereo at 48 kHz.
    let rate = 48_000;
    let mut samples = Vec::new();
    for i in 0..rate {
        let t = i as f64 / f64::from(rate);
        let on = !(0.3..0.6).contains(&t);
        let v = if on {
            (8_000.0 * (2.0 * std::f64::consts::PI * (200.0 + 300.0 * t) * t).sin()) as i16
        } else {
            0
        };
        samples.extend([v, v / 2]);
    }
    let pcm = Pcm {
        sample_rate: rate,
        channels: 2,
        samples,
    };
    round_trip("stereo 48 kHz", &pcm);
}

#[test]
fn settings_libopus_cannot_use_are_refused() {
    let pcm = Pcm {
        sample_rate: 16_000,
        channels: 1,
        samples: vec![0; 100],
    };
    for bad in [
        VoiceConfig {
            sample_rate: 22_050,
            ..VoiceConfig::default()
        },
        VoiceConfig {
            frame_ms: 25,
            ..VoiceConfig::default()
        },
        VoiceConfig {
            bitrate: 500,
            ..VoiceConfig::default()
        },
    ] {
        let e = VoiceEncoder::new(&pcm, &bad).err().expect("refused");
        assert!(matches!(e, facekit_opus::OpusError::Config(_)), "{e}");
    }
    // A packet that is not Opus is an error, not a crash.
    let mut dec = Decoder::new(16_000).unwrap();
    assert!(dec.decode(&[0xff; 3]).is_err());
}
