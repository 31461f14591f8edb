//! The .fap reader and writer: corpus, round trips, malformed input.

use fap_codec::text::{
    FapFileReader, FapHeader, TextError, TextErrorKind, read_fap_file, write_fap_file,
};
use mpeg4_fap::{FapFrame, FapMask};
use proptest::prelude::*;

use crate::common::{corpus, fap_files};

fn read_str(s: &str) -> Result<(FapHeader, Vec<FapFrame>), TextError> {
    let mut r = FapFileReader::new(s.as_bytes())?;
    let mut frames = Vec::new();
    for f in r.by_ref() {
        frames.push(f?);
    }
    Ok((r.header().clone(), frames))
}

fn mask_line(faps: &[usize], columns: usize) -> String {
    (1..=columns)
        .map(|f| if faps.contains(&f) { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
}

fn round_trip(header: &FapHeader, frames: &[FapFrame]) -> (FapHeader, Vec<FapFrame>) {
    let bytes = write_fap_file(Vec::new(), header, frames).unwrap();
    read_str(std::str::from_utf8(&bytes).unwrap()).unwrap()
}

#[test]
fn corpus_files_read_and_round_trip() {
    let Some(dir) = corpus("corpus_files_read_and_round_trip") else {
        return;
    };
    let files = fap_files(&dir);
    let mut checked = 0;
    for path in &files {
        let (header, frames) = read_fap_file(path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            frames.len() as u64,
            header.frame_count,
            "{}",
            path.display()
        );
        assert!(!frames.is_empty(), "{}", path.display());
        assert!(frames.windows(2).all(|w| w[0].time_us < w[1].time_us));
        let (h2, f2) = round_trip(&header, &frames);
        assert_eq!(h2, header, "{}", path.display());
        assert_eq!(f2, frames, "{}", path.display());
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} corpus .fap files were read");
}

#[test]
fn corpus_xface_anger_has_108_frames_of_48_faps_and_a_crlf_twin() {
    let Some(dir) = corpus("corpus_xface_anger") else {
        return;
    };
    let (h, frames) = read_fap_file(dir.join("fap/xface/anger.fap")).unwrap();
    assert_eq!(
        (h.version.as_str(), h.fps, frames.len()),
        ("2.1", 25.0, 108)
    );
    assert_eq!(h.name, r"C:\Users\balci\Work\FACE\exml2fap\files\TempFile");
    assert!(frames.iter().all(|f| f.mask.iter().count() == 48));
    assert_eq!(frames[1].time_us, 40_000);
    // Frame 1: `1 0 8 10 1 1 8 8 ...`; FAP 3 is the first masked FAP.
    assert_eq!(frames[1].get(3), Some(0.0));
    assert_eq!(frames[1].get(4), Some(8.0));
    assert_eq!(frames[1].get(5), Some(10.0));
    let (_, crlf) = read_fap_file(dir.join("fap/xface/anger.crlf.fap")).unwrap();
    assert_eq!(crlf, frames);
}

#[test]
fn corpus_vreng_eyes_starts_at_frame_1() {
    let Some(dir) = corpus("corpus_vreng_eyes") else {
        return;
    };
    let mut r = FapFileReader::open(dir.join("fap/vreng/eyes.fap")).unwrap();
    assert_eq!((r.header().version.as_str(), r.header().fps), ("2.0", 2.0));
    let first = r.next_numbered().unwrap().unwrap();
    assert_eq!(first.number, 1);
    assert_eq!(first.frame.time_us, 500_000);
    assert_eq!(
        first.frame.mask.iter().collect::<Vec<_>>(),
        (19..=26).collect::<Vec<_>>()
    );
    assert_eq!(r.count(), 51);
}

#[test]
fn corpus_greta_69_columns_first_entry_is_fap_1() {
    let Some(dir) = corpus("corpus_greta") else {
        return;
    };
    let (h, frames) = read_fap_file(dir.join("fap/greta/AU_Interpolation_1131.fap")).unwrap();
    assert_eq!(h.mask_columns, 69);
    assert_eq!(h.name, "AU Interpolation_1131.fap");
    // The eyelids (19..=22) close: the upper lids more than the lower.
    let f = &frames[0];
    assert_eq!(f.mask.iter().collect::<Vec<_>>(), vec![19, 20, 21, 22]);
    assert_eq!([f.get(19), f.get(21)], [Some(626.0), Some(133.0)]);
}

#[test]
fn corpus_synthetic_high_level() {
    let Some(dir) = corpus("corpus_synthetic_high_level") else {
        return;
    };
    let (_, frames) = read_fap_file(dir.join("fap/synthetic/highlevel_example.fap")).unwrap();
    assert_eq!(frames.len(), 3);
    let f = &frames[1];
    assert_eq!(
        (f.viseme.select1, f.viseme.select2, f.viseme.blend),
        (1, 10, 32)
    );
    let e = f.expression;
    assert_eq!(
        (e.select1, e.intensity1, e.select2, e.intensity2),
        (1, 63, 6, 20)
    );
    assert_eq!(f.get(3), Some(300.0));
}

#[test]
fn tabs_crlf_comments_gaps_and_blank_lines() {
    let m = mask_line(&[3, 48], 68).replace(' ', "\t");
    let text = format!(
        "# made by hand\r\n\r\n2.0\tmy face.fap\t10\t3\r\n{m}\r\n0\t5\t-170\r\n# a comment between frames\r\n{m}\r\n4 6 0\r\n\n{m}\n9 7 340"
    );
    let (h, frames) = read_str(&text).unwrap();
    assert_eq!((h.name.as_str(), h.fps), ("my face.fap", 10.0));
    assert_eq!(
        frames.iter().map(|f| f.time_us).collect::<Vec<_>>(),
        vec![0, 400_000, 900_000]
    );
    assert_eq!(frames[2].get(48), Some(340.0));
    assert_eq!(frames[0].get(48), Some(-170.0));
    let (_, back) = round_trip(&h, &frames);
    assert_eq!(back, frames);
}

#[test]
fn a_long_file_streams_without_loading_it_whole() {
    // A reader over a generator: 200,000 frames are read while at most one
    // line is held.
    struct Gen {
        n: u64,
        total: u64,
        pending: Vec<u8>,
        pos: usize,
    }
    impl std::io::Read for Gen {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.pos == self.pending.len() {
                if self.n > self.total {
                    return Ok(0);
                }
                self.pending = if self.n == 0 {
                    format!("2.1 gen 25 {}\n", self.total).into_bytes()
                } else {
                    format!("{}\n{} {}\n", mask_line(&[3], 68), self.n - 1, self.n % 100)
                        .into_bytes()
                };
                self.pos = 0;
                self.n += 1;
            }
            let k = buf.len().min(self.pending.len() - self.pos);
            buf[..k].copy_from_slice(&self.pending[self.pos..self.pos + k]);
            self.pos += k;
            Ok(k)
        }
    }
    let total = 200_000;
    let source = Gen {
        n: 0,
        total,
        pending: Vec::new(),
        pos: 0,
    };
    let r = FapFileReader::new(std::io::BufReader::new(source)).unwrap();
    let mut count = 0u64;
    let mut last = FapFrame::default();
    for f in r {
        last = f.unwrap();
        count += 1;
    }
    assert_eq!(count, total);
    assert_eq!(last.get(3), Some((total % 100) as f32));
}

fn error_of(text: &str) -> TextError {
    match read_str(text) {
        Ok(_) => panic!("accepted a malformed file:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn malformed_short_frame_line() {
    let text = format!("2.1 x 25 1\n{}\n0 1 2\n", mask_line(&[3, 4, 5], 68));
    let e = error_of(&text);
    assert!(
        matches!(
            e.kind,
            TextErrorKind::ShortFrameLine {
                expected: 3,
                found: 2
            }
        ),
        "{e}"
    );
    assert_eq!((e.line, e.column), (3, 6));
    assert_eq!(
        e.to_string(),
        "3:6: the frame line has 2 values after the frame number; the mask asks for 3"
    );
}

#[test]
fn malformed_long_frame_line_points_at_the_extra_value() {
    let text = format!("2.1 x 25 1\n{}\n0 1 2 99\n", mask_line(&[3, 4], 68));
    let e = error_of(&text);
    assert!(
        matches!(
            e.kind,
            TextErrorKind::LongFrameLine {
                expected: 2,
                found: 3
            }
        ),
        "{e}"
    );
    assert_eq!((e.line, e.column), (3, 7));
}

#[test]
fn malformed_mask_of_wrong_length() {
    let text = format!("2.1 x 25 1\n{}\n0 1\n", mask_line(&[3], 67));
    let e = error_of(&text);
    assert!(
        matches!(e.kind, TextErrorKind::MaskLength { found: 67 }),
        "{e}"
    );
    assert_eq!(e.line, 2);
    let text = format!("2.1 x 25 1\n{} 0 0\n0 1\n", mask_line(&[3], 68));
    let e = error_of(&text);
    assert!(
        matches!(e.kind, TextErrorKind::MaskLength { found: 70 }),
        "{e}"
    );
    assert_eq!((e.line, e.column), (2, 2 * 69 + 1));
}

#[test]
fn malformed_mask_entry() {
    let text = format!("2.1 x 25 1\n2 {}\n0 1\n", &mask_line(&[3], 68)[2..]);
    let e = error_of(&text);
    assert!(
        matches!(e.kind, TextErrorKind::BadMaskEntry { index: 1, .. }),
        "{e}"
    );
    assert_eq!((e.line, e.column), (2, 1));
}

#[test]
fn malformed_value_out_of_range() {
    // open_jaw: QP 4, so at most 1860 * 4 = 7440 FAPU.
    let text = format!("2.1 x 25 1\n{}\n0 7441\n", mask_line(&[3], 68));
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, TextErrorKind::OutOfRange { what, max, .. } if what == "FAP 3 (open_jaw)" && *max == 7440.0),
        "{e}"
    );
    assert_eq!((e.line, e.column), (3, 3));
    let text = format!("2.1 x 25 1\n{}\n0 15 0 0 0 0\n", mask_line(&[1, 3], 68));
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, TextErrorKind::OutOfRange { what, .. } if what == "viseme_select1"),
        "{e}"
    );
    let text = format!("2.1 x 25 1\n{}\n0 1 64 0 0 0 0\n", mask_line(&[2], 68));
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, TextErrorKind::OutOfRange { what, .. } if what == "expression_intensity1"),
        "{e}"
    );
    assert_eq!(e.column, 5);
}

