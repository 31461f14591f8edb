//! `facekit convert-stream`: FAP streams written as Live Link Face CSV
//! takes and ARKit-named JSON; the round trip over the corpus take.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use fap_codec::text::{FapFileWriter, FapHeader};
use fap_tracking::arkit::{ARKIT_BLENDSHAPES, ArkitMapping};
use fap_tracking::blendshapes::{BlendshapeCsvReader, BlendshapeJsonReader, CsvFlavour};
use fap_tracking::read::{Sample, TrackReader};

/// How far a round-tripped weight of one of a frame's strongest shapes may
/// be from the take's (weights run 0..=1). Measured on the corpus take: at worst 0.038
/// (eyeBlinkRight, frame 122, among 450 strong shapes);
/// see `the_corpus_take_round_trips_keeping_its_strongest_shapes`.
const TOLERANCE: f32 = 0.05;

fn facekit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .output()
        .expect("facekit runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("convert-stream-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read_csv(path: &Path) -> Vec<Sample> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let name = path.display().to_string();
    let mut r = BlendshapeCsvReader::new(file, &name, CsvFlavour::LiveLinkFace, 30.0).unwrap();
    std::iter::from_fn(|| r.next_sample().unwrap()).collect()
}

/// The take as FAPs through fap-tracking's reader and mapping, in a .fap
/// file at 30 fps (the take's rate).
fn take_as_fap(take: &Path, out: &Path) -> Vec<Sample> {
    let samples = read_csv(take);
    let mapping = ArkitMapping::default();
    let header = FapHeader::new("alex_rom_3", 30.0, samples.len() as u64);
    let mut w = FapFileWriter::new(std::fs::File::create(out).unwrap(), &header).unwrap();
    for (k, s) in samples.iter().enumerate() {
        let weights: [f32; 52] = s.values[..52].try_into().unwrap();
        let v = &s.values[52..];
        let mut frame = mapping.map(
            &weights,
            Some([v[0], v[1], v[2]]),
            Some([v[3], v[4], v[5], v[6]]),
        );
        // The writer numbers frames by their time at the header's rate.
        frame.time_us = (k as f64 * 1e6 / 30.0).round() as i64;
        w.write_frame(&frame).unwrap();
    }
    w.finish().unwrap();
    samples
}

