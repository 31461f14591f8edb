//! MediaPipe Face Landmarker's head pose (`facialTransformationMatrixes`)
//! in the shapes its JavaScript and Python results take, and as matrix
//! columns of a CSV: the head angles, FAPs 48-50 with Live Link Face's
//! signs, and the errors.

use fap_plugin::FapFrame;
use fap_tracking::arkit::ArkitMapping;
use fap_tracking::blendshapes::{BlendshapeCsvReader, BlendshapeJsonReader, CsvFlavour};
use fap_tracking::read::{ReadError, Sample, TrackReader};
use fap_tracking::{Plugin, TrackingPlugin};
use serde_json::json;

use crate::common::{config, drain, fixture, scratch};

/// The poses `fixtures/mediapipe-pose.py` wrote, per frame: the turn to
/// the subject's own left, the nod down, the tilt to the subject's right
/// (radians); frame 3 found no face.
const POSES: [Option<(f32, f32, f32)>; 5] = [
    Some((0.0, 0.0, 0.0)),
    Some((0.1, 0.05, 0.0)),
    Some((0.25, 0.1, -0.05)),
    None,
    Some((0.4, -0.15, 0.1)),
];

/// The fixtures' matrices carry 7 decimals.
const TOLERANCE: f32 = 1e-5;

fn all(reader: &mut dyn TrackReader) -> Vec<Sample> {
    let mut out = Vec::new();
    while let Some(s) = reader.next_sample().unwrap() {
        out.push(s);
    }
    out
}

/// The head channels (head_yaw, head_pitch, head_roll: 52..55) of each
/// sample hold the fixture's pose in the channels' (Live Link Face's)
/// convention: yaw positive to the face's right, so minus the turn left.
fn check_angles(
    what: &str,
    reader: &dyn TrackReader,
    samples: &[Sample],
    poses: &[(f32, f32, f32)],
) {
    for name in ["head_yaw", "head_pitch", "head_roll"] {
        let c = reader.channels().iter().find(|c| c.name == name).unwrap();
        assert!(c.present, "{what}: {name} is not present");
    }
    assert_eq!(samples.len(), poses.len(), "{what}");
    for (k, (s, &(left, down, right))) in samples.iter().zip(poses).enumerate() {
        let [yaw, pitch, roll] = [s.values[52], s.values[53], s.values[54]];
        assert!(
            (yaw + left).abs() < TOLERANCE,
            "{what} frame {k}: yaw {yaw}, turn left {left}"
        );
        assert!(
            (pitch - down).abs() < TOLERANCE,
            "{what} frame {k}: pitch {pitch}"
        );
        assert!(
            (roll - right).abs() < TOLERANCE,
            "{what} frame {k}: roll {roll}"
        );
    }
}

#[test]
fn the_javascript_result_gives_the_head_angles() {
    let text = std::fs::read_to_string(fixture("mediapipe-face-landmarker-pose.json")).unwrap();
    let mut r = BlendshapeJsonReader::new(&text, "mp.json", 30.0).unwrap();
    let s = all(&mut r);
    assert_eq!(s.len(), 5);
    assert!(!s[3].good, "frame 3 found no face");
    let kept: Vec<Sample> = s.iter().filter(|s| s.good).cloned().collect();
    let poses: Vec<_> = POSES.iter().flatten().copied().collect();
    check_angles("JavaScript", &r, &kept, &poses);
}

#[test]
fn the_python_result_gives_the_same_angles() {
    let text = std::fs::read_to_string(fixture("mediapipe-python-pose.json")).unwrap();
    let mut r = BlendshapeJsonReader::new(&text, "mp-py.json", 30.0).unwrap();
    let s = all(&mut r);
    assert_eq!((s.len(), s[3].good), (5, false));
    assert_eq!(
        s[1].time_us, 33_000,
        "timestamp_ms written as whole milliseconds"
    );
    let kept: Vec<Sample> = s.iter().filter(|s| s.good).cloned().collect();
    let poses: Vec<_> = POSES.iter().flatten().copied().collect();
    check_angles("Python", &r, &kept, &poses);
    // The blendshapes still read beside the matrices.
    let blink = fap_tracking::arkit::index_of("eyeBlinkLeft").unwrap();
    assert!(s[1].values[blink] > 0.5, "{}", s[1].values[blink]);
}

#[test]
fn matrix_columns_of_a_csv_give_the_same_angles() {
    let csv = std::fs::read(fixture("mediapipe-pose.csv")).unwrap();
    let mut r = BlendshapeCsvReader::new(&csv[..], "mp.csv", CsvFlavour::Generic, 30.0).unwrap();
    let s = all(&mut r);
    let poses: Vec<_> = POSES.iter().flatten().copied().collect();
    check_angles("CSV", &r, &s, &poses);
}

/// FAP `n` of a frame (0 when the frame leaves it out).
fn fap(f: &FapFrame, n: usize) -> f32 {
    f.get(n).unwrap_or(0.0)
}

