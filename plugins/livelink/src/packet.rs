//! The Live Link Face UDP packet: one datagram per ARKit frame.
//!
//! The layout (version 6, all multi-byte numbers big-endian), as Epic's
//! Live Link Face app sends it and as the MIT-licensed PyLiveLinkFace
//! (JimWest/PyLiveLinkFace, `pylivelinkface.py`, `encode`/`decode`) writes
//! and reads it:
//!
//! | field | bytes |
//! |---|---|
//! | version | `u8`, 6 |
//! | device id | `i32` length, then that many bytes of UTF-8 |
//! | subject name | `i32` length, then that many bytes of UTF-8 |
//! | frame number | `i32` |
//! | sub-frame | `f32`, the fraction of a frame, in [0, 1) |
//! | frame rate | `i32` numerator, `i32` denominator (frames a second = num / den) |
//! | blendshape count | `u8`, 61 |
//! | values | `count` × `f32`: the 52 ARKit blendshapes in [`NAMES`] order, then head yaw, pitch, roll and each eye's yaw, pitch, roll (radians) |
//!
//! PyLiveLinkFace writes the version as a little-endian `u32` followed by
//! the device id with a leading `$` and no length: the bytes are the same
//! (`06 00 00 00 24` is version 6 and a length of 36, `$` being 0x24, then
//! the 36 characters of a UUID).

use std::fmt;

use fap_tracking::arkit::ARKIT_BLENDSHAPES;

/// The packet version this reader knows (Unreal's `BLEND_SHAPE_PACKET_VER`).
pub const VERSION: u8 = 6;

/// Values in a full packet: 52 blendshapes and 9 angles.
pub const VALUE_COUNT: usize = 61;

/// The ARKit blendshapes among the values.
pub const BLENDSHAPE_COUNT: usize = 52;

/// The longest device id or subject name read, in bytes. The app sends a
/// UUID (36) and a device name; more is not a Live Link packet.
pub const MAX_NAME_BYTES: usize = 256;

/// The largest packet: version, two names at their longest, the frame time
/// and 61 values.
pub const MAX_PACKET_BYTES: usize = 1 + 2 * (4 + MAX_NAME_BYTES) + 16 + 1 + 4 * VALUE_COUNT;

/// The head and eye angles after the blendshapes, as the app's CSV takes
/// name them.
pub const ANGLE_NAMES: [&str; VALUE_COUNT - BLENDSHAPE_COUNT] = [
    "HeadYaw",
    "HeadPitch",
    "HeadRoll",
    "LeftEyeYaw",
    "LeftEyePitch",
    "LeftEyeRoll",
    "RightEyeYaw",
    "RightEyePitch",
    "RightEyeRoll",
];

/// The values in wire order: ARKit's 52 blendshapes in ARKit's own order
/// (`fap_tracking::arkit::ARKIT_BLENDSHAPES`, which is the order of
/// Unreal's `EARFaceBlendShape` and of PyLiveLinkFace's `FaceBlendShape`
/// enum), then [`ANGLE_NAMES`]. It is not the column order of the app's CSV
/// takes, which swap JawLeft/JawRight and MouthLeft/MouthRight: read values
/// by name ([`index_of`]), never by position.
pub const NAMES: [&str; VALUE_COUNT] = {
    let mut names = [""; VALUE_COUNT];
    let mut i = 0;
    while i < VALUE_COUNT {
        names[i] = if i < BLENDSHAPE_COUNT {
            ARKIT_BLENDSHAPES[i]
        } else {
            ANGLE_NAMES[i - BLENDSHAPE_COUNT]
        };
        i += 1;
    }
    names
};

/// The index in [`NAMES`] of `name` (ARKit's camelCase or the app's
/// PascalCase: case is ignored).
pub fn index_of(name: &str) -> Option<usize> {
    NAMES.iter().position(|n| n.eq_ignore_ascii_case(name))
}

/// When a frame was captured: Unreal's `FQualifiedFrameTime`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTime {
    /// The frame number at `rate`.
    pub frame: i32,
    /// The fraction of a frame, in [0, 1).
    pub sub_frame: f32,
    /// Frames a second: numerator (positive).
    pub rate_num: i32,
    /// Frames a second: denominator (positive).
    pub rate_den: i32,
}

impl FrameTime {
    /// The time in seconds: `(frame + sub_frame) * den / num`.
    pub fn seconds(&self) -> f64 {
        (f64::from(self.frame) + f64::from(self.sub_frame)) * f64::from(self.rate_den)
            / f64::from(self.rate_num)
    }

