//! The whole source: mapping, hold, calibration, filter, seeking, the
//! plugin through the host, the configuration's rules.

use fap_plugin::{FapFrame, FapSource, Plugin, SourceError};
use fap_tracking::TrackingPlugin;
use fap_tracking::arkit::index_of;
use fap_tracking::blendshapes::{BlendshapeCsvReader, CsvFlavour};
use fap_tracking::openface::{AuMapping, DEFAULT_OPENFACE_TOML};
use fap_tracking::read::TrackReader;
use serde_json::json;

use crate::common::{TAKE, config, corpus, drain, fixture, plugin_library, scratch};

const OFF: &str = r#"{"enabled": false}"#;

fn play(format: &str, path: &std::path::Path, more: serde_json::Value) -> Vec<FapFrame> {
    let mut p = TrackingPlugin::new(&config(format, path, more)).unwrap();
    drain(&mut p).unwrap()
}

fn unfiltered() -> serde_json::Value {
    json!({ "filter": serde_json::from_str::<serde_json::Value>(OFF).unwrap() })
}

/// Index of the frame where blendshape `name` is strongest in the take.
fn strongest(take: &[u8], name: &str) -> usize {
    let mut r = BlendshapeCsvReader::new(take, "take", CsvFlavour::LiveLinkFace, 30.0).unwrap();
    let i = index_of(name).unwrap();
    let mut best = (0, f32::MIN);
    let mut k = 0;
    while let Some(s) = r.next_sample().unwrap() {
        if s.values[i] > best.1 {
            best = (k, s.values[i]);
        }
        k += 1;
    }
    best.0
}

#[test]
fn the_take_moves_the_face_as_its_blendshapes_say() {
    let Some(root) = corpus("the_take_moves_the_face_as_its_blendshapes_say") else {
        return;
    };
    let path = root.join(TAKE);
    let take = std::fs::read(&path).unwrap();
    let frames = play("livelinkface", &path, unfiltered());
    assert_eq!(frames.len(), 150);
    assert_eq!(frames[1].time_us, 33_317);
    for f in &frames {
        f.validate().unwrap();
    }
    let at = |name: &str| &frames[strongest(&take, name)];
    assert!(
        at("jawOpen").get(3).unwrap() > 600.0,
        "open_jaw {:?}",
        at("jawOpen").get(3)
    );
    assert!(
        at("eyeBlinkLeft").get(19).unwrap() > 600.0,
        "close_t_l_eyelid"
    );
    assert!(
        at("eyeBlinkRight").get(20).unwrap() > 600.0,
        "close_t_r_eyelid"
    );
    let smile = at("mouthSmileLeft");
    assert!(
        smile.get(53).unwrap() > 0.0 && smile.get(59).unwrap() > 0.0,
        "stretch/raise_l_cornerlip"
    );
    // The eyes: LeftEyeYaw is negative (towards the face's left) all through
    // this take, so yaw_l_eyeball is positive (the standard's left).
    assert!(frames.iter().all(|f| f.get(23).unwrap() > 0.0));
    // Head angles are in the file (0: not streamed), so the head FAPs are sent, at rest.
    assert!(frames.iter().all(|f| f.get(49) == Some(0.0)));
}

#[test]
fn the_take_round_trips_through_arkit_names() {
    let Some(root) = corpus("the_take_round_trips_through_arkit_names") else {
        return;
    };
    let path = root.join(TAKE);
    let take = std::fs::read(&path).unwrap();
    let mapping = fap_tracking::arkit::ArkitMapping::default();
    let mut r =
        BlendshapeCsvReader::new(&take[..], "take", CsvFlavour::LiveLinkFace, 30.0).unwrap();
    let mut kept = 0;
    let mut frames = 0;
    while let Some(s) = r.next_sample().unwrap() {
        let mut w = [0.0; 52];
        w.copy_from_slice(&s.values[..52]);
        let back = mapping.unmap(&mapping.map(&w, None, None));
        // The strongest shape of the frame comes back among the three strongest,
        // within 0.15 of its weight.
        let top = (0..52).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap();
        let mut order: Vec<usize> = (0..52).collect();
        order.sort_by(|&a, &b| back[b].total_cmp(&back[a]));
        if order[..3].contains(&top) && (back[top] - w[top]).abs() < 0.15 {
            kept += 1;
        }
        frames += 1;
    }
    assert_eq!(frames, 150);
    assert!(
        kept >= 145,
        "the strongest shape came back in {kept} of {frames} frames"
    );
}

