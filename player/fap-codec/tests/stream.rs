//! Streams of any length: the streaming encoder's bytes, its bounded
//! groups, long streams past the last time code, and the one rule for
//! pauses (`fap_codec::MAX_FRAME_GAP_US`) in the encoder and the decoder.

use std::io::Write;

use fap_codec::fba::{
    CodecSummary, Decoder, EncodeError, Encoder, EncoderConfig, FbaErrorKind, MAX_GOP_FRAMES,
    decode,
};
use mpeg4_fap::FapFrame;

fn encoder(intra_period: u32) -> Encoder {
    Encoder::new(EncoderConfig {
        fap_quant: 1,
        fps: 25.0,
        intra_period,
        ..EncoderConfig::default()
    })
    .unwrap()
}

fn frame(i: usize) -> FapFrame {
    let mut f = FapFrame::default();
    let t = i as f32 / 10.0;
    f.set(3, (200.0 * t.sin().abs()).round()).unwrap();
    f.set(48, (3000.0 * (t * 0.3).sin()).round()).unwrap();
    if i % 997 < 40 {
        f.set(31, 50.0).unwrap(); // a mask change now and then
    }
    f.time_us = (i as f64 * 40_000.0) as i64;
    f
}

/// Counts the bytes and how many writes there were, keeping none.
#[derive(Default)]
struct Sink {
    bytes: Vec<u8>,
    writes: usize,
    largest_write: usize,
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.bytes.extend_from_slice(buf);
        self.writes += 1;
        self.largest_write = self.largest_write.max(buf.len());
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn the_streaming_encoder_writes_what_encode_full_makes_group_by_group() {
    let frames: Vec<FapFrame> = (0..12_000).map(frame).collect();
    for period in [0, 1, 7, 256] {
        let e = encoder(period);
        let full = e.encode_full(&frames).unwrap();
        let mut stream = e.stream(Sink::default());
        for f in &frames {
            stream.push(*f).unwrap();
        }
        let done = stream.finish().unwrap();
        assert_eq!(done.out.bytes, full.bytes, "intra period {period}");
        assert_eq!(done.bytes as usize, full.bytes.len());
        assert_eq!(
            (done.intra_frames, done.predicted_frames),
            (full.intra_frames, full.predicted_frames)
        );
        // Written a group at a time, never the whole stream at once.
        assert!(done.out.writes > 3, "{} writes", done.out.writes);
        assert!(done.out.largest_write < full.bytes.len() / 2);
        // The running summary is the one computed from the whole stream.
        let whole = CodecSummary::compare(&frames, &full.reconstruction, full.bytes.len(), 25.0);
        assert_eq!(done.summary, whole);
        assert_eq!(decode(&full.bytes).unwrap(), full.reconstruction);
    }
}

#[test]
fn a_group_holds_at_most_max_gop_frames_even_without_an_intra_period() {
    let frames: Vec<FapFrame> = (0..3 * MAX_GOP_FRAMES)
        .map(|i| {
            let mut f = frame(i);
            f.set(31, 0.0).unwrap(); // one mask throughout
            f
        })
        .collect();
    let full = encoder(0).encode_full(&frames).unwrap();
    assert!(full.intra_frames >= 3, "{} intra frames", full.intra_frames);
    assert_eq!(decode(&full.bytes).unwrap(), full.reconstruction);
}

#[test]
fn a_stream_longer_than_the_last_time_code_encodes_and_decodes() {
    // Frames each 30 minutes apart, up to 40 hours: past 31:59:59 the intra
    // frames carry no time code and the clock counts on.
    let frames: Vec<FapFrame> = (0..80)
        .map(|i| {
            let mut f = frame(i);
            f.time_us = i as i64 * 1_800_000_000;
            f
        })
        .collect();
    let full = encoder(1).encode_full(&frames).unwrap();
    let back = decode(&full.bytes).unwrap();
    assert_eq!(back, full.reconstruction);
    assert_eq!(back.last().unwrap().time_us, 79 * 1_800_000_000);
}

#[test]
fn the_encoder_refuses_a_pause_longer_than_an_hour() {
    let mut frames: Vec<FapFrame> = (0..3).map(frame).collect();
    frames[2].time_us = frames[1].time_us + fap_codec::MAX_FRAME_GAP_US + 1;
    match encoder(0).encode_full(&frames) {
        Err(EncodeError::BadFrame { index: 2, reason }) => {
            assert!(reason.contains("at most 3600 s apart"), "{reason}")
        }
        other => panic!("{other:?}"),
    }
    // Exactly an hour is taken.
    frames[2].time_us = frames[1].time_us + fap_codec::MAX_FRAME_GAP_US;
    encoder(0).encode_full(&frames).unwrap();
    // The jump of the issue (frame 1,000,000,000 at 25 fps) is refused
    // instead of becoming 33 MB of skip codes.
    frames[2].time_us = 40_000_000_000_000;
    assert!(encoder(0).encode_full(&frames).is_err());
}

#[test]
fn the_decoder_refuses_a_pause_longer_than_an_hour() {
    // Intra frames at 0 and 50 min, each with a time code (0:00:00,
    // 0:50:00); then the second time code's hours are set to 3 by hand:
    // 3:50:00 is 230 minutes after the frame before.
    let frames: Vec<FapFrame> = (0..2)
        .map(|i| {
            let mut f = frame(i);
            f.time_us = i as i64 * 3_000_000_000;
            f
        })
        .collect();
    let mut bytes = encoder(1).encode(&frames).unwrap();
    assert_eq!(decode(&bytes).unwrap()[1].time_us, 3_000_000_000);
    let planes: Vec<usize> = bytes
        .windows(4)
        .enumerate()
        .filter(|(_, w)| *w == [0, 0, 1, 0xBB])
        .map(|(i, _)| i)
        .collect();
    assert_eq!(planes.len(), 2);
    // is_intra(1) fba_object_mask(2) is_frame_rate(1) frame_rate(8)
    // seconds(4) frequency_offset(1) is_time_code(1), then hours(5).
    let hours_bit = (planes[1] + 4) * 8 + 18;
    for (k, bit) in [0u8, 0, 0, 1, 1].into_iter().enumerate() {
        let (byte, shift) = ((hours_bit + k) / 8, 7 - (hours_bit + k) % 8);
        bytes[byte] = (bytes[byte] & !(1 << shift)) | (bit << shift);
    }
    let mut d = Decoder::new(&bytes[..]).unwrap();
    assert!(d.next_frame().unwrap().is_some());
    let e = d.next_frame().unwrap_err();
    assert_eq!(
        e.kind,
        FbaErrorKind::FrameGap {
            previous_us: 0,
            time_us: 13_800_000_000
        },
        "{e}"
    );
    assert!(e.to_string().contains("at most 3600 s apart"), "{e}");
}
