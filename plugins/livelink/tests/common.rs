//! Loopback helpers: a receiver on a port the system chooses, a sender to
//! it, and bounded waiting.

use std::time::{Duration, Instant};

use livelink::{Received, Receiver, ReceiverOptions, Sender};

/// The longest any test waits for packets on loopback: a bound against a
/// hang on a slow machine, never a timing assertion.
pub const PATIENCE: Duration = Duration::from_secs(20);

/// A receiver on 127.0.0.1 at a free port, with `options` otherwise.
pub fn receiver(options: ReceiverOptions) -> Receiver {
    Receiver::bind(ReceiverOptions {
        bind: ([127, 0, 0, 1], 0).into(),
        ..options
    })
    .unwrap()
}

/// A 60 fps sender of device `DEVICE`, subject `iPhone`, to `r`.
pub fn sender_to(r: &Receiver) -> Sender {
    Sender::new(r.local_addr(), DEVICE, "iPhone", 60, 1).unwrap()
}

/// The sender's device id.
pub const DEVICE: &str = "6BA7B810-9DAD-11D1-80B4-00C04FD430C8";

/// Values with `jawOpen` (wire index 17) at `jaw`.
pub fn jaw(jaw: f32) -> [f32; 61] {
    let mut v = [0.0; 61];
    v[17] = jaw;
    v
}

/// Polls until the receiver has read `datagrams` datagrams in all (or
/// [`PATIENCE`] passes), returning every packet it gave.
pub fn poll_until(r: &mut Receiver, datagrams: u64) -> Vec<Received> {
    let start = Instant::now();
    let mut out = Vec::new();
    loop {
        while let Some(p) = r.poll().unwrap() {
            out.push(p);
        }
        if r.stats().datagrams >= datagrams {
            return out;
        }
        assert!(
            start.elapsed() < PATIENCE,
            "only {} of {datagrams} datagrams arrived in {PATIENCE:?}",
            r.stats().datagrams
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}
