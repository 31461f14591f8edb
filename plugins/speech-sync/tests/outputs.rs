//! The cue TSV (`cues_tsv`) is written by the rules of facekit's outputs:
//! a device or FIFO is written in place (never replaced by a renamed
//! file), a link is followed, an existing file keeps its permissions.

use std::os::unix::fs::{FileTypeExt, PermissionsExt};

use fap_speech_sync::cues::write_atomically;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("speech-sync-out-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_device_behind_a_link_is_written_in_place_not_replaced() {
    let dir = scratch("device");
    let link = dir.join("cues.tsv");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    write_atomically(&link, "0.000\t0.100\t-\tsil\tX\n").unwrap();
    let null = std::fs::metadata("/dev/null").unwrap();
    assert!(
        null.file_type().is_char_device(),
        "/dev/null is still a device"
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link stays a link"
    );
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 1,
        "no temporary left"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_link_is_followed_and_permissions_are_kept() {
    let dir = scratch("link");
    let real = dir.join("real.tsv");
    std::fs::write(&real, "old").unwrap();
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).unwrap();
    let link = dir.join("cues.tsv");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    write_atomically(&link, "new").unwrap();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
    let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
    // A folder is refused, and left as it was.
    assert!(write_atomically(&dir, "x").is_err());
    assert!(dir.is_dir());
    std::fs::remove_dir_all(&dir).unwrap();
}
