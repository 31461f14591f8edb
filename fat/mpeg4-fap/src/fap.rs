//! The 68 Facial Animation Parameters of MPEG-4 FBA (ISO/IEC 14496-2 Annex C),
//! their groups and their units.
//!
//! The figures come from `reference/mpeg4-fba.md` §1 (which cites the public
//! reimplementations it read). Where those sources disagree, this table makes
//! a choice, stated on the entry and in `docs/face-model-format.md`:
//!
//! - FAPs 23-28 (eyeball yaw, pitch, thrust): the standard lists no feature
//!   point ("na"). We record the pupil (3.5 left, 3.6 right), because the pupil
//!   is the point whose motion these FAPs make visible, and tests and importers
//!   need a point to check the direction of motion against.
//! - FAPs 41/42 (`lift_*_cheek`): intra maximum 600 (the visage decoder, derived
//!   from the reference codec), not Greta's 900.
//! - FAP 47 (`tongue_roll`): unidirectional with intra 0..300 and predicted 0..60,
//!   as GPAC's BIFS bounds (`[0,+I)`) and the table say; the visage decoder's
//!   ±1080/±420 is not taken.
//! - Ranges (`intra_max`, `predicted_max`) are in *quantised* units, as the
//!   visage decoder uses them (Greta's eyeball ranges of ±153600 = 1200 × 128
//!   confirm this); multiply by `qp` (and `fap_quant`) for FAPU counts.

use crate::feature_points::FeaturePoint;

/// The unit a FAP's value counts in.
///
/// The names are the standard's own (IRISD, ES, ENS, MNS, MW, AU).
#[allow(clippy::upper_case_acronyms)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FapuKind {
    /// Iris diameter IRISD0 / 1024.
    IRISD,
    /// Eye separation ES0 / 1024.
    ES,
    /// Eye-nose separation ENS0 / 1024.
    ENS,
    /// Mouth-nose separation MNS0 / 1024.
    MNS,
    /// Mouth width MW0 / 1024.
    MW,
    /// Angle unit, 1e-5 rad.
    AU,
}

/// The angle unit AU in radians.
pub const AU_RADIANS: f32 = 1e-5;

impl FapuKind {
    /// All six units, in the standard's order.
    pub const ALL: [FapuKind; 6] = [
        FapuKind::IRISD,
        FapuKind::ES,
        FapuKind::ENS,
        FapuKind::MNS,
        FapuKind::MW,
        FapuKind::AU,
    ];

    /// The unit's name as the standard writes it.
    pub fn name(self) -> &'static str {
        match self {
            FapuKind::IRISD => "IRISD",
            FapuKind::ES => "ES",
            FapuKind::ENS => "ENS",
            FapuKind::MNS => "MNS",
            FapuKind::MW => "MW",
            FapuKind::AU => "AU",
        }
    }

    /// Parses a unit name (case-insensitive; "IRISD0" and the like accepted).
    pub fn from_name(s: &str) -> Option<FapuKind> {
        let s = s.trim();
        let s = s.strip_suffix('0').unwrap_or(s);
        FapuKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
    }

    /// Whether this is the angle unit (the FAP rotates rather than moves).
    pub fn is_angle(self) -> bool {
        self == FapuKind::AU
    }
}

/// Whether a FAP takes negative values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Directionality {
    /// Only values ≥ 0 (e.g. `open_jaw`).
    Unidirectional,
    /// Positive and negative values.
    Bidirectional,
}

/// What kind of motion a low-level FAP makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// FAP 1 and 2: not a motion but a choice of viseme or expression.
    HighLevel,
    /// The feature point moves along `FapInfo::direction`.
    Translation,
    /// A rotation by a positive angle about `axis` (right-hand rule, MPEG-4
    /// coordinates) about a pivot (the eyeball centre, or 7.1 for the head).
    Rotation {
        /// The rotation axis, a unit vector.
        axis: [f32; 3],
    },
    /// The pupil grows (29, 30): no single direction.
    Dilation,
    /// The tongue rolls into a U (47): its borders 6.3 and 6.4 rise.
    Roll,
}

