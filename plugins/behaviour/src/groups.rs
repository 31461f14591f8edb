//! Names for sets of FAPs, as a mixer layer's `groups` gives them.
//!
//! The standard's ten FAP groups (`mpeg4-fap`'s `GROUPS`) by their numbers
//! (`group2`) or content, plus finer names for what a source usually drives.
//! A viseme (FAP 1) is a mouth shape, so `jaw`, `lips` and `mouth` each
//! include it; an expression (FAP 2) is its own set.

use mpeg4_fap::FapMask;

/// The names [`mask_of`] knows, with the FAPs of each (inclusive ranges).
pub const NAMES: &[(&str, &[(usize, usize)])] = &[
    ("all", &[(1, 68)]),
    ("visemes", &[(1, 1)]),
    ("expressions", &[(2, 2)]),
    ("high-level", &[(1, 2)]),
    ("low-level", &[(3, 68)]),
    ("jaw", &[(1, 1), (3, 3), (14, 15)]),
    ("lips", &[(1, 1), (4, 13), (16, 18), (51, 60)]),
    ("mouth", &[(1, 1), (3, 18), (43, 47), (51, 60)]),
    ("tongue", &[(43, 47)]),
    ("eyes", &[(19, 30)]),
    ("eyelids", &[(19, 22)]),
    ("gaze", &[(23, 28)]),
    ("pupils", &[(29, 30)]),
    ("eyebrows", &[(31, 38)]),
    ("cheeks", &[(39, 42)]),
    ("head", &[(48, 50)]),
    ("nose", &[(61, 64)]),
    ("ears", &[(65, 68)]),
];

/// Why a group name was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown FAP group `{0}`: give one of {names}, `group1`..`group10`, a FAP number or a range like `48-50`",
    names = NAMES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
)]
pub struct UnknownGroup(pub String);

/// The FAPs of one name: a name of [`NAMES`], `group1`..`group10` (the
/// standard's groups), a FAP number `3` or a range `48-50` (1..=68).
pub fn mask_of(name: &str) -> Result<FapMask, UnknownGroup> {
    let bad = || UnknownGroup(mpeg4_fap::quote::quote(name));
    let key = name.trim().to_ascii_lowercase();
    let mut mask = FapMask::default();
    let mut add = |a: usize, b: usize| (a..=b).for_each(|f| mask.set(f, true));
    if let Some((_, ranges)) = NAMES.iter().find(|(n, _)| *n == key) {
        ranges.iter().for_each(|&(a, b)| add(a, b));
        return Ok(mask);
    }
    if let Some(n) = key.strip_prefix("group") {
        let n: u8 = n.parse().map_err(|_| bad())?;
        let g = mpeg4_fap::fap::GROUPS
            .iter()
            .find(|g| g.number == n)
            .ok_or_else(bad)?;
        add(g.first, g.last);
        return Ok(mask);
    }
    let (a, b) = key.split_once('-').unwrap_or((&key, &key));
    let fap = |s: &str| {
        s.trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=68).contains(n))
    };
    match (fap(a), fap(b)) {
        (Some(a), Some(b)) if a <= b => {
            add(a, b);
            Ok(mask)
        }
        _ => Err(bad()),
    }
}

/// The union of the FAPs of `names`.
pub fn mask_of_all<S: AsRef<str>>(names: &[S]) -> Result<FapMask, UnknownGroup> {
    names.iter().try_fold(FapMask::default(), |m, n| {
        Ok(FapMask(m.0 | mask_of(n.as_ref())?.0))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_groups_numbers_and_ranges() {
        assert_eq!(
            mask_of("head").unwrap().iter().collect::<Vec<_>>(),
            [48, 49, 50]
        );
        assert_eq!(mask_of("48-50").unwrap(), mask_of("group7").unwrap());
        assert_eq!(mask_of("Eyes").unwrap(), mask_of("group3").unwrap());
        assert!(mask_of("jaw").unwrap().contains(1));
        assert_eq!(mask_of("3").unwrap().iter().collect::<Vec<_>>(), [3]);
        for bad in ["lipz", "group11", "0", "69", "50-48", ""] {
            assert!(mask_of(bad).is_err(), "{bad}");
        }
        assert!(
            mask_of("lipz")
                .unwrap_err()
                .to_string()
                .contains("eyebrows")
        );
    }
}
