//! The other way: ARKit blendshape frames written as a Live Link Face CSV
//! take or as ARKit-named JSON, for rigs in Unreal, Unity and three.js.
//!
//! The writers stream (a frame at a time, nothing held) into any
//! [`Write`]; making the frames from FAPs is fap-tracking's
//! `ArkitMapping::unmap` and `unmap_angles` (`facekit convert-stream` does
//! both).
//!
//! ```
//! use livelink::export::{ArkitFrame, LiveLinkCsvWriter, timecode};
//!
//! let mut csv = Vec::new();
//! let mut w = LiveLinkCsvWriter::new(&mut csv, 0.0)?;
//! let mut frame = ArkitFrame::neutral(0.5);
//! frame.weights[17] = 0.25; // jawOpen
//! w.write_frame(&frame)?;
//! w.finish()?;
//! let text = String::from_utf8(csv).unwrap();
//! assert!(text.starts_with("Timecode,BlendShapeCount,EyeBlinkLeft,"));
//! assert!(text.lines().nth(1).unwrap().starts_with("00:00:00:30.000,61,0.0000000000,"));
//! assert_eq!(timecode(13.0 * 3600.0 + 13.0 * 60.0 + 58.0 + 53.212 / 60.0), "13:13:58:53.212");
//! # Ok::<(), std::io::Error>(())
//! ```

use std::io::{self, Write};

use fap_tracking::arkit::ARKIT_BLENDSHAPES;

use crate::packet::{ANGLE_NAMES, BLENDSHAPE_COUNT};

/// One frame of ARKit values.
#[derive(Clone, Debug, PartialEq)]
pub struct ArkitFrame {
    /// Seconds from the stream's start.
    pub time_s: f64,
    /// The 52 weights in ARKit order (`fap_tracking::arkit::ARKIT_BLENDSHAPES`).
    pub weights: [f32; BLENDSHAPE_COUNT],
    /// Head yaw, pitch, roll (radians).
    pub head: [f32; 3],
    /// Left eye yaw, pitch, right eye yaw, pitch (radians).
    pub eyes: [f32; 4],
}

impl ArkitFrame {
    /// Every weight and angle 0, at `time_s`.
    pub fn neutral(time_s: f64) -> ArkitFrame {
        ArkitFrame {
            time_s,
            weights: [0.0; BLENDSHAPE_COUNT],
            head: [0.0; 3],
            eyes: [0.0; 4],
        }
    }
}

/// The blendshape columns of a Live Link Face CSV take, as indices into
/// ARKit's order: the app writes ARKit's order except that it swaps
/// JawLeft/JawRight (15, 16) and MouthLeft/MouthRight (21, 22), as the
/// corpus take's header shows.
pub fn csv_blendshape_order() -> [usize; BLENDSHAPE_COUNT] {
    let mut order: [usize; BLENDSHAPE_COUNT] = std::array::from_fn(|i| i);
    order.swap(15, 16);
    order.swap(21, 22);
    order
}

/// ARKit's camelCase name in Live Link Face's PascalCase (`jawOpen` ->
/// `JawOpen`).
pub fn pascal_case(name: &str) -> String {
    let mut c = name.chars();
    match c.next() {
        Some(first) => first.to_ascii_uppercase().to_string() + c.as_str(),
        None => String::new(),
    }
}

/// The header line of a take: `Timecode,BlendShapeCount,` the 52 shapes
/// (PascalCase, the app's order), then the 9 angles.
pub fn csv_header() -> String {
    let mut h = String::from("Timecode,BlendShapeCount");
    for i in csv_blendshape_order() {
        h.push(',');
        h.push_str(&pascal_case(ARKIT_BLENDSHAPES[i]));
    }
    for a in ANGLE_NAMES {
        h.push(',');
        h.push_str(a);
    }
    h
}

/// `seconds` (of the day) as the app's timecode `HH:MM:SS:FF.fff`: FF the
/// frame at 60 fps, `.fff` the sub-frame to a thousandth (wrapping at 24
/// hours; negative times count as 0).
pub fn timecode(seconds: f64) -> String {
    // In thousandths of a 60 fps frame, so that rounding carries into the
    // frame, the second and so on (59.9996 frames is 00:00:01:00.000).
    let milli_frames = (seconds.max(0.0) * 60_000.0).round() as u64;
    let frames = milli_frames / 1000;
    let fff = milli_frames % 1000;
    let ff = frames % 60;
    let s = frames / 60;
    format!(
        "{:02}:{:02}:{:02}:{ff:02}.{fff:03}",
        (s / 3600) % 24,
        (s / 60) % 60,
        s % 60
    )
}

