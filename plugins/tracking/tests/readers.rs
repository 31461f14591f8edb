//! The readers over the corpus files and the fixtures: frame counts, times,
//! value ranges, held frames, located errors.

use fap_tracking::arkit::index_of;
use fap_tracking::blendshapes::{
    BlendshapeCsvReader, BlendshapeJsonReader, CsvFlavour, timecode_seconds,
};
use fap_tracking::openface::OpenFaceReader;
use fap_tracking::read::{ReadError, Sample, TrackReader};
use fap_tracking::source::scan;

use crate::common::{TAKE, corpus, fixture};

fn all(reader: &mut dyn TrackReader) -> Vec<Sample> {
    let mut out = Vec::new();
    while let Some(s) = reader.next_sample().unwrap() {
        out.push(s);
    }
    out
}

fn channel(reader: &dyn TrackReader, name: &str) -> usize {
    reader
        .channels()
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no channel {name}"))
}

#[test]
fn timecodes_are_60_fps_frames() {
    assert_eq!(timecode_seconds("00:00:01:30.000"), Some(1.5));
    let t = timecode_seconds("13:13:04:31.652").unwrap();
    assert!((t - (47584.0 + 31.652 / 60.0)).abs() < 1e-9);
    for bad in [
        "13:13:04",
        "13:13:04:60.0",
        "1:2:3:4:5",
        "aa:00:00:00",
        "00:61:00:00",
        "00:00:00:1x",
        "",
    ] {
        assert_eq!(timecode_seconds(bad), None, "{bad}");
    }
}

#[test]
fn the_live_link_face_take_reads_at_30_hz() {
    let Some(root) = corpus("the_live_link_face_take_reads_at_30_hz") else {
        return;
    };
    let text = std::fs::read(root.join(TAKE)).unwrap();
    let mut r = BlendshapeCsvReader::new(&text[..], TAKE, CsvFlavour::LiveLinkFace, 30.0).unwrap();
    assert!(
        r.channels()[..52].iter().all(|c| c.present),
        "all 52 shapes in the header"
    );
    assert!(
        r.channels()[52..].iter().all(|c| c.present),
        "head and eye angles"
    );
    let samples = all(&mut r);
    assert_eq!(samples.len(), 150);
    assert_eq!(samples[0].time_us, 0);
    // 30 Hz: FF steps by 2 at 60 fps, 33.3 ms (the .fff fraction moves it by < 0.02 ms).
    for w in samples.windows(2) {
        let dt = w[1].time_us - w[0].time_us;
        assert!((33_316..=33_334).contains(&dt), "{dt} µs");
    }
    assert!((samples[149].time_us - 4_965_983).abs() <= 1);
    for s in &samples {
        assert!(s.values[..52].iter().all(|v| (0.0..=1.0).contains(v)));
        assert!(
            s.values[55..].iter().all(|v| v.abs() < 0.7),
            "eye angles in radians"
        );
    }
    assert_eq!(r.clamped(), 0, "this take stays within [0, 1]");
    // The strongest moments of a range-of-motion take.
    let jaw = index_of("jawOpen").unwrap();
    let blink = index_of("eyeBlinkLeft").unwrap();
    let max = |i: usize| samples.iter().map(|s| s.values[i]).fold(0.0, f32::max);
    assert!(
        max(jaw) > 0.9 && max(blink) > 0.9,
        "{} {}",
        max(jaw),
        max(blink)
    );
}

#[test]
fn the_take_summary_names_what_never_moves() {
    let Some(root) = corpus("the_take_summary_names_what_never_moves") else {
        return;
    };
    let text = std::fs::read(root.join(TAKE)).unwrap();
    let mut r = BlendshapeCsvReader::new(&text[..], TAKE, CsvFlavour::LiveLinkFace, 30.0).unwrap();
    let s = scan(&mut r).unwrap();
    assert_eq!(s.frames, 150);
    assert!((s.fps.unwrap() - 30.0).abs() < 0.01, "{:?}", s.fps);
    // Head rotation was not streamed in this take.
    for head in ["head_yaw", "head_pitch", "head_roll"] {
        assert!(s.never_moved.iter().any(|n| n == head), "{head}: {s}");
    }
    assert!(!s.never_moved.iter().any(|n| n == "jawOpen"));
    assert!(s.missing.is_empty(), "{s}");
}

#[test]
fn overshoots_are_clamped_and_counted() {
    let take = "Timecode,BlendshapeCount,JawOpen,EyeLookInRight\n00:00:00:00.000,61,-0.01,1.003\n00:00:00:02.000,61,0.5,0.9\n";
    let mut r =
        BlendshapeCsvReader::new(take.as_bytes(), "t.csv", CsvFlavour::LiveLinkFace, 30.0).unwrap();
    let s = all(&mut r);
    assert_eq!(s[0].values[index_of("jawOpen").unwrap()], 0.0);
    assert_eq!(s[0].values[index_of("eyeLookInRight").unwrap()], 1.0);
    assert_eq!(s[1].time_us, 33_333);
    assert_eq!(r.clamped(), 2);
}

