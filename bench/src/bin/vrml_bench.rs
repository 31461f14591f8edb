//! VRML parse benchmark: facekit's `vrml-parser` against the `vrml97` crate and three.js
//! VRMLLoader, side by side in one run.
//!
//! ```text
//! vrml-bench [--repeat N] [--timeout SECS] [--three DIR] [--no-three] FILE...
//! vrml-bench --worker facekit|vrml97 FILE      (internal: one parse in this process)
//! ```
//!
//! Every measurement runs in a child process of its own, so that one tool's heap never
//! counts against another and the peak resident set size (from `wait4(2)`) belongs to that
//! one parse. A worker reads the file into a string first and times only the parse, so
//! throughput is bytes of input over parse time; the peak RSS includes the input text, since
//! a parser cannot do without its input.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--worker") {
        let tool = args.get(1).context("--worker needs a tool name")?;
        let file = args.get(2).context("--worker needs a file")?;
        return worker(tool, Path::new(file));
    }
    let opts = Options::parse(&args)?;
    run(&opts)
}

struct Options {
    repeat: usize,
    timeout: Duration,
    three_dir: Option<PathBuf>,
    files: Vec<PathBuf>,
}

impl Options {
    fn parse(args: &[String]) -> Result<Options> {
        let mut repeat = 3;
        let mut timeout = Duration::from_secs(300);
        let mut three_dir = Some(default_three_dir());
        let mut files = Vec::new();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            match a.as_str() {
                "--repeat" => repeat = it.next().context("--repeat N")?.parse()?,
                "--timeout" => {
                    timeout = Duration::from_secs(it.next().context("--timeout SECS")?.parse()?)
                }
                "--three" => three_dir = Some(PathBuf::from(it.next().context("--three DIR")?)),
                "--no-three" => three_dir = None,
                "-h" | "--help" => {
                    println!(
                        "usage: vrml-bench [--repeat N] [--timeout SECS] [--three DIR] [--no-three] FILE..."
                    );
                    std::process::exit(0);
                }
                f if f.starts_with("--") => bail!("unknown option {f}"),
                f => files.push(PathBuf::from(f)),
            }
        }
        if files.is_empty() {
            bail!("no input files (try: bench/run-vrml-bench)");
        }
        if repeat == 0 {
            bail!("--repeat must be at least 1");
        }
        Ok(Options {
            repeat,
            timeout,
            three_dir,
            files,
        })
    }
}

fn default_three_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("three")
}

/// One parse in this process; prints one JSON line for the parent.
///
/// The file is read into a `String` before the clock starts (both parsers take text), so the
/// time is the parse alone: tokens, tree, typed fields and each parser's own checks.
fn worker(tool: &str, file: &Path) -> Result<()> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("reading {} as UTF-8 text", file.display()))?;
    let name = file.display().to_string();
    let start = Instant::now();
    let outcome: Result<u64, String> = match tool {
        "facekit" => facekit_parse(text, &name, false),
        "facekit-scene" => facekit_parse(text, &name, true),
        "vrml97" => vrml97_parse(&text, &name),
        other => bail!("unknown tool {other}"),
    };
    let parse_ms = start.elapsed().as_secs_f64() * 1e3;
    let line = match outcome {
        Ok(items) => serde_json::json!({"ok": true, "parse_ms": parse_ms, "items": items}),
        Err(e) => serde_json::json!({"ok": false, "parse_ms": parse_ms, "error": e}),
    };
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")?;
    out.flush()?;
    Ok(())
}

fn vrml97_parse(text: &str, name: &str) -> Result<u64, String> {
    let url = format!("file://{name}");
    let scene = vrml97::Parser::new(text, &url)
        .parse()
        .map_err(|e| e.to_string())?;
    // Keep the scene alive until here so that its memory is part of the peak.
    let kept = std::hint::black_box(scene);
    drop(kept);
    Ok(0)
}

/// facekit's parse: the checked lossless tree, whose numbers are scanned and validated but
/// decoded only when asked for. With `scene`, also the typed scene (every value decoded,
/// PROTOs expanded), which is what the vrml97 crate's parse builds.
fn facekit_parse(text: String, name: &str, scene: bool) -> Result<u64, String> {
    let doc = vrml_parser::parse_string(text, name, &vrml_parser::Limits::default())
        .map_err(|e| e.to_string())?;
    let nodes = doc.node_count() as u64;
    let typed = if scene {
        Some(doc.scene().map_err(|e| e.to_string())?)
    } else {
        None
    };
    let kept = std::hint::black_box((doc, typed));
    drop(kept);
    Ok(nodes)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Tool {
    Facekit,
    FacekitScene,
    Vrml97,
    Three,
}

impl Tool {
    fn name(self) -> &'static str {
        match self {
            Tool::Facekit => "facekit",
            Tool::FacekitScene => "facekit + scene",
            Tool::Vrml97 => "vrml97 crate",
            Tool::Three => "three.js",
        }
    }
}