/// One FAP as the standard tabulates it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FapInfo {
    /// 1..=68 (a FAP number is a `usize` everywhere in facekit).
    pub number: usize,
    /// The standard's name, e.g. `open_jaw`.
    pub name: &'static str,
    /// The field name in the BIFS `FAP` node, which differs for FAPs 6, 7, 10,
    /// 11, 53 and 54 (GPAC templates1.txt).
    pub bifs_name: &'static str,
    /// The standard's description of the motion.
    pub description: &'static str,
    /// The unit; `None` for FAP 1 and 2.
    pub unit: Option<FapuKind>,
    /// `None` for FAP 1 and 2.
    pub directionality: Option<Directionality>,
    /// Unit vector of the feature point's motion for a positive value, in
    /// MPEG-4 coordinates (+x the face's left, +y up, +z forward). For
    /// rotations, the motion of the front of the eyeball or face. `None` for
    /// FAP 1, 2 and the pupil dilations.
    pub direction: Option<[f32; 3]>,
    /// How the FAP moves its feature points.
    pub motion: Motion,
    /// FAP group 1..=10.
    pub group: u8,
    /// The feature points this FAP moves (empty for 1, 2 and the head).
    pub feature_points: &'static [FeaturePoint],
    /// Quantiser step size; the real step is `qp * fap_quant`.
    pub qp: u16,
    /// Default intra range maximum, in quantised units (0..=max when
    /// unidirectional, ±max when bidirectional).
    pub intra_max: u16,
    /// Default predicted (inter) range maximum, in quantised units.
    pub predicted_max: u16,
}

/// The largest range magnitude the bitstream can code: a 5-bit `new_max`
/// times `RANGE_DELTA` 60 (`mpeg4-fba.md` §5.4).
pub const MAX_CODED_RANGE: u16 = 31 * 60;

impl FapInfo {
    /// Whether the FAP takes negative values.
    pub fn is_bidirectional(&self) -> bool {
        self.directionality == Some(Directionality::Bidirectional)
    }

    /// Whether this is FAP 1 or 2.
    pub fn is_high_level(&self) -> bool {
        self.number <= 2
    }

    /// The default intra range in FAPU counts at `fap_quant` = 1.
    pub fn default_intra_range(&self) -> (f32, f32) {
        self.range_of(self.intra_max)
    }

    /// The default predicted range (of one frame's change) in FAPU counts at
    /// `fap_quant` = 1.
    pub fn default_predicted_range(&self) -> (f32, f32) {
        self.range_of(self.predicted_max)
    }

    /// The widest range of values the FBA bitstream can carry for this FAP,
    /// in FAPU counts: ±1860 quantised steps of `qp`. The step `fap_quant`
    /// cancels out: ranges are sent divided by it. Symmetric also for the
    /// unidirectional FAPs: an intra frame can send a new minimum for any
    /// FAP (§5.4), and real files hold small negative values of them (the
    /// Xface .fap files: `open_jaw` -7, `lift_l_cheek` -8).
    pub fn codable_range(&self) -> (f32, f32) {
        let max = f32::from(MAX_CODED_RANGE) * f32::from(self.qp);
        (-max, max)
    }

    fn range_of(&self, max_quantised: u16) -> (f32, f32) {
        let max = f32::from(max_quantised) * f32::from(self.qp);
        if self.is_bidirectional() {
            (-max, max)
        } else {
            (0.0, max)
        }
    }
}

/// A FAP group of the bitstream's `fap_group_mask`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FapGroup {
    /// 1..=10.
    pub number: u8,
    /// First FAP of the group.
    pub first: usize,
    /// Last FAP of the group (inclusive).
    pub last: usize,
    /// Bits in the group's `fap_group_mask` (= its number of FAPs).
    pub mask_bits: u8,
    /// What the group moves, in the standard's words.
    pub content: &'static str,
}

impl FapGroup {
    /// The FAP numbers of the group.
    pub fn faps(&self) -> std::ops::RangeInclusive<usize> {
        self.first..=self.last
    }
}

