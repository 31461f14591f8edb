//! The source in process: packets become FAP frames through fap-tracking's
//! mapping; the configuration's rules.

use fap_plugin::{FapSource, Pull, SourceError};
use livelink::packet::index_of;
use livelink::{Config, LiveLinkSource, Sender};

use crate::common::{DEVICE, PATIENCE};

fn config(json: &str) -> Config {
    serde_json::from_str(json).unwrap()
}

fn open(json: &str) -> LiveLinkSource {
    config(json).open().unwrap()
}

/// Pulls until a frame comes (bounded by PATIENCE).
fn next_frame(s: &mut LiveLinkSource) -> fap_plugin::FapFrame {
    let start = std::time::Instant::now();
    loop {
        match s.pull().unwrap() {
            Pull::Frame(f) => return f,
            Pull::Pending => {
                assert!(start.elapsed() < PATIENCE, "no frame in {PATIENCE:?}");
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            Pull::End => panic!("a live source never ends"),
        }
    }
}

fn values(named: &[(&str, f32)]) -> [f32; 61] {
    let mut v = [0.0; 61];
    for &(n, x) in named {
        v[index_of(n).unwrap()] = x;
    }
    v
}

#[test]
fn each_shape_moves_the_fap_its_name_says() {
    let mut s = open(r#"{"port": 0}"#);
    let mut phone = Sender::new(s.receiver().local_addr(), DEVICE, "iPhone", 60, 1).unwrap();
    // A frame at rest first, then one shape at a time.
    phone.send_frame(0, values(&[])).unwrap();
    let rest = next_frame(&mut s);
    assert_eq!(rest.time_us, 0);
    assert_eq!(
        rest.get(3),
        Some(0.0),
        "a face at rest drives open_jaw to 0"
    );
    let cases: [(&str, f32, usize, f32); 6] = [
        ("JawOpen", 0.6, 3, 1.0),         // open_jaw
        ("EyeBlinkLeft", 1.0, 19, 1.0),   // close_t_l_eyelid
        ("EyeBlinkRight", 1.0, 20, 1.0),  // close_t_r_eyelid
        ("MouthSmileLeft", 0.8, 59, 1.0), // raise_l_cornerlip
        ("BrowInnerUp", 0.5, 31, 1.0),    // raise_l_i_eyebrow
        ("HeadYaw", 0.2, 49, -1.0),       // head_yaw: the app's sign is flipped
    ];
    for (k, (name, w, fap, sign)) in cases.iter().enumerate() {
        phone
            .send_frame(k as i32 + 1, values(&[(name, *w)]))
            .unwrap();
        let f = next_frame(&mut s);
        assert_eq!(f.time_us, ((k as f64 + 1.0) * 1e6 / 60.0).round() as i64);
        let v = f.get(*fap).unwrap_or(0.0);
        assert!(v * sign > 0.0, "{name} {w} -> FAP {fap} = {v}");
    }
    assert_eq!(s.frames(), 7);
    assert!(
        s.summary().starts_with("7 frames from 7 datagrams"),
        "{}",
        s.summary()
    );
}

#[test]
fn pending_between_packets_and_weights_beyond_one_are_clamped_and_counted() {
    let mut s = open(r#"{"port": 0}"#);
    assert_eq!(s.pull().unwrap(), Pull::Pending);
    assert_eq!(s.info().duration_us, None);
    assert_eq!((s.info().fps_num, s.info().fps_den), (60, 1));
    let mut phone = Sender::new(s.receiver().local_addr(), DEVICE, "iPhone", 60, 1).unwrap();
    phone
        .send_frame(5, values(&[("JawOpen", 1.003), ("MouthClose", -0.01)]))
        .unwrap();
    let over = next_frame(&mut s);
    assert_eq!(s.pull().unwrap(), Pull::Pending);
    phone.send_frame(6, values(&[("JawOpen", 1.0)])).unwrap();
    let one = next_frame(&mut s);
    assert_eq!(over.get(3), one.get(3), "1.003 reads as 1");
    assert_eq!(s.clamped(), 2);
}

#[test]
fn a_packet_without_angles_sends_no_head_or_eye_faps_and_the_switches_turn_them_off() {
    let mut with = open(r#"{"port": 0}"#);
    let mut without = open(r#"{"port": 0, "head": false, "eyes": false}"#);
    for s in [&mut with, &mut without] {
        let mut phone = Sender::new(s.receiver().local_addr(), DEVICE, "iPhone", 60, 1).unwrap();
        let mut p = phone.packet(1, values(&[("HeadPitch", 0.1), ("LeftEyeYaw", 0.2)]));
        phone.send(&p).unwrap();
        p.count = 52;
        p.time.frame = 2;
        phone.send(&p).unwrap();
    }
    let full = next_frame(&mut with);
    let short = next_frame(&mut with);
    assert!(full.get(48).is_some_and(|v| v != 0.0), "head_pitch");
    assert!(full.get(23).is_some_and(|v| v != 0.0), "yaw_l_eyeball");
    assert_eq!(short.get(48), None);
    let off = next_frame(&mut without);
    assert_eq!(off.get(48), None);
    assert_ne!(off.get(23), full.get(23));
}

#[test]
fn the_configuration_is_checked_key_by_key() {
    let wrong = |json: &str, key: &str| match config(json).open() {
        Err(SourceError::InvalidConfig(m)) => assert!(m.contains(key), "{m}"),
        other => panic!("{json}: {other:?}"),
    };
    wrong(r#"{"port": 0, "bind": "localhost:9"}"#, "\"bind\"");
    wrong(r#"{"port": 0, "queue": 0}"#, "\"queue\"");
    wrong(r#"{"port": 0, "queue": 5000}"#, "\"queue\"");
    wrong(r#"{"port": 0, "fps": 0}"#, "\"fps\"");
    wrong(
        r#"{"port": 0, "restart_after_s": -1}"#,
        "\"restart_after_s\"",
    );
    assert!(serde_json::from_str::<Config>(r#"{"prot": 1}"#).is_err());
    // The default listens on loopback only.
    let c = config("{}");
    assert_eq!(c.port, 11111);
    assert!(c.receiver_options().unwrap().bind.ip().is_loopback());
    let any = config(r#"{"bind": "0.0.0.0", "port": 0}"#);
    assert!(any.receiver_options().unwrap().bind.ip().is_unspecified());
}

#[test]
fn a_port_in_use_is_an_io_error_naming_the_address() {
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    match config(&format!(r#"{{"port": {port}}}"#)).open() {
        Err(SourceError::Io(e)) => {
            assert_eq!(e.kind(), std::io::ErrorKind::AddrInUse);
            assert!(e.to_string().contains(&format!("127.0.0.1:{port}")), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_mapping_file_replaces_the_default_and_a_bad_one_is_malformed_at_its_line() {
    let dir = std::env::temp_dir().join(format!("fap-livelink-mapping-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mine = dir.join("jaw-only.toml");
    std::fs::write(&mine, "[blendshapes]\njawOpen = { 3 = 1000 }\n").unwrap();
    let mut s = open(&serde_json::json!({"port": 0, "mapping": mine}).to_string());
    let mut phone = Sender::new(s.receiver().local_addr(), DEVICE, "iPhone", 60, 1).unwrap();
    phone
        .send_frame(1, values(&[("JawOpen", 0.5), ("EyeBlinkLeft", 1.0)]))
        .unwrap();
    let f = next_frame(&mut s);
    assert_eq!(f.get(3), Some(500.0));
    assert_eq!(f.get(19), None, "the file maps no blink");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[blendshapes]\njawOpen = { 99 = 1 }\n").unwrap();
    match config(&serde_json::json!({"port": 0, "mapping": bad}).to_string()).open() {
        Err(SourceError::Malformed(e)) => {
            assert!(e.to_string().contains("bad.toml:2:"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    let missing = dir.join("missing.toml");
    assert!(matches!(
        config(&serde_json::json!({"port": 0, "mapping": missing}).to_string()).open(),
        Err(SourceError::Io(_))
    ));
    let _ = std::fs::remove_dir_all(&dir);
}
