//! Issue 15's rules, checked on the command as a user runs it (the rules
//! found not to hold by the audit of 2026-12-22; the others are tested where
//! they are held).

use super::*;

/// Runs facekit, killed after a generous bound so that a hang fails the
/// test instead of stopping the suite (never a timing assertion).
fn facekit_bounded(args: &[&str]) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_facekit"))
        .args(args)
        .env_remove("FACEKIT_PLUGIN_PATH")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("facekit runs");
    let start = std::time::Instant::now();
    while start.elapsed() < std::time::Duration::from_secs(120) {
        if child.try_wait().expect("wait").is_some() {
            return Some(child.wait_with_output().expect("output"));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// Rule "only regular files": a FIFO named as an input (which nobody
/// writes to) is refused at once with exit 4; opening it would block for
/// ever. Each reader: the model loader, the VRML checker, the .fap encoder,
/// the .fba decoder, a texture url of a plain scene.
#[test]
fn a_fifo_as_an_input_or_a_url_is_refused_not_waited_on() {
    let dir = scratch("fifo-inputs");
    for name in ["in.wrl", "in.fap", "in.fba", "pipe.png"] {
        let made = Command::new("mkfifo")
            .arg(dir.join(name))
            .status()
            .expect("mkfifo (coreutils) runs");
        assert!(made.success());
    }
    let p = |name: &str| s(&dir.join(name));
    let runs: Vec<Vec<String>> = vec![
        vec!["info".into(), p("in.wrl")],
        vec!["check".into(), p("in.wrl")],
        vec!["convert".into(), p("in.wrl"), p("out.glb")],
        vec!["encode".into(), p("in.fap"), p("out.fba")],
        vec!["decode".into(), p("in.fba"), p("out.fap")],
    ];
    for args in &runs {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = facekit_bounded(&args).unwrap_or_else(|| panic!("{args:?} hung on a FIFO"));
        assert_eq!(o.status.code(), Some(4), "{args:?}: {}", stderr(&o));
        // `check` lists its findings on stdout, the others say it on stderr.
        let said = format!("{}{}", stdout(&o), stderr(&o));
        assert!(said.contains("not a regular file"), "{args:?}: {said}");
    }
    // A texture url naming a FIFO in the model's own folder: a warning, and
    // the scene converts without it.
    let scene = dir.join("scene.wrl");
    std::fs::write(
        &scene,
        "#VRML V2.0 utf8\nShape { appearance Appearance { texture ImageTexture { url \"pipe.png\" } } \
         geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }\n",
    )
    .unwrap();
    let o = facekit_bounded(&["convert", &s(&scene), &p("scene.glb")])
        .expect("convert hung on a FIFO texture");
    ok(&o);
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Rule "messages quote bounded text": a huge `--fps` is shown in a few
/// characters (`1e300`), not as its 301 digits.
#[test]
fn a_huge_fps_is_quoted_short() {
    for args in [
        &[
            "play", "demo", "--source", "demo", "--fps", "1e300", "--out", "x.png",
        ][..],
        &["convert-stream", "demo", "x.csv", "--fps", "1e300"][..],
    ] {
        let o = facekit(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("1e300"), "{}", stderr(&o));
        assert!(stderr(&o).len() < 200, "{}", stderr(&o));
    }
}