/// The ten FAP groups (`mask_index[] = {0,2,18,30,38,42,47,50,60,64,68}`).
pub const GROUPS: [FapGroup; 10] = [
    FapGroup {
        number: 1,
        first: 1,
        last: 2,
        mask_bits: 2,
        content: "visemes and expressions",
    },
    FapGroup {
        number: 2,
        first: 3,
        last: 18,
        mask_bits: 16,
        content: "jaw, chin, inner lips, lip corners",
    },
    FapGroup {
        number: 3,
        first: 19,
        last: 30,
        mask_bits: 12,
        content: "eyelids, eyeballs, pupils",
    },
    FapGroup {
        number: 4,
        first: 31,
        last: 38,
        mask_bits: 8,
        content: "eyebrows",
    },
    FapGroup {
        number: 5,
        first: 39,
        last: 42,
        mask_bits: 4,
        content: "cheeks",
    },
    FapGroup {
        number: 6,
        first: 43,
        last: 47,
        mask_bits: 5,
        content: "tongue",
    },
    FapGroup {
        number: 7,
        first: 48,
        last: 50,
        mask_bits: 3,
        content: "head rotation",
    },
    FapGroup {
        number: 8,
        first: 51,
        last: 60,
        mask_bits: 10,
        content: "outer lips",
    },
    FapGroup {
        number: 9,
        first: 61,
        last: 64,
        mask_bits: 4,
        content: "nose",
    },
    FapGroup {
        number: 10,
        first: 65,
        last: 68,
        mask_bits: 4,
        content: "ears",
    },
];

/// The group FAP `fap` belongs to.
pub fn group_of(fap: usize) -> Option<&'static FapGroup> {
    GROUPS.iter().find(|g| g.faps().contains(&fap))
}

const fn fp(group: u8, index: u8) -> FeaturePoint {
    FeaturePoint::new(group, index)
}

const UP: Option<[f32; 3]> = Some([0.0, 1.0, 0.0]);
const DOWN: Option<[f32; 3]> = Some([0.0, -1.0, 0.0]);
/// The face's left is +x.
const LEFT: Option<[f32; 3]> = Some([1.0, 0.0, 0.0]);
const RIGHT: Option<[f32; 3]> = Some([-1.0, 0.0, 0.0]);
const FORWARD: Option<[f32; 3]> = Some([0.0, 0.0, 1.0]);

const U: Option<Directionality> = Some(Directionality::Unidirectional);
const B: Option<Directionality> = Some(Directionality::Bidirectional);
const T: Motion = Motion::Translation;
// Positive pitch turns the front of the face down: a positive rotation about
// +x moves (0,0,1) to (0,-sin,cos). Positive yaw turns it to the face's left
// (+x): a positive rotation about +y. Positive roll tilts the top of the head
// to the face's right (-x): a positive rotation about +z.
const PITCH: Motion = Motion::Rotation {
    axis: [1.0, 0.0, 0.0],
};
const YAW: Motion = Motion::Rotation {
    axis: [0.0, 1.0, 0.0],
};
const ROLL: Motion = Motion::Rotation {
    axis: [0.0, 0.0, 1.0],
};

#[allow(clippy::too_many_arguments)]
const fn f(
    number: usize,
    name: &'static str,
    bifs_name: &'static str,
    description: &'static str,
    unit: FapuKind,
    directionality: Option<Directionality>,
    direction: Option<[f32; 3]>,
    motion: Motion,
    group: u8,
    feature_points: &'static [FeaturePoint],
    qp: u16,
    intra_max: u16,
    predicted_max: u16,
) -> FapInfo {
    FapInfo {
        number,
        name,
        bifs_name,
        description,
        unit: Some(unit),
        directionality,
        direction,
        motion,
        group,
        feature_points,
        qp,
        intra_max,
        predicted_max,
    }
}

use FapuKind::{AU, ENS, ES, IRISD, MNS, MW};

