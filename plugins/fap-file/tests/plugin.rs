//! Playing files in process and through the host.

use std::path::Path;

use fap_codec::fba::{Encoder, EncoderConfig, decode};
use fap_codec::source::{FapFileSource, Format};
use fap_codec::text::read_fap_file;
use fap_file::FapFilePlugin;
use fap_plugin::{FapFrame, FapSource, Plugin, Pull, SourceError};

use crate::common::{corpus, plugin_library, scratch};

fn drain(source: &mut dyn FapSource) -> Result<Vec<FapFrame>, SourceError> {
    let mut out = Vec::new();
    loop {
        match source.pull()? {
            Pull::Frame(f) => out.push(f),
            Pull::End => return Ok(out),
            Pull::Pending => panic!("a file source is never pending"),
        }
    }
}

fn config(path: &Path) -> String {
    serde_json::json!({ "path": path }).to_string()
}

/// anger.fap and an .fba encoding of it, with the frames the library gives.
fn fixtures(test: &str) -> Option<[(std::path::PathBuf, Vec<FapFrame>); 2]> {
    let dir = corpus(test)?;
    let fap = dir.join("fap/xface/anger.fap");
    let (h, frames) = read_fap_file(&fap).unwrap();
    let bytes = Encoder::new(EncoderConfig {
        fap_quant: 2,
        fps: h.fps,
        ..EncoderConfig::default()
    })
    .unwrap()
    .encode(&frames)
    .unwrap();
    // No extension: the format is found by the magic bytes.
    let fba = scratch().join(format!("{test}-anger"));
    std::fs::write(&fba, &bytes).unwrap();
    Some([(fap, frames), (fba, decode(&bytes).unwrap())])
}

#[test]
fn in_process_plays_fap_and_fba_like_the_library() {
    let Some(files) = fixtures("in_process") else {
        return;
    };
    for (path, expected) in files {
        let mut s = FapFilePlugin::new(&config(&path)).unwrap();
        let info = s.info();
        assert_eq!((info.fps_num, info.fps_den), (25, 1));
        assert_eq!(info.duration_us, Some(108 * 40_000));
        assert_eq!(drain(&mut s).unwrap(), expected, "{}", path.display());
        assert_eq!(s.pull().unwrap(), Pull::End);
    }
}

#[test]
fn through_the_host_the_plugin_streams_the_same_frames() {
    let Some(files) = fixtures("through_the_host") else {
        return;
    };
    let lib = plugin_library();
    let plugin = fap_plugin_host::Plugin::open(lib).unwrap();
    assert_eq!(plugin.info().id, "org.facekit.fap-file");
    for (path, expected) in files {
        let mut source = plugin.create(&config(&path)).unwrap();
        assert_eq!(source.info().fps(), 25.0);
        let got = drain(&mut source).unwrap();
        assert_eq!(got.len(), 108);
        assert_eq!(got, expected, "{}", path.display());
        // Seeking back replays from the first frame at or after the time.
        source.seek(2_000_000).unwrap();
        let rest = drain(&mut source).unwrap();
        assert_eq!(rest, expected[50..].to_vec());
    }
}

#[test]
fn through_the_host_every_corpus_fap_file_plays() {
    let Some(dir) = corpus("every_corpus_fap_file") else {
        return;
    };
    let plugin = fap_plugin_host::Plugin::open(plugin_library()).unwrap();
    let files = facekit_test_support::corpus::fap_files(&dir);
    for path in &files {
        let (_, expected) = read_fap_file(path).unwrap();
        let mut source = plugin.create(&config(path)).unwrap();
        assert_eq!(drain(&mut source).unwrap(), expected, "{}", path.display());
    }
    assert!(files.len() >= 20, "only {} files", files.len());
}