#[test]
fn the_openface_corpus_files_read_by_name() {
    let Some(root) = corpus("the_openface_corpus_files_read_by_name") else {
        return;
    };
    let dir = root.join("tracking/openface");
    // (file, frames, columns, gaze present)
    let files = [
        ("facsvatar_demo_openface2_first10frames.csv", 10, 714, true),
        (
            "facsvatar_demo_openface2_clean_first50frames.csv",
            50,
            26,
            true,
        ),
        ("pyfeat_OpenFace_Test_first5frames.csv", 5, 431, false),
    ];
    let mut ran = 0;
    for (name, frames, columns, gaze) in files {
        let text = std::fs::read(dir.join(name)).unwrap();
        let header = text.split(|&b| b == b'\n').next().unwrap();
        assert_eq!(
            header.iter().filter(|&&b| b == b',').count() + 1,
            columns,
            "{name}"
        );
        let mut r = OpenFaceReader::new(&text[..], name, 0.75, None).unwrap();
        let aus = r
            .channels()
            .iter()
            .filter(|c| c.name.starts_with("AU"))
            .count();
        assert_eq!(aus, 17, "{name}: the 17 AU intensities");
        assert_eq!(
            r.channels()[channel(&r, "gaze_angle_x")].present,
            gaze,
            "{name}"
        );
        assert!(r.channels()[channel(&r, "pose_Ry")].present, "{name}");
        let s = all(&mut r);
        assert_eq!(s.len(), frames, "{name}");
        assert!(s.iter().all(|s| s.good), "{name}: every frame tracked");
        for s in &s {
            for (c, v) in r.channels().iter().zip(&s.values) {
                if c.name.starts_with("AU") {
                    assert!((0.0..=5.0).contains(v), "{name}: {} {v}", c.name);
                } else {
                    assert!(v.abs() < 1.6, "{name}: {} {v} rad", c.name);
                }
            }
        }
        ran += 1;
    }
    assert_eq!(ran, 3);
    // FACSvatar's demo is 25 fps; its clean subset renumbers frames from 0 but keeps the times.
    let text = std::fs::read(dir.join(files[0].0)).unwrap();
    let s = all(&mut OpenFaceReader::new(&text[..], "f", 0.75, None).unwrap());
    assert_eq!(s[1].time_us, 40_000);
    assert_eq!(s[9].time_us, 360_000);
}

#[test]
fn openface_frames_below_the_threshold_are_not_good() {
    for (name, frames) in [("openface2-714.csv", 6), ("openface1-old.csv", 4)] {
        let text = std::fs::read(fixture(name)).unwrap();
        let mut r = OpenFaceReader::new(&text[..], name, 0.75, None).unwrap();
        let s = all(&mut r);
        assert_eq!(s.len(), frames);
        let good: Vec<bool> = s.iter().map(|s| s.good).collect();
        assert_eq!(
            &good[..4],
            [true, true, false, true],
            "{name}: success 0 at frame 3"
        );
        if frames == 6 {
            assert!(!good[4], "confidence 0.40 < 0.75");
            assert!(good[5]);
        }
        let au12 = channel(&r, "AU12");
        assert_eq!(s[3].values[au12], 4.0);
        assert_eq!(s[3].time_us, 120_000);
    }
    // A lower threshold lets frame 5 through.
    let text = std::fs::read(fixture("openface2-714.csv")).unwrap();
    let s = all(&mut OpenFaceReader::new(&text[..], "f", 0.3, None).unwrap());
    assert!(s[4].good);
}

#[test]
fn mediapipe_has_no_tongue_out_and_never_moves_cheek_puff() {
    let text = std::fs::read_to_string(fixture("mediapipe-face-landmarker.json")).unwrap();
    let mut r = BlendshapeJsonReader::new(&text, "mp.json", 30.0).unwrap();
    let tongue = index_of("tongueOut").unwrap();
    assert!(!r.channels()[tongue].present);
    let summary = scan(&mut r).unwrap();
    assert_eq!(summary.frames, 5);
    assert_eq!(summary.held, 1, "frame 3 found no face");
    assert!(
        summary.never_moved.contains(&"cheekPuff".to_string()),
        "{summary}"
    );
    assert!(
        summary.missing.contains(&"tongueOut".to_string()),
        "{summary}"
    );
    assert!(
        summary.missing.contains(&"head_yaw".to_string()),
        "{summary}"
    );

    let csv = std::fs::read(fixture("mediapipe-blendshapes.csv")).unwrap();
    let mut r = BlendshapeCsvReader::new(&csv[..], "mp.csv", CsvFlavour::Generic, 30.0).unwrap();
    let s = all(&mut r);
    assert_eq!(s.len(), 4);
    assert_eq!(s[1].time_us, 33_333);
    assert_eq!(s[2].values[index_of("eyeBlinkLeft").unwrap()], 0.95);
    // A frame-number column is not a blendshape.
    let csv = "frame,jawOpen\n0,0.5\n1,0.25\n";
    let mut r =
        BlendshapeCsvReader::new(csv.as_bytes(), "f.csv", CsvFlavour::Generic, 25.0).unwrap();
    let s = all(&mut r);
    assert_eq!(
        (s[1].time_us, s[1].values[index_of("jawOpen").unwrap()]),
        (40_000, 0.25)
    );
    assert!(!r.channels()[tongue].present);
}

