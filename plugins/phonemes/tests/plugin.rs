//! In process and through the host: every corpus file of a supported kind.

use std::path::{Path, PathBuf};

use fap_lipsync::readers::Format;
use fap_lipsync::{Alphabet, VisemeClass};
use fap_phonemes::PhonemesPlugin;
use fap_plugin::{FapFrame, FapSource, Plugin, SourceError};

use crate::common::{config, corpus, drain, plugin_library, scratch};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../player/lipsync/tests/data")
        .join(name)
}

/// The corpus files the plugin reads with "auto", with the format it must
/// find and the frame count at 25 fps: the input's end, then closing
/// silence until the track has ended on 300 ms of silence, rounded up to a
/// frame (e.g. Rhubarb's librivox cues end on 250 ms of X at 2.99 s: 50 ms
/// more, 3.04 s, frames 0..=76).
fn corpus_files(root: &Path) -> Vec<(PathBuf, Format, usize)> {
    let s = root.join("speech");
    vec![
        (
            s.join("pocketsphinx/librivox_0880.allphone.txt"),
            Format::PocketSphinx,
            83,
        ),
        (
            s.join("pocketsphinx/librivox_0880.phones_forced.txt"),
            Format::PocketSphinx,
            79,
        ),
        (s.join("rhubarb/librivox_0880.tsv"), Format::RhubarbTsv, 77),
        (
            s.join("rhubarb/librivox_0880.phonetic.tsv"),
            Format::RhubarbTsv,
            79,
        ),
        (
            s.join("rhubarb/librivox_0880.basic_shapes.tsv"),
            Format::RhubarbTsv,
            84,
        ),
        (
            s.join("rhubarb/espeak_en-us.dialog.tsv"),
            Format::RhubarbTsv,
            58,
        ),
        (s.join("rhubarb/librivox_0880.xml"), Format::RhubarbXml, 77),
        (
            s.join("rhubarb/librivox_0880.json"),
            Format::RhubarbJson,
            77,
        ),
        (
            s.join("rhubarb/librivox_0880.dialog.json"),
            Format::RhubarbJson,
            77,
        ),
        (
            s.join("espeak-ng/events_en-us_ascii.tsv"),
            Format::EspeakEvents(Alphabet::EspeakAscii),
            59,
        ),
        (
            s.join("espeak-ng/events_en-us_ipa.tsv"),
            Format::EspeakEvents(Alphabet::Ipa),
            59,
        ),
    ]
}

fn check(frames: &[FapFrame], expected: usize, what: &str) {
    assert_eq!(frames.len(), expected, "{what}");
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.time_us, k as i64 * 40_000, "{what}");
        f.validate().unwrap();
        assert!(f.mask.contains(1), "{what}");
    }
    assert_eq!(
        frames.last().unwrap().viseme.select1,
        0,
        "{what} ends neutral"
    );
    // Speech moves the mouth: more than two visemes appear.
    let mut seen: Vec<u8> = frames.iter().map(|f| f.viseme.select1).collect();
    seen.sort();
    seen.dedup();
    assert!(seen.len() > 2, "{what}: {seen:?}");
}

#[test]
fn corpus_every_supported_file_plays_in_process_and_through_the_host() {
    let Some(root) = corpus("corpus_every_supported_file_plays") else {
        return;
    };
    let plugin = fap_plugin_host::Plugin::open(plugin_library()).unwrap();
    assert_eq!(plugin.info().id, "org.facekit.fap-phonemes");
    let files = corpus_files(&root);
    for (path, format, frames) in &files {
        let mut own = PhonemesPlugin::new(&config(path, "")).unwrap();
        assert_eq!(own.format(), *format, "{}", path.display());
        // The length is known before playing, and is the frames' length.
        let duration = own.info().duration_us;
        assert_eq!(
            duration,
            Some(*frames as i64 * 40_000),
            "{}",
            path.display()
        );
        let expected = drain(&mut own).unwrap();
        check(&expected, *frames, &path.display().to_string());
        let mut hosted = plugin.create(&config(path, "")).unwrap();
        assert_eq!(hosted.info().fps(), 25.0);
        assert_eq!(drain(&mut hosted).unwrap(), expected, "{}", path.display());
        // Seeking: JSON inputs are held whole and seek back; streamed ones
        // seek forward only.
        let mut fresh = plugin.create(&config(path, "")).unwrap();
        fresh.seek(1_000_000).unwrap();
        assert_eq!(
            drain(&mut fresh).unwrap(),
            expected[25..].to_vec(),
            "{}",
            path.display()
        );
        let back = fresh.seek(0);
        if format.streams() {
            assert!(matches!(back, Err(SourceError::Unsupported(_))), "{back:?}");
        } else {
            back.unwrap();
            assert_eq!(drain(&mut fresh).unwrap(), expected, "{}", path.display());
        }
    }
    assert_eq!(files.len(), 11);
}

