//! The adaptive arithmetic coder (the H.263 Annex E "SAC" coder as
//! `mpeg4-fba.md` §5.3 describes it): 16-bit registers, cumulative-frequency
//! models that start uniform and count every coded symbol, halving all
//! frequencies when the total reaches [`MAX_FREQUENCY`].
//!
//! The models keep the description's arithmetic (the same cumulative counts,
//! so the same code) but store the frequencies in a Fenwick tree, so that
//! coding a symbol costs O(log n) instead of the linear search and update
//! over the whole alphabet.

use super::bits::{BitReader, BitWriter, Checkpoint, ReadFail, STUFF_AFTER_ZEROS};

const TOP: u32 = 65535;
const Q1: u32 = 16384;
const Q2: u32 = 32768;
const Q3: u32 = 49152;

/// When a model's total count reaches this, every frequency is halved
/// (`(f + 1) / 2`). It keeps every symbol's share of a 16-bit interval at
/// least 1.
pub const MAX_FREQUENCY: u32 = 16383;

/// The largest alphabet one model codes. Larger alphabets (only with
/// `fap_quant` = 0) are split into a high and a low part ([`Coder`]).
pub const MAX_ALPHABET: u32 = 4096;

/// The decoder reads 16 bits at the start of a segment and one per
/// renormalisation, the encoder writes one per renormalisation plus two at
/// the flush: after a segment the decoder has read exactly this many bits
/// past its end, and steps back.
pub const DECODER_OVERREAD: u32 = 14;

/// An adaptive frequency model over `n` symbols.
#[derive(Clone, Debug)]
pub struct Model {
    freq: Vec<u32>,
    tree: Vec<u32>,
    total: u32,
    /// The highest power of two ≤ n, for the tree search.
    top_bit: usize,
}

impl Model {
    /// A uniform model (every frequency 1). `n` must be in 1..=MAX_ALPHABET.
    pub fn new(n: u32) -> Model {
        debug_assert!((1..=MAX_ALPHABET).contains(&n));
        let n = n as usize;
        // With every frequency 1, node i of the tree sums lowbit(i) of them.
        let tree = (0..=n).map(|i| (i & i.wrapping_neg()) as u32).collect();
        Model {
            freq: vec![1; n],
            tree,
            total: n as u32,
            top_bit: if n == 0 {
                0
            } else {
                1 << (usize::BITS - 1 - n.leading_zeros())
            },
        }
    }

    fn rebuild(&mut self) {
        let n = self.freq.len();
        self.tree.iter_mut().for_each(|t| *t = 0);
        for i in 1..=n {
            self.tree[i] += self.freq[i - 1];
            let j = i + (i & i.wrapping_neg());
            if j <= n {
                self.tree[j] += self.tree[i];
            }
        }
        self.total = self.freq.iter().sum();
    }

    /// Sum of the frequencies of symbols `0..s`.
    fn prefix(&self, s: usize) -> u32 {
        let mut i = s;
        let mut sum = 0;
        while i > 0 {
            sum += self.tree[i];
            i &= i - 1;
        }
        sum
    }

    /// The description's `cumul[s]`: the count of symbols ≥ `s`.
    fn cumul(&self, s: usize) -> u32 {
        self.total - self.prefix(s)
    }

    /// The symbol `s` with `prefix(s) < t <= prefix(s + 1)`, for 1 ≤ t ≤
    /// total, and `prefix(s)` (the tree nodes the descent steps over).
    fn find(&self, mut t: u32) -> (usize, u32) {
        let n = self.freq.len();
        let mut pos = 0;
        let mut below = 0;
        let mut step = self.top_bit;
        while step > 0 {
            let next = pos + step;
            if next <= n && self.tree[next] < t {
                pos = next;
                t -= self.tree[next];
                below += self.tree[next];
            }
            step >>= 1;
        }
        (pos, below)
    }

    fn update(&mut self, s: usize) {
        self.freq[s] += 1;
        self.total += 1;
        let n = self.freq.len();
        let mut i = s + 1;
        while i <= n {
            self.tree[i] += 1;
            i += i & i.wrapping_neg();
        }
        if self.total >= MAX_FREQUENCY {
            self.freq.iter_mut().for_each(|f| *f = f.div_ceil(2));
            self.rebuild();
        }
    }
}

/// A model for an alphabet of up to 2^24 symbols: one [`Model`], or for
/// alphabets over [`MAX_ALPHABET`] a high part (`symbol >> shift`) and a low
/// part (`symbol & (2^shift - 1)`), each adaptive.
#[derive(Clone, Debug)]
pub enum Coder {
    Single(Model),
    Split { shift: u32, high: Model, low: Model },
}