#[test]
fn openface_moves_the_face_and_holds_lost_frames() {
    let path = fixture("openface2-714.csv");
    let frames = play("openface", &path, unfiltered());
    assert_eq!(frames.len(), 6);
    assert_eq!(frames[5].time_us, 200_000);
    for f in &frames {
        f.validate().unwrap();
    }
    // Frame 4: AU12 4.0 (smile), AU26 3.0 (jaw), AU45 4.5 (blink), pose_Ry 0.2.
    let f = &frames[3];
    assert!(
        f.get(59).unwrap() > 0.0 && f.get(53).unwrap() > 0.0,
        "raise/stretch_l_cornerlip"
    );
    assert!(
        (f.get(3).unwrap() - 220.0 * 3.0 / 5.0).abs() < 1e-3,
        "open_jaw from Greta's AU26"
    );
    assert!(f.get(19).unwrap() > 600.0, "close_t_l_eyelid from AU45");
    // The head turned to the camera's right is the face's right: head_yaw negative.
    assert_eq!(f.get(49), Some(-20_000.0));
    assert_eq!(f.get(23), Some(20_000.0));
    // success 0 (frame 3) and confidence 0.40 (frame 5) hold the last good pose.
    assert_eq!(frames[2].values, frames[1].values);
    assert_eq!(frames[4].values, frames[3].values);
    assert_ne!(frames[5].values, frames[3].values);
    // The older layout has no gaze: the eyeball FAPs are not sent.
    let old = play("openface", &fixture("openface1-old.csv"), unfiltered());
    assert_eq!(old.len(), 4);
    assert_eq!(old[3].get(23), None);
    assert_eq!(old[3].get(49), Some(-20_000.0));
}

#[test]
fn the_corpus_openface_files_play() {
    let Some(root) = corpus("the_corpus_openface_files_play") else {
        return;
    };
    let mut ran = 0;
    for (name, frames) in [
        ("facsvatar_demo_openface2_first10frames.csv", 10),
        ("facsvatar_demo_openface2_clean_first50frames.csv", 50),
        ("pyfeat_OpenFace_Test_first5frames.csv", 5),
    ] {
        let path = root.join("tracking/openface").join(name);
        let mut p = TrackingPlugin::new(&config("openface", &path, json!({}))).unwrap();
        assert_eq!(p.source().summary().frames, frames, "{name}");
        let got = drain(&mut p).unwrap();
        assert_eq!(got.len(), frames, "{name}");
        for f in &got {
            f.validate().unwrap();
        }
        ran += 1;
    }
    assert_eq!(ran, 3);
    // FACSvatar's demo at 25 fps.
    let p = TrackingPlugin::new(&config(
        "openface",
        &root.join("tracking/openface/facsvatar_demo_openface2_first10frames.csv"),
        json!({}),
    ))
    .unwrap();
    assert_eq!(p.info().fps(), 25.0);
}

#[test]
fn greta_xml_is_a_mapping_too() {
    let Some(root) = corpus("greta_xml_is_a_mapping_too") else {
        return;
    };
    let xml = root.join("behaviour/greta/aulibrary.xml");
    let greta = AuMapping::from_file(&xml).unwrap();
    let shipped = AuMapping::default();
    // The shipped rows are Greta's, but AU09 (no Greta row) and AU45 (Greta's AU43).
    for (au, row) in &shipped.aus {
        match au {
            9 => assert!(!greta.aus.contains_key(&9)),
            _ => assert_eq!(greta.aus.get(au), Some(row), "AU{au}"),
        }
    }
    assert_eq!(greta.aus[&45], greta.aus[&43]);
    // And it drives the source.
    let frames = play(
        "openface",
        &fixture("openface2-714.csv"),
        json!({ "mapping": xml, "filter": {"enabled": false} }),
    );
    assert!(frames[3].get(59).unwrap() > 0.0);
    assert!(DEFAULT_OPENFACE_TOML.contains("au_r_full = 5.0"));
}