/// Writes a Live Link Face CSV take: the corpus take's header, a line per
/// frame with its timecode, `61`, the weights and angles with 10 decimals
/// (eye roll 0: MPEG-4 eyeballs do not roll).
pub struct LiveLinkCsvWriter<W: Write> {
    out: W,
    start_s: f64,
    order: [usize; BLENDSHAPE_COUNT],
    line: String,
}

impl<W: Write> LiveLinkCsvWriter<W> {
    /// Writes the header; frames are stamped `start_s` (seconds of the day,
    /// the take's first timecode) plus their own time.
    pub fn new(mut out: W, start_s: f64) -> io::Result<Self> {
        out.write_all(csv_header().as_bytes())?;
        out.write_all(b"\n")?;
        Ok(LiveLinkCsvWriter {
            out,
            start_s,
            order: csv_blendshape_order(),
            line: String::with_capacity(1024),
        })
    }

    /// Writes one frame.
    pub fn write_frame(&mut self, frame: &ArkitFrame) -> io::Result<()> {
        use std::fmt::Write as _;
        let l = &mut self.line;
        l.clear();
        l.push_str(&timecode(self.start_s + frame.time_s));
        l.push_str(",61");
        let [ly, lp, ry, rp] = frame.eyes;
        let angles = frame.head.into_iter().chain([ly, lp, 0.0, ry, rp, 0.0]);
        for v in self.order.iter().map(|&i| frame.weights[i]).chain(angles) {
            // A non-finite value would make the take unreadable.
            let v = if v.is_finite() { v } else { 0.0 };
            let _ = write!(l, ",{v:.10}");
        }
        l.push('\n');
        self.out.write_all(l.as_bytes())
    }

    /// Flushes the output.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Writes ARKit-named JSON, the shape fap-tracking's
/// `BlendshapeJsonReader` reads back:
/// `{"fps": F, "frames": [{"time": s, "blendshapes": {"eyeBlinkLeft": w,
/// ...}, "head": {"yaw", "pitch", "roll"}, "eyes": {"leftYaw",
/// "leftPitch", "rightYaw", "rightPitch"}}, ...]}`, one frame a line.
pub struct ArkitJsonWriter<W: Write> {
    out: W,
    frames: u64,
    line: String,
}

impl<W: Write> ArkitJsonWriter<W> {
    /// Writes the opening, with the stream's frame rate.
    pub fn new(mut out: W, fps: f64) -> io::Result<Self> {
        let fps = if fps.is_finite() { fps } else { 0.0 };
        write!(out, "{{\"fps\": {fps}, \"frames\": [")?;
        Ok(ArkitJsonWriter {
            out,
            frames: 0,
            line: String::with_capacity(2048),
        })
    }

    /// Writes one frame.
    pub fn write_frame(&mut self, frame: &ArkitFrame) -> io::Result<()> {
        use std::fmt::Write as _;
        let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
        let l = &mut self.line;
        l.clear();
        l.push_str(if self.frames == 0 { "\n" } else { ",\n" });
        let _ = write!(l, "{{\"time\": {:.6}, \"blendshapes\": {{", frame.time_s);
        for (i, (name, w)) in ARKIT_BLENDSHAPES.iter().zip(frame.weights).enumerate() {
            let sep = if i == 0 { "" } else { ", " };
            let _ = write!(l, "{sep}\"{name}\": {:.6}", finite(w));
        }
        let [y, p, r] = frame.head.map(finite);
        let [ly, lp, ry, rp] = frame.eyes.map(finite);
        let _ = write!(
            l,
            "}}, \"head\": {{\"yaw\": {y:.6}, \"pitch\": {p:.6}, \"roll\": {r:.6}}}, \
             \"eyes\": {{\"leftYaw\": {ly:.6}, \"leftPitch\": {lp:.6}, \"rightYaw\": {ry:.6}, \"rightPitch\": {rp:.6}}}}}"
        );
        self.frames += 1;
        self.out.write_all(l.as_bytes())
    }

