//! Bit I/O with start codes and emulation prevention.
//!
//! Payload bits (everything between start codes) are written with *stuffing*:
//! after 22 consecutive 0 bits the writer inserts a 1, and the reader removes
//! it. The run is counted over every physical bit, start codes included, so
//! writer and reader always agree. A start code (`00 00 01 xx`, 23 zeros and
//! a 1, byte-aligned) therefore never appears inside payload.

/// After this many 0 bits in a row, a 1 is stuffed.
pub const STUFF_AFTER_ZEROS: u32 = 22;

#[derive(Clone, Debug, Default)]
pub struct BitWriter {
    bytes: Vec<u8>,
    cur: u8,
    nbits: u8,
    zero_run: u32,
    /// Physical bits written before `bytes` (for forks).
    base_bits: u64,
}

impl BitWriter {
    pub fn new() -> Self {
        Self::default()
    }

    /// Physical bits written so far.
    pub fn bit_len(&self) -> u64 {
        self.base_bits + self.bytes.len() as u64 * 8 + u64::from(self.nbits)
    }

    fn raw(&mut self, bit: bool) {
        self.cur = (self.cur << 1) | u8::from(bit);
        self.nbits += 1;
        if self.nbits == 8 {
            self.bytes.push(self.cur);
            self.cur = 0;
            self.nbits = 0;
        }
        self.zero_run = if bit { 0 } else { self.zero_run + 1 };
    }

    /// One payload bit (stuffed when it completes a run of 22 zeros).
    pub fn bit(&mut self, bit: bool) {
        self.raw(bit);
        if self.zero_run == STUFF_AFTER_ZEROS {
            self.raw(true);
        }
    }

    /// `n` payload bits of `value`, most significant first.
    pub fn bits(&mut self, value: u32, n: u32) {
        for i in (0..n).rev() {
            self.bit((value >> i) & 1 == 1);
        }
    }

    pub fn is_aligned(&self) -> bool {
        self.nbits == 0
    }

    /// `next_start_code()`: a 0 then 1s up to the byte boundary (at least
    /// one bit, as in MPEG-4 video).
    pub fn next_start_code(&mut self) {
        self.bit(false);
        while !self.is_aligned() {
            self.raw(true);
        }
    }

    /// A start code `00 00 01 code`; the writer must be byte-aligned.
    pub fn start_code(&mut self, code: u8) {
        debug_assert!(self.is_aligned());
        for b in [0u8, 0, 1, code] {
            for i in (0..8).rev() {
                self.raw((b >> i) & 1 == 1);
            }
        }
    }

    /// A writer that continues this one (same partial byte and zero run) into
    /// a fresh buffer, to try an encoding and keep it or drop it.
    pub fn fork(&self) -> BitWriter {
        BitWriter {
            bytes: Vec::new(),
            cur: self.cur,
            nbits: self.nbits,
            zero_run: self.zero_run,
            base_bits: self.base_bits + self.bytes.len() as u64 * 8,
        }
    }

    /// Takes over what `fork` wrote after this writer's state.
    pub fn join(&mut self, fork: BitWriter) {
        self.bytes.extend_from_slice(&fork.bytes);
        self.cur = fork.cur;
        self.nbits = fork.nbits;
        self.zero_run = fork.zero_run;
    }

    /// Takes the whole bytes written so far (to write them out); the
    /// partial byte, the zero run and the bit count stay.
    pub fn take_bytes(&mut self) -> Vec<u8> {
        self.base_bits += self.bytes.len() as u64 * 8;
        std::mem::take(&mut self.bytes)
    }

    /// The bytes; the writer must be byte-aligned (it is after a start code).
    #[cfg(test)]
    pub fn into_bytes(self) -> Vec<u8> {
        debug_assert!(self.is_aligned());
        self.bytes
    }
}

/// Why a read failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadFail {
    /// The data ended.
    End,
    /// 23 zeros in payload: a start code (or a bit error) where payload was
    /// expected.
    StartCode,
}

/// A position to come back to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Checkpoint {
    pos: u64,
    zero_run: u32,
}

#[derive(Clone, Debug)]
pub struct BitReader<B> {
    data: B,
    pos: u64,
    zero_run: u32,
}

impl BitReader<Vec<u8>> {
    /// Bytes that came after those so far.
    pub fn extend(&mut self, more: &[u8]) {
        self.data.extend_from_slice(more);
    }
}

impl<B: AsRef<[u8]>> BitReader<B> {
    pub fn new(data: B) -> Self {
        BitReader {
            data,
            pos: 0,
            zero_run: 0,
        }
    }

    /// Physical bit position.
    pub fn position(&self) -> u64 {
        self.pos
    }

    pub fn len_bits(&self) -> u64 {
        self.data.as_ref().len() as u64 * 8
    }

