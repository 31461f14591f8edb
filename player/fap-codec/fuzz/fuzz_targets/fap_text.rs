//! The .fap reader on any bytes: never a panic or a hang, and what it reads
//! writes back and reads again the same.
#![no_main]

use fap_codec::text::{FapFileReader, write_fap_file};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(mut reader) = FapFileReader::new(data) else {
        return;
    };
    let mut frames = Vec::new();
    for f in reader.by_ref() {
        match f {
            Ok(f) => frames.push(f),
            Err(e) => {
                let _ = e.to_string();
                return;
            }
        }
    }
    let header = reader.header().clone();
    let written = match write_fap_file(Vec::new(), &header, &frames) {
        Ok(w) => w,
        Err(e) => panic!("a frame the reader accepted cannot be written: {e}"),
    };
    let again: Vec<_> = FapFileReader::new(&written[..])
        .expect("written header reads")
        .collect::<Result<_, _>>()
        .expect("written frames read");
    assert_eq!(again, frames);
});
