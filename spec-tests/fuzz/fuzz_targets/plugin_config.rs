//! The fap-file plugin's configuration on any text: `parse_config` never
//! panics, and a configuration it accepts opens through `FapFilePlugin::new`
//! with its path confined to a temporary folder (only the path's last
//! component is kept, so the fuzzer never opens files elsewhere). The folder
//! holds a small .fap, a small .fba and a file of garbage; what opens is
//! played to its end (or a bounded number of frames).
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use fap_codec::fba::{Encoder, EncoderConfig};
use fap_codec::text::FapFileReader;
use fap_file::{Config, ConfigFormat, FapFilePlugin};
use fap_plugin::{FapSource, Plugin, Pull};
use libfuzzer_sys::fuzz_target;

/// Two frames of open_jaw (FAP 3) at 25 fps.
fn fap_text() -> Vec<u8> {
    let mut mask = vec!["0"; 68];
    mask[2] = "1";
    let mask = mask.join(" ");
    format!("2.1 fuzz.fap 25 2\n{mask}\n0 100\n{mask}\n1 200\n").into_bytes()
}

fn folder() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir =
            std::env::temp_dir().join(format!("facekit-fuzz-plugin-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fap = fap_text();
        std::fs::write(dir.join("a.fap"), &fap).unwrap();
        // The same frames as an FBA stream.
        let frames: Vec<_> = FapFileReader::new(&fap[..])
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        let fba = Encoder::new(EncoderConfig::default())
            .unwrap()
            .encode(&frames)
            .unwrap();
        std::fs::write(dir.join("b.fba"), fba).unwrap();
        std::fs::write(dir.join("c"), b"not a fap file\n").unwrap();
        dir
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let config: Config = match fap_plugin::parse_config(text) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    // Confine the path: its last component, inside the folder (a file name
    // has no separators and is never "..").
    let Some(name) = config.path.file_name() else {
        return;
    };
    let path = folder().join(name);
    let format = match config.format {
        ConfigFormat::Auto => "auto",
        ConfigFormat::Fap => "fap",
        ConfigFormat::Fba => "fba",
    };
    let json = serde_json::json!({ "path": path, "format": format }).to_string();
    match FapFilePlugin::new(&json) {
        Ok(mut source) => {
            let _ = source.info();
            for _ in 0..1000 {
                match source.pull() {
                    Ok(Pull::Frame(_)) => {}
                    Ok(_) => break,
                    Err(e) => {
                        let _ = e.to_string();
                        break;
                    }
                }
            }
            let _ = source.seek(0);
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
