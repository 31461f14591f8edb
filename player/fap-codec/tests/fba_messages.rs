//! The FBA decoder's messages never quote the stream: a 10 MB run of text
//! with a NUL byte, read as an FBA stream, gives a short located message
//! without the NUL (the decoder names syntax elements and numbers only; the
//! .fap reader's quoting is tested in `text.rs`).

use fap_codec::fba::{Decoder, FbaErrorKind, decode};

/// 10 MB of an identifier with a NUL byte in it.
fn hostile_text() -> Vec<u8> {
    let mut bytes = b"name\0".to_vec();
    bytes.resize(10 << 20, b'x');
    bytes
}

fn assert_short_and_clean(msg: &str) {
    assert!(msg.len() < 200, "{} bytes: {}", msg.len(), &msg[..200]);
    assert!(!msg.contains('\0'), "{msg:?}");
    assert!(!msg.contains("xxxx"), "{msg}");
    assert!(!msg.contains("name"), "{msg}");
}

#[test]
fn a_10_mb_text_with_a_nul_is_refused_without_quoting_it() {
    let err = decode(&hostile_text()).unwrap_err();
    assert_eq!(err.kind, FbaErrorKind::NoObjectStart);
    let msg = err.to_string();
    assert!(msg.contains("bit 0"), "{msg}");
    assert_short_and_clean(&msg);
}

#[test]
fn a_start_code_then_10_mb_of_text_gives_a_short_located_message() {
    let mut bytes = vec![0, 0, 1, 0xBA];
    bytes.extend(hostile_text());
    let err = match Decoder::new(bytes) {
        Err(e) => e,
        Ok(mut d) => d
            .find_map(Result::err)
            .expect("text after the start code is not a stream"),
    };
    let msg = err.to_string();
    assert!(msg.starts_with("FBA stream, frame "), "{msg}");
    assert_short_and_clean(&msg);
}