#[test]
fn bad_configurations_and_files_are_errors() {
    assert!(matches!(
        FapFilePlugin::new("{}"),
        Err(SourceError::InvalidConfig(_))
    ));
    assert!(matches!(
        FapFilePlugin::new(r#"{"path": "x.fap", "speed": 2}"#),
        Err(SourceError::InvalidConfig(_))
    ));
    let missing = scratch().join("missing.fap");
    let e = FapFilePlugin::new(&config(&missing)).err().unwrap();
    assert!(matches!(e, SourceError::Io(_)), "{e}");
    assert!(e.to_string().contains("missing.fap"), "{e}");
    // A text file read as FBA, and a malformed .fap file.
    let bad = scratch().join("bad.fap");
    std::fs::write(&bad, "2.1 bad 25 1\n0 1 0\n").unwrap();
    let e = FapFileSource::open(&bad, Format::Fba).err().unwrap();
    assert!(e.to_string().contains("fba_object_start_code"), "{e}");
    // Typed: the cause is the decoder's own error, and the variant says the
    // input is malformed (not that the source failed).
    let SourceError::Malformed(cause) = &e else {
        panic!("not Malformed: {e:?}");
    };
    assert!(
        cause
            .downcast_ref::<fap_codec::source::FbaFileError>()
            .is_some()
    );
    let e = FapFileSource::open(&bad, Format::Auto)
        .err()
        .map(|e| e.to_string());
    let e = match e {
        Some(e) => e,
        None => {
            let mut s = FapFileSource::open(&bad, Format::Auto).unwrap();
            drain(&mut s).unwrap_err().to_string()
        }
    };
    assert!(e.contains("bad.fap:2:"), "{e}");
}

#[test]
fn a_damaged_fba_file_plays_up_to_the_damage_then_fails() {
    let Some([_, (fba, expected)]) = fixtures("damaged_fba") else {
        return;
    };
    let bytes = std::fs::read(&fba).unwrap();
    let cut = scratch().join("cut.fba");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let mut s = FapFileSource::open(&cut, Format::Auto).unwrap();
    assert_eq!(s.format(), Format::Fba);
    let mut got = Vec::new();
    let err = loop {
        match s.pull() {
            Ok(Pull::Frame(f)) => got.push(f),
            Ok(_) => panic!("a cut stream played to its end"),
            Err(e) => break e,
        }
    };
    assert!(!got.is_empty());
    assert_eq!(got, expected[..got.len()].to_vec());
    assert!(err.to_string().contains("cut.fba"), "{err}");
}

/// The one pause rule (`fap_codec::MAX_FRAME_GAP_US`) holds through the
/// plugin too: a .fap whose frame numbers jump to 1,000,000,000 is malformed
/// there as in `facekit play` and `facekit encode`, with file:line:column.
#[test]
fn a_jump_to_frame_one_billion_is_malformed_through_the_plugin() {
    let mask: Vec<&str> = (1..=68).map(|f| if f == 3 { "1" } else { "0" }).collect();
    let mask = mask.join(" ");
    let path = scratch().join("jump.fap");
    std::fs::write(
        &path,
        format!("2.1 jump 25 3\n{mask}\n0 10\n{mask}\n1 20\n{mask}\n1000000000 30\n"),
    )
    .unwrap();
    let mut source = FapFilePlugin::new(&config(&path)).unwrap();
    let e = drain(&mut source).unwrap_err();
    assert!(matches!(e, SourceError::Malformed(_)), "{e:?}");
    assert!(e.to_string().contains("jump.fap:7:1:"), "{e}");
    assert!(e.to_string().contains("at most 3600 s apart"), "{e}");
    // And through the host, as a loaded library.
    let plugin = fap_plugin_host::Plugin::open(plugin_library()).unwrap();
    let mut source = plugin.create(&config(&path)).unwrap();
    let e = drain(&mut source).unwrap_err();
    assert!(matches!(e, SourceError::Malformed(_)), "{e:?}");
    assert!(e.to_string().contains("at most 3600 s apart"), "{e}");
}