impl Coder {
    pub fn new(n: u64) -> Coder {
        let n = n.max(1);
        if n <= u64::from(MAX_ALPHABET) {
            return Coder::Single(Model::new(n as u32));
        }
        let shift = split_shift(n);
        Coder::Split {
            shift,
            high: Model::new((((n - 1) >> shift) + 1) as u32),
            low: Model::new(1 << shift),
        }
    }
}

/// Encodes one segment; [`flush`](Self::flush) ends it.
pub struct Encoder {
    low: u32,
    high: u32,
    opposite: u32,
}

impl Encoder {
    pub fn new() -> Self {
        Encoder {
            low: 0,
            high: TOP,
            opposite: 0,
        }
    }

    fn emit(&mut self, w: &mut BitWriter, bit: bool) {
        w.bit(bit);
        while self.opposite > 0 {
            w.bit(!bit);
            self.opposite -= 1;
        }
    }

    /// Codes the interval `[lo, hi)` of `total`.
    fn interval(&mut self, w: &mut BitWriter, lo: u32, hi: u32, total: u32) {
        let range = self.high - self.low + 1;
        self.high = self.low + range * hi / total - 1;
        self.low += range * lo / total;
        loop {
            if self.high < Q2 {
                self.emit(w, false);
            } else if self.low >= Q2 {
                self.emit(w, true);
                self.low -= Q2;
                self.high -= Q2;
            } else if self.low >= Q1 && self.high < Q3 {
                self.opposite += 1;
                self.low -= Q1;
                self.high -= Q1;
            } else {
                break;
            }
            self.low <<= 1;
            self.high = (self.high << 1) | 1;
        }
    }

    /// Codes `s` with an adaptive model and counts it.
    pub fn model(&mut self, w: &mut BitWriter, m: &mut Model, s: usize) {
        if m.freq.len() == 1 {
            // The whole interval: nothing to code, and counting changes no
            // probability.
            return;
        }
        let hi = m.cumul(s);
        let lo = hi - m.freq[s];
        self.interval(w, lo, hi, m.total);
        m.update(s);
    }

    /// Codes `s` of `n` equally likely symbols: what a fresh uniform model
    /// codes (intra values are coded once per fresh model).
    pub fn uniform(&mut self, w: &mut BitWriter, n: u64, s: u64) {
        if n == 1 {
            return;
        }
        if n <= u64::from(MAX_ALPHABET) {
            let n = n as u32;
            let s = s as u32;
            self.interval(w, n - s - 1, n - s, n);
        } else {
            let shift = split_shift(n);
            let high_n = ((n - 1) >> shift) + 1;
            self.uniform(w, high_n, s >> shift);
            self.uniform(w, 1 << shift, s & ((1 << shift) - 1));
        }
    }

    pub fn coder(&mut self, w: &mut BitWriter, c: &mut Coder, s: u64) {
        match c {
            Coder::Single(m) => self.model(w, m, s as usize),
            Coder::Split { shift, high, low } => {
                let shift = *shift;
                self.model(w, high, (s >> shift) as usize);
                self.model(w, low, (s & ((1 << shift) - 1)) as usize);
            }
        }
    }

    /// Ends the segment: two bits (and any pending opposite bits) that pin
    /// the code inside the final interval whatever follows.
    pub fn flush(mut self, w: &mut BitWriter) {
        self.opposite += 1;
        let bit = self.low >= Q1;
        self.emit(w, bit);
    }
}

/// The low part's bits for an alphabet of `n` > MAX_ALPHABET (≤ 2^24) symbols.
fn split_shift(n: u64) -> u32 {
    debug_assert!(n <= u64::from(MAX_ALPHABET) * u64::from(MAX_ALPHABET));
    let mut shift = 1;
    while (n - 1) >> shift >= u64::from(MAX_ALPHABET) {
        shift += 1;
    }
    shift
}

/// Why a segment could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArFail {
    /// The segment runs past the end of the data or into a start code.
    Truncated(ReadFail),
    /// The code left the coding interval: the data is corrupt.
    Corrupt,
}

/// Decodes one segment; [`finish`](Self::finish) steps back the look-ahead.
pub struct Decoder {
    low: u32,
    high: u32,
    code: u32,
    /// Bits taken from the reader (valid or not).
    taken: u32,
    /// Bits taken before the first failed read.
    valid: u32,
    fail: Option<ReadFail>,
    /// The reader's state before each of the last 16 reads, and `taken`
    /// then. A read takes at least one bit, so the last
    /// [`DECODER_OVERREAD`] bits start at or after the oldest.
    ring: [(Checkpoint, u32); 16],
    reads: u32,
}

impl Decoder {
    pub fn start<B: AsRef<[u8]>>(r: &mut BitReader<B>) -> Decoder {
        let mut d = Decoder {
            low: 0,
            high: TOP,
            code: 0,
            taken: 0,
            valid: 0,
            fail: None,
            ring: [(Checkpoint::default(), 0); 16],
            reads: 0,
        };
        d.code = d.next_bits(r, 16);
        d
    }

