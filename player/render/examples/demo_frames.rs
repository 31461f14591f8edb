//! How fast the demo face's animation renders at the video size (384 x 384,
//! supersampling 2): the built-in 6 s sequence at 25 fps, frame after frame
//! on the calling thread (no rayon), then through `render_states` on every
//! core. Renders only; `facekit-bench --bin speech` adds ffmpeg's encoding.
//!
//! `cargo run --release -p facekit-render --example demo_frames [RUNS]`

#![forbid(unsafe_code)]

use std::time::{Duration, Instant};

use facekit_render::{Camera, RenderOptions, Renderer, Textures};
use player::{Engine, RecordLimits, Timeline};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(3);
    let face = facekit_demo::face();
    let engine = Engine::new(&face)?;
    let mut timeline = Timeline::new(Box::new(facekit_demo::sequence()), 25, 1)?;
    let recording = timeline.record(&RecordLimits::default(), &mut |_| {})?;
    let states: Vec<&player::FapState> = recording.samples().iter().map(|s| &s.state).collect();
    let options = RenderOptions {
        width: 384,
        height: 384,
        margin: 0.12,
        ..Default::default()
    };
    let renderer = Renderer::new(&face, &Textures::new());
    let camera = Camera::framing(&engine.new_output(), &options);
    let spoken = states.len() as f64 / 25.0;
    let (_, stats) = renderer.render_with_stats(&engine.new_output(), &camera, &options);
    println!("neutral frame: {stats:?}");
    let mut one = Vec::new();
    let mut all = Vec::new();
    let mut checksum = 0u64;
    for _ in 0..runs {
        let start = Instant::now();
        let mut out = engine.new_output();
        for s in &states {
            engine.evaluate_with(s, &mut out, player::Threads::Single);
            let img = renderer.render(&out, &camera, &options);
            checksum = checksum.wrapping_add(u64::from(img.rgb[img.rgb.len() / 2]));
        }
        one.push(start.elapsed());
        let start = Instant::now();
        renderer.render_states(&engine, &states, &camera, &options, &mut |_, img| {
            checksum = checksum.wrapping_add(u64::from(img.rgb[img.rgb.len() / 2]));
            Ok::<_, std::convert::Infallible>(())
        })?;
        all.push(start.elapsed());
    }
    let median = |v: &mut Vec<Duration>| {
        v.sort();
        v[v.len() / 2]
    };
    let (one, all) = (median(&mut one), median(&mut all));
    for (name, t) in [("one thread", one), ("render_states", all)] {
        println!(
            "{name:<14} {} frames ({spoken:.1} s at 25 fps) in {:.3} s: {:.2} ms a frame, {:.2}x real time",
            states.len(),
            t.as_secs_f64(),
            t.as_secs_f64() * 1e3 / states.len() as f64,
            spoken / t.as_secs_f64()
        );
    }
    println!("(checksum {checksum})");
    Ok(())
}