/// The 68 FAPs; `FAPS[n - 1]` is FAP `n`.
#[rustfmt::skip]
pub static FAPS: [FapInfo; 68] = [
    FapInfo {
        number: 1,
        name: "viseme",
        bifs_name: "viseme",
        description: "Blend of two visemes",
        unit: None,
        directionality: None,
        direction: None,
        motion: Motion::HighLevel,
        group: 1,
        feature_points: &[],
        qp: 1,
        intra_max: 14,
        predicted_max: 14,
    },
    FapInfo {
        number: 2,
        name: "expression",
        bifs_name: "expression",
        description: "Two expressions with their intensities",
        unit: None,
        directionality: None,
        direction: None,
        motion: Motion::HighLevel,
        group: 1,
        feature_points: &[],
        qp: 1,
        intra_max: 6,
        predicted_max: 6,
    },
    f(3, "open_jaw", "open_jaw", "Vertical jaw displacement (does not affect mouth opening)", MNS, U, DOWN, T, 2, &[fp(2, 1)], 4, 1080, 360),
    f(4, "lower_t_midlip", "lower_t_midlip", "Vertical top middle inner lip displacement", MNS, B, DOWN, T, 2, &[fp(2, 2)], 2, 600, 180),
    f(5, "raise_b_midlip", "raise_b_midlip", "Vertical bottom middle inner lip displacement", MNS, B, UP, T, 2, &[fp(2, 3)], 2, 1860, 600),
    f(6, "stretch_l_cornerlip", "stretch_l_corner", "Horizontal displacement of left inner lip corner", MW, B, LEFT, T, 2, &[fp(2, 4)], 2, 600, 180),
    f(7, "stretch_r_cornerlip", "stretch_r_corner", "Horizontal displacement of right inner lip corner", MW, B, RIGHT, T, 2, &[fp(2, 5)], 2, 600, 180),
    f(8, "lower_t_lip_lm", "lower_t_lip_lm", "Vertical displacement of midpoint between left corner and middle of top inner lip", MNS, B, DOWN, T, 2, &[fp(2, 6)], 2, 600, 180),
    f(9, "lower_t_lip_rm", "lower_t_lip_rm", "Vertical displacement of midpoint between right corner and middle of top inner lip", MNS, B, DOWN, T, 2, &[fp(2, 7)], 2, 600, 180),
    f(10, "raise_b_lip_lm", "lower_b_lip_lm", "Vertical displacement of midpoint between left corner and middle of bottom inner lip", MNS, B, UP, T, 2, &[fp(2, 8)], 2, 1860, 600),
    f(11, "raise_b_lip_rm", "lower_b_lip_rm", "Vertical displacement of midpoint between right corner and middle of bottom inner lip", MNS, B, UP, T, 2, &[fp(2, 9)], 2, 1860, 600),
    f(12, "raise_l_cornerlip", "raise_l_cornerlip", "Vertical displacement of left inner lip corner", MNS, B, UP, T, 2, &[fp(2, 4)], 2, 600, 180),
    f(13, "raise_r_cornerlip", "raise_r_cornerlip", "Vertical displacement of right inner lip corner", MNS, B, UP, T, 2, &[fp(2, 5)], 2, 600, 180),
    f(14, "thrust_jaw", "thrust_jaw", "Depth displacement of jaw", MNS, U, FORWARD, T, 2, &[fp(2, 1)], 1, 600, 180),
    f(15, "shift_jaw", "shift_jaw", "Side to side displacement of jaw", MW, B, RIGHT, T, 2, &[fp(2, 1)], 1, 1080, 360),
    f(16, "push_b_lip", "push_b_lip", "Depth displacement of bottom middle lip", MNS, B, FORWARD, T, 2, &[fp(2, 3)], 1, 1080, 360),
    f(17, "push_t_lip", "push_t_lip", "Depth displacement of top middle lip", MNS, B, FORWARD, T, 2, &[fp(2, 2)], 1, 1080, 360),
    f(18, "depress_chin", "depress_chin", "Upward and compressing movement of the chin (like in sadness)", MNS, B, UP, T, 2, &[fp(2, 10)], 1, 420, 180),
    f(19, "close_t_l_eyelid", "close_t_l_eyelid", "Vertical displacement of top left eyelid", IRISD, B, DOWN, T, 3, &[fp(3, 1)], 1, 1080, 600),
    f(20, "close_t_r_eyelid", "close_t_r_eyelid", "Vertical displacement of top right eyelid", IRISD, B, DOWN, T, 3, &[fp(3, 2)], 1, 1080, 600),
    f(21, "close_b_l_eyelid", "close_b_l_eyelid", "Vertical displacement of bottom left eyelid", IRISD, B, UP, T, 3, &[fp(3, 3)], 1, 600, 240),
    f(22, "close_b_r_eyelid", "close_b_r_eyelid", "Vertical displacement of bottom right eyelid", IRISD, B, UP, T, 3, &[fp(3, 4)], 1, 600, 240),
    f(23, "yaw_l_eyeball", "yaw_l_eyeball", "Horizontal orientation of left eyeball", AU, B, LEFT, YAW, 3, &[fp(3, 5)], 128, 1200, 420),
    f(24, "yaw_r_eyeball", "yaw_r_eyeball", "Horizontal orientation of right eyeball", AU, B, LEFT, YAW, 3, &[fp(3, 6)], 128, 1200, 420),
    f(25, "pitch_l_eyeball", "pitch_l_eyeball", "Vertical orientation of left eyeball", AU, B, DOWN, PITCH, 3, &[fp(3, 5)], 128, 900, 300),
    f(26, "pitch_r_eyeball", "pitch_r_eyeball", "Vertical orientation of right eyeball", AU, B, DOWN, PITCH, 3, &[fp(3, 6)], 128, 900, 300),
    f(27, "thrust_l_eyeball", "thrust_l_eyeball", "Depth displacement of left eyeball", ES, B, FORWARD, T, 3, &[fp(3, 5)], 1, 600, 180),
    f(28, "thrust_r_eyeball", "thrust_r_eyeball", "Depth displacement of right eyeball", ES, B, FORWARD, T, 3, &[fp(3, 6)], 1, 600, 180),
    f(29, "dilate_l_pupil", "dilate_l_pupil", "Dilation of left pupil", IRISD, B, None, Motion::Dilation, 3, &[fp(3, 5)], 1, 420, 120),
    f(30, "dilate_r_pupil", "dilate_r_pupil", "Dilation of right pupil", IRISD, B, None, Motion::Dilation, 3, &[fp(3, 6)], 1, 420, 120),
    f(31, "raise_l_i_eyebrow", "raise_l_i_eyebrow", "Vertical displacement of left inner eyebrow", ENS, B, UP, T, 4, &[fp(4, 1)], 2, 900, 360),
    f(32, "raise_r_i_eyebrow", "raise_r_i_eyebrow", "Vertical displacement of right inner eyebrow", ENS, B, UP, T, 4, &[fp(4, 2)], 2, 900, 360),
    f(33, "raise_l_m_eyebrow", "raise_l_m_eyebrow", "Vertical displacement of left middle eyebrow", ENS, B, UP, T, 4, &[fp(4, 3)], 2, 900, 360),
    f(34, "raise_r_m_eyebrow", "raise_r_m_eyebrow", "Vertical displacement of right middle eyebrow", ENS, B, UP, T, 4, &[fp(4, 4)], 2, 900, 360),
    f(35, "raise_l_o_eyebrow", "raise_l_o_eyebrow", "Vertical displacement of left outer eyebrow", ENS, B, UP, T, 4, &[fp(4, 5)], 2, 900, 360),
    f(36, "raise_r_o_eyebrow", "raise_r_o_eyebrow", "Vertical displacement of right outer eyebrow", ENS, B, UP, T, 4, &[fp(4, 6)], 2, 900, 360),
    f(37, "squeeze_l_eyebrow", "squeeze_l_eyebrow", "Horizontal displacement of left eyebrow", ES, B, RIGHT, T, 4, &[fp(4, 1)], 1, 900, 300),
    f(38, "squeeze_r_eyebrow", "squeeze_r_eyebrow", "Horizontal displacement of right eyebrow", ES, B, LEFT, T, 4, &[fp(4, 2)], 1, 900, 300),
    f(39, "puff_l_cheek", "puff_l_cheek", "Horizontal displacement of left cheek", ES, B, LEFT, T, 5, &[fp(5, 1)], 2, 900, 300),
    f(40, "puff_r_cheek", "puff_r_cheek", "Horizontal displacement of right cheek", ES, B, RIGHT, T, 5, &[fp(5, 2)], 2, 900, 300),
    f(41, "lift_l_cheek", "lift_l_cheek", "Vertical displacement of left cheek", ENS, U, UP, T, 5, &[fp(5, 3)], 2, 600, 180),
    f(42, "lift_r_cheek", "lift_r_cheek", "Vertical displacement of right cheek", ENS, U, UP, T, 5, &[fp(5, 4)], 2, 600, 180),
    f(43, "shift_tongue_tip", "shift_tongue_tip", "Horizontal displacement of tongue tip", MW, B, RIGHT, T, 6, &[fp(6, 1)], 1, 1080, 420),
    f(44, "raise_tongue_tip", "raise_tongue_tip", "Vertical displacement of tongue tip", MNS, B, UP, T, 6, &[fp(6, 1)], 1, 1080, 420),
    f(45, "thrust_tongue_tip", "thrust_tongue_tip", "Depth displacement of tongue tip", MW, B, FORWARD, T, 6, &[fp(6, 1)], 1, 1080, 420),
    f(46, "raise_tongue", "raise_tongue", "Vertical displacement of tongue", MNS, B, UP, T, 6, &[fp(6, 2)], 1, 1080, 420),
    f(47, "tongue_roll", "tongue_roll", "Rolling of the tongue into U shape", AU, U, UP, Motion::Roll, 6, &[fp(6, 3), fp(6, 4)], 512, 300, 60),
    f(48, "head_pitch", "head_pitch", "Head pitch angle from top of spine", AU, B, DOWN, PITCH, 7, &[], 170, 1860, 600),
    f(49, "head_yaw", "head_yaw", "Head yaw angle from top of spine", AU, B, LEFT, YAW, 7, &[], 170, 1860, 600),
    f(50, "head_roll", "head_roll", "Head roll angle from top of spine", AU, B, RIGHT, ROLL, 7, &[], 170, 1860, 600),
    f(51, "lower_t_midlip_o", "lower_t_midlip_o", "Vertical top middle outer lip displacement", MNS, B, DOWN, T, 8, &[fp(8, 1)], 2, 600, 180),
    f(52, "raise_b_midlip_o", "raise_b_midlip_o", "Vertical bottom middle outer lip displacement", MNS, B, UP, T, 8, &[fp(8, 2)], 2, 1860, 600),
    f(53, "stretch_l_cornerlip_o", "stretch_l_cornerlip", "Horizontal displacement of left outer lip corner", MW, B, LEFT, T, 8, &[fp(8, 3)], 2, 600, 180),
    f(54, "stretch_r_cornerlip_o", "stretch_r_cornerlip", "Horizontal displacement of right outer lip corner", MW, B, RIGHT, T, 8, &[fp(8, 4)], 2, 600, 180),
    f(55, "lower_t_lip_lm_o", "lower_t_lip_lm_o", "Vertical displacement of midpoint between left corner and middle of top outer lip", MNS, B, DOWN, T, 8, &[fp(8, 5)], 2, 600, 180),
    f(56, "lower_t_lip_rm_o", "lower_t_lip_rm_o", "Vertical displacement of midpoint between right corner and middle of top outer lip", MNS, B, DOWN, T, 8, &[fp(8, 6)], 2, 600, 180),
    f(57, "raise_b_lip_lm_o", "raise_b_lip_lm_o", "Vertical displacement of midpoint between left corner and middle of bottom outer lip", MNS, B, UP, T, 8, &[fp(8, 7)], 2, 1860, 600),
    f(58, "raise_b_lip_rm_o", "raise_b_lip_rm_o", "Vertical displacement of midpoint between right corner and middle of bottom outer lip", MNS, B, UP, T, 8, &[fp(8, 8)], 2, 1860, 600),
    f(59, "raise_l_cornerlip_o", "raise_l_cornerlip_o", "Vertical displacement of left outer lip corner", MNS, B, UP, T, 8, &[fp(8, 3)], 2, 600, 180),
    f(60, "raise_r_cornerlip_o", "raise_r_cornerlip_o", "Vertical displacement of right outer lip corner", MNS, B, UP, T, 8, &[fp(8, 4)], 2, 600, 180),
    f(61, "stretch_l_nose", "stretch_l_nose", "Horizontal displacement of left side of nose", ENS, B, LEFT, T, 9, &[fp(9, 1)], 1, 540, 120),
    f(62, "stretch_r_nose", "stretch_r_nose", "Horizontal displacement of right side of nose", ENS, B, RIGHT, T, 9, &[fp(9, 2)], 1, 540, 120),
    f(63, "raise_nose", "raise_nose", "Vertical displacement of nose tip", ENS, B, UP, T, 9, &[fp(9, 3)], 1, 680, 180),
    f(64, "bend_nose", "bend_nose", "Horizontal displacement of nose tip", ENS, B, RIGHT, T, 9, &[fp(9, 3)], 1, 900, 180),
    f(65, "raise_l_ear", "raise_l_ear", "Vertical displacement of left ear", ENS, B, UP, T, 10, &[fp(10, 1)], 1, 900, 240),
    f(66, "raise_r_ear", "raise_r_ear", "Vertical displacement of right ear", ENS, B, UP, T, 10, &[fp(10, 2)], 1, 900, 240),
    f(67, "pull_l_ear", "pull_l_ear", "Horizontal displacement of left ear", ENS, B, LEFT, T, 10, &[fp(10, 3)], 1, 900, 300),
    f(68, "pull_r_ear", "pull_r_ear", "Horizontal displacement of right ear", ENS, B, RIGHT, T, 10, &[fp(10, 4)], 1, 900, 300),
];

