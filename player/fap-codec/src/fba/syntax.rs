//! What encoder and decoder share: start codes, ranges, quantisation, the
//! frame rate and the per-stream state that prediction runs on.

use mpeg4_fap::fap::{FAPS, GROUPS};
use mpeg4_fap::{FAP_COUNT, FapMask};

use super::arith::Coder;

pub const OBJECT_START: u8 = 0xBA;
pub const PLANE_START: u8 = 0xBB;
pub const SEQUENCE_END: u8 = 0xB1;

/// The unit of the 5-bit `new_max` / `new_min` values.
pub const RANGE_DELTA: i64 = 60;
/// The largest 5-bit range value.
pub const MAX_RANGE_VALUE: u8 = 31;

/// The four range blocks of an intra frame, in stream order.
pub const I_MAX: usize = 0;
pub const I_MIN: usize = 1;
pub const P_MAX: usize = 2;
pub const P_MIN: usize = 3;

/// The quantiser step of low-level FAP `fap` (3..=68) in FAPU: QP ×
/// `fap_quant`, or 1 for `fap_quant` 0 (lossless).
pub fn step(fap: usize, fap_quant: u8) -> i64 {
    if fap_quant == 0 {
        1
    } else {
        i64::from(FAPS[fap - 1].qp) * i64::from(fap_quant)
    }
}

/// The range magnitude (in quantised units) of a 5-bit range value.
pub fn range_of(value: u8, fap: usize, fap_quant: u8) -> i64 {
    let v = i64::from(value) * RANGE_DELTA;
    if fap_quant == 0 {
        v * i64::from(FAPS[fap - 1].qp)
    } else {
        v / i64::from(fap_quant)
    }
}

/// The smallest range value whose range covers `magnitude` quantised units
/// (capped at 31).
pub fn value_covering(magnitude: i64, fap: usize, fap_quant: u8) -> u8 {
    (0..=MAX_RANGE_VALUE)
        .find(|&v| range_of(v, fap, fap_quant) >= magnitude)
        .unwrap_or(MAX_RANGE_VALUE)
}

/// The standard's default range values of FAP `fap` (3..=68) for the four
/// blocks: the table's maxima rounded up to multiples of 60. The intra
/// minimum is 0 for unidirectional FAPs; predicted ranges are symmetric for
/// every FAP, because a unidirectional FAP also moves back.
pub fn default_values(fap: usize) -> [u8; 4] {
    let info = &FAPS[fap - 1];
    let up =
        |m: u16| (u64::from(m).div_ceil(RANGE_DELTA as u64)).min(u64::from(MAX_RANGE_VALUE)) as u8;
    let imax = up(info.intra_max);
    let pmax = up(info.predicted_max);
    let imin = if info.is_bidirectional() { imax } else { 0 };
    [imax, imin, pmax, pmax]
}

/// `quant(x, s)` of §5.3 on the integer nearest to `x`: zero within half a
/// step, otherwise `(|x| + s/2) / s` with its sign.
pub fn quant(x: f64, s: i64) -> i64 {
    let xi = x.round() as i64;
    let a = xi.abs();
    let q = if a <= s / 2 { 0 } else { (a + s / 2) / s };
    if xi < 0 { -q } else { q }
}

/// The seven viseme and expression values: viseme_select1, viseme_select2,
/// viseme_blend, expression_select1, expression_intensity1,
/// expression_select2, expression_intensity2.
pub const VE_COUNT: usize = 7;

/// The largest (quantised) value of ve value `k`.
pub fn ve_max(k: usize, fap_quant: u8) -> i64 {
    match k {
        0 | 1 => 14,
        3 | 5 => 6,
        _ => {
            let q = i64::from(fap_quant.max(1));
            (63 + q / 2) / q
        }
    }
}

/// The step of the blend and intensities.
pub fn ve_step(fap_quant: u8) -> i64 {
    i64::from(fap_quant.max(1))
}

/// Frame rate as the bitstream codes it: `frame_rate + seconds/16`, times
/// 1000/1001 with the frequency offset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRate {
    pub rate: u8,
    pub sixteenths: u8,
    pub offset: bool,
}

