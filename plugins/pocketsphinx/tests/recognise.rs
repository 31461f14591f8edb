//! Phone recognition without text.

use crate::common::*;
use fap_pocketsphinx::ARPABET;

/// Same engine, same settings (`-beam 1e-20 -pbeam 1e-20 -lw 2.0`), same
/// feeding as `librivox_0880.allphone.txt`: here it gave the same 29
/// segments at the same frames. The test asks for at least 90% of the
/// reference's segments found with the same name within one frame.
#[test]
fn librivox_allphone_resembles_the_reference() {
    let test = "librivox_allphone_resembles_the_reference";
    let (Some(pcm), Some(reference)) = (
        librivox(test),
        reference(test, "librivox_0880.allphone.txt"),
    ) else {
        return;
    };
    let ours = recogniser().recognise(&pcm).expect("recognises");
    let found = reference
        .iter()
        .filter(|r| {
            ours.iter()
                .any(|o| o.name == r.name && o.start_ms.abs_diff(r.start_ms) <= 10)
        })
        .count();
    assert_eq!(reference.len(), 29);
    assert!(
        found * 10 >= reference.len() * 9,
        "{found} of {} found: {ours:?}",
        reference.len()
    );
    assert!(ours.len().abs_diff(reference.len()) <= 3, "{ours:?}");
    for p in &ours {
        assert!(
            p.name == "SIL" || p.name == "+SPN+" || ARPABET.contains(&p.name.as_str()),
            "an ARPAbet phone: {p:?}"
        );
    }
    assert!(
        ours.windows(2).all(|w| w[0].end_ms <= w[1].start_ms),
        "in time order: {ours:?}"
    );
}