/// The best of `repeat` runs of one tool on one file.
struct Measure {
    ok: bool,
    error: Option<String>,
    parse_ms: f64,
    peak_rss: u64,
}

fn run(opts: &Options) -> Result<()> {
    let exe = std::env::current_exe()?;
    let mut tools = vec![Tool::Facekit, Tool::FacekitScene, Tool::Vrml97];
    if let Some(dir) = &opts.three_dir {
        if dir.join("node_modules/three").is_dir() {
            tools.push(Tool::Three);
        } else {
            eprintln!(
                "note: three.js not installed in {} (run `npm ci` there); leaving it out",
                dir.display()
            );
        }
    }
    let mut rows = Vec::new();
    for file in &opts.files {
        let size = std::fs::metadata(file)
            .with_context(|| format!("{}", file.display()))?
            .len();
        let mut per_tool = Vec::new();
        for &tool in &tools {
            let mut cmd = match tool {
                Tool::Facekit | Tool::FacekitScene | Tool::Vrml97 => {
                    let worker = match tool {
                        Tool::Facekit => "facekit",
                        Tool::FacekitScene => "facekit-scene",
                        _ => "vrml97",
                    };
                    let mut c = Command::new(&exe);
                    c.arg("--worker").arg(worker).arg(file);
                    c
                }
                Tool::Three => {
                    let dir = opts.three_dir.as_ref().expect("three.js needs its dir");
                    let mut c = Command::new("node");
                    c.arg(dir.join("parse.mjs")).arg(file).current_dir(dir);
                    c
                }
            };
            let m = measure(&mut cmd, opts.repeat, opts.timeout)?;
            eprintln!(
                "{:<14} {:<30} {}",
                tool.name(),
                file.display(),
                if m.ok {
                    format!("{:.0} ms, {:.1} MB peak", m.parse_ms, mb(m.peak_rss))
                } else {
                    format!("failed: {}", m.error.as_deref().unwrap_or("?"))
                }
            );
            per_tool.push((tool, m));
        }
        rows.push((file.clone(), size, per_tool));
    }
    print_table(&rows);
    Ok(())
}

fn measure(cmd: &mut Command, repeat: usize, timeout: Duration) -> Result<Measure> {
    let mut best: Option<Measure> = None;
    let started = Instant::now();
    for i in 0..repeat {
        // Slow peers (three.js takes ~50 s on the 77 MB grid) get fewer repeats: after 30 s,
        // one more run would not change the picture.
        if i > 0 && started.elapsed() > Duration::from_secs(30) {
            break;
        }
        let m = measure_once(cmd, timeout)?;
        let failed = !m.ok;
        best = Some(match best {
            None => m,
            Some(b) if m.ok && m.parse_ms < b.parse_ms => Measure {
                peak_rss: b.peak_rss.max(m.peak_rss),
                ..m
            },
            Some(b) => Measure {
                peak_rss: b.peak_rss.max(m.peak_rss),
                ..b
            },
        });
        // A tool that fails fails every time; do not spend the repeats on it.
        if failed {
            break;
        }
    }
    Ok(best.expect("repeat >= 1"))
}