#[test]
fn neutral_calibration_rests_the_face() {
    let Some(root) = corpus("neutral_calibration_rests_the_face") else {
        return;
    };
    let path = root.join(TAKE);
    let calibrated = play(
        "livelinkface",
        &path,
        json!({ "filter": {"enabled": false}, "calibration": {"neutral_frames": 1} }),
    );
    assert_eq!(
        calibrated.len(),
        150,
        "the calibration frames are played too"
    );
    assert!(
        calibrated[0].values.iter().all(|&v| v == 0.0),
        "the neutral frame drives nothing"
    );
    let raw = play("livelinkface", &path, unfiltered());
    assert!(raw[0].get(3).unwrap() > 0.0);
    // Later frames move by what differs from the neutral.
    let k = strongest(&std::fs::read(&path).unwrap(), "jawOpen");
    assert!(calibrated[k].get(3).unwrap() > 0.0);
    assert!(calibrated[k].get(3).unwrap() < raw[k].get(3).unwrap());
    // A given neutral.
    let given = play(
        "livelinkface",
        &path,
        json!({ "filter": {"enabled": false}, "calibration": {"neutral": {"jawOpen": 1.0}} }),
    );
    assert!(given.iter().all(|f| f.get(3) == Some(0.0)));
    // A neutral for a channel the source does not have is refused.
    let e = TrackingPlugin::new(&config(
        "livelinkface",
        &path,
        json!({ "calibration": {"neutral": {"AU12": 1.0}} }),
    ))
    .err()
    .unwrap();
    assert!(
        matches!(e, SourceError::InvalidConfig(ref m) if m.contains("AU12")),
        "{e}"
    );
}

#[test]
fn the_filter_smooths_and_can_be_turned_off() {
    let Some(root) = corpus("the_filter_smooths_and_can_be_turned_off") else {
        return;
    };
    let path = root.join(TAKE);
    let raw = play("livelinkface", &path, unfiltered());
    let smooth = play("livelinkface", &path, json!({}));
    // Total variation of every FAP: the filter removes frame-to-frame jitter.
    let variation = |frames: &[FapFrame]| -> f64 {
        frames
            .windows(2)
            .map(|w| {
                w[0].values
                    .iter()
                    .zip(&w[1].values)
                    .map(|(a, b)| f64::from((a - b).abs()))
                    .sum::<f64>()
            })
            .sum()
    };
    let (r, s) = (variation(&raw), variation(&smooth));
    assert!(s < 0.9 * r, "filtered {s} vs raw {r}");
    assert_eq!(
        raw[0].values, smooth[0].values,
        "the first frame is passed through"
    );
    let e = TrackingPlugin::new(&config(
        "livelinkface",
        &path,
        json!({ "filter": {"min_cutoff": 0} }),
    ))
    .err()
    .unwrap();
    assert!(matches!(e, SourceError::InvalidConfig(_)), "{e}");
}

#[test]
fn seeking_lands_on_the_frame_as_played() {
    let Some(root) = corpus("seeking_lands_on_the_frame_as_played") else {
        return;
    };
    let path = root.join(TAKE);
    let all = play("livelinkface", &path, json!({}));
    let mut p = TrackingPlugin::new(&config("livelinkface", &path, json!({}))).unwrap();
    p.seek(1_000_000).unwrap();
    let rest = drain(&mut p).unwrap();
    let k = all.iter().position(|f| f.time_us >= 1_000_000).unwrap();
    assert_eq!(rest, all[k..].to_vec());
    assert_eq!(p.info().fps(), 30.0);
    // 149 steps of 33.3 ms and the last frame's own 33.3 ms.
    assert_eq!(p.info().duration_us, Some(4_965_983 + 33_333));
}

