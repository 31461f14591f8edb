//! The Live Link Face receiver: packet-to-frame latency and the packets a
//! second it sustains on one core.
//!
//! Everything runs on one thread (one core), on loopback:
//! - latency: send one packet (fap-livelink's `Sender`), then pull the
//!   `LiveLinkSource` until its FAP frame comes; the time from just before
//!   the send to the frame in hand (the send and receive system calls, the
//!   kernel's loopback, parsing, the ARKit -> FAP mapping), over many
//!   packets: median, 99th percentile and maximum. In `facekit play` the
//!   player polls a pending source every 2 ms, which adds up to 2 ms on
//!   top of this.
//! - throughput: send a burst of as many packets as the receiver's queue
//!   holds, pull them all, repeat for a while; packets turned into frames a
//!   second, the sender's work on the same core included (so the receiver
//!   alone does better).
//! - the work per packet without the socket: parse + map.
//!
//! Run: `cargo run --release -p facekit-bench --bin livelink`
//! (`-- --quick` for a short run). Goals (issue 12): at least 10,000
//! packets/s, under 1 ms from packet to frame.

#![forbid(unsafe_code)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use livelink::{Config, LiveLinkSource, Sender, packet};
use livelink::{FapFrame, FapSource, Pull};

fn values(k: u32) -> [f32; 61] {
    let mut v = [0.0f32; 61];
    for (i, x) in v.iter_mut().enumerate().take(packet::BLENDSHAPE_COUNT) {
        // Every shape moving, differently from packet to packet.
        *x = (((k as usize * 7 + i * 13) % 100) as f32) / 100.0;
    }
    v[55] = 0.1;
    v[58] = -0.1;
    v
}

fn open(queue: usize) -> Result<(LiveLinkSource, Sender)> {
    let config: Config = serde_json::from_str(&format!(r#"{{"port": 0, "queue": {queue}}}"#))?;
    let source = config.open()?;
    let sender = Sender::new(
        source.receiver().local_addr(),
        "BENCH-DEVICE",
        "iPhone",
        60,
        1,
    )?;
    Ok((source, sender))
}

/// Pulls until a frame comes; fails after a second (a lost packet).
fn frame(source: &mut LiveLinkSource) -> Result<FapFrame> {
    let start = Instant::now();
    loop {
        match source.pull()? {
            Pull::Frame(f) => return Ok(f),
            Pull::Pending if start.elapsed() < Duration::from_secs(1) => {}
            Pull::Pending => bail!("a packet was lost on loopback"),
            Pull::End => bail!("a live source ended"),
        }
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn main() -> Result<()> {
    let quick = std::env::args().any(|a| a == "--quick");
    let (packets, run) = if quick {
        (2_000, Duration::from_millis(500))
    } else {
        (20_000, Duration::from_secs(3))
    };

    // Latency.
    let (mut source, mut sender) = open(8)?;
    let mut frame_no = 0i32;
    for _ in 0..500 {
        sender.send_frame(frame_no, values(frame_no as u32))?;
        frame_no += 1;
        black_box(frame(&mut source)?);
    }
    let mut latencies = Vec::with_capacity(packets);
    for _ in 0..packets {
        let v = values(frame_no as u32);
        let start = Instant::now();
        sender.send_frame(frame_no, v)?;
        let f = frame(&mut source)?;
        latencies.push(start.elapsed().as_secs_f64() * 1e6);
        black_box(f);
        frame_no += 1;
    }
    latencies.sort_by(f64::total_cmp);
    let stats = source.stats();
    println!(
        "latency, packet to FAP frame ({packets} packets, one at a time): median {:.1} us, p99 {:.1} us, max {:.1} us",
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.99),
        latencies[latencies.len() - 1]
    );
    if stats.late + stats.malformed + stats.overflowed > 0 {
        bail!("packets dropped in the latency run: {}", stats.summary());
    }

    // Throughput on one core.
    let queue = 64;
    let (mut source, mut sender) = open(queue)?;
    let mut frame_no = 0i32;
    let mut frames = 0u64;
    let start = Instant::now();
    while start.elapsed() < run {
        for _ in 0..queue {
            sender.send_frame(frame_no, values(frame_no as u32))?;
            frame_no += 1;
        }
        for _ in 0..queue {
            black_box(frame(&mut source)?);
            frames += 1;
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let stats = source.stats();
    println!(
        "throughput, sender and receiver on one thread (bursts of {queue}): {:.0} packets/s ({frames} frames in {elapsed:.2} s; {})",
        frames as f64 / elapsed,
        stats.summary()
    );

    // The work per packet without the socket.
    let mut bytes = Vec::new();
    packet::encode(&sender.packet(1, values(1)), &mut bytes)?;
    let mut p = packet::parse(&bytes)?;
    let n = if quick { 20_000 } else { 200_000 };
    let start = Instant::now();
    for k in 0..n {
        packet::parse_into(black_box(&bytes), &mut p)?;
        p.values[17] = (k % 100) as f32 / 100.0;
        black_box(source.frame_of(&p));
    }
    let per = start.elapsed().as_secs_f64() / f64::from(n) * 1e6;
    println!(
        "parse + map alone: {per:.2} us a packet ({:.0} packets/s)",
        1e6 / per
    );
    Ok(())
}
