//! The 84 feature points of MPEG-4 FBA (groups 2-11), with the standard's
//! descriptions (`reference/mpeg4-fba.md` §2.3).
//!
//! Paired points have odd indices on the face's left (+x) and even on its
//! right, except the lip midpoints whose sides the descriptions give. The
//! names of 6.3/6.4, 9.8-9.11 and 10.x are not in the CANDIDE-3 report and come
//! from the standard's figure (marked ⚠ in the reference).

use core::fmt;

/// A feature point label such as 2.1 (`group` 2, `index` 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FeaturePoint {
    /// The group, 2..=11 (2 chin and lips, 3 eyes, 4 eyebrows, ...).
    pub group: u8,
    /// The point within its group, from 1.
    pub index: u8,
}

impl FeaturePoint {
    /// The point `group.index`.
    pub const fn new(group: u8, index: u8) -> Self {
        FeaturePoint { group, index }
    }
}

impl fmt::Display for FeaturePoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.group, self.index)
    }
}

/// One feature point and what it marks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FeaturePointInfo {
    /// The label.
    pub point: FeaturePoint,
    /// What it marks, in the standard's words.
    pub description: &'static str,
}

const fn p(group: u8, index: u8, description: &'static str) -> FeaturePointInfo {
    FeaturePointInfo {
        point: FeaturePoint::new(group, index),
        description,
    }
}

/// All 84 feature points in ascending label order (the order of
/// `FDP.featurePointsCoord`).
pub const ALL: [FeaturePointInfo; 84] = [
    p(2, 1, "bottom of the chin"),
    p(2, 2, "middle point of inner upper lip contour"),
    p(2, 3, "middle point of inner lower lip contour"),
    p(2, 4, "left corner of inner lip contour"),
    p(2, 5, "right corner of inner lip contour"),
    p(
        2,
        6,
        "midpoint between 2.2 and 2.4 in the inner upper lip contour (left)",
    ),
    p(
        2,
        7,
        "midpoint between 2.2 and 2.5 in the inner upper lip contour (right)",
    ),
    p(
        2,
        8,
        "midpoint between 2.3 and 2.4 in the inner lower lip contour (left)",
    ),
    p(
        2,
        9,
        "midpoint between 2.3 and 2.5 in the inner lower lip contour (right)",
    ),
    p(2, 10, "chin boss"),
    p(2, 11, "chin left corner"),
    p(2, 12, "chin right corner"),
    p(2, 13, "left corner of jaw bone"),
    p(2, 14, "right corner of jaw bone"),
    p(3, 1, "centre of upper inner left eyelid"),
    p(3, 2, "centre of upper inner right eyelid"),
    p(3, 3, "centre of lower inner left eyelid"),
    p(3, 4, "centre of lower inner right eyelid"),
    p(3, 5, "centre of the pupil of the left eye"),
    p(3, 6, "centre of the pupil of the right eye"),
    p(3, 7, "left (outer) corner of left eye"),
    p(3, 8, "left (inner) corner of right eye"),
    p(3, 9, "centre of lower outer left eyelid"),
    p(3, 10, "centre of lower outer right eyelid"),
    p(3, 11, "right (inner) corner of left eye"),
    p(3, 12, "right (outer) corner of right eye"),
    p(3, 13, "centre of upper outer left eyelid"),
    p(3, 14, "centre of upper outer right eyelid"),
    p(4, 1, "right (inner) corner of left eyebrow"),
    p(4, 2, "left (inner) corner of right eyebrow"),
    p(4, 3, "uppermost point of the left eyebrow"),
    p(4, 4, "uppermost point of the right eyebrow"),
    p(4, 5, "left (outer) corner of left eyebrow"),
    p(4, 6, "right (outer) corner of right eyebrow"),
    p(5, 1, "centre of the left cheek"),
    p(5, 2, "centre of the right cheek"),
    p(5, 3, "left cheek bone"),
    p(5, 4, "right cheek bone"),
    p(6, 1, "tip of the tongue"),
    p(6, 2, "centre of the tongue body"),
    p(6, 3, "left border of the tongue"),
    p(6, 4, "right border of the tongue"),
    p(7, 1, "top of spine (centre of head rotation)"),
    p(8, 1, "middle point of outer upper lip contour"),
    p(8, 2, "middle point of outer lower lip contour"),
    p(8, 3, "left corner of outer lip contour"),
    p(8, 4, "right corner of outer lip contour"),
    p(
        8,
        5,
        "midpoint between 8.3 and 8.1 in the outer upper lip contour (left)",
    ),
    p(
        8,
        6,
        "midpoint between 8.4 and 8.1 in the outer upper lip contour (right)",
    ),
    p(
        8,
        7,
        "midpoint between 8.3 and 8.2 in the outer lower lip contour (left)",
    ),
    p(
        8,
        8,
        "midpoint between 8.4 and 8.2 in the outer lower lip contour (right)",
    ),
    p(8, 9, "right high point of Cupid's bow"),
    p(8, 10, "left high point of Cupid's bow"),
    p(9, 1, "left nostril border"),
    p(9, 2, "right nostril border"),
    p(9, 3, "nose tip"),
    p(9, 4, "bottom right edge of nose"),
    p(9, 5, "bottom left edge of nose"),
    p(9, 6, "right upper edge of nose bone"),
    p(9, 7, "left upper edge of nose bone"),
    p(9, 8, "top of the upper teeth"),
    p(9, 9, "bottom of the lower teeth"),
    p(9, 10, "bottom of the upper teeth"),
    p(9, 11, "top of the lower teeth"),
    p(9, 12, "middle lower edge of nose bone (nose bump)"),
    p(9, 13, "left lower edge of nose bone"),
    p(9, 14, "right lower edge of nose bone"),
    p(9, 15, "bottom middle edge of nose"),
    p(10, 1, "top of left ear"),
    p(10, 2, "top of right ear"),
    p(10, 3, "back of left ear"),
    p(10, 4, "back of right ear"),
    p(10, 5, "bottom of left ear lobe"),
    p(10, 6, "bottom of right ear lobe"),
    p(10, 7, "lower contact point between left lobe and face"),
    p(10, 8, "lower contact point between right lobe and face"),
    p(10, 9, "upper contact point between left ear and face"),
    p(10, 10, "upper contact point between right ear and face"),
    p(11, 1, "middle border between hair and forehead"),
    p(11, 2, "right border between hair and forehead"),
    p(11, 3, "left border between hair and forehead"),
    p(11, 4, "top of skull"),
    p(11, 5, "hair thickness over 11.4"),
    p(11, 6, "back of skull"),
];

