//! The frame <-> ABI conversion, over generated frames.

use mpeg4_fap::{Expression, FapFrame, FapMask, Viseme};
use proptest::prelude::*;

fn frame() -> impl Strategy<Value = FapFrame> {
    (
        any::<i64>(),
        any::<u128>(),
        proptest::collection::vec(-1000.0f32..1000.0, 68),
        (0u8..=14, 0u8..=14, 0u8..=63, any::<bool>()),
        (
            0u8..=6,
            0u8..=63,
            0u8..=6,
            0u8..=63,
            any::<bool>(),
            any::<bool>(),
        ),
    )
        .prop_map(|(time_us, mask, values, v, e)| FapFrame {
            time_us,
            // `frame_to_abi` writes FAPs 1..=68 only.
            mask: FapMask(mask & FapMask::ALL.0),
            values: values.try_into().unwrap(),
            viseme: Viseme {
                select1: v.0,
                select2: v.1,
                blend: v.2,
                def: v.3,
            },
            expression: Expression {
                select1: e.0,
                intensity1: e.1,
                select2: e.2,
                intensity2: e.3,
                init_face: e.4,
                def: e.5,
            },
        })
}

proptest! {
    #[test]
    // The one conversion both sides of the ABI use (the host calls the
    // SDK's `frame_from_abi`): writing a frame and reading it back loses
    // nothing, for any mask, time, values and selects.
    fn frame_to_abi_then_frame_from_abi_is_identity(frame in frame()) {
        let abi = fap_plugin::frame_to_abi(&frame);
        prop_assert_eq!(fap_plugin::frame_from_abi(&abi), frame);
    }
}
