//! The naming convention: which target a file shows, and at which value.
//!
//! A target file's name, without its folders and extension (`.obj`, `.wrl`,
//! `.wrl.gz`, `.x3dv`, `.wrz`), is `NAME` or `NAME@VALUE`:
//!
//! - `NAME` is a low-level FAP's standard name (`open_jaw`, `raise_l_cornerlip`;
//!   any spelling [`fat::fap::by_any_name`] takes: BIFS field names, known
//!   misspellings, ASCII case ignored), a viseme's name with its `viseme_`
//!   prefix (`viseme_aa`, `viseme_PP`, OVR's `viseme_I`; see
//!   [`fat::viseme::by_name`]) or an expression's name (`joy`, `sadness`,
//!   `anger`, `fear`, `disgust`, `surprise`);
//! - `VALUE` is the FAP value the file shows, in FAPU counts for a low-level
//!   FAP (`open_jaw@512`, `stretch_l_cornerlip@-200`), the weight (viseme) or
//!   intensity (expression) in `0..=63` otherwise. Without it, the value is
//!   [`default_value`]: 1024 for the length units (IRISD, ES, ENS, MNS, MW:
//!   one whole FAPU distance), 20000 AU (0.2 rad, 11.5°) for angles, and 63
//!   (full weight) for a viseme or expression.
//!
//! A value is never 0 (the neutral face), and a unidirectional FAP (such as
//! `open_jaw`) takes only positive values.

use fat::fap::{self, FapuKind};
use fat::{FatTarget, expression, viseme};

use crate::error::ComposeError;

/// What a target file shows: a target at a value of its variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetSpec {
    /// The FAP, viseme or expression.
    pub target: FatTarget,
    /// The FAP value (FAPU counts) or viseme weight / expression intensity.
    pub value: f32,
}

/// The largest viseme weight and expression intensity (FAP 1 and 2 code them
/// in six bits).
pub const MAX_WEIGHT: f32 = 63.0;

/// The value a target file shows when its name says none (see the module docs).
pub fn default_value(target: FatTarget) -> f32 {
    match target {
        FatTarget::LowLevel(n) => match fap::info(n).and_then(|f| f.unit) {
            Some(FapuKind::AU) => 20000.0,
            _ => 1024.0,
        },
        FatTarget::Viseme(_) | FatTarget::Expression(_) => MAX_WEIGHT,
    }
}

/// The name a target goes by in file names and messages: the FAP's standard
/// name, `viseme_<name>`, or the expression's name.
pub fn target_name(target: FatTarget) -> String {
    match target {
        FatTarget::LowLevel(n) => fap::info(n).map_or(format!("FAP {n}"), |f| f.name.to_string()),
        FatTarget::Viseme(v) => {
            viseme::info(v.into()).map_or(format!("viseme {v}"), |i| i.name.to_string())
        }
        FatTarget::Expression(e) => {
            expression::info(e.into()).map_or(format!("expression {e}"), |i| i.name.to_string())
        }
    }
}

/// Every name a target can be given by, for "did you mean".
fn all_names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = fap::FAPS[2..].iter().map(|f| f.name).collect();
    names.extend(viseme::VISEMES[1..].iter().map(|v| v.name));
    names.extend(expression::EXPRESSIONS[1..].iter().map(|e| e.name));
    names
}