impl FrameRate {
    /// The coded rate nearest to `fps`, preferring no offset on a tie.
    pub fn nearest(fps: f64) -> Option<FrameRate> {
        if !(fps.is_finite() && fps > 0.0) {
            return None;
        }
        let mut best: Option<(f64, FrameRate)> = None;
        for offset in [false, true] {
            let x = if offset { fps * 1001.0 / 1000.0 } else { fps };
            let v16 = (x * 16.0).round();
            if !(1.0..=4095.0).contains(&v16) {
                continue;
            }
            let v16 = v16 as u16;
            let fr = FrameRate {
                rate: (v16 / 16) as u8,
                sixteenths: (v16 % 16) as u8,
                offset,
            };
            let err = (fr.fps() - fps).abs();
            if best.is_none_or(|(e, _)| err < e - 1e-12) {
                best = Some((err, fr));
            }
        }
        best.map(|(_, f)| f)
    }

    /// As a fraction `num / den` frames per second.
    pub fn ratio(self) -> (i128, i128) {
        let v16 = i128::from(self.rate) * 16 + i128::from(self.sixteenths);
        if self.offset {
            (v16 * 1000, 16 * 1001)
        } else {
            (v16, 16)
        }
    }

    pub fn fps(self) -> f64 {
        let (n, d) = self.ratio();
        n as f64 / d as f64
    }

    /// The presentation time of frame `index` after `origin_us`.
    pub fn time_us(self, origin_us: i64, index: u64) -> Option<i64> {
        let (n, d) = self.ratio();
        let t = i128::from(origin_us) + (i128::from(index) * 1_000_000 * d * 2 + n) / (2 * n);
        i64::try_from(t).ok()
    }

    /// The frame index nearest to `time_us` after `origin_us`.
    pub fn index_of(self, origin_us: i64, time_us: i64) -> i128 {
        let (n, d) = self.ratio();
        let dt = i128::from(time_us) - i128::from(origin_us);
        // round(dt * n / (d * 1e6)), halves up
        let den = d * 1_000_000;
        (2 * dt * n + den).div_euclid(2 * den)
    }
}

/// The presentation clock: PTS = origin + index / frame rate. A time code
/// sets the origin (and the frame carrying it has index `skip`); a change of
/// frame rate restarts the count at the previous frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    pub origin_us: i64,
    pub last_index: Option<u64>,
    pub last_time_us: Option<i64>,
    pub rate: Option<FrameRate>,
}

/// The state prediction runs on, rebuilt at every intra frame.
#[derive(Clone, Debug)]
pub struct StreamState {
    pub fap_quant: u8,
    pub mask: FapMask,
    /// Range values of the four blocks, per FAP (index `fap - 1`).
    pub values: [[u8; FAP_COUNT]; 4],
    /// The reconstructed value of each low-level FAP, in FAPU.
    pub ll: [i64; FAP_COUNT],
    /// The previous quantised viseme and expression values.
    pub ve: [i64; VE_COUNT],
    /// Adaptive predicted-frame models per low-level FAP (made when used).
    pub p_models: Vec<Option<Coder>>,
    pub ve_models: Vec<Coder>,
    /// The intra and predicted ranges (quantised units) from `values`,
    /// worked out once: `[i_min, i_max, p_min, p_max]` per FAP.
    ranges: [[i64; 4]; FAP_COUNT],
    /// The quantiser step of each FAP.
    steps: [i64; FAP_COUNT],
    /// The masked low-level FAPs, ascending.
    low_level: Vec<u8>,
}

impl StreamState {
    /// The state after an intra header: models fresh, ranges from `values`.
    pub fn new(fap_quant: u8, mask: FapMask, values: [[u8; FAP_COUNT]; 4]) -> StreamState {
        let mut ranges = [[0i64; 4]; FAP_COUNT];
        for fap in 3..=FAP_COUNT {
            let r = |b: usize| range_of(values[b][fap - 1], fap, fap_quant);
            ranges[fap - 1] = [-r(I_MIN), r(I_MAX), -r(P_MIN), r(P_MAX)];
        }
        let mut steps = [1i64; FAP_COUNT];
        for (fap, s) in steps.iter_mut().enumerate().skip(2) {
            *s = step(fap + 1, fap_quant);
        }
        StreamState {
            ranges,
            steps,
            low_level: mask.iter().filter(|&k| k >= 3).map(|k| k as u8).collect(),
            fap_quant,
            mask,
            values,
            ll: [0; FAP_COUNT],
            ve: [0; VE_COUNT],
            p_models: vec![None; FAP_COUNT],
            ve_models: (0..VE_COUNT)
                .map(|k| Coder::new(2 * ve_max(k, fap_quant) as u64 + 1))
                .collect(),
        }
    }

