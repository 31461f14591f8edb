//! Azure Speech viseme events.

use super::{Located, ReadError, array_object_positions, json_error};
use crate::track::TimedPhoneme;

/// One `VisemeReceived` event as Azure's Speech SDK gives it: `audioOffset`
/// in ticks of 100 ns and `visemeId` (0-21). The C# names (`AudioOffset`,
/// `VisemeId`) are accepted too; other fields (`animation`, the blend-shape
/// frames) are ignored.
#[derive(Clone, Debug, PartialEq, Eq, serde::Deserialize)]
pub struct AzureViseme {
    /// Offset in the synthesised audio, in ticks of 100 ns.
    #[serde(rename = "audioOffset", alias = "AudioOffset")]
    pub audio_offset: u64,
    /// Azure's viseme ID, 0-21.
    #[serde(rename = "visemeId", alias = "VisemeId")]
    pub viseme_id: u32,
}

/// Reads a JSON list of Azure viseme events (`[{"audioOffset": 500000,
/// "visemeId": 21}, ...]`, or an object whose `visemes` is that list), as
/// an application that collects `VisemeReceived` events writes them. Each
/// viseme lasts until the next event's offset; the last has no length (the
/// track's closing silence follows). The phoneme names are the IDs
/// ([`crate::Alphabet::Azure`]). Offsets must not decrease; IDs are 0-21.
pub fn read_azure_visemes(json: &str, file: &str) -> Result<Vec<Located<TimedPhoneme>>, ReadError> {
    #[derive(serde::Deserialize)]
    struct Object {
        visemes: Vec<AzureViseme>,
    }
    let object = json.trim_start().starts_with('{');
    let events: Vec<AzureViseme> = if object {
        serde_json::from_str::<Object>(json).map(|o| o.visemes)
    } else {
        serde_json::from_str::<Vec<AzureViseme>>(json)
    }
    .map_err(|e| json_error(file, &e))?;
    let positions = array_object_positions(json, object.then_some("visemes"));
    let mut out: Vec<Located<TimedPhoneme>> = Vec::with_capacity(events.len());
    for (i, v) in events.iter().enumerate() {
        let (line, column) = positions.get(i).copied().unwrap_or((1, 1));
        if v.viseme_id > 21 {
            return Err(ReadError::expected(
                file,
                line,
                column,
                "a visemeId of 0-21",
                v.viseme_id.to_string(),
            ));
        }
        let t = (v.audio_offset / 10) as i64;
        if let Some(prev) = out.last_mut() {
            if v.audio_offset < events[i - 1].audio_offset {
                return Err(ReadError::expected(
                    file,
                    line,
                    column,
                    "an audioOffset not before the previous event's",
                    v.audio_offset.to_string(),
                ));
            }
            prev.value.end_us = t;
        }
        out.push(Located {
            value: TimedPhoneme::new(t, t, v.viseme_id.to_string()),
            line,
            column,
        });
    }
    Ok(out)
}