#[test]
fn malformed_number() {
    let text = format!("2.1 x 25 1\n{}\n0 1x\n", mask_line(&[3], 68));
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, TextErrorKind::BadNumber { found, .. } if found == "1x"),
        "{e}"
    );
    let text = format!("2.1 x 25 1\n{}\nA 1\n", mask_line(&[3], 68));
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, TextErrorKind::BadNumber { what, .. } if what == "the frame number"),
        "{e}"
    );
    let text = format!("2.1 x 25 1\n{}\n0 nan\n", mask_line(&[3], 68));
    assert!(matches!(
        error_of(&text).kind,
        TextErrorKind::BadNumber { .. }
    ));
}

#[test]
fn malformed_truncated_file() {
    let frame = format!("{}\n0 1\n", mask_line(&[3], 68));
    // Fewer frames than declared.
    let e = error_of(&format!("2.1 x 25 3\n{frame}"));
    assert!(
        matches!(
            e.kind,
            TextErrorKind::Truncated {
                declared: 3,
                found: 1
            }
        ),
        "{e}"
    );
    // Cut after a mask line.
    let e = error_of(&format!("2.1 x 25 2\n{frame}{}\n", mask_line(&[3], 68)));
    assert!(matches!(e.kind, TextErrorKind::MissingFrameLine), "{e}");
    assert_eq!(e.line, 4);
    // Cut in the middle of a frame line.
    let e = error_of(&format!("2.1 x 25 1\n{}\n0", mask_line(&[3, 4], 68)));
    assert!(
        matches!(e.kind, TextErrorKind::ShortFrameLine { .. }),
        "{e}"
    );
    // A header count of 0 is "not known".
    assert_eq!(
        read_str(&format!("2.1 x 25 0\n{frame}")).unwrap().1.len(),
        1
    );
}