    /// Closes the document and flushes.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.write_all(b"\n]}\n")?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_the_corpus_takes_header() {
        // The first line of corpus/tracking/livelinkface/alex_rom_3_rows1631-1780.csv.
        let take = "Timecode,BlendShapeCount,EyeBlinkLeft,EyeLookDownLeft,EyeLookInLeft,EyeLookOutLeft,EyeLookUpLeft,EyeSquintLeft,EyeWideLeft,EyeBlinkRight,EyeLookDownRight,EyeLookInRight,EyeLookOutRight,EyeLookUpRight,EyeSquintRight,EyeWideRight,JawForward,JawRight,JawLeft,JawOpen,MouthClose,MouthFunnel,MouthPucker,MouthRight,MouthLeft,MouthSmileLeft,MouthSmileRight,MouthFrownLeft,MouthFrownRight,MouthDimpleLeft,MouthDimpleRight,MouthStretchLeft,MouthStretchRight,MouthRollLower,MouthRollUpper,MouthShrugLower,MouthShrugUpper,MouthPressLeft,MouthPressRight,MouthLowerDownLeft,MouthLowerDownRight,MouthUpperUpLeft,MouthUpperUpRight,BrowDownLeft,BrowDownRight,BrowInnerUp,BrowOuterUpLeft,BrowOuterUpRight,CheekPuff,CheekSquintLeft,CheekSquintRight,NoseSneerLeft,NoseSneerRight,TongueOut,HeadYaw,HeadPitch,HeadRoll,LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,RightEyePitch,RightEyeRoll";
        assert_eq!(csv_header(), take);
    }

    #[test]
    fn timecodes_count_60_fps_frames_and_carry() {
        assert_eq!(timecode(0.0), "00:00:00:00.000");
        assert_eq!(timecode(1.0 / 30.0), "00:00:00:02.000");
        assert_eq!(timecode(0.999_999_99), "00:00:01:00.000");
        assert_eq!(timecode(3600.0 * 25.0), "01:00:00:00.000");
        assert_eq!(timecode(-1.0), "00:00:00:00.000");
        let t = 13.0 * 3600.0 + 13.0 * 60.0 + 58.0 + 55.211 / 60.0;
        assert_eq!(timecode(t), "13:13:58:55.211");
    }

    #[test]
    fn a_csv_line_has_61_values_in_the_apps_column_order() {
        let mut frame = ArkitFrame::neutral(0.0);
        frame.weights[15] = 0.25; // jawLeft
        frame.head = [0.5, 0.0, 0.0];
        frame.eyes = [0.125, 0.375, 0.5, f32::NAN];
        let mut out = Vec::new();
        let mut w = LiveLinkCsvWriter::new(&mut out, 0.0).unwrap();
        w.write_frame(&frame).unwrap();
        w.finish().unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 63);
        assert_eq!(row.len(), 63);
        let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!(col("JawLeft"), "0.2500000000");
        assert_eq!(col("JawRight"), "0.0000000000");
        assert_eq!(col("HeadYaw"), "0.5000000000");
        assert_eq!(col("LeftEyePitch"), "0.3750000000");
        assert_eq!(col("LeftEyeRoll"), "0.0000000000");
        assert_eq!(col("RightEyePitch"), "0.0000000000", "NaN is written as 0");
    }

    #[test]
    fn json_is_one_document_with_every_name() {
        let mut out = Vec::new();
        let mut w = ArkitJsonWriter::new(&mut out, 30.0).unwrap();
        for k in 0..3 {
            let mut f = ArkitFrame::neutral(f64::from(k) / 30.0);
            f.weights[17] = 0.5;
            w.write_frame(&f).unwrap();
        }
        w.finish().unwrap();
        let text = String::from_utf8(out).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let frames = v["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[2]["blendshapes"]["jawOpen"], 0.5);
        assert_eq!(frames[0]["blendshapes"].as_object().unwrap().len(), 52);
        assert_eq!(frames[1]["head"]["roll"], 0.0);
        let empty = ArkitJsonWriter::new(Vec::new(), 60.0)
            .unwrap()
            .finish()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&empty).unwrap();
        assert_eq!(v["frames"].as_array().unwrap().len(), 0);
    }
}