    /// One frame at this rate, in seconds.
    pub fn period_s(&self) -> f64 {
        f64::from(self.rate_den) / f64::from(self.rate_num)
    }
}

/// One decoded packet.
#[derive(Clone, Debug, PartialEq)]
pub struct Packet {
    /// Always [`VERSION`] once parsed.
    pub version: u8,
    /// The sending device (the app sends a UUID).
    pub device_id: String,
    /// The Live Link subject name (the app's setting, e.g. the phone's name).
    pub subject: String,
    /// When the frame was captured.
    pub time: FrameTime,
    /// How many values the packet carried (61; fewer leave the rest 0).
    pub count: u8,
    /// The values in [`NAMES`] order: blendshapes in [0, 1], angles in radians.
    pub values: [f32; VALUE_COUNT],
}

impl Packet {
    /// A full packet (61 values) of `device_id`/`subject` at `time`.
    pub fn new(
        device_id: &str,
        subject: &str,
        time: FrameTime,
        values: [f32; VALUE_COUNT],
    ) -> Self {
        Packet {
            version: VERSION,
            device_id: device_id.to_owned(),
            subject: subject.to_owned(),
            time,
            count: VALUE_COUNT as u8,
            values,
        }
    }

    /// The value called `name` ([`index_of`]).
    pub fn value(&self, name: &str) -> Option<f32> {
        index_of(name).map(|i| self.values[i])
    }
}

/// Which part of a packet a [`PacketError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The version byte.
    Version,
    /// The device id (its length or bytes).
    DeviceId,
    /// The subject name (its length or bytes).
    Subject,
    /// The frame time and rate.
    FrameTime,
    /// The blendshape count.
    Count,
    /// The values.
    Values,
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Field::Version => "version",
            Field::DeviceId => "device id",
            Field::Subject => "subject name",
            Field::FrameTime => "frame time",
            Field::Count => "blendshape count",
            Field::Values => "values",
        })
    }
}

/// Why a datagram is not a Live Link Face packet. Offsets are bytes from
/// the datagram's start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PacketError {
    /// The datagram ends inside a field.
    #[error("packet of {len} bytes ends inside the {field} (byte {offset} needs {needed} more)")]
    Truncated {
        /// The field being read.
        field: Field,
        /// Where it starts.
        offset: usize,
        /// The bytes it needs from there.
        needed: usize,
        /// The datagram's length.
        len: usize,
    },
    /// Larger than any Live Link packet ([`MAX_PACKET_BYTES`]).
    #[error(
        "packet of {len} bytes or more is larger than a Live Link packet ({MAX_PACKET_BYTES} at most)"
    )]
    TooLong {
        /// The datagram's length (at least).
        len: usize,
    },
    /// Another packet version.
    #[error("packet version {found} at byte 0; expected {VERSION}")]
    Version {
        /// The version byte.
        found: u8,
    },
    /// A name's length is negative or beyond [`MAX_NAME_BYTES`].
    #[error("{field} length {length} at byte {offset}; expected 0..={MAX_NAME_BYTES}")]
    NameLength {
        /// Which name.
        field: Field,
        /// Where the length is.
        offset: usize,
        /// The length read.
        length: i32,
    },
    /// A name is not UTF-8.
    #[error("{field} at byte {offset} is not UTF-8")]
    NotUtf8 {
        /// Which name.
        field: Field,
        /// Where its bytes start.
        offset: usize,
    },
    /// The frame rate is not positive, or the sub-frame not in [0, 1).
    #[error("frame time at byte {offset}: {what}")]
    BadFrameTime {
        /// Where the frame time starts.
        offset: usize,
        /// What is wrong.
        what: String,
    },
    /// More values than the 61 the format has.
    #[error("blendshape count {count} at byte {offset}; expected at most {VALUE_COUNT}")]
    Count {
        /// Where the count is.
        offset: usize,
        /// The count read.
        count: u8,
    },
    /// A value is NaN or infinite.
    #[error("value {name} (index {index}) at byte {offset} is {value}; expected a finite number")]
    NotFinite {
        /// Its index in [`NAMES`].
        index: usize,
        /// Its name.
        name: &'static str,
        /// Where it is.
        offset: usize,
        /// What it is.
        value: f32,
    },
    /// Bytes after the last value.
    #[error("{extra} bytes after the last value at byte {offset}")]
    TrailingBytes {
        /// Where the last value ends.
        offset: usize,
        /// How many bytes follow.
        extra: usize,
    },
}