#[test]
fn malformed_header_and_order() {
    assert!(matches!(error_of("").kind, TextErrorKind::MissingHeader));
    assert!(matches!(
        error_of("# only a comment\n").kind,
        TextErrorKind::MissingHeader
    ));
    assert!(matches!(
        error_of("3.1 bap 25 1\n").kind,
        TextErrorKind::UnsupportedVersion(_)
    ));
    assert!(matches!(
        error_of("2.1 x 25\n").kind,
        TextErrorKind::BadHeader { .. }
    ));
    assert!(matches!(
        error_of("2.1 x 0 1\n").kind,
        TextErrorKind::BadNumber { .. }
    ));
    let frame = |n: u32| format!("{}\n{n} 1\n", mask_line(&[3], 68));
    let e = error_of(&format!("2.1 x 25 2\n{}{}", frame(5), frame(5)));
    assert!(
        matches!(
            e.kind,
            TextErrorKind::FrameOrder {
                previous: 5,
                found: 5
            }
        ),
        "{e}"
    );
    assert_eq!((e.line, e.column), (5, 1));
    let e = error_of(&format!("2.1 x 25 1\n{}{}", frame(0), frame(1)));
    assert!(
        matches!(e.kind, TextErrorKind::TooManyFrames { declared: 1 }),
        "{e}"
    );
}

