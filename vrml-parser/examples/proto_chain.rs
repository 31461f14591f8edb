//! Issue 15's PROTO doubling chain: `PROTO P{i}` instantiates `P{i-1}` twice, N deep (2^N
//! leaves from a file of a few KB). Builds the scene and prints how long it took and how it
//! ended; run under `/usr/bin/time -v` for the peak memory:
//!
//!     cargo run --release -p vrml-parser --example proto_chain -- 30
//!
//! With the default limits the scene's byte budget (`Limits::max_scene_bytes`) stops it.

fn main() {
    let depth: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(30);
    let mut text = String::from("#VRML V2.0 utf8\nPROTO P0 [] { Group { } }\n");
    for i in 1..=depth {
        text.push_str(&format!(
            "PROTO P{i} [] {{ Group {{ children [ P{p} {{ }} P{p} {{ }} ] }} }}\n",
            p = i - 1
        ));
    }
    text.push_str(&format!("P{depth} {{ }}\n"));
    let start = std::time::Instant::now();
    let doc = vrml_parser::parse(&text, "chain.wrl").expect("the chain parses");
    let result = doc.scene();
    let took = start.elapsed();
    match result {
        Ok(scene) => println!(
            "depth {depth}: {} bytes of text, a scene of {} nodes in {:.3} s",
            text.len(),
            scene.nodes.len(),
            took.as_secs_f64()
        ),
        Err(e) => println!(
            "depth {depth}: {} bytes of text, refused in {:.3} s: {e}",
            text.len(),
            took.as_secs_f64()
        ),
    }
}