/// FAP `n` (1..=68).
pub fn info(n: usize) -> Option<&'static FapInfo> {
    n.checked_sub(1).and_then(|i| FAPS.get(i))
}

/// The FAP with the standard name `name` (exact, e.g. `"open_jaw"`).
pub fn by_name(name: &str) -> Option<&'static FapInfo> {
    FAPS.iter().find(|f| f.name == name)
}

/// Misspellings of FAP names found in real files (`mpeg4-fba.md` §1 quirks),
/// with the FAP they mean.
const KNOWN_MISSPELLINGS: [(&str, u8); 4] = [
    ("thrust_r_eyebal", 28),
    ("strecth_l_nose", 61),
    ("lower_t_midlip _o", 51),
    ("raise_l_cornerlib_o", 59),
];

/// The FAP named `name` in any spelling seen in practice: the standard name,
/// the BIFS `FAP` node field name, or a known misspelling; ASCII case is
/// ignored. Because BIFS reuses `stretch_l_cornerlip` for FAP 53, that name
/// resolves to FAP 6 here (the standard's meaning); read BIFS `FAP` nodes
/// with [`by_bifs_name`].
pub fn by_any_name(name: &str) -> Option<&'static FapInfo> {
    let name = name.trim();
    FAPS.iter()
        .find(|f| f.name.eq_ignore_ascii_case(name))
        .or_else(|| FAPS.iter().find(|f| f.bifs_name.eq_ignore_ascii_case(name)))
        .or_else(|| {
            KNOWN_MISSPELLINGS
                .iter()
                .find(|(m, _)| m.eq_ignore_ascii_case(name))
                .and_then(|&(_, n)| info(n as usize))
        })
}