#[test]
fn arkit_json_reads_names_head_and_eyes() {
    let text = r#"{"frames": [
        {"time": 0.0, "blendshapes": {"jawOpen": 0.5, "EyeBlinkLeft": 1.2}, "head": [0.1, 0.0, 0.0]},
        {"time": 0.5, "blendshapes": [{"name": "jawOpen", "value": 0.25}], "eyes": {"leftYaw": 0.1, "rightPitch": -0.2}}
    ]}"#;
    let mut r = BlendshapeJsonReader::new(text, "a.json", 30.0).unwrap();
    assert_eq!(r.clamped(), 1);
    let s = all(&mut r);
    assert_eq!(s[1].time_us, 500_000);
    assert_eq!(s[0].values[index_of("eyeBlinkLeft").unwrap()], 1.0);
    assert_eq!(s[0].values[52], 0.1);
    assert_eq!(s[1].values[55], 0.1);
    assert_eq!(s[1].values[58], -0.2);
}

fn located(e: ReadError) -> (usize, usize, String) {
    match e {
        ReadError::Malformed {
            line,
            column,
            message,
            ..
        } => (line, column, message),
        e => panic!("{e}"),
    }
}

fn at(e: ReadError) -> (usize, usize) {
    let (line, column, _) = located(e);
    (line, column)
}

#[test]
fn malformed_files_are_located() {
    // A number that is not one, in the row's third field (after ", ").
    let csv = "frame, timestamp, confidence, success, AU12_r\n1, 0.0, 0.9, 1, 1.0\n2, 0.04, 0.9, 1, abc\n";
    let mut r = OpenFaceReader::new(csv.as_bytes(), "of.csv", 0.75, None).unwrap();
    r.next_sample().unwrap();
    let (line, column, message) = located(r.next_sample().unwrap_err());
    assert_eq!((line, column), (3, 18), "{message}");
    assert!(message.contains("AU12"), "{message}");
    // A short row.
    let csv = "frame, timestamp, AU12_r\n1, 0.0\n";
    let mut r = OpenFaceReader::new(csv.as_bytes(), "of.csv", 0.75, None).unwrap();
    let (line, _, message) = located(r.next_sample().unwrap_err());
    assert_eq!(line, 2);
    assert!(message.contains("2 fields: the header has 3"), "{message}");
    // Time going back.
    let csv = "frame, timestamp, AU12_r\n1, 0.5, 1\n2, 0.1, 1\n";
    let mut r = OpenFaceReader::new(csv.as_bytes(), "of.csv", 0.75, None).unwrap();
    r.next_sample().unwrap();
    assert_eq!(located(r.next_sample().unwrap_err()).0, 3);
    // Not OpenFace at all.
    let e = OpenFaceReader::new("a,b,c\n1,2,3\n".as_bytes(), "x.csv", 0.75, None)
        .err()
        .unwrap();
    assert!(located(e).2.contains("nothing to animate"));
    // A bad timecode, an unknown column.
    let take = "Timecode,JawOpen\n00:00:00:00.000,0.1\n00:00:00:99.000,0.1\n";
    let mut r =
        BlendshapeCsvReader::new(take.as_bytes(), "t.csv", CsvFlavour::LiveLinkFace, 30.0).unwrap();
    r.next_sample().unwrap();
    assert_eq!(at(r.next_sample().unwrap_err()), (3, 1));
    let e = BlendshapeCsvReader::new(
        "Timecode,JawOpen,JawShut\n".as_bytes(),
        "t.csv",
        CsvFlavour::LiveLinkFace,
        30.0,
    )
    .err()
    .unwrap();
    let (line, column, message) = located(e);
    assert_eq!((line, column), (1, 18), "{message}");
    // JSON: serde's place, or the key's.
    let e = BlendshapeJsonReader::new("[{\"jawOpen\": 0.1},\n {\"jawOpen\": }]", "j.json", 30.0)
        .err()
        .unwrap();
    assert_eq!(located(e).0, 2);
    let e = BlendshapeJsonReader::new(
        "[{\"blendshapes\":\n {\"jawOpen\": \"x\"}}]",
        "j.json",
        30.0,
    )
    .err()
    .unwrap();
    assert_eq!(at(e), (2, 3));
}

#[test]
fn hostile_lines_are_bounded() {
    // A line longer than the bound is refused, not buffered without end.
    let long = format!("frame, timestamp, AU12_r\n1, 0, {}\n", "1".repeat(2 << 20));
    let mut r = OpenFaceReader::new(long.as_bytes(), "big.csv", 0.75, None).unwrap();
    assert!(
        located(r.next_sample().unwrap_err())
            .2
            .contains("longer than")
    );
    // Bytes that are not UTF-8.
    let mut r = OpenFaceReader::new(
        &b"frame, timestamp, AU12_r\n1, 0, \xff\n"[..],
        "b.csv",
        0.75,
        None,
    )
    .unwrap();
    assert_eq!(at(r.next_sample().unwrap_err()), (2, 7));
}