/// A cursor over a datagram that reports where it ran out.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, field: Field) -> Result<&'a [u8], PacketError> {
        let left = self.bytes.len() - self.at;
        if left < n {
            return Err(PacketError::Truncated {
                field,
                offset: self.at,
                needed: n - left,
                len: self.bytes.len(),
            });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    fn u8(&mut self, field: Field) -> Result<u8, PacketError> {
        Ok(self.take(1, field)?[0])
    }

    fn i32(&mut self, field: Field) -> Result<i32, PacketError> {
        let b = self.take(4, field)?;
        Ok(i32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn f32(&mut self, field: Field) -> Result<f32, PacketError> {
        let b = self.take(4, field)?;
        Ok(f32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn name(&mut self, field: Field) -> Result<&'a str, PacketError> {
        let offset = self.at;
        let length = self.i32(field)?;
        let n = usize::try_from(length)
            .ok()
            .filter(|&n| n <= MAX_NAME_BYTES)
            .ok_or(PacketError::NameLength {
                field,
                offset,
                length,
            })?;
        let start = self.at;
        let bytes = self.take(n, field)?;
        std::str::from_utf8(bytes).map_err(|_| PacketError::NotUtf8 {
            field,
            offset: start,
        })
    }
}

/// Decodes one datagram. Never panics; every malformed datagram is a
/// [`PacketError`] saying which field and where.
pub fn parse(bytes: &[u8]) -> Result<Packet, PacketError> {
    let mut packet = Packet {
        version: 0,
        device_id: String::new(),
        subject: String::new(),
        time: FrameTime {
            frame: 0,
            sub_frame: 0.0,
            rate_num: 1,
            rate_den: 1,
        },
        count: 0,
        values: [0.0; VALUE_COUNT],
    };
    parse_into(bytes, &mut packet)?;
    Ok(packet)
}

/// As [`parse`], into `packet` (whose name buffers are reused, so a receiver
/// allocates nothing per packet once they have grown). On an error `packet`
/// holds whatever was read before it.
pub fn parse_into(bytes: &[u8], packet: &mut Packet) -> Result<(), PacketError> {
    if bytes.len() > MAX_PACKET_BYTES {
        return Err(PacketError::TooLong { len: bytes.len() });
    }
    let mut r = Reader { bytes, at: 0 };
    let version = r.u8(Field::Version)?;
    if version != VERSION {
        return Err(PacketError::Version { found: version });
    }
    packet.version = version;
    let device = r.name(Field::DeviceId)?;
    packet.device_id.clear();
    packet.device_id.push_str(device);
    let subject = r.name(Field::Subject)?;
    packet.subject.clear();
    packet.subject.push_str(subject);
    let time_at = r.at;
    let time = FrameTime {
        frame: r.i32(Field::FrameTime)?,
        sub_frame: r.f32(Field::FrameTime)?,
        rate_num: r.i32(Field::FrameTime)?,
        rate_den: r.i32(Field::FrameTime)?,
    };
    let bad_time = |what: String| PacketError::BadFrameTime {
        offset: time_at,
        what,
    };
    if time.rate_num <= 0 || time.rate_den <= 0 {
        return Err(bad_time(format!(
            "frame rate {}/{}; expected a positive numerator and denominator",
            time.rate_num, time.rate_den
        )));
    }
    if !(0.0..1.0).contains(&time.sub_frame) {
        return Err(bad_time(format!(
            "sub-frame {}; expected a fraction in [0, 1)",
            time.sub_frame
        )));
    }
    packet.time = time;
    let count_at = r.at;
    let count = r.u8(Field::Count)?;
    if usize::from(count) > VALUE_COUNT {
        return Err(PacketError::Count {
            offset: count_at,
            count,
        });
    }
    packet.count = count;
    packet.values = [0.0; VALUE_COUNT];
    for (index, slot) in packet.values.iter_mut().take(count.into()).enumerate() {
        let offset = r.at;
        let value = r.f32(Field::Values)?;
        if !value.is_finite() {
            return Err(PacketError::NotFinite {
                index,
                name: NAMES[index],
                offset,
                value,
            });
        }
        *slot = value;
    }
    if r.at != bytes.len() {
        return Err(PacketError::TrailingBytes {
            offset: r.at,
            extra: bytes.len() - r.at,
        });
    }
    Ok(())
}

/// Why a packet cannot be encoded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// A name longer than [`MAX_NAME_BYTES`].
    #[error("{field} of {len} bytes is longer than {MAX_NAME_BYTES}")]
    NameTooLong {
        /// Which name.
        field: Field,
        /// Its length in bytes.
        len: usize,
    },
    /// More than 61 values.
    #[error("blendshape count {0} is more than {VALUE_COUNT}")]
    Count(u8),
}

/// Appends the datagram of `packet` to `out` (the layout of the module
/// documentation; `count` values are written, with the version given).
pub fn encode(packet: &Packet, out: &mut Vec<u8>) -> Result<(), EncodeError> {
    for (field, name) in [
        (Field::DeviceId, &packet.device_id),
        (Field::Subject, &packet.subject),
    ] {
        if name.len() > MAX_NAME_BYTES {
            return Err(EncodeError::NameTooLong {
                field,
                len: name.len(),
            });
        }
    }
    if usize::from(packet.count) > VALUE_COUNT {
        return Err(EncodeError::Count(packet.count));
    }
    out.push(packet.version);
    for name in [&packet.device_id, &packet.subject] {
        // At most MAX_NAME_BYTES: fits an i32.
        out.extend_from_slice(&(name.len() as i32).to_be_bytes());
        out.extend_from_slice(name.as_bytes());
    }
    out.extend_from_slice(&packet.time.frame.to_be_bytes());
    out.extend_from_slice(&packet.time.sub_frame.to_be_bytes());
    out.extend_from_slice(&packet.time.rate_num.to_be_bytes());
    out.extend_from_slice(&packet.time.rate_den.to_be_bytes());
    out.push(packet.count);
    for v in &packet.values[..usize::from(packet.count)] {
        out.extend_from_slice(&v.to_be_bytes());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Packet {
        let mut values = [0.0; VALUE_COUNT];
        for (i, v) in values.iter_mut().enumerate() {
            *v = i as f32 / 100.0;
        }
        Packet::new(
            "$0A1B2C3D-0000-1111-2222-333344445555",
            "iPhone",
            FrameTime {
                frame: 2_880_000,
                sub_frame: 0.25,
                rate_num: 60,
                rate_den: 1,
            },
            values,
        )
    }

    fn bytes_of(p: &Packet) -> Vec<u8> {
        let mut b = Vec::new();
        encode(p, &mut b).unwrap();
        b
    }

    #[test]
    fn a_packet_round_trips_and_has_the_documented_length() {
        let p = sample();
        let b = bytes_of(&p);
        assert_eq!(b.len(), 1 + 4 + 37 + 4 + 6 + 16 + 1 + 61 * 4);
        assert_eq!(parse(&b).unwrap(), p);
        assert_eq!(p.value("jawOpen"), Some(0.17));
        assert_eq!(p.value("RightEyeRoll"), Some(0.60));
    }

    /// PyLiveLinkFace's encode: `struct.pack('<I', 6)`, the id with its `$`
    /// and no length, `'!i'` name length, name, `'!II'` frames and sub-frame
    /// bits, `'!II'` rate, `'!B61f'` count and values.
    #[test]
    fn pylivelinkface_bytes_read_as_version_6_with_a_36_byte_device_id() {
        let uuid = "$6ba7b810-9dad-11d1-80b4-00c04fd430c8";
        let mut b = Vec::new();
        b.extend_from_slice(&6u32.to_le_bytes());
        b.extend_from_slice(uuid.as_bytes());
        b.extend_from_slice(&19i32.to_be_bytes());
        b.extend_from_slice(b"Python_LiveLinkFace");
        b.extend_from_slice(&1234u32.to_be_bytes());
        b.extend_from_slice(&1_056_060_032u32.to_be_bytes());
        b.extend_from_slice(&60u32.to_be_bytes());
        b.extend_from_slice(&1u32.to_be_bytes());
        b.push(61);
        for i in 0..61 {
            b.extend_from_slice(&(if i == 17 { 0.5f32 } else { 0.0 }).to_be_bytes());
        }
        let p = parse(&b).unwrap();
        assert_eq!(p.device_id, &uuid[1..]);
        assert_eq!(p.subject, "Python_LiveLinkFace");
        assert_eq!(p.time.frame, 1234);
        assert!(
            (p.time.sub_frame - 0.4731).abs() < 1e-3,
            "{}",
            p.time.sub_frame
        );
        assert_eq!(p.value("JawOpen"), Some(0.5));
    }

    #[test]
    fn every_truncation_is_a_typed_error_naming_its_field() {
        let b = bytes_of(&sample());
        for len in 0..b.len() {
            match parse(&b[..len]) {
                Err(PacketError::Truncated {
                    field,
                    offset,
                    len: l,
                    ..
                }) => {
                    assert_eq!(l, len);
                    assert!(offset <= len);
                    let expected = match len {
                        0 => Field::Version,
                        1..=41 => Field::DeviceId,
                        42..=51 => Field::Subject,
                        52..=67 => Field::FrameTime,
                        68 => Field::Count,
                        _ => Field::Values,
                    };
                    assert_eq!(field, expected, "cut at {len}");
                }
                other => panic!("cut at {len}: {other:?}"),
            }
        }
    }

    #[test]
    fn malformed_fields_are_refused_with_their_offset() {
        let good = bytes_of(&sample());
        let edit = |at: usize, with: &[u8]| {
            let mut b = good.clone();
            b[at..at + with.len()].copy_from_slice(with);
            parse(&b).unwrap_err()
        };
        assert_eq!(edit(0, &[5]), PacketError::Version { found: 5 });
        assert_eq!(
            edit(1, &(-1i32).to_be_bytes()),
            PacketError::NameLength {
                field: Field::DeviceId,
                offset: 1,
                length: -1
            }
        );
        assert!(matches!(
            edit(1, &10_000i32.to_be_bytes()),
            PacketError::NameLength { length: 10_000, .. }
        ));
        assert_eq!(
            edit(46, &[0xff]),
            PacketError::NotUtf8 {
                field: Field::Subject,
                offset: 46
            }
        );
        assert!(matches!(
            edit(60, &0i32.to_be_bytes()),
            PacketError::BadFrameTime { offset: 52, .. }
        ));
        assert!(matches!(
            edit(56, &1.5f32.to_be_bytes()),
            PacketError::BadFrameTime { .. }
        ));
        assert!(matches!(
            edit(56, &f32::NAN.to_be_bytes()),
            PacketError::BadFrameTime { .. }
        ));
        assert_eq!(
            edit(68, &[62]),
            PacketError::Count {
                offset: 68,
                count: 62
            }
        );
        assert_eq!(
            edit(69 + 4 * 17, &f32::INFINITY.to_be_bytes()),
            PacketError::NotFinite {
                index: 17,
                name: "jawOpen",
                offset: 137,
                value: f32::INFINITY
            }
        );
        let mut long = good.clone();
        long.extend_from_slice(&[0, 0]);
        assert_eq!(
            parse(&long).unwrap_err(),
            PacketError::TrailingBytes {
                offset: good.len(),
                extra: 2
            }
        );
        let huge = vec![6u8; MAX_PACKET_BYTES + 1];
        assert!(matches!(parse(&huge), Err(PacketError::TooLong { .. })));
    }

    #[test]
    fn fewer_values_leave_the_rest_zero() {
        let mut p = sample();
        p.count = 52;
        let b = bytes_of(&p);
        let q = parse(&b).unwrap();
        assert_eq!(q.count, 52);
        assert_eq!(q.values[..52], p.values[..52]);
        assert!(q.values[52..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn random_bytes_never_panic() {
        // A small LCG: the same bytes every run.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let good = bytes_of(&sample());
        for _ in 0..20_000 {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let mut b = good.clone();
            let n = (x >> 33) as usize % 4 + 1;
            for k in 0..n {
                let y = x.rotate_left(13 * k as u32 + 7);
                let at = (y as usize) % b.len();
                b[at] = (y >> 40) as u8;
            }
            let cut = (x >> 20) as usize % (b.len() + 1);
            let _ = parse(&b[..cut]);
            let _ = parse(&b);
        }
    }

    #[test]
    fn names_are_found_in_either_case() {
        // PyLiveLinkFace's FaceBlendShape numbers.
        for (name, index) in [
            ("EyeBlinkLeft", 0),
            ("jawLeft", 15),
            ("JawRight", 16),
            ("JawOpen", 17),
            ("MouthLeft", 21),
            ("MouthRight", 22),
            ("BrowInnerUp", 43),
            ("tongueOut", 51),
            ("HeadYaw", 52),
            ("LeftEyeYaw", 55),
            ("RightEyeRoll", 60),
        ] {
            assert_eq!(index_of(name), Some(index), "{name}");
        }
        assert_eq!(index_of("nope"), None);
    }
}
