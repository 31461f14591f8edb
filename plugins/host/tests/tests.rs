//! Builds the example plugins (Rust with cargo, C with cc) and test plugins
//! from `tests/data/`, loads them, and checks what crosses the ABI.

mod build {
    //! Building plugin libraries for the tests (plugins/ABI.md §8).

    use std::path::{Path, PathBuf};
    use std::process::Command;
    use std::sync::OnceLock;

    pub use facekit_test_support::build::profile_dir;

    /// Builds `example-rust-plugin` with the cargo that runs these tests,
    /// into the same target directory, once per test process.
    pub fn rust_plugin() -> &'static Path {
        static BUILT: OnceLock<PathBuf> = OnceLock::new();
        BUILT.get_or_init(|| {
            let library = facekit_test_support::build::cargo_build_library(
                "example-rust-plugin",
                &[],
                &profile_dir(),
                Path::new(env!("CARGO_MANIFEST_DIR")),
            );
            assert_eq!(
                library.file_name().unwrap().to_string_lossy(),
                fap_plugin_host::library_file_name("example-rust-plugin")
            );
            library
        })
    }

    /// A fresh directory for this test process's C builds.
    pub fn scratch() -> &'static Path {
        static DIR: OnceLock<PathBuf> = OnceLock::new();
        DIR.get_or_init(|| {
            let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
            // Earlier runs' directories: gone after an hour (a run takes
            // seconds; a younger one may belong to a run in progress).
            for entry in std::fs::read_dir(tmp).into_iter().flatten().flatten() {
                let old = entry.metadata().and_then(|m| m.modified()).is_ok_and(|t| {
                    t.elapsed()
                        .is_ok_and(|age| age > std::time::Duration::from_secs(3600))
                });
                if old
                    && entry
                        .file_name()
                        .to_string_lossy()
                        .starts_with("fap-plugin-host-")
                {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
            let dir = tmp.join(format!("fap-plugin-host-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            dir
        })
    }

    fn include_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../abi/include")
    }

    /// Compiles `source` (relative to the repository root) with `cc -std=c11
    /// -Wall -Werror`, as a shared library named for plugin `name` unless
    /// `executable`. Libraries are never unloaded, so every build gets its
    /// own file name.
    fn cc(source: &str, name: &str, defines: &[&str], executable: bool) -> PathBuf {
        let source = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(source);
        let out = if executable {
            scratch().join(name)
        } else {
            scratch().join(fap_plugin_host::library_file_name(name))
        };
        let mut cc = Command::new("cc");
        cc.args(["-std=c11", "-Wall", "-Werror"]);
        if !executable {
            cc.args(["-shared", "-fPIC"]);
        }
        cc.arg("-I").arg(include_dir());
        for define in defines {
            cc.arg(format!("-D{define}"));
        }
        cc.arg("-o").arg(&out).arg(&source).arg("-lm");
        let output = cc.output().expect("cannot run cc (install gcc)");
        assert!(
            output.status.success(),
            "cc {} failed:\n{}",
            source.display(),
            String::from_utf8_lossy(&output.stderr)
        );
        out
    }

    /// A C plugin library.
    pub fn c_plugin(source: &str, name: &str, defines: &[&str]) -> PathBuf {
        cc(source, name, defines, false)
    }

    /// A C program.
    pub fn c_program(source: &str, name: &str) -> PathBuf {
        cc(source, name, &[], true)
    }
}

mod rust_plugin {
    use super::{build, logs};
    use fap_plugin_host::{HostError, Plugin, SearchPath};
    use fap_source::{Audio, FapSource, Pull};

    const ID: &str = "org.facekit.example.procedural";

    fn load(config: &str) -> Result<fap_plugin_host::PluginSource, HostError> {
        Plugin::open(build::rust_plugin())?.create(config)
    }

    fn frames(source: &mut impl FapSource) -> Vec<mpeg4_fap::FapFrame> {
        let mut frames = Vec::new();
        loop {
            match source.pull().unwrap() {
                Pull::Frame(frame) => frames.push(frame),
                Pull::End => return frames,
                Pull::Pending => panic!("a procedural source is never pending"),
            }
        }
    }

    #[test]
    fn streams_frames_with_the_configured_jaw_and_blinks() {
        let mut source = load(
            r#"{"fps": 10, "duration_s": 2, "jaw_amplitude": 300, "jaw_hz": 1,
                "blink_period_s": 1, "blink_duration_s": 0.2}"#,
        )
        .unwrap();
        let info = source.info();
        assert_eq!(
            (info.fps_num, info.fps_den, info.duration_us),
            (10, 1, Some(2_000_000))
        );
        let frames = frames(&mut source);
        assert_eq!(frames.len(), 20);
        for (n, frame) in frames.iter().enumerate() {
            assert_eq!(frame.time_us, n as i64 * 100_000);
            assert_eq!(
                frame.mask.iter().collect::<Vec<_>>(),
                vec![3, 19, 20],
                "frame {n}"
            );
            let t = n as f64 / 10.0;
            let jaw = 300.0 * 0.5 * (1.0 - (std::f64::consts::TAU * t).cos());
            assert!(
                (f64::from(frame.get(3).unwrap()) - jaw).abs() < 1e-3,
                "frame {n}"
            );
        }
        assert_eq!(frames[5].get(3), Some(300.0), "widest at half a cycle");
        // Blinks are centred in each period: closed at 0.5 s and 1.5 s only.
        for (n, frame) in frames.iter().enumerate() {
            let closed = if n % 10 == 5 { 1024.0 } else { 0.0 };
            assert!((frame.get(19).unwrap() - closed).abs() < 1e-3, "frame {n}");
            assert_eq!(frame.get(20), frame.get(19), "frame {n}");
        }
        assert_eq!(source.pull().unwrap(), Pull::End, "stays ended");
    }

    #[test]
    fn table_describes_the_plugin() {
        let plugin = Plugin::open(build::rust_plugin()).unwrap();
        let info = plugin.info();
        assert_eq!(info.id, ID);
        assert_eq!(info.version, "0.1.0");
        // The Rust example is built against this SDK, so it reports the ABI this
        // crate was built with (1.1 since the MALFORMED status).
        assert_eq!(
            (info.abi_major, info.abi_minor),
            (fap_plugin_abi::FAP_ABI_MAJOR, fap_plugin_abi::FAP_ABI_MINOR)
        );
        assert_eq!(info.abi_minor, 1);
        assert!(info.has_seek && info.has_audio);
        assert!(info.description.as_deref().unwrap().contains("Rust"));
        let schema: serde_json::Value =
            serde_json::from_str(info.config_schema.as_deref().unwrap()).unwrap();
        assert_eq!(schema["additionalProperties"], false);
        assert_eq!(info.path, build::rust_plugin().canonicalize().unwrap());
    }

    #[test]
    fn found_by_name_in_the_builds_own_folder() {
        build::rust_plugin();
        let path = SearchPath::from_env();
        assert!(
            path.dirs().contains(&build::profile_dir()),
            "{:?}",
            path.dirs()
        );
        let mut source = fap_plugin_host::load("example-rust-plugin", "").unwrap();
        assert_eq!(source.plugin_info().id, ID);
        assert_eq!(frames(&mut source).len(), 100, "defaults: 4 s at 25 fps");
        let listed = fap_plugin_host::discover();
        assert!(listed.iter().any(|p| p.id == ID), "{listed:?}");
    }

    #[test]
    fn unknown_field_wrong_type_and_bad_json_are_clear_errors() {
        let path = build::rust_plugin().canonicalize().unwrap();
        let err = load(r#"{"fps": 25, "fsp": 3}"#).unwrap_err();
        let HostError::InvalidConfig { plugin, message } = &err else {
            panic!("{err:?}")
        };
        assert_eq!(plugin.id.as_deref(), Some(ID));
        assert_eq!(plugin.path, path);
        assert!(message.contains("unknown field `fsp`"), "{message}");
        let shown = err.to_string();
        assert!(
            shown.contains(ID) && shown.contains(&path.display().to_string()),
            "{shown}"
        );

        let err = load(r#"{"fps": "fast"}"#).unwrap_err();
        assert!(
            matches!(&err, HostError::InvalidConfig { message, .. }
            if message.contains("invalid type: string \"fast\", expected u32")),
            "{err}"
        );

        let err = load(r#"{"fps": 0}"#).unwrap_err();
        assert!(
            err.to_string()
                .contains("`fps` is 0, but it must be 1..=1000"),
            "{err}"
        );

        let err = load("{\n  \"fps\": ,\n}").unwrap_err();
        let HostError::ConfigSyntax { line, column, .. } = &err else {
            panic!("{err:?}")
        };
        assert_eq!((*line, *column), (2, 10));
        assert!(err.to_string().contains("not valid JSON") && err.to_string().contains(ID));
    }

    #[test]
    fn panic_is_caught_reported_and_poisons_the_instance() {
        let mut source = load(r#"{"panic_at_frame": 2}"#).unwrap();
        assert!(matches!(source.pull().unwrap(), Pull::Frame(_)));
        assert!(matches!(source.pull().unwrap(), Pull::Frame(_)));
        let err = source.pull().unwrap_err().to_string();
        assert!(err.contains(ID) && err.contains("panicked"), "{err}");
        assert!(
            err.contains("panic_at_frame 2 reached (fault injection)"),
            "{err}"
        );
        assert!(
            err.contains("(at examples/rust-plugin/src/lib.rs:"),
            "where: {err}"
        );
        assert!(source.is_poisoned());
        let err = source.pull().unwrap_err().to_string();
        assert!(err.contains("poisoned"), "{err}");
        assert!(source.seek(0).unwrap_err().to_string().contains("poisoned"));
        assert!(source.audio().unwrap_err().to_string().contains("poisoned"));
        drop(source);
        // The library is fine: a new instance streams again.
        let mut again = load(r#"{"duration_s": 0.2}"#).unwrap();
        assert_eq!(frames(&mut again).len(), 5);
    }

    #[test]
    fn seeks_and_gives_audio_as_pcm_or_wav_path() {
        let mut source = load(r#"{"fps": 20, "duration_s": 1, "tone_hz": 500}"#).unwrap();
        source.seek(500_000).unwrap();
        let Pull::Frame(frame) = source.pull().unwrap() else {
            panic!("no frame")
        };
        assert_eq!(frame.time_us, 500_000);
        source.seek(0).unwrap();
        assert_eq!(
            frames(&mut source).len(),
            20,
            "times may restart after a seek"
        );
        let Some(Audio::Pcm {
            sample_rate,
            channels,
            samples,
        }) = source.audio().unwrap()
        else {
            panic!("no PCM")
        };
        assert_eq!((sample_rate, channels, samples.len()), (16_000, 1, 16_000));
        // 500 Hz at 16 kHz: 32 samples a cycle, amplitude 8192.
        assert_eq!(
            [samples[0], samples[8], samples[16], samples[24]],
            [0, 8192, 0, -8192]
        );

        let mut source = load(r#"{"wav": "voice/take1.wav"}"#).unwrap();
        let audio = source.audio().unwrap();
        assert_eq!(audio, Some(Audio::WavPath("voice/take1.wav".into())));
        let mut silent = load("{}").unwrap();
        assert_eq!(silent.audio().unwrap(), None);
    }

    #[test]
    fn instances_move_between_threads() {
        let mut source = load(r#"{"duration_s": 1}"#).unwrap();
        assert!(matches!(source.pull().unwrap(), Pull::Frame(_)));
        let rest = std::thread::spawn(move || frames(&mut source).len())
            .join()
            .unwrap();
        assert_eq!(rest, 24);
    }

    #[test]
    fn plugin_logs_reach_the_logger_with_its_id() {
        logs::lines(); // installs the logger before the plugin logs
        let _source = load(r#"{"fps": 40, "duration_s": 3}"#).unwrap();
        let line = (
            ID.to_owned(),
            fap_plugin_host::LogLevel::Debug,
            "120 frames at 40 fps".to_owned(),
        );
        assert!(logs::lines().contains(&line), "{:?}", logs::lines());
    }

    #[test]
    fn instances_start_and_stream_on_many_threads_at_once() {
        let counts: Vec<usize> = (0..4)
            .map(|i| {
                std::thread::spawn(move || {
                    let config = format!(r#"{{"fps": {}, "duration_s": 1}}"#, 10 + i);
                    frames(&mut load(&config).unwrap()).len()
                })
            })
            .collect::<Vec<_>>()
            .into_iter()
            .map(|t| t.join().unwrap())
            .collect();
        assert_eq!(counts, [10, 11, 12, 13]);
    }
}

mod logs {
    //! One logger for the whole test process (the logger is global), keeping
    //! every plugin log line.

    use fap_plugin_host::LogLevel;
    use std::sync::{Arc, Mutex, OnceLock};

    type Line = (String, LogLevel, String);

    pub fn lines() -> Vec<Line> {
        static LINES: OnceLock<Arc<Mutex<Vec<Line>>>> = OnceLock::new();
        let lines = LINES.get_or_init(|| {
            let lines = Arc::new(Mutex::new(Vec::new()));
            let sink = lines.clone();
            fap_plugin_host::set_logger(Arc::new(move |id, level, message| {
                sink.lock()
                    .unwrap()
                    .push((id.to_owned(), level, message.to_owned()));
            }));
            lines
        });
        lines.lock().unwrap().clone()
    }

    /// How many times plugin `id` logged `message`.
    pub fn count(id: &str, message: &str) -> usize {
        lines()
            .iter()
            .filter(|(i, _, m)| i == id && m == message)
            .count()
    }
}

mod c_plugin {
    use super::build;
    use fap_plugin_host::{HostError, Plugin};
    use fap_source::{FapSource, Pull};
    use std::path::PathBuf;
    use std::sync::OnceLock;

    fn nod() -> &'static PathBuf {
        static BUILT: OnceLock<PathBuf> = OnceLock::new();
        BUILT.get_or_init(|| build::c_plugin("examples/c-plugin/nod.c", "example-c-plugin", &[]))
    }

    #[test]
    fn c_plugin_streams_nods_smiles_and_visemes() {
        let plugin = Plugin::open(nod()).unwrap();
        assert_eq!(plugin.info().id, "org.facekit.example.c-nod");
        assert!(plugin.info().has_seek && !plugin.info().has_audio);
        let mut source = plugin.create("{ }").unwrap();
        let info = source.info();
        assert_eq!((info.fps(), info.duration_us), (25.0, Some(2_000_000)));
        let mut n = 0;
        while let Pull::Frame(frame) = source.pull().unwrap() {
            assert_eq!(frame.time_us, n * 40_000);
            assert_eq!(frame.mask.iter().collect::<Vec<_>>(), vec![1, 2, 48]);
            let pitch = 10_000.0 * (std::f64::consts::TAU * n as f64 / 25.0).sin();
            assert!(
                (f64::from(frame.get(48).unwrap()) - pitch).abs() < 0.01,
                "frame {n}"
            );
            assert_eq!(frame.expression.select1, 1, "joy");
            assert_eq!(i64::from(frame.expression.intensity1), 63 * n / 49);
            assert_eq!(i64::from(frame.viseme.select1), 1 + (n / 5) % 14);
            assert_eq!(frame.viseme.blend, 63);
            n += 1;
        }
        assert_eq!(n, 50);
        source.seek(1_000_000).unwrap();
        let Pull::Frame(frame) = source.pull().unwrap() else {
            panic!("no frame after seek")
        };
        assert_eq!(frame.time_us, 1_000_000);
        assert_eq!(source.audio().unwrap(), None, "no audio slot");
    }

    #[test]
    fn c_plugin_refuses_options() {
        let err = Plugin::open(nod())
            .unwrap()
            .create(r#"{"speed": 2}"#)
            .unwrap_err();
        let HostError::InvalidConfig { plugin, message } = &err else {
            panic!("{err:?}")
        };
        assert_eq!(plugin.id.as_deref(), Some("org.facekit.example.c-nod"));
        assert!(message.contains("takes no options"), "{message}");
    }
}

mod refused {
    //! Libraries the host must refuse, each with an error naming it.

    use super::build;
    use fap_plugin_host::{HostError, Plugin, SearchPath};
    use fap_source::FapSource;

    const BAD_TABLE: &str = "plugins/host/tests/data/bad_tables.c";

    fn open_error(path: &std::path::Path) -> (HostError, String) {
        let err = Plugin::open(path).unwrap_err();
        let shown = err.to_string();
        let canonical = path.canonicalize().unwrap_or(path.to_owned());
        assert!(
            shown.contains(&canonical.display().to_string()),
            "no path in: {shown}"
        );
        (err, shown)
    }

    #[test]
    fn another_abi_major_is_refused_naming_the_plugin() {
        let path = build::c_plugin(BAD_TABLE, "abi-v2", &["ABI_V2"]);
        let (err, shown) = open_error(&path);
        assert!(
            matches!(
                err,
                HostError::AbiMismatch {
                    major: 2,
                    minor: 3,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(
            shown.contains("plugin `org.facekit.test.bad-table`"),
            "{shown}"
        );
        assert!(
            shown.contains("uses ABI 2.3, but this host supports ABI 1.x"),
            "{shown}"
        );
    }

    #[test]
    fn malformed_tables_are_refused() {
        for (define, expected) in [
            ("NULL_SLOT", "the required slot `next_frame` is null"),
            ("SMALL_TABLE", "struct_size is 24, smaller than"),
            ("BAD_UTF8", "`name` is not UTF-8"),
            ("REFUSE", "refused this host"),
        ] {
            let path = build::c_plugin(BAD_TABLE, &format!("bad-{define}"), &[define]);
            let (_, shown) = open_error(&path);
            assert!(shown.contains(expected), "{define}: {shown}");
        }
    }

    #[test]
    fn failed_create_carries_the_plugins_status_and_message() {
        let path = build::c_plugin(BAD_TABLE, "create-fails", &[]);
        let err = Plugin::open(&path).unwrap().create("{}").unwrap_err();
        let HostError::Failed {
            operation,
            status,
            message,
            ..
        } = &err
        else {
            panic!("{err:?}")
        };
        assert_eq!(
            (*operation, *status, message.as_str()),
            ("create", "IO", "the device is unplugged")
        );
    }

    #[test]
    fn missing_entry_symbol_is_not_a_plugin() {
        let path = build::c_plugin("plugins/host/tests/data/no_entry.c", "no-entry", &[]);
        let (err, shown) = open_error(&path);
        assert!(matches!(err, HostError::MissingEntry { .. }), "{err:?}");
        assert!(
            shown.contains("does not export `fap_plugin_entry_v1`"),
            "{shown}"
        );
    }

    #[test]
    fn library_that_fails_to_load_names_the_missing_symbol() {
        let path = build::c_plugin("plugins/host/tests/data/unresolved.c", "unresolved", &[]);
        let (err, shown) = open_error(&path);
        assert!(matches!(err, HostError::Load { .. }), "{err:?}");
        assert!(
            shown.contains("facekit_test_symbol_that_does_not_exist"),
            "{shown}"
        );
    }

    #[test]
    fn file_that_is_not_a_library_fails_cleanly() {
        let path = build::scratch().join(fap_plugin_host::library_file_name("not-a-library"));
        std::fs::write(&path, "this is text, not a shared library\n").unwrap();
        let (err, shown) = open_error(&path);
        assert!(matches!(err, HostError::Load { .. }), "{err:?}");
        assert!(shown.contains("cannot load the library"), "{shown}");
    }

    #[test]
    fn missing_file_and_unknown_name_are_errors() {
        let err = Plugin::open(&build::scratch().join("libnowhere.so")).unwrap_err();
        assert!(matches!(err, HostError::NoFile { .. }), "{err:?}");
        let err = SearchPath::new(vec![build::scratch().to_owned()]).load("nowhere", "{}");
        assert!(matches!(err, Err(HostError::NotFound { .. })), "{err:?}");
    }

    #[test]
    fn what_a_plugin_sends_is_checked() {
        super::logs::lines(); // installs the logger before the plugin logs
        let path = build::c_plugin("plugins/host/tests/data/faulty.c", "faulty", &[]);
        let plugin = Plugin::open(&path).unwrap();
        for (fault, expected) in [
            (
                "nan",
                "FAP 3 (open_jaw) is NaN, which is not a finite number",
            ),
            ("viseme", "viseme_select1 is 20, but visemes are 0..=14"),
            (
                "backwards",
                "sent frames out of order: -40000 us after 0 us",
            ),
            ("mask", "bits set beyond FAP 68"),
            ("status", "returned an unknown status 42"),
            ("fail", "reading frames failed: the input ended mid-frame"),
        ] {
            let mut source = plugin
                .create(&format!(r#"{{"fault": "{fault}"}}"#))
                .unwrap();
            source.pull().unwrap();
            let err = source.pull().unwrap_err().to_string();
            assert!(
                err.contains("plugin `org.facekit.test.faulty`"),
                "{fault}: {err}"
            );
            assert!(err.contains(expected), "{fault}: {err}");
        }
        // Every instance was destroyed once, also the one whose stream info
        // the host refused (it logs "destroyed" from destroy).
        let destroyed = super::logs::count("org.facekit.test.faulty", "destroyed");
        assert_eq!(destroyed, 6, "destroy calls after six instances");
        let err = plugin
            .create(r#"{"fault": "fps"}"#)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("invalid stream info: frame rate 25/0"),
            "{err}"
        );
        let destroyed = super::logs::count("org.facekit.test.faulty", "destroyed");
        assert_eq!(destroyed, 7, "the refused instance was destroyed too");
    }
}

mod discovery {
    use super::build;
    use fap_plugin_host::{HostError, SearchPath};

    #[test]
    fn lists_plugins_and_problems_but_not_other_libraries() {
        let dir = build::scratch().join("plugin-dir");
        std::fs::create_dir_all(&dir).unwrap();
        let nod = build::c_plugin("examples/c-plugin/nod.c", "listed-nod", &[]);
        let v2 = build::c_plugin(
            "plugins/host/tests/data/bad_tables.c",
            "listed-v2",
            &["ABI_V2"],
        );
        let other = build::c_plugin("plugins/host/tests/data/no_entry.c", "listed-other", &[]);
        for file in [&nod, &v2, &other] {
            std::fs::rename(file, dir.join(file.file_name().unwrap())).unwrap();
        }
        std::fs::write(dir.join("README.txt"), "not a library").unwrap();
        let found = SearchPath::new(vec![dir.clone(), dir.join("missing")]).discover();
        let ids: Vec<&str> = found.plugins.iter().map(|p| p.id.as_str()).collect();
        assert_eq!(ids, ["org.facekit.example.c-nod"]);
        assert_eq!(
            found.plugins[0].path,
            dir.join(nod.file_name().unwrap()).canonicalize().unwrap()
        );
        assert_eq!(found.problems.len(), 1, "{:?}", found.problems);
        assert!(matches!(found.problems[0], HostError::AbiMismatch { .. }));
        let path = SearchPath::new(vec![dir.clone()]);
        assert_eq!(
            path.open("listed-nod").unwrap().info().id,
            "org.facekit.example.c-nod"
        );
    }

    #[test]
    fn plugin_path_dirs_come_first_then_the_builds_folders() {
        let (a, b) = (
            build::scratch().join("path-a"),
            build::scratch().join("path-b"),
        );
        for dir in [&a, &b] {
            std::fs::create_dir_all(dir).unwrap();
        }
        let nod = build::c_plugin("examples/c-plugin/nod.c", "on-plugin-path", &[]);
        std::fs::rename(&nod, b.join(nod.file_name().unwrap())).unwrap();
        let var = std::env::join_paths([&a, &b]).unwrap();
        let path = SearchPath::from_plugin_path(Some(&var));
        let dirs = path.dirs();
        assert_eq!(
            &dirs[..2],
            &[a.canonicalize().unwrap(), b.canonicalize().unwrap()]
        );
        assert_eq!(&dirs[2..], SearchPath::build_dirs().as_slice());
        assert_eq!(
            dirs[2],
            build::profile_dir(),
            "target/<profile>/, not deps/"
        );
        let mut source = path.load("on-plugin-path", "{}").unwrap();
        assert_eq!(source.plugin_info().id, "org.facekit.example.c-nod");
        assert!(fap_source::FapSource::pull(&mut source).is_ok());
    }
}

mod layout {
    //! The C header's layout is Rust's, field by field (plugins/ABI.md §8).

    use super::build;
    use fap_plugin_abi as abi;
    use std::collections::BTreeMap;

    #[test]
    fn c_header_layout_matches_rust_field_by_field() {
        let program = build::c_program("plugins/host/tests/data/layout.c", "layout");
        let output = std::process::Command::new(&program).output().unwrap();
        assert!(output.status.success());
        let text = String::from_utf8(output.stdout).unwrap();
        let mut c = BTreeMap::new();
        let mut consts = BTreeMap::new();
        for line in text.lines() {
            let words: Vec<&str> = line.split(' ').collect();
            if words[0].starts_with("FAP_") {
                consts.insert(words[0], words[1..].join(" "));
                continue;
            }
            let field = if words[1] == "-" { "" } else { words[1] };
            let (offset, size) = (
                words[2].parse::<usize>().unwrap(),
                words[3].parse::<usize>().unwrap(),
            );
            c.insert((words[0].to_owned(), field.to_owned()), (offset, size));
        }
        let rust: BTreeMap<_, _> = abi::LAYOUT
            .iter()
            .map(|&(ty, field, offset, size)| ((ty.to_owned(), field.to_owned()), (offset, size)))
            .collect();
        assert_eq!(rust.len(), 58);
        assert_eq!(c, rust);
        assert_eq!(
            consts["FAP_ABI"],
            format!(
                "{} {} {} {}",
                abi::FAP_ABI_MAJOR,
                abi::FAP_ABI_MINOR,
                abi::FAP_ENTRY_SYMBOL.to_str().unwrap(),
                abi::FAP_COUNT
            )
        );
        let statuses = [
            abi::FapStatus::OK,
            abi::FapStatus::END,
            abi::FapStatus::PENDING,
            abi::FapStatus::INVALID_CONFIG,
            abi::FapStatus::IO,
            abi::FapStatus::FAILED,
            abi::FapStatus::PANICKED,
            abi::FapStatus::UNSUPPORTED,
            abi::FapStatus::MALFORMED,
        ];
        let statuses: Vec<String> = statuses.iter().map(|s| s.0.to_string()).collect();
        assert_eq!(consts["FAP_STATUS"], statuses.join(" "));
        let others = [
            abi::FAP_AUDIO_NONE,
            abi::FAP_AUDIO_WAV_PATH,
            abi::FAP_AUDIO_PCM_S16,
            abi::FAP_LOG_ERROR,
            abi::FAP_LOG_WARN,
            abi::FAP_LOG_INFO,
            abi::FAP_LOG_DEBUG,
        ];
        let others: Vec<String> = others.iter().map(u32::to_string).collect();
        assert_eq!(consts["FAP_CONSTS"], others.join(" "));
    }
}