#[test]
fn errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("fap-codec-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.fap");
    std::fs::write(&path, "2.1 x 25 1\n0 0\n").unwrap();
    let e = read_fap_file(&path).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}:2:4: the mask line has 2 entries; expected 68 (or Greta's 69)",
            path.display()
        )
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn greta_extra_column_set_carries_a_skipped_value() {
    let text = format!("2.1 g 25 1\n{} 1\n0 10 99\n", mask_line(&[3], 68));
    let (h, frames) = read_str(&text).unwrap();
    assert_eq!(h.mask_columns, 69);
    assert_eq!(frames[0].get(3), Some(10.0));
    assert_eq!(frames[0].mask, FapMask(1 << 2));
}

fn arb_frame() -> impl Strategy<Value = FapFrame> {
    (
        any::<u128>(),
        proptest::collection::vec(-1800i32..1800, 68),
        (0u8..=14, 0u8..=14, 0u8..=63, any::<bool>()),
        (
            0u8..=6,
            0u8..=63,
            0u8..=6,
            0u8..=63,
            any::<bool>(),
            any::<bool>(),
        ),
        any::<bool>(),
    )
        .prop_map(|(mask, vals, v, e, half)| {
            let mut f = FapFrame {
                mask: FapMask(mask & FapMask::ALL.0),
                ..FapFrame::default()
            };
            for n in f.mask.iter().filter(|&n| n >= 3) {
                f.values[n - 1] = vals[n - 1] as f32 + if half { 0.5 } else { 0.0 };
            }
            if f.mask.contains(1) {
                f.viseme = mpeg4_fap::Viseme {
                    select1: v.0,
                    select2: v.1,
                    blend: v.2,
                    def: v.3,
                };
            }
            if f.mask.contains(2) {
                f.expression = mpeg4_fap::Expression {
                    select1: e.0,
                    intensity1: e.1,
                    select2: e.2,
                    intensity2: e.3,
                    init_face: e.4,
                    def: e.5,
                };
            }
            f
        })
}

proptest! {
    #![proptest_config(crate::common::proptest_config("text", 256))]
    #[test]
    fn write_then_read_gives_the_same_frames(
        frames in proptest::collection::vec((arb_frame(), 1u64..5), 1..20),
        greta in any::<bool>(),
        fps in prop_oneof![Just(25.0), Just(10.0), Just(30.0), Just(12.5)],
    ) {
        let mut n = 0;
        let frames: Vec<FapFrame> = frames
            .into_iter()
            .map(|(mut f, gap)| {
                n += gap;
                f.time_us = (n as f64 * 1e6 / fps).round() as i64;
                f
            })
            .collect();
        let mut header = FapHeader::new("prop test", fps, 0);
        if greta {
            header.mask_columns = 69;
        }
        let (h, back) = round_trip(&header, &frames);
        prop_assert_eq!(h.mask_columns, header.mask_columns);
        prop_assert_eq!(back, frames);
    }
}