/// The number of points in each group 2..=11 (index 0 is group 2).
pub const GROUP_SIZES: [u8; 10] = [14, 14, 6, 4, 4, 1, 10, 15, 10, 6];

/// The standard's entry for `point`, or `None` if it is not one of the 84.
pub fn info(point: FeaturePoint) -> Option<&'static FeaturePointInfo> {
    ALL.binary_search_by(|i| i.point.cmp(&point))
        .ok()
        .map(|k| &ALL[k])
}

/// Whether `point` is one of the 84 standard feature points.
pub fn is_standard(point: FeaturePoint) -> bool {
    info(point).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascending_and_grouped() {
        assert!(ALL.windows(2).all(|w| w[0].point < w[1].point));
        for (k, &n) in GROUP_SIZES.iter().enumerate() {
            let group = k as u8 + 2;
            let count = ALL.iter().filter(|i| i.point.group == group).count();
            assert_eq!(count, n as usize, "group {group}");
            assert!(
                ALL.iter()
                    .filter(|i| i.point.group == group)
                    .all(|i| i.point.index <= n)
            );
        }
    }

    #[test]
    fn lookup() {
        assert_eq!(
            info(FeaturePoint::new(7, 1)).unwrap().description,
            "top of spine (centre of head rotation)"
        );
        assert!(info(FeaturePoint::new(7, 2)).is_none());
        assert!(!is_standard(FeaturePoint::new(12, 1)));
    }
}

/// A feature point label that is not of the form `<group>.<index>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseFeaturePointError(pub String);