fn measure_once(cmd: &mut Command, timeout: Duration) -> Result<Measure> {
    let child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {cmd:?}"))?;
    let pid = child.id() as libc::pid_t;
    let start = Instant::now();
    let mut status: libc::c_int = 0;
    // SAFETY: `rusage` is plain old data; all-zero is a valid value for wait4 to overwrite.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let mut timed_out = false;
    loop {
        // SAFETY: `pid` is our own child, not yet reaped (std's Child never waited on it);
        // `status` and `usage` are valid, exclusively borrowed out-parameters.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        if r < 0 {
            bail!("wait4 failed: {}", std::io::Error::last_os_error());
        }
        if start.elapsed() > timeout && !timed_out {
            timed_out = true;
            // SAFETY: signalling our own unreaped child; the pid cannot have been reused.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // The child is reaped; its pipes are still readable to the end.
    let output = child.wait_with_output_after_reap()?;
    // ru_maxrss is in kilobytes on Linux.
    let peak_rss = (usage.ru_maxrss as u64) * 1024;
    if timed_out {
        return Ok(Measure {
            ok: false,
            error: Some(format!("timed out after {} s", timeout.as_secs())),
            parse_ms: f64::NAN,
            peak_rss,
        });
    }
    let stdout = String::from_utf8_lossy(&output.0);
    let line = stdout.lines().rev().find(|l| l.starts_with('{'));
    let Some(line) = line else {
        let stderr = String::from_utf8_lossy(&output.1);
        return Ok(Measure {
            ok: false,
            error: Some(format!(
                "no result (exit status {status}): {}",
                stderr.lines().last().unwrap_or("")
            )),
            parse_ms: f64::NAN,
            peak_rss,
        });
    };
    let v: serde_json::Value = serde_json::from_str(line).context("worker output")?;
    Ok(Measure {
        ok: v["ok"].as_bool() == Some(true),
        error: v["error"].as_str().map(str::to_string),
        parse_ms: v["parse_ms"].as_f64().unwrap_or(f64::NAN),
        peak_rss,
    })
}

/// Reading a reaped child's pipes: `Child::wait_with_output` would wait(2) again and fail,
/// so read the pipes directly.
trait ReapedOutput {
    fn wait_with_output_after_reap(self) -> Result<(Vec<u8>, Vec<u8>)>;
}

impl ReapedOutput for std::process::Child {
    fn wait_with_output_after_reap(mut self) -> Result<(Vec<u8>, Vec<u8>)> {
        use std::io::Read;
        let mut out = Vec::new();
        let mut err = Vec::new();
        if let Some(mut s) = self.stdout.take() {
            s.read_to_end(&mut out)?;
        }
        if let Some(mut s) = self.stderr.take() {
            s.read_to_end(&mut err)?;
        }
        Ok((out, err))
    }
}

fn mb(bytes: u64) -> f64 {
    bytes as f64 / 1e6
}

type Row = (PathBuf, u64, Vec<(Tool, Measure)>);

fn print_table(rows: &[Row]) {
    println!();
    println!(
        "| file | size MB | tool | parse s | MB/s | peak RSS MB | peak / size | facekit speed x | facekit memory x | facekit+scene speed x | facekit+scene memory x |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut verdicts = Vec::new();
    for (file, size, per_tool) in rows {
        let name = file
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default();
        let find = |want: Tool| {
            per_tool
                .iter()
                .find(|(t, _)| *t == want)
                .map(|(_, m)| m)
                .filter(|m| m.ok)
        };
        let facekit = find(Tool::Facekit);
        let scene = find(Tool::FacekitScene);
        for (tool, m) in per_tool {
            let (secs, rate) = if m.ok {
                let s = m.parse_ms / 1e3;
                (format!("{s:.3}"), format!("{:.1}", mb(*size) / s))
            } else {
                (
                    format!("failed: {}", m.error.as_deref().unwrap_or("?")),
                    "-".to_string(),
                )
            };
            let peer = matches!(tool, Tool::Vrml97 | Tool::Three) && m.ok;
            let ratios = |f: Option<&Measure>| match f {
                Some(f) if peer => (
                    format!("{:.2}", m.parse_ms / f.parse_ms),
                    format!("{:.2}", f.peak_rss as f64 / m.peak_rss as f64),
                ),
                _ => (String::new(), String::new()),
            };
            let (fs, fm) = ratios(facekit);
            let (ss, sm) = ratios(scene);
            println!(
                "| {name} | {:.2} | {} | {secs} | {rate} | {:.1} | {:.2} | {fs} | {fm} | {ss} | {sm} |",
                mb(*size),
                tool.name(),
                mb(m.peak_rss),
                m.peak_rss as f64 / *size as f64,
            );
            if *tool == Tool::Vrml97
                && let (Some(f), true) = (facekit, m.ok)
            {
                let x = m.parse_ms / f.parse_ms;
                verdicts.push(format!(
                    "{name}: facekit {x:.2}x the vrml97 crate's throughput (target 3x: {}); peak RSS {:.2}x the file size (target 1.5x: {})",
                    if x >= 3.0 { "met" } else { "NOT met" },
                    f.peak_rss as f64 / *size as f64,
                    if f.peak_rss as f64 <= 1.5 * *size as f64 {
                        "met"
                    } else {
                        "NOT met"
                    }
                ));
            }
        }
    }
    println!();
    println!(
        "speed x: the peer's parse time over facekit's (above 1: facekit is faster); memory x: facekit's peak RSS over the peer's (below 1: facekit uses less)."
    );
    println!(
        "facekit: the checked lossless tree (numbers validated, decoded on demand); facekit + scene: also Document::scene() (every value decoded, PROTOs expanded), like the vrml97 crate's Scene."
    );
    for v in verdicts {
        println!("{v}");
    }
}