#[test]
fn the_fixture_formats_play_and_the_options_apply() {
    for (name, format) in [
        ("hello.pho", Format::Mbrola),
        ("ciao_xface.pho", Format::Xface),
        ("azure_visemes.json", Format::Azure),
        ("azure_object.json", Format::Azure),
    ] {
        let mut p = PhonemesPlugin::new(&config(&fixture(name), "")).unwrap();
        assert_eq!(p.format(), format, "{name}");
        assert!(drain(&mut p).unwrap().len() > 5, "{name}");
    }
    let path = fixture("hello.pho");
    let mut p = PhonemesPlugin::new(&config(
        &path,
        r#"{"fps": 50, "low_level": true, "visemes": false}"#,
    ))
    .unwrap();
    assert_eq!(p.info().fps(), 50.0);
    let frames = drain(&mut p).unwrap();
    assert!(
        frames
            .iter()
            .all(|f| !f.mask.contains(1) && f.get(3).is_some())
    );
    assert!(
        frames.iter().any(|f| f.get(3).unwrap() > 100.0),
        "the jaw opens"
    );
    let dom = drain(&mut PhonemesPlugin::new(&config(&path, "")).unwrap()).unwrap();
    let key =
        drain(&mut PhonemesPlugin::new(&config(&path, r#"{"coarticulation": false}"#)).unwrap())
            .unwrap();
    assert_eq!(dom.len(), key.len());
    assert_ne!(dom, key, "keyframe blending differs from dominance");
    // Forcing a format reads the file as that format.
    let e = PhonemesPlugin::new(&config(&path, r#"{"format": "rhubarb-tsv"}"#)).err();
    let e = match e {
        Some(e) => e,
        None => {
            drain(&mut PhonemesPlugin::new(&config(&path, r#"{"format": "rhubarb-tsv"}"#)).unwrap())
                .unwrap_err()
        }
    };
    assert!(matches!(e, SourceError::Malformed(_)), "{e:?}");
    assert!(e.to_string().contains("hello.pho:1:"), "{e}");
    let _ = VisemeClass::Aa;
}

#[test]
fn malformed_files_are_malformed_at_their_place_through_the_host() {
    let dir = scratch("malformed");
    let plugin = fap_plugin_host::Plugin::open(plugin_library()).unwrap();
    for (name, text, at) in [
        (
            "bad.tsv",
            "0.00\tX\n0.10\tB\n0.20\tZ\n0.30\tX\n",
            "bad.tsv:3:6",
        ),
        ("late.pho", "_ 50\nh 60\nl 7x\n", "late.pho:3:3"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let mut own = PhonemesPlugin::new(&config(&path, "")).unwrap();
        let e = drain(&mut own).unwrap_err();
        assert!(matches!(e, SourceError::Malformed(_)), "{e:?}");
        assert!(e.to_string().contains(at), "{e}");
        let SourceError::Malformed(cause) = &e else {
            unreachable!()
        };
        assert!(
            cause
                .downcast_ref::<fap_lipsync::readers::ReadError>()
                .is_some()
        );
        let mut hosted = plugin.create(&config(&path, "")).unwrap();
        let e = drain(&mut hosted).unwrap_err();
        assert!(matches!(e, SourceError::Malformed(_)), "{e:?}");
        assert!(e.to_string().contains(at), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn configurations_and_paths_are_checked() {
    for bad in [
        "{}",
        r#"{"path": "x.tsv", "speed": 2}"#,
        r#"{"path": "x.tsv", "format": "wav"}"#,
    ] {
        assert!(
            matches!(PhonemesPlugin::new(bad), Err(SourceError::InvalidConfig(_))),
            "{bad}"
        );
    }
    let path = fixture("hello.pho");
    for fps in ["0", "-3", "5000"] {
        let e = PhonemesPlugin::new(&config(&path, &format!(r#"{{"fps": {fps}}}"#)))
            .err()
            .unwrap();
        assert!(matches!(e, SourceError::InvalidConfig(_)), "{fps}: {e:?}");
    }
    let e = PhonemesPlugin::new(&config(&path, r#"{"visemes": false}"#))
        .err()
        .unwrap();
    assert!(matches!(e, SourceError::InvalidConfig(_)), "{e:?}");
    let dir = scratch("paths");
    let missing = dir.join("missing.tsv");
    let e = PhonemesPlugin::new(&config(&missing, "")).err().unwrap();
    assert!(
        matches!(e, SourceError::Io(_)) && e.to_string().contains("missing.tsv"),
        "{e}"
    );
    // A folder and a device are not regular files (a device could be read without end).
    for p in [dir.clone(), PathBuf::from("/dev/zero")] {
        let e = PhonemesPlugin::new(&config(&p, "")).err().unwrap();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }
    // A file whose format is not recognised asks for "format".
    let odd = dir.join("odd.dat");
    std::fs::write(&odd, "MohoSwitch1\n1 rest\n").unwrap();
    let e = PhonemesPlugin::new(&config(&odd, "")).err().unwrap();
    assert!(
        matches!(e, SourceError::InvalidConfig(_)) && e.to_string().contains("\"format\""),
        "{e}"
    );
    // Larger than the limit: refused before reading.
    let big = dir.join("big.tsv");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(fap_phonemes::MAX_INPUT_BYTES + 1).unwrap();
    let e = PhonemesPlugin::new(&config(&big, "")).err().unwrap();
    assert!(e.to_string().contains("larger than"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