#[test]
fn frame_rates_and_numbers_whose_times_cannot_be_told_apart_are_refused() {
    let frame = |n: u64| format!("{}\n{n} 1\n", mask_line(&[3], 68));
    let e = error_of(&format!("2.1 x 1e300 1\n{}", frame(0)));
    assert!(matches!(e.kind, TextErrorKind::BadNumber { .. }), "{e}");
    let e = error_of(&format!("2.1 x 25 1\n{}", frame(u64::MAX)));
    assert!(
        matches!(&e.kind, TextErrorKind::OutOfRange { what, .. } if what == "the frame number"),
        "{e}"
    );
    assert_eq!((e.line, e.column), (3, 1));
    // The largest frame number: past it, the one-hour gap rule says no
    // first (a frame that far cannot follow frame 0).
    let max = (fap_codec::text::MAX_TIME_US as f64 * 25.0 / 1e6) as u64;
    let e = error_of(&format!("2.1 x 25 1\n{}", frame(max)));
    assert!(matches!(e.kind, TextErrorKind::FrameGap { .. }), "{e}");
    // The latest first frame taken (one hour at 25 fps) converts back exactly.
    let (h, frames) = read_str(&format!("2.1 x 25 1\n{}", frame(90_000))).unwrap();
    let (_, back) = round_trip(&h, &frames);
    assert_eq!(back, frames);
}

/// One rule for pauses (`fap_codec::MAX_FRAME_GAP_US`, one hour) in the
/// .fap reader, with the frame number's line and column.
#[test]
fn a_frame_more_than_an_hour_after_the_one_before_is_refused_where_it_is() {
    let frame = |n: u64| format!("{}\n{n} 1\n", mask_line(&[3], 68));
    // 25 fps: 90,000 frames is one hour exactly.
    let ok = format!("2.1 x 25 0\n{}{}", frame(0), frame(90_000));
    assert_eq!(read_str(&ok).unwrap().1.len(), 2);
    let e = error_of(&format!("2.1 x 25 0\n{}{}", frame(0), frame(90_001)));
    assert!(
        matches!(
            e.kind,
            TextErrorKind::FrameGap {
                previous: Some(0),
                found: 90_001,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!((e.line, e.column), (5, 1));
    assert!(e.to_string().contains("at most 3600 s apart"), "{e}");
    // The jump of the issue: frame numbers that leap to 1,000,000,000.
    let e = error_of(&format!("2.1 x 25 0\n{}{}", frame(1), frame(1_000_000_000)));
    assert!(matches!(e.kind, TextErrorKind::FrameGap { .. }), "{e}");
    // The first frame follows time 0.
    let e = error_of(&format!("2.1 x 25 0\n{}", frame(1_000_000_000)));
    assert!(
        matches!(e.kind, TextErrorKind::FrameGap { previous: None, .. }),
        "{e}"
    );
}

/// Tokens quoted in errors are bounded and escaped (issue 15).
#[test]
fn errors_quote_bounded_escaped_text() {
    let long = "9".repeat(100_000);
    let e = error_of(&format!("2.1 x 25 1\n{}\n{long}x 1\n", mask_line(&[3], 68)));
    let msg = e.to_string();
    assert!(msg.len() < 400, "{} bytes: {msg}", msg.len());
    assert!(msg.contains('…'), "{msg}");
    let e = error_of(&format!(
        "2.1 x 25 1\n{}\n0 1\0\x1b[2J\n",
        mask_line(&[3], 68)
    ));
    let msg = e.to_string();
    assert!(msg.contains("1\\0\\x1b[2J"), "{msg}");
    assert!(!msg.contains('\0') && !msg.contains('\x1b'), "{msg:?}");
}
