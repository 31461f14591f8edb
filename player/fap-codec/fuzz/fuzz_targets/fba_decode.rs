//! The FBA decoder on any bytes: never a panic or a hang; after an error it
//! resyncs and goes on, and every loop ends.
#![no_main]

use fap_codec::fba::Decoder;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Also without the object start code in front, which the decoder needs.
    let mut bytes = vec![0, 0, 1, 0xBA];
    bytes.extend_from_slice(data);
    for input in [data, &bytes[..]] {
        let Ok(mut d) = Decoder::new(input) else {
            continue;
        };
        let mut steps = 0usize;
        loop {
            steps += 1;
            assert!(
                steps <= 2 * input.len() * 8 + 16,
                "the decoder does not end"
            );
            match d.next_frame() {
                Ok(Some(f)) => assert!(f.values.iter().all(|v| !v.is_nan())),
                Ok(None) => break,
                Err(e) => {
                    let _ = e.to_string();
                    if !d.resync() {
                        break;
                    }
                }
            }
        }
    }
});