    /// The next `n` (1..=31) bits of the code; after a failed read, 0s.
    #[inline]
    fn next_bits<B: AsRef<[u8]>>(&mut self, r: &mut BitReader<B>, n: u32) -> u32 {
        self.ring[(self.reads & 15) as usize] = (r.checkpoint(), self.taken);
        self.reads += 1;
        self.taken += n;
        if self.fail.is_none()
            && n <= STUFF_AFTER_ZEROS
            && let Some(v) = r.plain_bits(n)
        {
            self.valid += n;
            return v;
        }
        // Bit by bit: the stuffing, the end and start codes.
        let mut v = 0;
        for _ in 0..n {
            let bit = match self.fail {
                Some(_) => 0,
                None => match r.bit() {
                    Ok(b) => {
                        self.valid += 1;
                        u32::from(b)
                    }
                    Err(e) => {
                        self.fail = Some(e);
                        0
                    }
                },
            };
            v = (v << 1) | bit;
        }
        v
    }

    /// The count `cum` with `cumul[s+1] <= cum < cumul[s]` for the coded `s`.
    fn target(&self, total: u32) -> Result<u32, ArFail> {
        if self.code < self.low || self.code > self.high {
            return Err(ArFail::Corrupt);
        }
        let range = self.high - self.low + 1;
        Ok(((self.code - self.low + 1) * total - 1) / range)
    }

    fn narrow<B: AsRef<[u8]>>(
        &mut self,
        r: &mut BitReader<B>,
        lo: u32,
        hi: u32,
        total: u32,
    ) -> Result<(), ArFail> {
        let range = self.high - self.low + 1;
        self.high = self.low + range * hi / total - 1;
        self.low += range * lo / total;
        if self.code < self.low || self.code > self.high {
            return Err(ArFail::Corrupt);
        }
        // The description's renormalisation shifts one bit at a time while
        // the interval lies in one half (E1, E2), then while it straddles
        // the middle within the middle half (E3); once an E3 shift happened
        // neither half can hold it. Both runs are counted and shifted at once.
        let same = (((self.low ^ self.high) << 16).leading_zeros()).min(16);
        let low = (self.low << same) & TOP;
        let high = ((self.high << same) | ((1u32 << same) - 1)) & TOP;
        // E3 while bit 14 of low is 1 and of high 0 (top bits 0 and 1):
        // each shift drops bit 14 and keeps the top bit.
        let straddle = ((low & !high & 0x7FFF) << 17).leading_ones();
        let ones = (1u32 << straddle) - 1;
        self.low = (low << straddle) & 0x7FFF;
        self.high = ((high << straddle) & 0x7FFF) | Q2 | ones;
        // One read for both runs (at most 16 + 15 bits).
        let n = same + straddle;
        if n > 0 {
            let bits = self.next_bits(r, n);
            let code = ((self.code << same) & TOP) | (bits >> straddle);
            self.code = (code & Q2) | ((code << straddle) & 0x7FFF) | (bits & ones);
        }
        Ok(())
    }

    pub fn model<B: AsRef<[u8]>>(
        &mut self,
        r: &mut BitReader<B>,
        m: &mut Model,
    ) -> Result<usize, ArFail> {
        if m.freq.len() == 1 {
            return Ok(0);
        }
        let cum = self.target(m.total)?;
        // cumul[s] = total - prefix(s): find s with prefix(s) < total - cum <= prefix(s+1).
        let (s, below) = m.find(m.total - cum);
        if s >= m.freq.len() {
            return Err(ArFail::Corrupt);
        }
        let hi = m.total - below;
        let lo = hi - m.freq[s];
        self.narrow(r, lo, hi, m.total)?;
        m.update(s);
        Ok(s)
    }

    pub fn uniform<B: AsRef<[u8]>>(&mut self, r: &mut BitReader<B>, n: u64) -> Result<u64, ArFail> {
        if n <= 1 {
            return Ok(0);
        }
        if n <= u64::from(MAX_ALPHABET) {
            let n = n as u32;
            let cum = self.target(n)?;
            let s = n - 1 - cum;
            self.narrow(r, n - s - 1, n - s, n)?;
            Ok(u64::from(s))
        } else {
            let shift = split_shift(n);
            let high_n = ((n - 1) >> shift) + 1;
            let high = self.uniform(r, high_n)?;
            let low = self.uniform(r, 1 << shift)?;
            let s = (high << shift) | low;
            if s >= n {
                return Err(ArFail::Corrupt);
            }
            Ok(s)
        }
    }

