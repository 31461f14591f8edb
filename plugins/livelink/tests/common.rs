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

/// Builds the plugin's `cdylib` (`liblivelink.so`, package
/// `fap-livelink-plugin`: named `livelink` so that `--source livelink`
/// finds it) with the cargo running
/// these tests, into the same target directory, once.
pub fn plugin_library() -> &'static std::path::Path {
    use std::path::PathBuf;
    use std::sync::OnceLock;
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| facekit_test_support::build::plugin("fap-livelink-plugin", "livelink"))
}

/// A UDP port that was free a moment ago (for a receiver in another
/// process or plugin, which cannot tell us the port it was given).
pub fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Sends 60 fps frames to 127.0.0.1:`port` from a thread, one every
/// `every`, the jaw swinging, until `stop` is set or `max_packets` are
/// sent; returns how many were sent.
pub fn stream_to(
    port: u16,
    every: Duration,
    max_packets: i32,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::thread::JoinHandle<i32> {
    std::thread::spawn(move || {
        let mut s = Sender::new(([127, 0, 0, 1], port).into(), DEVICE, "iPhone", 60, 1).unwrap();
        let start = Instant::now();
        let mut sent = 0;
        while sent < max_packets
            && !stop.load(std::sync::atomic::Ordering::Relaxed)
            && start.elapsed() < PATIENCE * 3
        {
            // Nobody listening yet is not an error for UDP.
            let _ = s.send_frame(sent, jaw(0.5 + 0.5 * (sent as f32 / 10.0).sin()));
            sent += 1;
            std::thread::sleep(every);
        }
        sent
    })
}
