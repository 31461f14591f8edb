//! MP4 through the real ffmpeg, checked with the real ffprobe.

use std::path::{Path, PathBuf};

use facekit_io::video::{Mp4Writer, PcmAudio, VideoAudio, VideoError, VideoSpec};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("facekit-io-video-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every file in `dir`.
fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// (codec_type, codec_name, nb_frames, duration) of each stream.
fn probe(path: &Path) -> Vec<(String, String, Option<u64>, f64)> {
    let out = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            "stream=codec_type,codec_name,nb_frames,duration",
        ])
        .args(["-of", "csv=p=0:nk=0"])
        .arg(path)
        .output()
        .expect("ffprobe runs (apt-get install ffmpeg)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|line| {
            let mut kind = String::new();
            let mut codec = String::new();
            let mut frames = None;
            let mut duration = 0.0;
            for field in line.split(',') {
                match field.split_once('=') {
                    Some(("codec_type", v)) => kind = v.into(),
                    Some(("codec_name", v)) => codec = v.into(),
                    Some(("nb_frames", v)) => frames = v.parse().ok(),
                    Some(("duration", v)) => duration = v.parse().unwrap_or(0.0),
                    _ => {}
                }
            }
            (kind, codec, frames, duration)
        })
        .collect()
}

/// A frame whose colour changes with `i`.
fn frame(w: u32, h: u32, i: u64) -> Vec<u8> {
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    for (k, px) in rgb.chunks_mut(3).enumerate() {
        px[0] = (i * 5) as u8;
        px[1] = (k % 251) as u8;
        px[2] = 200;
    }
    rgb
}

#[test]
fn frames_and_sound_make_an_h264_aac_mp4_of_the_sound_s_length() {
    let dir = scratch("av");
    let out = dir.join("talk.mp4");
    let spec = VideoSpec {
        width: 96,
        height: 64,
        fps_num: 25,
        fps_den: 1,
    };
    // 2.0 s of a 220 Hz tone, and the 50 frames that cover it.
    let samples: Vec<i16> = (0..44_100)
        .map(|i| ((i as f32 * 220.0 * std::f32::consts::TAU / 22_050.0).sin() * 8000.0) as i16)
        .collect();
    let audio = PcmAudio {
        sample_rate: 22_050,
        channels: 1,
        samples: &samples,
    };
    let mut video = Mp4Writer::start(&out, &spec, Some(VideoAudio::Pcm(audio))).unwrap();
    for i in 0..50 {
        video.push_rgb(&frame(96, 64, i)).unwrap();
    }
    // Nothing is at the output until the video is finished.
    assert!(!out.exists());
    let summary = video.finish().unwrap();
    assert_eq!(summary.frames, 50);
    assert_eq!(files(&dir), ["talk.mp4"], "no temporary file is left");
    let streams = probe(&out);
    let video = streams
        .iter()
        .find(|s| s.0 == "video")
        .expect("a video stream");
    let sound = streams
        .iter()
        .find(|s| s.0 == "audio")
        .expect("an audio stream");
    assert_eq!(video.1, "h264");
    assert_eq!(sound.1, "aac");
    assert_eq!(video.2, Some(50));
    assert!((video.3 - 2.0).abs() <= 0.04, "video lasts {} s", video.3);
    // AAC adds its priming: the sound lasts 2 s within one frame.
    assert!((sound.3 - 2.0).abs() <= 0.04, "sound lasts {} s", sound.3);
}

#[test]
fn a_silent_video_has_only_a_video_stream_and_odd_sizes_are_padded() {
    let dir = scratch("silent");
    let out = dir.join("silent.mp4");
    let spec = VideoSpec {
        width: 33,
        height: 17,
        fps_num: 30_000,
        fps_den: 1001,
    };
    let mut video = Mp4Writer::start(&out, &spec, None).unwrap();
    for i in 0..12 {
        video.push_rgb(&frame(33, 17, i)).unwrap();
    }
    video.finish().unwrap();
    let streams = probe(&out);
    assert_eq!(streams.len(), 1, "{streams:?}");
    assert_eq!((streams[0].0.as_str(), streams[0].2), ("video", Some(12)));
}

#[test]
fn a_missing_ffmpeg_is_named_and_leaves_nothing() {
    let dir = scratch("missing");
    let out = dir.join("x.mp4");
    let spec = VideoSpec {
        width: 16,
        height: 16,
        fps_num: 25,
        fps_den: 1,
    };
    let samples = [0i16; 100];
    let audio = PcmAudio {
        sample_rate: 22_050,
        channels: 1,
        samples: &samples,
    };
    let Err(e) = Mp4Writer::start_with(
        Path::new("/nonexistent/ffmpeg"),
        &out,
        &spec,
        Some(VideoAudio::Pcm(audio)),
    ) else {
        panic!("started a program that does not exist");
    };
    assert!(matches!(e, VideoError::MissingProgram { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent/ffmpeg"), "{e}");
    assert!(files(&dir).is_empty(), "{:?}", files(&dir));
}

#[test]
fn an_abandoned_or_failed_video_leaves_the_old_file_as_it_was() {
    let dir = scratch("abandon");
    let out = dir.join("old.mp4");
    std::fs::write(&out, b"the old file").unwrap();
    let spec = VideoSpec {
        width: 16,
        height: 16,
        fps_num: 25,
        fps_den: 1,
    };
    let mut video = Mp4Writer::start(&out, &spec, None).unwrap();
    video.push_rgb(&frame(16, 16, 0)).unwrap();
    // A frame of the wrong size is refused, naming the sizes.
    let e = video.push_rgb(&[0; 10]).unwrap_err();
    assert!(e.to_string().contains("768"), "{e}");
    drop(video);
    assert_eq!(std::fs::read(&out).unwrap(), b"the old file");
    assert_eq!(files(&dir), ["old.mp4"]);
    // No frames at all: an error, and nothing replaced.
    let video = Mp4Writer::start(&out, &spec, None).unwrap();
    assert!(video.finish().is_err());
    assert_eq!(std::fs::read(&out).unwrap(), b"the old file");
    assert_eq!(files(&dir), ["old.mp4"]);
}

#[test]
fn a_sound_file_is_muxed_as_it_is() {
    let dir = scratch("file");
    let wav = dir.join("in.wav");
    let samples = vec![1000i16; 11_025];
    std::fs::write(&wav, facekit_io::video::wav_bytes(22_050, 1, &samples)).unwrap();
    let out = dir.join("file.mp4");
    let spec = VideoSpec {
        width: 16,
        height: 16,
        fps_num: 25,
        fps_den: 1,
    };
    let mut video = Mp4Writer::start(&out, &spec, Some(VideoAudio::File(&wav))).unwrap();
    for i in 0..13 {
        video.push_rgb(&frame(16, 16, i)).unwrap();
    }
    video.finish().unwrap();
    let streams = probe(&out);
    assert!(
        streams.iter().any(|s| s.0 == "audio" && s.1 == "aac"),
        "{streams:?}"
    );
    assert_eq!(files(&dir), ["file.mp4", "in.wav"]);
}