    pub fn coder<B: AsRef<[u8]>>(
        &mut self,
        r: &mut BitReader<B>,
        c: &mut Coder,
    ) -> Result<u64, ArFail> {
        match c {
            Coder::Single(m) => self.model(r, m).map(|s| s as u64),
            Coder::Split { shift, high, low } => {
                let shift = *shift;
                let h = self.model(r, high)? as u64;
                let l = self.model(r, low)? as u64;
                Ok((h << shift) | l)
            }
        }
    }

    /// Ends the segment: puts the reader just after the encoder's flush bits.
    pub fn finish<B: AsRef<[u8]>>(self, r: &mut BitReader<B>) -> Result<(), ArFail> {
        let keep = self.taken - DECODER_OVERREAD;
        if keep > self.valid {
            return Err(ArFail::Truncated(self.fail.unwrap_or(ReadFail::End)));
        }
        // The latest read that started at or before `keep`; its bits up to
        // `keep` were valid, so reading them again gives the same.
        let oldest = self.reads.saturating_sub(16);
        for i in (oldest..self.reads).rev() {
            let (at, taken) = self.ring[(i & 15) as usize];
            if taken <= keep {
                r.restore(at);
                r.bits(keep - taken).map_err(ArFail::Truncated)?;
                return Ok(());
            }
        }
        // Every read takes a bit or more, so the last DECODER_OVERREAD bits
        // span at most that many reads, all in the ring.
        debug_assert!(false, "the read at bit {keep} left the ring");
        Err(ArFail::Corrupt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(alphabet: u64, symbols: &[u64], adaptive: bool) {
        let mut w = BitWriter::new();
        w.bits(0b1011, 4);
        let mut e = Encoder::new();
        let mut c = Coder::new(alphabet);
        for &s in symbols {
            if adaptive {
                e.coder(&mut w, &mut c, s);
            } else {
                e.uniform(&mut w, alphabet, s);
            }
        }
        e.flush(&mut w);
        w.bits(0x2A5, 10);
        w.next_start_code();
        w.start_code(0xB1);
        let bytes = w.into_bytes();
        let mut r = BitReader::new(&bytes[..]);
        assert_eq!(r.bits(4), Ok(0b1011));
        let mut d = Decoder::start(&mut r);
        let mut c = Coder::new(alphabet);
        for &s in symbols {
            let got = if adaptive {
                d.coder(&mut r, &mut c).unwrap()
            } else {
                d.uniform(&mut r, alphabet).unwrap()
            };
            assert_eq!(got, s);
        }
        d.finish(&mut r).unwrap();
        assert_eq!(
            r.bits(10),
            Ok(0x2A5),
            "the decoder ends where the encoder's flush did"
        );
        assert_eq!(r.take_start_code(), Some(0xB1));
    }

    #[test]
    fn symbols_round_trip_in_every_alphabet_size() {
        for n in [1u64, 2, 3, 15, 121, 721, 3721, 4096, 4097, 632_401] {
            let syms: Vec<u64> = (0..300u64).map(|i| (i * i * 7919 + i) % n).collect();
            round_trip(n, &syms, true);
            round_trip(n, &syms, false);
            round_trip(n, &[], true);
            let skewed: Vec<u64> = (0..5000u64)
                .map(|i| if i % 17 == 0 { n - 1 } else { n / 2 })
                .collect();
            round_trip(n, &skewed, true);
        }
    }

    #[test]
    fn fenwick_model_matches_the_linear_description() {
        let mut m = Model::new(37);
        let mut freq = [1u32; 37];
        for i in 0..20_000usize {
            let s = (i * 31 + i / 7) % 37;
            let cumul: Vec<u32> = (0..=37).map(|k| freq[k..].iter().sum()).collect();
            for (k, c) in cumul.iter().enumerate().take(37) {
                assert_eq!(m.cumul(k), *c);
            }
            m.update(s);
            freq[s] += 1;
            if freq.iter().sum::<u32>() >= MAX_FREQUENCY {
                freq.iter_mut().for_each(|f| *f = f.div_ceil(2));
            }
        }
    }

    #[test]
    fn the_coder_spends_what_the_model_predicts() {
        let mut w = BitWriter::new();
        let mut e = Encoder::new();
        let mut m = Model::new(121);
        let mut ideal = 0.0f64;
        for i in 0..2000 {
            let s = if i % 50 == 0 { 3 } else { 60 };
            ideal += (f64::from(m.total) / f64::from(m.freq[s])).log2();
            e.model(&mut w, &mut m, s);
        }
        e.flush(&mut w);
        let bits = w.bit_len() as f64;
        assert!(bits < 2000.0, "{bits} bits: under one bit a symbol");
        assert!(
            (bits - ideal).abs() < 24.0,
            "{bits} bits for an ideal {ideal:.1}"
        );
    }
}