#[test]
fn corpus_the_corpus_take_round_trips_keeping_its_strongest_shapes() {
    let Some(root) = facekit_test_support::corpus::root("corpus_the_corpus_take_round_trips")
    else {
        return;
    };
    let take = root.join("tracking/livelinkface/alex_rom_3_rows1631-1780.csv");
    let dir = scratch("round-trip");
    let fap = dir.join("take.fap");
    let original = take_as_fap(&take, &fap);
    assert_eq!(original.len(), 150);
    let csv = dir.join("back.csv");
    let o = facekit(&[
        "convert-stream",
        fap.to_str().unwrap(),
        csv.to_str().unwrap(),
        "--timecode",
        "13:13:58:53.212",
    ]);
    assert!(
        o.status.success(),
        "{}\n{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    assert!(
        text(&o.stdout).contains("150 frames"),
        "{}",
        text(&o.stdout)
    );
    // The corpus take's exact header and timecode format.
    let written = std::fs::read_to_string(&csv).unwrap();
    let corpus = std::fs::read_to_string(&take).unwrap();
    assert_eq!(written.lines().next(), corpus.lines().next());
    let first_row = written.lines().nth(1).unwrap();
    assert!(first_row.starts_with("13:13:58:53.212,61,"), "{first_row}");
    assert!(
        written
            .lines()
            .nth(2)
            .unwrap()
            .starts_with("13:13:58:55.212,61,")
    );
    let back = read_csv(&csv);
    assert_eq!(back.len(), original.len());
    // Every frame's three strongest shapes (those above 0.2) come back.
    let mut checked = 0;
    let mut worst = (0.0f32, "", 0);
    for (k, (a, b)) in original.iter().zip(&back).enumerate() {
        let mut order: Vec<usize> = (0..52).collect();
        order.sort_by(|&i, &j| a.values[j].total_cmp(&a.values[i]));
        // The eyeLook* shapes are left to the eye angles, checked below: the
        // take has both, and its FAPs 23-26 come from the angles (the
        // shapes then drive only the eyelids), so unmap splits the gaze
        // between shapes that the take weighs otherwise.
        let gaze = |i: usize| ARKIT_BLENDSHAPES[i].starts_with("eyeLook");
        order.retain(|&i| !gaze(i));
        for &i in order.iter().take(3).filter(|&&i| a.values[i] > 0.2) {
            let err = (a.values[i] - b.values[i]).abs();
            if err > worst.0 {
                worst = (err, ARKIT_BLENDSHAPES[i], k);
            }
            checked += 1;
        }
    }
    eprintln!(
        "round trip: {checked} strong shapes, worst error {:.4} ({} in frame {})",
        worst.0, worst.1, worst.2
    );
    assert!(checked >= 150, "{checked}");
    assert!(
        worst.0 <= TOLERANCE,
        "{} in frame {} is off by {}",
        worst.1,
        worst.2,
        worst.0
    );
    // The eye angles come back through unmap_angles.
    for (a, b) in original.iter().zip(&back) {
        for c in 55..59 {
            assert!(
                (a.values[c] - b.values[c]).abs() < 1e-3,
                "{} vs {}",
                a.values[c],
                b.values[c]
            );
        }
    }
    // JSON holds the same weights, and fap-tracking's JSON reader reads it.
    let json = dir.join("back.json");
    let o = facekit(&[
        "convert-stream",
        fap.to_str().unwrap(),
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let json_text = std::fs::read_to_string(&json).unwrap();
    let mut r = BlendshapeJsonReader::new(&json_text, "back.json", 30.0).unwrap();
    let from_json: Vec<Sample> = std::iter::from_fn(|| r.next_sample().unwrap()).collect();
    assert_eq!(from_json.len(), back.len());
    for (a, b) in from_json.iter().zip(&back) {
        assert!(
            (a.time_us - b.time_us).abs() <= 1,
            "{} vs {}",
            a.time_us,
            b.time_us
        );
        for i in 0..52 {
            assert!((a.values[i] - b.values[i]).abs() < 1e-5);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_jaw_ramp_becomes_jaw_open_rising_at_the_rate_asked() {
    let dir = scratch("ramp");
    let fap = dir.join("ramp.fap");
    let header = FapHeader::new("ramp", 25.0, 3);
    let mut w = FapFileWriter::new(std::fs::File::create(&fap).unwrap(), &header).unwrap();
    for k in 0..3 {
        let mut f = fap_source::FapFrame {
            time_us: k * 40_000,
            ..fap_source::FapFrame::default()
        };
        f.set(3, 200.0 * k as f32).unwrap(); // open_jaw, MNS
        w.write_frame(&f).unwrap();
    }
    w.finish().unwrap();
    let csv = dir.join("ramp.csv");
    let o = facekit(&[
        "convert-stream",
        fap.to_str().unwrap(),
        csv.to_str().unwrap(),
        "--fps",
        "50",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let rows = read_csv(&csv);
    let jaw = fap_tracking::arkit::index_of("jawOpen").unwrap();
    let jaws: Vec<f32> = rows.iter().map(|s| s.values[jaw]).collect();
    // 3 frames at 25 fps are 0.12 s: 6 rows at 50 fps, the jaw opening.
    assert_eq!(jaws.len(), 6, "{jaws:?}");
    assert!(jaws[0] < 0.05, "{jaws:?}");
    assert!(jaws.windows(2).all(|w| w[1] >= w[0] - 1e-4), "{jaws:?}");
    assert!(jaws[4] > jaws[1] + 0.05, "{jaws:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_outputs_and_inputs_exit_with_their_codes_and_write_nothing() {
    let dir = scratch("errors");
    let bad = dir.join("bad.fap");
    std::fs::write(&bad, "2.1 bad 25 1\n0 0 1 0\n").unwrap();
    let out = dir.join("out.csv");
    let o = facekit(&[
        "convert-stream",
        bad.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("bad.fap:"), "{}", text(&o.stderr));
    assert!(!out.exists());
    let o = facekit(&[
        "convert-stream",
        "demo",
        dir.join("out.txt").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let o = facekit(&[
        "convert-stream",
        "demo",
        out.to_str().unwrap(),
        "--timecode",
        "25:61:00:00",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let missing = dir.join("missing.fba");
    let o = facekit(&[
        "convert-stream",
        missing.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(4), "{}", text(&o.stderr));
    assert!(!out.exists());
    // Nothing but what was asked for is left in the folder.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_demo_sequence_converts_and_its_visemes_are_reported_as_left_out() {
    let dir = scratch("demo");
    let out = dir.join("demo.json");
    let o = facekit(&["convert-stream", "demo", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let frames = v["frames"].as_array().unwrap();
    // The demo is 6 s at 25 fps.
    assert_eq!(frames.len(), 150);
    assert_eq!(frames[0]["blendshapes"].as_object().unwrap().len(), 52);
    // Its blinks and head turns come through; its visemes cannot.
    let blinks = frames
        .iter()
        .filter(|f| f["blendshapes"]["eyeBlinkLeft"].as_f64().unwrap() > 0.5)
        .count();
    assert!(blinks > 0, "the demo blinks");
    assert!(
        frames
            .iter()
            .any(|f| f["head"]["yaw"].as_f64().unwrap().abs() > 0.05)
    );
    let note = text(&o.stderr);
    assert!(
        note.contains("visemes or expressions") && note.contains("of 150 frames"),
        "{note}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