    pub fn at_end(&self) -> bool {
        self.pos >= self.len_bits()
    }

    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            pos: self.pos,
            zero_run: self.zero_run,
        }
    }

    pub fn restore(&mut self, c: Checkpoint) {
        self.pos = c.pos;
        self.zero_run = c.zero_run;
    }

    fn raw(&mut self) -> Result<bool, ReadFail> {
        let data = self.data.as_ref();
        let byte = *data.get((self.pos >> 3) as usize).ok_or(ReadFail::End)?;
        let bit = (byte >> (7 - (self.pos & 7))) & 1 == 1;
        self.pos += 1;
        self.zero_run = if bit { 0 } else { self.zero_run + 1 };
        Ok(bit)
    }

    /// One payload bit, with stuffing removed.
    pub fn bit(&mut self) -> Result<bool, ReadFail> {
        let bit = self.raw()?;
        if self.zero_run == STUFF_AFTER_ZEROS {
            let before = self.checkpoint();
            if !self.raw()? {
                self.restore(before);
                return Err(ReadFail::StartCode);
            }
        }
        Ok(bit)
    }

    /// `n` ≤ 22 payload bits at once, when that is certain to be plain: the
    /// bits are in the data and no run of zeros in them (counted on from the
    /// run before) reaches the stuffing length, so there is no stuffed bit
    /// to remove and no start code. `None` (and nothing read) otherwise; the
    /// caller then reads bit by bit, which finds the stuffing or the error.
    #[inline]
    pub fn plain_bits(&mut self, n: u32) -> Option<u32> {
        debug_assert!(n <= STUFF_AFTER_ZEROS);
        if n == 0 {
            return Some(0);
        }
        let data = self.data.as_ref();
        let byte = (self.pos >> 3) as usize;
        let window = data.get(byte..byte + 8)?;
        let word = u64::from_be_bytes(window.try_into().ok()?) << (self.pos & 7);
        // 8 bytes from a byte boundary hold at least 57 bits past `pos`.
        let chunk = (word >> (64 - n)) as u32;
        let leading_zeros = (chunk << (32 - n)).leading_zeros().min(n);
        // A run that reaches STUFF_AFTER_ZEROS can only start the chunk:
        // after a 1, fewer than n <= 22 bits remain.
        if self.zero_run + leading_zeros >= STUFF_AFTER_ZEROS {
            return None;
        }
        self.zero_run = if chunk == 0 {
            self.zero_run + n
        } else {
            chunk.trailing_zeros()
        };
        self.pos += u64::from(n);
        Some(chunk)
    }

    /// `n` ≤ 32 payload bits, most significant first.
    pub fn bits(&mut self, n: u32) -> Result<u32, ReadFail> {
        let mut v = 0u32;
        for _ in 0..n {
            v = (v << 1) | u32::from(self.bit()?);
        }
        Ok(v)
    }

    pub fn is_aligned(&self) -> bool {
        self.pos & 7 == 0
    }

    /// The code byte of a byte-aligned start code at the current position.
    fn start_code_here(&self) -> Option<u8> {
        if !self.is_aligned() {
            return None;
        }
        let i = (self.pos >> 3) as usize;
        match self.data.as_ref().get(i..i + 4) {
            Some([0, 0, 1, c]) => Some(*c),
            _ => None,
        }
    }

    /// Whether the stream ends inside a start code: what is left is the
    /// `next_start_code()` stuffing to the byte boundary (a 0 and 1s), then a
    /// proper prefix of `00 00 01 xx` (possibly empty after stuffing).
    pub fn ends_inside_a_start_code(&self) -> bool {
        let data = self.data.as_ref();
        if self.at_end() {
            return false;
        }
        if !self.is_aligned() {
            let byte = data[(self.pos >> 3) as usize];
            let left = 8 - (self.pos & 7) as u32;
            let tail = u32::from(byte) & ((1 << left) - 1);
            let stuffing = (1 << (left - 1)) - 1;
            if tail != stuffing {
                return false;
            }
        }
        let i = (self.pos.div_ceil(8) as usize).min(data.len());
        let rest = &data[i..];
        rest.len() < 4 && rest == &[0, 0, 1][..rest.len()]
    }

    /// If a start code follows, either right here (byte-aligned) or after
    /// `next_start_code()` stuffing (a 0 and 1s to the byte boundary),
    /// consumes it and returns its code byte. Otherwise leaves the position
    /// unchanged.
    pub fn take_start_code(&mut self) -> Option<u8> {
        let start = self.checkpoint();
        if let Some(c) = self.start_code_here() {
            self.consume_start_code();
            return Some(c);
        }
        let stuffed = (|| {
            if self.bit().ok()? {
                return None;
            }
            while !self.is_aligned() {
                if !self.raw().ok()? {
                    return None;
                }
            }
            self.start_code_here()
        })();
        match stuffed {
            Some(c) => {
                self.consume_start_code();
                Some(c)
            }
            None => {
                self.restore(start);
                None
            }
        }
    }

    fn consume_start_code(&mut self) {
        for _ in 0..32 {
            let _ = self.raw();
        }
    }

    /// Moves to the next byte-aligned start code (or the end), for resyncing
    /// after an error. Returns whether one was found.
    pub fn seek_start_code(&mut self) -> bool {
        let data = self.data.as_ref();
        let from = self.pos.div_ceil(8) as usize;
        let found = data
            .get(from..)
            .and_then(|tail| tail.windows(3).position(|w| w == [0, 0, 1]));
        match found {
            Some(i) => {
                self.pos = ((from + i) * 8) as u64;
                self.zero_run = 0;
                true
            }
            None => {
                self.pos = self.len_bits();
                false
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_zero_runs_are_stuffed_and_unstuffed() {
        let mut w = BitWriter::new();
        w.start_code(0xBA);
        w.bits(0, 30);
        w.bits(0, 30);
        w.bit(true);
        w.next_start_code();
        w.start_code(0xB1);
        let bytes = w.into_bytes();
        // No start code other than the two written.
        let codes = bytes.windows(3).filter(|w| *w == [0, 0, 1]).count();
        assert_eq!(codes, 2);
        let mut r = BitReader::new(&bytes[..]);
        assert_eq!(r.take_start_code(), Some(0xBA));
        assert_eq!(r.bits(30), Ok(0));
        assert_eq!(r.bits(30), Ok(0));
        assert_eq!(r.bit(), Ok(true));
        assert_eq!(r.take_start_code(), Some(0xB1));
        assert!(r.at_end());
    }

    #[test]
    fn reading_into_a_start_code_fails_cleanly() {
        let mut w = BitWriter::new();
        w.start_code(0xBA);
        w.bit(true);
        w.next_start_code();
        w.start_code(0xB1);
        let bytes = w.into_bytes();
        let mut r = BitReader::new(&bytes[..]);
        r.take_start_code();
        assert_eq!(r.bit(), Ok(true));
        let mut fail = None;
        for _ in 0..64 {
            if let Err(e) = r.bit() {
                fail = Some(e);
                break;
            }
        }
        assert_eq!(fail, Some(ReadFail::StartCode));
    }

    #[test]
    fn plain_bits_read_what_bit_by_bit_reads() {
        // Payload with zero runs of every length around the stuffing one.
        let mut w = BitWriter::new();
        w.start_code(0xBA);
        let mut payload = Vec::new();
        for i in 0..400u32 {
            let run = (i * 7) % 30;
            payload.extend(std::iter::repeat_n(false, run as usize));
            payload.push(true);
            payload.extend((0..(i % 5)).map(|k| (i >> k) & 1 == 1));
        }
        for &b in &payload {
            w.bit(b);
        }
        w.next_start_code();
        w.start_code(0xB1);
        let bytes = w.into_bytes();
        let mut r = BitReader::new(&bytes[..]);
        assert_eq!(r.take_start_code(), Some(0xBA));
        let (mut at, mut plain, mut i) = (0usize, 0, 0u32);
        while at < payload.len() {
            let n = (1 + (i * 5) % STUFF_AFTER_ZEROS).min((payload.len() - at) as u32);
            let want = payload[at..at + n as usize]
                .iter()
                .fold(0u32, |v, &b| (v << 1) | u32::from(b));
            let before = r.checkpoint();
            let got = match r.plain_bits(n) {
                Some(v) => {
                    plain += 1;
                    v
                }
                None => {
                    assert_eq!(r.checkpoint(), before, "a refused read reads nothing");
                    r.bits(n).unwrap()
                }
            };
            assert_eq!(got, want, "{n} bits at payload bit {at}");
            at += n as usize;
            i += 1;
        }
        assert!(plain > i / 2, "{plain} of {i} reads were plain");
        assert_eq!(r.take_start_code(), Some(0xB1));
        assert!(r.at_end());
    }

    #[test]
    fn fork_and_join_continue_the_stream() {
        let mut a = BitWriter::new();
        a.bits(0b101, 3);
        let mut f = a.fork();
        f.bits(0, 25);
        f.bits(0xFF, 5);
        a.join(f);
        let mut b = BitWriter::new();
        b.bits(0b101, 3);
        b.bits(0, 25);
        b.bits(0xFF, 5);
        assert_eq!(a.bit_len(), b.bit_len());
        a.next_start_code();
        b.next_start_code();
        assert_eq!(a.into_bytes(), b.into_bytes());
    }
}