/// Edit distance (insertions, deletions, substitutions), ASCII case ignored.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<u8> = a.bytes().map(|c| c.to_ascii_lowercase()).collect();
    let b: Vec<u8> = b.bytes().map(|c| c.to_ascii_lowercase()).collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, &ca) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Up to three target names nearest to `name` (edit distance at most a
/// third of its length, and at least 2 allowed).
pub fn suggestions(name: &str) -> Vec<&'static str> {
    let limit = (name.len() / 3).max(2);
    let mut scored: Vec<(usize, &'static str)> = all_names()
        .into_iter()
        .map(|n| (distance(name, n), n))
        .filter(|&(d, _)| d <= limit)
        .collect();
    scored.sort();
    scored.into_iter().take(3).map(|(_, n)| n).collect()
}

/// The target `name` names (see the module docs); `file` names the file (or
/// manifest) in the error.
pub fn parse_target(name: &str, file: &str) -> Result<FatTarget, ComposeError> {
    let unknown = |hint: String| ComposeError::UnknownTarget {
        file: file.to_string(),
        name: name.to_string(),
        hint,
    };
    let trimmed = name.trim();
    let has_viseme_prefix = trimmed
        .get(..7)
        .is_some_and(|p| p.eq_ignore_ascii_case("viseme_"));
    if has_viseme_prefix {
        return match viseme::by_name(trimmed) {
            Some(v) if v.number > 0 => Ok(FatTarget::Viseme(v.number)),
            Some(_) => Err(unknown(
                "viseme_sil is the neutral face, not a target".into(),
            )),
            None => Err(unknown(did_you_mean(trimmed))),
        };
    }
    if let Some(e) = expression::by_name(trimmed) {
        return if e.number > 0 {
            Ok(FatTarget::Expression(e.number))
        } else {
            Err(unknown(
                "`neutral` is the neutral face, not a target".into(),
            ))
        };
    }
    match fap::by_any_name(trimmed) {
        Some(f) if f.is_high_level() => Err(unknown(format!(
            "FAP {} ({}) is not one target; name a viseme (viseme_aa ...) or an expression (joy ...)",
            f.number, f.name
        ))),
        Some(f) => Ok(FatTarget::LowLevel(f.number)),
        None => Err(unknown(did_you_mean(trimmed))),
    }
}

fn did_you_mean(name: &str) -> String {
    let near = suggestions(name);
    let what = "expected a low-level FAP name (open_jaw ...), viseme_<name> (viseme_aa ...) or an expression (joy ...)";
    if near.is_empty() {
        what.to_string()
    } else {
        format!("did you mean {}? ({what})", near.join(", "))
    }
}

/// Checks that `target` can be shown at `value` (see the module docs).
pub fn check_value(target: FatTarget, value: f32, file: &str) -> Result<(), ComposeError> {
    let bad = |why: &str| ComposeError::BadTargetValue {
        file: file.to_string(),
        target_name: target_name(target),
        value,
        why: why.to_string(),
    };
    if !value.is_finite() {
        return Err(bad("the value is not a finite number"));
    }
    if value == 0.0 {
        return Err(bad(
            "0 is the neutral face; a target shows the FAP at a value other than 0",
        ));
    }
    if value.abs() < fat::validate::MIN_INTERVAL_WIDTH {
        return Err(bad(&format!(
            "too close to 0 for a table interval (at least {} from it)",
            fat::validate::MIN_INTERVAL_WIDTH
        )));
    }
    match target {
        FatTarget::LowLevel(n) => {
            let info = fap::info(n).ok_or_else(|| bad("no such FAP"))?;
            if !info.is_bidirectional() && value < 0.0 {
                return Err(bad(
                    "the FAP is unidirectional: it takes only positive values",
                ));
            }
            let (lo, hi) = info.codable_range();
            if value < lo || value > hi {
                return Err(bad(&format!(
                    "beyond the values the FAP can take ({lo} ..= {hi})"
                )));
            }
        }
        FatTarget::Viseme(_) | FatTarget::Expression(_) => {
            if !(0.0..=MAX_WEIGHT).contains(&value) {
                return Err(bad(
                    "a viseme weight or expression intensity is in 0 ..= 63",
                ));
            }
        }
    }
    Ok(())
}

/// A file's name without its folders and model extension.
pub fn file_stem(file: &str) -> &str {
    let base = file.rsplit(['/', '\\']).next().unwrap_or(file);
    let lower = base.to_ascii_lowercase();
    for ext in [".wrl.gz", ".obj", ".wrl", ".x3dv", ".wrz", ".gz"] {
        if lower.ends_with(ext) {
            return &base[..base.len() - ext.len()];
        }
    }
    base
}

/// Parses `NAME` or `NAME@VALUE` (a file stem or a manifest's target).
pub fn parse_spec(text: &str, file: &str) -> Result<TargetSpec, ComposeError> {
    let (name, value) = match text.split_once('@') {
        Some((n, v)) => (n, Some(v)),
        None => (text, None),
    };
    let target = parse_target(name, file)?;
    let value = match value {
        Some(v) => v
            .trim()
            .parse::<f32>()
            .map_err(|_| ComposeError::BadValue {
                file: file.to_string(),
                text: v.to_string(),
            })?,
        None => default_value(target),
    };
    check_value(target, value, file)?;
    Ok(TargetSpec { target, value })
}

/// What a target file shows, by the naming convention.
///
/// ```
/// use fat::FatTarget;
/// use fat_compose::names::target_from_file_name;
///
/// let s = target_from_file_name("targets/open_jaw@512.obj").unwrap();
/// assert_eq!((s.target, s.value), (FatTarget::LowLevel(3), 512.0));
/// assert_eq!(target_from_file_name("viseme_aa.wrl").unwrap().target, FatTarget::Viseme(10));
/// assert_eq!(target_from_file_name("joy.obj").unwrap().value, 63.0);
/// let err = target_from_file_name("open_jow.obj").unwrap_err();
/// assert!(err.to_string().contains("did you mean open_jaw?"), "{err}");
/// ```
pub fn target_from_file_name(file: &str) -> Result<TargetSpec, ComposeError> {
    parse_spec(file_stem(file), file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_target_name_parses_back_to_its_target() {
        let mut n = 0;
        for f in 3..=68 {
            let t = FatTarget::LowLevel(f);
            assert_eq!(parse_target(&target_name(t), "x").unwrap(), t);
            n += 1;
        }
        for v in 1..=14 {
            let t = FatTarget::Viseme(v);
            assert_eq!(parse_target(&target_name(t), "x").unwrap(), t);
            n += 1;
        }
        for e in 1..=6 {
            let t = FatTarget::Expression(e);
            assert_eq!(parse_target(&target_name(t), "x").unwrap(), t);
            n += 1;
        }
        assert_eq!(n, 86, "the 86 MPEG-4 targets");
        assert_eq!(all_names().len(), 86);
    }

    #[test]
    fn distance_counts_edits() {
        assert_eq!(distance("open_jaw", "open_jaw"), 0);
        assert_eq!(distance("open_jow", "open_jaw"), 1);
        assert_eq!(distance("OPEN_JAW", "open_jaw"), 0);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("kitten", "sitting"), 3);
    }

    #[test]
    fn stems_lose_folders_and_model_extensions() {
        assert_eq!(file_stem("a/b/open_jaw@512.obj"), "open_jaw@512");
        assert_eq!(file_stem("joy.WRL.GZ"), "joy");
        assert_eq!(file_stem("c:\\x\\viseme_aa.wrl"), "viseme_aa");
    }
}