impl fmt::Display for ParseFeaturePointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` is not a feature point label like 2.1", self.0)
    }
}

impl std::error::Error for ParseFeaturePointError {}

impl std::str::FromStr for FeaturePoint {
    type Err = ParseFeaturePointError;

    /// Parses `2.1`, `10.10` ... (any group and index that fit in a byte:
    /// files carry non-standard groups too, which [`is_standard`] tells apart).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || ParseFeaturePointError(s.to_string());
        let (g, i) = s.trim().split_once('.').ok_or_else(err)?;
        let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
        if !digits(g) || !digits(i) {
            return Err(err());
        }
        Ok(FeaturePoint::new(
            g.parse().map_err(|_| err())?,
            i.parse().map_err(|_| err())?,
        ))
    }
}

#[cfg(test)]
mod parse_tests {
    use super::*;

    #[test]
    fn labels_parse_and_print_back() {
        for i in &ALL {
            let s = i.point.to_string();
            assert_eq!(s.parse::<FeaturePoint>().unwrap(), i.point);
        }
        assert!("2".parse::<FeaturePoint>().is_err());
        assert!("2.x".parse::<FeaturePoint>().is_err());
        assert!("2.-1".parse::<FeaturePoint>().is_err());
        assert!("300.1".parse::<FeaturePoint>().is_err());
    }
}

/// The groups beyond the standard's 2..=11 that real FDP files carry and
/// readers keep as non-standard points (visage's candide3.fdp has groups 12
/// and 14).
pub const EXTENSION_GROUPS: core::ops::RangeInclusive<u8> = 12..=14;

/// The largest index taken in an [`EXTENSION_GROUPS`] group: that of the
/// largest standard group (9.15).
pub const EXTENSION_MAX_INDEX: u8 = 15;

/// A feature point label that names no point: an index beyond its group
/// (`2.99`), or a group that is neither the standard's nor an
/// [`EXTENSION_GROUPS`] one (`99.99`). What every FDP reader says, with
/// where the label is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownFeaturePoint(pub FeaturePoint);

impl fmt::Display for UnknownFeaturePoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.0;
        match p.group {
            2..=11 => {
                let n = GROUP_SIZES[usize::from(p.group - 2)];
                write!(
                    f,
                    "feature point {p} does not exist: group {g} has points {g}.1..={g}.{n}",
                    g = p.group
                )
            }
            g if EXTENSION_GROUPS.contains(&g) => write!(
                f,
                "feature point {p} does not exist: the non-standard group {g} is read with points {g}.1..={g}.{EXTENSION_MAX_INDEX}"
            ),
            g => write!(
                f,
                "feature point {p} does not exist: group {g} is no feature point group (the standard's are 2..=11, points 2.1..=11.6; groups {}..={} are read as non-standard)",
                EXTENSION_GROUPS.start(),
                EXTENSION_GROUPS.end()
            ),
        }
    }
}

impl std::error::Error for UnknownFeaturePoint {}

/// Whether an FDP may name `point`: one of the standard's 84, or a point of
/// an [`EXTENSION_GROUPS`] group with an index 1..=[`EXTENSION_MAX_INDEX`].
pub fn check_known(point: FeaturePoint) -> Result<(), UnknownFeaturePoint> {
    let known = match point.group {
        2..=11 => is_standard(point),
        g if EXTENSION_GROUPS.contains(&g) => (1..=EXTENSION_MAX_INDEX).contains(&point.index),
        _ => false,
    };
    if known {
        Ok(())
    } else {
        Err(UnknownFeaturePoint(point))
    }
}

#[cfg(test)]
mod known_tests {
    use super::*;

    #[test]
    fn unknown_points_are_named_with_the_valid_range() {
        assert!(check_known(FeaturePoint::new(2, 14)).is_ok());
        assert!(check_known(FeaturePoint::new(11, 6)).is_ok());
        assert!(check_known(FeaturePoint::new(12, 1)).is_ok());
        assert!(check_known(FeaturePoint::new(14, 2)).is_ok());
        let e = check_known(FeaturePoint::new(2, 99)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "feature point 2.99 does not exist: group 2 has points 2.1..=2.14"
        );
        let e = check_known(FeaturePoint::new(99, 99)).unwrap_err();
        assert!(e.to_string().contains("the standard's are 2..=11"), "{e}");
        assert!(check_known(FeaturePoint::new(2, 0)).is_err());
        assert!(check_known(FeaturePoint::new(1, 1)).is_err());
        assert!(check_known(FeaturePoint::new(7, 2)).is_err());
        assert!(check_known(FeaturePoint::new(12, 16)).is_err());
        // Every standard point is known.
        assert!(ALL.iter().all(|i| check_known(i.point).is_ok()));
    }
}
