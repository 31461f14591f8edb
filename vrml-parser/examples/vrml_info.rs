//! Parses VRML files and prints what it found, with the parse time:
//! `cargo run --release -p vrml-parser --example vrml_info -- file.wrl [--decode] [--scene] [--pretty] [--lenient]`.
//! `--lenient` reads in `Mode::Lenient` and prints the warnings; the last line counts the files
//! accepted.

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.iter().any(|a| a == "--scene");
    let pretty = args.iter().any(|a| a == "--pretty");
    let decode = args.iter().any(|a| a == "--decode");
    let limits = if args.iter().any(|a| a == "--lenient") {
        vrml_parser::Limits::lenient()
    } else {
        vrml_parser::Limits::default()
    };
    let (mut files, mut accepted) = (0, 0);
    let mut failed = false;
    for path in args.iter().filter(|a| !a.starts_with("--")) {
        let t0 = Instant::now();
        files += 1;
        match vrml_parser::load_with(path, &limits) {
            Ok(doc) => {
                accepted += 1;
                for w in doc.warnings() {
                    println!("  warning: {w}");
                }
                let dt = t0.elapsed().as_secs_f64();
                let mb = doc.text().len() as f64 / 1e6;
                println!(
                    "{path}: {} nodes, {} PROTOs, {} ROUTEs; {:.1} MB parsed in {:.3} s ({:.0} MB/s)",
                    doc.node_count(),
                    doc.protos().count(),
                    doc.routes().count(),
                    mb,
                    dt,
                    mb / dt
                );
                if decode {
                    // Typed values are decoded on demand; this decodes every one once.
                    let t1 = Instant::now();
                    let values: usize = doc
                        .nodes()
                        .map(|n| n.fields().filter_map(|f| f.value()).count())
                        .sum();
                    println!(
                        "  decoded {values} field values in {:.3} s",
                        t1.elapsed().as_secs_f64()
                    );
                }
                if scene {
                    let t1 = Instant::now();
                    match doc.scene() {
                        Ok(s) => println!(
                            "  scene: {} nodes in {:.3} s",
                            s.nodes.len(),
                            t1.elapsed().as_secs_f64()
                        ),
                        Err(e) => println!("  scene: {e}"),
                    }
                }
                if pretty {
                    print!("{}", doc.to_pretty());
                }
            }
            Err(e) => {
                eprintln!("{e}");
                failed = true;
            }
        }
    }
    println!("accepted {accepted} of {files} files");
    std::process::exit(i32::from(failed));
}