    /// The predicted-frame model of FAP `fap`, made on first use (a group
    /// of frames often ends at its intra frame).
    pub fn p_model(&mut self, fap: usize) -> &mut Coder {
        let (lo, hi) = self.p_range(fap);
        self.p_models[fap - 1].get_or_insert_with(|| Coder::new((hi - lo + 1) as u64))
    }

    /// The masked low-level FAPs, ascending.
    pub fn low_level(&self) -> &[u8] {
        &self.low_level
    }

    /// The quantiser step of FAP `fap` in FAPU.
    pub fn step(&self, fap: usize) -> i64 {
        self.steps[fap - 1]
    }

    pub fn i_range(&self, fap: usize) -> (i64, i64) {
        let r = &self.ranges[fap - 1];
        (r[0], r[1])
    }

    pub fn p_range(&self, fap: usize) -> (i64, i64) {
        let r = &self.ranges[fap - 1];
        (r[2], r[3])
    }
}

/// The default range values for every FAP.
pub fn all_defaults() -> [[u8; FAP_COUNT]; 4] {
    let mut v = [[0u8; FAP_COUNT]; 4];
    for fap in 3..=FAP_COUNT {
        let d = default_values(fap);
        for b in 0..4 {
            v[b][fap - 1] = d[b];
        }
    }
    v
}

/// Calls `f(fap, marker_before)` over the positions of a range block: every
/// FAP 3..=68, group by group, with a marker bit before positions 0, 4, 8, …
/// of each group (counted over all its FAPs, masked or not).
pub fn for_range_positions(mut f: impl FnMut(usize, bool)) {
    for g in &GROUPS[1..] {
        for (j, fap) in g.faps().enumerate() {
            f(fap, j % 4 == 0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quant_follows_the_description() {
        assert_eq!(quant(0.0, 4), 0);
        assert_eq!(quant(2.0, 4), 0);
        assert_eq!(quant(-2.0, 4), 0);
        assert_eq!(quant(3.0, 4), 1);
        assert_eq!(quant(6.0, 4), 2);
        assert_eq!(quant(-6.0, 4), -2);
        assert_eq!(quant(17.0, 1), 17);
        assert_eq!(quant(-17.4, 1), -17);
    }

    #[test]
    fn defaults_round_up_to_multiples_of_60() {
        // raise_nose: intra ±680 -> 12 × 60 = 720.
        assert_eq!(default_values(63), [12, 12, 3, 3]);
        // open_jaw: unidirectional, intra 0..1080, predicted ±360.
        assert_eq!(default_values(3), [18, 0, 6, 6]);
        assert_eq!(range_of(18, 3, 1), 1080);
        assert_eq!(range_of(18, 3, 8), 135);
        assert_eq!(range_of(31, 3, 0), 1860 * 4);
    }

    #[test]
    fn frame_rates_are_coded_exactly_when_they_can_be() {
        for fps in [25.0, 2.0, 10.0, 30.0, 12.5, 255.0] {
            let f = FrameRate::nearest(fps).unwrap();
            assert!(!f.offset);
            assert_eq!(f.fps(), fps);
        }
        let ntsc = FrameRate::nearest(30_000.0 / 1001.0).unwrap();
        assert_eq!(
            ntsc,
            FrameRate {
                rate: 30,
                sixteenths: 0,
                offset: true
            }
        );
        let f = FrameRate::nearest(25.0).unwrap();
        assert_eq!(f.time_us(0, 3), Some(120_000));
        assert_eq!(f.index_of(0, 120_000), 3);
        assert_eq!(f.index_of(0, 139_999), 3);
        assert!(FrameRate::nearest(0.0).is_none());
        assert!(FrameRate::nearest(300.0).is_none());
    }

    #[test]
    fn range_blocks_have_18_markers() {
        let mut markers = 0;
        let mut positions = 0;
        for_range_positions(|_, m| {
            markers += usize::from(m);
            positions += 1;
        });
        assert_eq!((markers, positions), (18, 66));
    }
}