#[test]
fn a_turn_to_the_left_is_positive_head_yaw_as_from_live_link_face() {
    // Through the whole plugin: the matrix -> head angles -> the ARKit
    // mapping's [rotations] -> FAPs 48-50.
    let path = fixture("mediapipe-face-landmarker-pose.json");
    let more = json!({ "filter": { "enabled": false } });
    let mut p = TrackingPlugin::new(&config("mediapipe-json", &path, more.clone())).unwrap();
    let frames = drain(&mut p).unwrap();
    assert_eq!(frames.len(), 5);
    let last = &frames[4];
    let (left, down, right) = POSES[4].unwrap();
    // FAP 49 head_yaw is positive to the face's left, 48 head_pitch
    // positive down, 50 head_roll positive to the face's right; 1 AU is
    // 1e-5 rad.
    assert!(
        (fap(last, 49) - left * 1e5).abs() < 5.0,
        "head_yaw {}",
        fap(last, 49)
    );
    assert!(
        (fap(last, 48) - down * 1e5).abs() < 5.0,
        "head_pitch {}",
        fap(last, 48)
    );
    assert!(
        (fap(last, 50) - right * 1e5).abs() < 5.0,
        "head_roll {}",
        fap(last, 50)
    );
    // The lost face holds the pose before it.
    assert_eq!(fap(&frames[3], 49), fap(&frames[2], 49));

    // Live Link Face's HeadYaw for the same turn (its yaw is positive to
    // the face's right) drives FAP 49 the same, through the same table.
    let dir = scratch("pose-llf");
    let take = dir.join("turn.csv");
    std::fs::write(
        &take,
        format!(
            "Timecode,BlendShapeCount,JawOpen,HeadYaw,HeadPitch,HeadRoll\n\
             10:00:00:00.000,61,0,0,0,0\n10:00:00:01.000,61,0,{},{down},{right}\n",
            -left
        ),
    )
    .unwrap();
    let mut p = TrackingPlugin::new(&config("livelinkface", &take, more)).unwrap();
    let llf = drain(&mut p).unwrap();
    for n in [48, 49, 50] {
        assert!(
            (fap(&llf[1], n) - fap(last, n)).abs() < 5.0,
            "FAP {n}: Live Link Face {} vs MediaPipe {}",
            fap(&llf[1], n),
            fap(last, n)
        );
    }
    // And the mapping alone agrees with both.
    let mapped = ArkitMapping::default().map(&[0.0; 52], Some([-left, down, right]), None);
    assert!((fap(&mapped, 49) - fap(last, 49)).abs() < 5.0);
    let _ = std::fs::remove_dir_all(&dir);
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

#[test]
fn bad_matrices_are_located_errors() {
    let frame = |m: &str| {
        format!(
            "[\n{{\"timestampMs\": 0, \"faceBlendshapes\": [{{\"categories\": [{{\"categoryName\": \"jawOpen\", \"score\": 0.5}}]}}],\n \"facialTransformationMatrixes\": [{m}]}}\n]"
        )
    };
    for (m, expected) in [
        (
            r#"{"rows": 4, "columns": 4, "data": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]}"#,
            "(16 numbers), found 12 numbers",
        ),
        (r#"{"rows": 3, "columns": 4, "data": []}"#, "rows: 3"),
        (
            r#"{"rows": 4, "columns": 4, "data": [1, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}"#,
            "not perpendicular",
        ),
        (
            r#"{"rows": 4, "columns": 4, "data": [-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}"#,
            "mirrors",
        ),
        (
            r#"{"data": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], "layout": "DIAGONAL"}"#,
            "layout",
        ),
        (r#"[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"#, "4 rows of 4"),
        (r#""identity""#, "a matrix per face"),
    ] {
        let text = frame(m);
        let e = BlendshapeJsonReader::new(&text, "m.json", 30.0)
            .err()
            .unwrap_or_else(|| panic!("{m} was read"));
        let (line, column, message) = located(e);
        assert_eq!((line, column), (3, 2), "{m}: {message}");
        assert!(message.contains(expected), "{m}: {message}");
        assert!(
            message.contains("facialTransformationMatrixes"),
            "{message}"
        );
    }
    // The pose given twice.
    let text = r#"[{"head": [0, 0, 0], "facialTransformationMatrixes": [], "jawOpen": 0.1}]"#;
    let (_, _, message) = located(
        BlendshapeJsonReader::new(text, "m.json", 30.0)
            .err()
            .unwrap(),
    );
    assert!(message.contains("give the head pose once"), "{message}");

    // A CSV with part of the rotation, or angles beside the matrix.
    let csv = "timestamp_ms,jawOpen,m00,m01,m02,m10,m11,m12,m20,m22\n0,0.1,1,0,0,0,1,0,0,1\n";
    let e = BlendshapeCsvReader::new(csv.as_bytes(), "p.csv", CsvFlavour::Generic, 30.0)
        .err()
        .unwrap();
    let (line, column, message) = located(e);
    assert_eq!((line, column), (1, 22), "{message}");
    assert!(message.contains("m21"), "{message}");
    let csv = "timestamp_ms,jawOpen,head_yaw,m00,m01,m02,m10,m11,m12,m20,m21,m22\n";
    let (_, column, message) = located(
        BlendshapeCsvReader::new(csv.as_bytes(), "p.csv", CsvFlavour::Generic, 30.0)
            .err()
            .unwrap(),
    );
    assert_eq!(column, 22, "{message}");
    assert!(message.contains("head pose once"), "{message}");
    // A row whose matrix is no rotation fails at its m00 cell.
    let csv = "time,jawOpen,m00,m01,m02,m10,m11,m12,m20,m21,m22\n0,0.1,0,0,0,0,1,0,0,0,1\n";
    let mut r =
        BlendshapeCsvReader::new(csv.as_bytes(), "p.csv", CsvFlavour::Generic, 30.0).unwrap();
    let (line, column, message) = located(r.next_sample().err().unwrap());
    assert_eq!((line, column), (2, 7), "{message}");
    assert!(message.contains("a column of zeros"), "{message}");
}
