//! `oxideav-conv IN.wrl OUT.glb`: the oxideav chain (oxideav-vrml's `VrmlDecoder` into an
//! `oxideav-mesh3d` scene, then oxideav-gltf's `GltfEncoder` in GLB form), as run in
//! `/work/shared/reference/vrml-peers.md` §3.3. Prints decode_ms, encode_ms and glb_bytes
//! on one line of JSON so the bench script can read them.

use std::time::Instant;

use oxideav_gltf::GltfEncoder;
use oxideav_mesh3d::Mesh3DEncoder;
use oxideav_vrml::VrmlDecoder;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output] = args.as_slice() else {
        eprintln!("usage: oxideav-conv IN.wrl OUT.glb");
        std::process::exit(2);
    };
    let bytes = std::fs::read(input).unwrap_or_else(|e| fail(&format!("{input}: {e}")));
    let t0 = Instant::now();
    let scene = VrmlDecoder::new()
        .decode_scene(&bytes)
        .unwrap_or_else(|e| fail(&format!("{input}: {e}")));
    let decode_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let glb = GltfEncoder::new()
        .encode(&scene)
        .unwrap_or_else(|e| fail(&format!("encode: {e}")));
    let encode_ms = t1.elapsed().as_secs_f64() * 1e3;
    std::fs::write(output, &glb).unwrap_or_else(|e| fail(&format!("{output}: {e}")));
    println!(
        "{{\"decode_ms\":{decode_ms:.1},\"encode_ms\":{encode_ms:.1},\"glb_bytes\":{}}}",
        glb.len()
    );
}

fn fail(msg: &str) -> ! {
    eprintln!("oxideav-conv: {msg}");
    std::process::exit(1);
}
