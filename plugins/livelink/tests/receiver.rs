//! The receiver on loopback, on raw packets.

use livelink::packet::{self, FrameTime, Packet};
use livelink::{PacketError, ReceiverOptions, Stats};

use crate::common::{DEVICE, jaw, poll_until, receiver, sender_to};

#[test]
fn packets_arrive_in_order_with_stream_times_and_nothing_is_pending_between() {
    let mut r = receiver(ReceiverOptions::default());
    assert!(r.poll().unwrap().is_none(), "nothing sent yet");
    let mut s = sender_to(&r);
    let mut got = Vec::new();
    for (k, frame) in (1000..1005).enumerate() {
        s.send_frame(frame, jaw(k as f32 / 10.0)).unwrap();
        got.extend(poll_until(&mut r, k as u64 + 1));
        assert!(r.poll().unwrap().is_none(), "pending between packets");
    }
    let times: Vec<i64> = got.iter().map(|p| p.time_us).collect();
    assert_eq!(times, [0, 16_667, 33_333, 50_000, 66_667]);
    let jaws: Vec<f32> = got
        .iter()
        .map(|p| p.packet.value("jawOpen").unwrap())
        .collect();
    assert_eq!(jaws, [0.0, 0.1, 0.2, 0.3, 0.4]);
    assert_eq!(got[0].packet.device_id, DEVICE);
    assert_eq!(got[0].packet.subject, "iPhone");
    assert_eq!(
        r.stats(),
        Stats {
            datagrams: 5,
            accepted: 5,
            ..Stats::default()
        }
    );
}

#[test]
fn late_repeated_and_malformed_packets_are_dropped_and_counted() {
    let mut r = receiver(ReceiverOptions::default());
    let mut s = sender_to(&r);
    for frame in [10, 11, 9, 11, 12] {
        s.send_frame(frame, jaw(0.5)).unwrap();
    }
    s.send_bytes(b"not a live link packet").unwrap();
    s.send_bytes(&[]).unwrap();
    // Frame 13, with the version byte changed.
    let mut bad = Vec::new();
    packet::encode(&s.packet(13, jaw(0.5)), &mut bad).unwrap();
    bad[0] = 7;
    s.send_bytes(&bad).unwrap();
    s.send_frame(14, jaw(0.5)).unwrap();
    let got = poll_until(&mut r, 9);
    let frames: Vec<i32> = got.iter().map(|p| p.packet.time.frame).collect();
    assert_eq!(frames, [10, 11, 12, 14]);
    let stats = r.stats();
    assert_eq!(stats.late, 2, "{stats:?}");
    assert_eq!(stats.malformed, 3, "{stats:?}");
    assert_eq!(stats.accepted, 4, "{stats:?}");
    assert_eq!(r.last_error(), Some(&PacketError::Version { found: 7 }));
    assert!(
        stats.summary().contains("3 malformed, 2 late"),
        "{}",
        stats.summary()
    );
}

#[test]
fn a_jump_far_back_or_another_device_starts_again_with_increasing_times() {
    let mut r = receiver(ReceiverOptions::default());
    let mut s = sender_to(&r);
    // Just before midnight at 60 fps, then just after.
    let day = 24 * 3600 * 60;
    s.send_frame(day - 2, jaw(0.1)).unwrap();
    s.send_frame(day - 1, jaw(0.1)).unwrap();
    s.send_frame(0, jaw(0.1)).unwrap();
    s.send_frame(1, jaw(0.1)).unwrap();
    let mut other = livelink::Sender::new(r.local_addr(), "OTHER", "iPhone", 30, 1).unwrap();
    other.send_frame(5, jaw(0.2)).unwrap();
    let got = poll_until(&mut r, 5);
    let times: Vec<i64> = got.iter().map(|p| p.time_us).collect();
    // Each restart is one frame (rounded to a microsecond) after the last time.
    assert_eq!(times, [0, 16_667, 33_334, 50_001, 83_334]);
    assert_eq!(r.stats().restarts, 2);
    assert_eq!(r.stats().late, 0);
}

#[test]
fn a_full_queue_keeps_the_newest_packets() {
    let mut r = receiver(ReceiverOptions {
        queue: 4,
        ..ReceiverOptions::default()
    });
    let mut s = sender_to(&r);
    for frame in 0..100 {
        s.send_frame(frame, jaw(0.0)).unwrap();
    }
    let got = poll_until(&mut r, 100);
    let stats = r.stats();
    assert_eq!(stats.accepted, 100);
    assert_eq!(got.len() as u64 + stats.overflowed, 100, "{stats:?}");
    assert!(got.len() >= 4, "{}", got.len());
    let frames: Vec<i32> = got.iter().map(|p| p.packet.time.frame).collect();
    assert!(frames.windows(2).all(|w| w[0] < w[1]), "{frames:?}");
    assert_eq!(frames.last(), Some(&99));
}

#[test]
fn only_the_subject_asked_for_is_taken() {
    let mut r = receiver(ReceiverOptions {
        subject: Some("Face".into()),
        ..ReceiverOptions::default()
    });
    let mut a = livelink::Sender::new(r.local_addr(), DEVICE, "Face", 60, 1).unwrap();
    let mut b = livelink::Sender::new(r.local_addr(), DEVICE, "Other", 60, 1).unwrap();
    a.send_frame(1, jaw(0.3)).unwrap();
    b.send_frame(2, jaw(0.9)).unwrap();
    a.send_frame(3, jaw(0.4)).unwrap();
    let got = poll_until(&mut r, 3);
    let jaws: Vec<f32> = got
        .iter()
        .map(|p| p.packet.value("JawOpen").unwrap())
        .collect();
    assert_eq!(jaws, [0.3, 0.4]);
    assert_eq!(r.stats().other_subject, 1);
}

#[test]
fn a_datagram_longer_than_any_packet_is_malformed() {
    let mut r = receiver(ReceiverOptions::default());
    let s = sender_to(&r);
    s.send_bytes(&vec![6u8; packet::MAX_PACKET_BYTES + 100])
        .unwrap();
    let got = poll_until(&mut r, 1);
    assert!(got.is_empty());
    assert!(matches!(r.last_error(), Some(PacketError::TooLong { .. })));
}

#[test]
fn the_sub_frame_places_a_packet_between_frames() {
    let mut r = receiver(ReceiverOptions::default());
    let mut s = sender_to(&r);
    let at = |frame, sub_frame| {
        Packet::new(
            DEVICE,
            "iPhone",
            FrameTime {
                frame,
                sub_frame,
                rate_num: 60,
                rate_den: 1,
            },
            jaw(0.0),
        )
    };
    s.send(&at(100, 0.0)).unwrap();
    s.send(&at(100, 0.5)).unwrap();
    s.send(&at(102, 0.25)).unwrap();
    let got = poll_until(&mut r, 3);
    let times: Vec<i64> = got.iter().map(|p| p.time_us).collect();
    assert_eq!(times, [0, 8_333, 37_500]);
}