/// The FAP whose BIFS `FAP` node field is `name` (exact).
pub fn by_bifs_name(name: &str) -> Option<&'static FapInfo> {
    FAPS.iter().find(|f| f.bifs_name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbered_in_order_and_grouped_consistently() {
        for (i, f) in FAPS.iter().enumerate() {
            assert_eq!(f.number, i + 1);
            let g = group_of(i + 1).unwrap();
            assert_eq!(g.number, f.group, "FAP {}", f.number);
        }
        let total: u32 = GROUPS.iter().map(|g| u32::from(g.mask_bits)).sum();
        assert_eq!(total, 68);
        for g in GROUPS {
            assert_eq!(usize::from(g.mask_bits), g.last - g.first + 1);
        }
    }

    #[test]
    fn qp_array_matches_the_reference_codec() {
        let qp: [u16; 68] = [
            1, 1, 4, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1, 1, 128, 128, 128, 128,
            1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 1, 1, 2, 2, 2, 2, 1, 1, 1, 1, 512, 170, 170, 170, 2, 2,
            2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1,
        ];
        for (f, q) in FAPS.iter().zip(qp) {
            assert_eq!(f.qp, q, "FAP {}", f.number);
        }
    }

    #[test]
    fn names_resolve_every_way() {
        assert_eq!(by_name("open_jaw").unwrap().number, 3);
        assert!(by_name("OPEN_JAW").is_none());
        assert_eq!(by_any_name("OPEN_JAW").unwrap().number, 3);
        assert_eq!(by_any_name("stretch_l_corner").unwrap().number, 6);
        assert_eq!(by_any_name("lower_b_lip_rm").unwrap().number, 11);
        assert_eq!(by_any_name("thrust_r_eyebal").unwrap().number, 28);
        assert_eq!(by_any_name("stretch_l_cornerlip").unwrap().number, 6);
        assert_eq!(by_bifs_name("stretch_l_cornerlip").unwrap().number, 53);
        assert!(by_any_name("no_such_fap").is_none());
        assert!(info(0).is_none() && info(69).is_none());
    }

    #[test]
    fn directions_are_unit_vectors() {
        for f in &FAPS {
            if let Some(d) = f.direction {
                assert!(
                    ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - 1.0).abs() < 1e-6,
                    "FAP {}",
                    f.number
                );
            }
            assert_eq!(f.is_high_level(), f.unit.is_none());
        }
    }

    #[test]
    fn ranges() {
        let jaw = info(3).unwrap();
        assert_eq!(jaw.default_intra_range(), (0.0, 4320.0));
        let yaw = info(23).unwrap();
        assert_eq!(yaw.default_intra_range(), (-153_600.0, 153_600.0));
        assert_eq!(info(48).unwrap().codable_range(), (-316_200.0, 316_200.0));
    }
}