#[test]
fn the_plugin_plays_through_the_host() {
    let Some(root) = corpus("the_plugin_plays_through_the_host") else {
        return;
    };
    let path = root.join(TAKE);
    let plugin = fap_plugin_host::Plugin::open(plugin_library()).unwrap();
    assert_eq!(plugin.info().id, "org.facekit.fap-tracking");
    let mut hosted = plugin
        .create(&config("livelinkface", &path, json!({})))
        .unwrap();
    let own = play("livelinkface", &path, json!({}));
    assert_eq!(drain(&mut hosted).unwrap(), own);
    let mp = fixture("mediapipe-face-landmarker.json");
    let mut hosted = plugin
        .create(&config("mediapipe-json", &mp, json!({})))
        .unwrap();
    let frames = drain(&mut hosted).unwrap();
    assert_eq!(frames.len(), 5);
    // The frame without a face holds the last pose (the filter sees the same value twice).
    assert!(frames[3].get(19).unwrap() >= frames[2].get(19).unwrap() * 0.99);
    // A malformed file is MALFORMED with its place.
    let bad = scratch("host").join("bad.csv");
    std::fs::write(&bad, "Timecode,JawOpen\n00:00:00:00.000,x\n").unwrap();
    // The stream reaches it as the first frame: the error is the pull's.
    let mut hosted = plugin
        .create(&config("livelinkface", &bad, json!({})))
        .unwrap();
    let e = drain(&mut hosted).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("bad.csv:2:17"), "{text}");
    // A bad header fails at once.
    std::fs::write(&bad, "Timecode,JawShut\n").unwrap();
    let e = plugin
        .create(&config("livelinkface", &bad, json!({})))
        .err()
        .unwrap();
    assert!(e.to_string().contains("bad.csv:1:10"), "{e}");
}

#[test]
fn the_path_is_a_regular_file() {
    let dir = scratch("path");
    for path in [dir.clone(), "/dev/zero".into(), dir.join("missing.csv")] {
        let e = TrackingPlugin::new(&config("arkit-csv", &path, json!({})))
            .err()
            .unwrap();
        assert!(matches!(e, SourceError::Io(_)), "{}: {e}", path.display());
    }
    let e = TrackingPlugin::new(r#"{"format": "kinect", "path": "x"}"#)
        .err()
        .unwrap();
    assert!(matches!(e, SourceError::InvalidConfig(_)), "{e}");
    let e = TrackingPlugin::new(&config(
        "arkit-csv",
        &fixture("mediapipe-blendshapes.csv"),
        json!({ "mapping": dir }),
    ))
    .err()
    .unwrap();
    assert!(e.to_string().contains("not a regular file"), "{e}");
}

/// Columns of an OpenFace CSV by name, per row.
fn columns(text: &str, names: &[&str]) -> Vec<Vec<f64>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').map(str::trim).collect();
    let at: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            at.iter().map(|&i| f[i].parse().unwrap()).collect()
        })
        .collect()
}

#[test]
fn openface_head_yaw_and_roll_signs_agree_with_the_landmarks() {
    let Some(root) = corpus("openface_head_yaw_and_roll_signs_agree_with_the_landmarks") else {
        return;
    };
    let mut ran = 0;
    for name in [
        "pyfeat_OpenFace_Test_first5frames.csv",
        "facsvatar_demo_openface2_first10frames.csv",
    ] {
        let path = root.join("tracking/openface").join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        // Face contour ends (0, 16), nose tip (30), outer eye corners (36: image left, the
        // person's right eye; 45: the person's left eye), in image pixels (y down).
        let lm = columns(&text, &["x_0", "x_16", "x_30", "y_36", "y_45"]);
        let frames = play("openface", &path, unfiltered());
        assert_eq!(frames.len(), lm.len());
        for (f, p) in frames.iter().zip(&lm) {
            // The nose right of the face's middle in the image: the head turned to the
            // person's left, head_yaw's positive direction.
            let nose = p[2] - (p[0] + p[1]) / 2.0;
            if nose.abs() > 0.003 * (p[1] - p[0]) {
                assert_eq!(
                    f.get(49).unwrap() > 0.0,
                    nose > 0.0,
                    "{name}: yaw {:?} nose {nose}",
                    f.get(49)
                );
            }
            // The person's left eye higher in the image: the head rolled towards the
            // person's right, head_roll's positive direction.
            let tilt = p[3] - p[4];
            if tilt.abs() > 1.0 {
                assert_eq!(
                    f.get(50).unwrap() > 0.0,
                    tilt > 0.0,
                    "{name}: roll {:?} tilt {tilt}",
                    f.get(50)
                );
            }
        }
        ran += 1;
    }
    assert_eq!(ran, 2);
}
