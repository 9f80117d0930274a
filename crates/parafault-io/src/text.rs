//! Where [`crate::map::RowText`] writes a CSV row: [`Line`], a fixed buffer written by
//! constant-size copies (one bounds check against a constant each, the cursor in a
//! register, no capacity check or length update of a `Vec` per cell, no `memcpy` call)
//! and appended to the output once per row; or, for a line longer than that buffer,
//! [`Grow`], the output `Vec` itself. [`Out`] is the interface both give the row's
//! cells, so a line is written by one code and the two give the same bytes.
//!
//! Every copy of [`Line`] writes `K` bytes (a constant) at the cursor and then advances
//! it by the length of the piece (at most `K`): the bytes past the piece are overwritten
//! by the next piece or never appended. The buffer holds [`LINE`] bytes, more than the
//! longest line of the map's columns (about 400 bytes: x 24, `,y,phi` 50,
//! `,z,roll,pitch` 75, the measures and counts, `--limits`, three `--modes` and the
//! `--wrench` cells), plus [`WIDEST`] bytes so that a copy at a position below [`LINE`]
//! stays inside: the copies need no bounds check. A longer line is refused whole, and
//! the caller writes it again by [`Grow`].

/// Bytes of the buffer of [`Line`].
pub(crate) const LINE: usize = 512;

/// The widest constant-size copy of [`Line`] (the `,y,phi` cell; a text's two copies
/// reach 32 bytes past the cursor).
pub(crate) const WIDEST: usize = 64;

/// Lines up to this length are appended by one constant-size copy (inlined moves), then
/// the tail cut.
const SHORT_LINE: usize = 128;

/// The pieces of a CSV line.
pub(crate) trait Out {
    /// Writes the first `len` bytes (`<= K`) of `s`.
    fn put<const K: usize>(&mut self, s: &[u8; K], len: usize);

    /// Writes `s` (a float's or an integer's text).
    fn text(&mut self, s: &[u8]);

    /// Writes one byte.
    #[inline(always)]
    fn byte(&mut self, c: u8) {
        self.put::<1>(&[c], 1);
    }

    /// Writes the decimal text of `n` (as `itoa`), one or two digits directly.
    #[inline(always)]
    fn count(&mut self, n: u32) {
        if n < 10 {
            self.put::<1>(&[b'0' + n as u8], 1);
        } else if n < 100 {
            self.put::<2>(&[b'0' + (n / 10) as u8, b'0' + (n % 10) as u8], 2);
        } else {
            self.text(itoa::Buffer::new().format(n).as_bytes());
        }
    }

    /// Writes `,true` or `,false`.
    #[inline(always)]
    fn flag(&mut self, b: bool) {
        if b {
            self.put::<8>(b",true\0\0\0", 5);
        } else {
            self.put::<8>(b",false\0\0", 6);
        }
    }
}

/// A line written into a fixed buffer (the formatter's, reused): pieces at positions
/// below [`LINE`], so no copy of up to [`WIDEST`] bytes leaves the buffer and none needs
/// a bounds check; a line of [`LINE`] bytes or more (its cursor reached it: the cursor
/// only grows) is refused whole by [`Line::append_to`].
pub(crate) struct Line<'a> {
    b: &'a mut [u8; LINE + WIDEST],
    /// Bytes written.
    n: usize,
}

impl<'a> Line<'a> {
    /// An empty line in `b`.
    #[inline(always)]
    pub(crate) fn new(b: &'a mut [u8; LINE + WIDEST]) -> Self {
        Line { b, n: 0 }
    }

    /// Appends the line to `l` and returns `true`; a short line by one constant-size
    /// copy of [`SHORT_LINE`] bytes and the tail cut, a longer one by its length.
    /// Returns `false`, appending nothing, for a line of [`LINE`] bytes or more (a piece
    /// may have been written at its position modulo [`LINE`]; below, none was).
    #[inline(always)]
    pub(crate) fn append_to(&self, l: &mut Vec<u8>) -> bool {
        let n = self.n;
        if n <= SHORT_LINE {
            let at = l.len();
            l.extend_from_slice(&self.b[..SHORT_LINE]);
            l.truncate(at + n);
            true
        } else if n < LINE {
            l.extend_from_slice(&self.b[..n]);
            true
        } else {
            false
        }
    }

    /// The position of the next piece: the cursor, taken modulo [`LINE`] (a power of
    /// two) so that a piece of up to [`WIDEST`] bytes is inside the buffer whatever the
    /// cursor (past [`LINE`], the line is refused anyway).
    #[inline(always)]
    fn at(&self) -> usize {
        self.n & (LINE - 1)
    }
}

impl Out for Line<'_> {
    #[inline(always)]
    fn put<const K: usize>(&mut self, s: &[u8; K], len: usize) {
        let at = self.at();
        if let Some(d) = self.b.get_mut(at..at + K) {
            if let Ok(d) = <&mut [u8; K]>::try_from(d) {
                *d = *s;
            }
        }
        self.n += len;
    }

    /// `s` of 4 to 32 bytes by two overlapping constant-size copies.
    #[inline(always)]
    fn text(&mut self, s: &[u8]) {
        let n = s.len();
        let at = self.at();
        if n <= 32 {
            if let Some(d) = self.b.get_mut(at..at + 32) {
                if n >= 16 {
                    copy_fixed::<16>(d, s, 0);
                    copy_fixed::<16>(d, s, n - 16);
                } else if n >= 8 {
                    copy_fixed::<8>(d, s, 0);
                    copy_fixed::<8>(d, s, n - 8);
                } else if n >= 4 {
                    copy_fixed::<4>(d, s, 0);
                    copy_fixed::<4>(d, s, n - 4);
                } else if let Some(d) = d.get_mut(..n) {
                    d.copy_from_slice(s);
                }
            }
        } else if let Some(d) = self.b.get_mut(at..at + n) {
            d.copy_from_slice(s);
        } else {
            // does not fit: the line is longer than the buffer (refused)
            self.n = LINE;
        }
        self.n += n;
    }
}

/// A line written straight into the output (a line longer than [`Line`] holds).
pub(crate) struct Grow<'a>(pub(crate) &'a mut Vec<u8>);

impl Out for Grow<'_> {
    fn put<const K: usize>(&mut self, s: &[u8; K], len: usize) {
        self.0.extend_from_slice(&s[..len.min(K)]);
    }

    fn text(&mut self, s: &[u8]) {
        self.0.extend_from_slice(s);
    }
}

/// Copies `s[from .. from + K]` to `d[from .. from + K]` (`K` constant: no `memcpy`
/// call); nothing when either is too short.
#[inline(always)]
pub(crate) fn copy_fixed<const K: usize>(d: &mut [u8], s: &[u8], from: usize) {
    if let (Some(d), Some(s)) = (d.get_mut(from..from + K), s.get(from..from + K)) {
        if let (Ok(d), Ok(s)) = (<&mut [u8; K]>::try_from(d), <&[u8; K]>::try_from(s)) {
            *d = *s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn appended(line: &Line) -> Vec<u8> {
        let mut l = b"pre".to_vec();
        assert!(line.append_to(&mut l));
        assert_eq!(&l[..3], b"pre");
        l[3..].to_vec()
    }

    /// The same pieces written into `out`.
    fn pieces(out: &mut impl Out, lead: &[u8], text: &[u8], n: u32) {
        out.text(lead);
        out.text(text);
        out.byte(b'\n');
        out.count(n);
        out.flag(n.is_multiple_of(2));
        out.put::<8>(b",,\0\0\0\0\0\0", 2);
        out.count(n);
    }

    #[test]
    fn texts_counts_and_flags_give_the_bytes_of_extend_and_itoa() {
        let text: Vec<u8> = (0..40u8).map(|k| b'a' + k % 26).collect();
        let counts: Vec<u32> = (0..300).chain([999, 1000, 12345, u32::MAX]).collect();
        let mut buf = [0u8; LINE + WIDEST];
        for pre in [
            0, 1, 7, 30, 127, 128, 200, 440, 470, 480, 490, 495, 505, 511, 512,
        ] {
            for n in 0..=40 {
                let count = counts[(pre * 41 + n) % counts.len()];
                let lead: Vec<u8> = (0..pre).map(|k| b'A' + (k % 26) as u8).collect();
                let f = if count.is_multiple_of(2) {
                    ",true"
                } else {
                    ",false"
                };
                let want = [
                    lead.clone(),
                    text[..n].to_vec(),
                    format!("\n{count}{f},,{count}").into_bytes(),
                ]
                .concat();
                let mut grown = Vec::new();
                pieces(&mut Grow(&mut grown), &lead, &text[..n], count);
                assert_eq!(grown, want, "pre {pre} n {n}");
                let mut line = Line::new(&mut buf);
                pieces(&mut line, &lead, &text[..n], count);
                // a line that fits with the widest copies is appended; one that does
                // not is refused whole
                let mut l = b"pre".to_vec();
                if line.append_to(&mut l) {
                    assert_eq!(&l[3..], want, "pre {pre} n {n}");
                } else {
                    assert_eq!(l, b"pre");
                    assert!(want.len() >= LINE, "pre {pre} n {n}: {}", want.len());
                }
                assert_eq!(want.len() < LINE, line.append_to(&mut Vec::new()));
            }
        }
    }

    #[test]
    fn a_new_line_starts_empty_in_a_used_buffer() {
        let mut buf = [b'z'; LINE + WIDEST];
        let mut line = Line::new(&mut buf);
        line.put::<8>(b",true,\0\0", 6);
        assert_eq!(appended(&line), b",true,");
        let line = Line::new(&mut buf);
        assert_eq!(appended(&line), b"");
    }

    use crate::map::{Row, RowText};
    use parafault::map::{ModeResult, PoseResult, WrenchResult};

    use crate::test_rng::Rng;

    /// Random pieces of rows for these tests.
    impl Rng {
        /// Floats of every kind: the texts of every length and form (fixed and
        /// exponent notation, subnormals, signed zeros, infinities, NaN).
        fn float(&mut self) -> f64 {
            const SPECIAL: [f64; 22] = [
                0.0,
                -0.0,
                1.0,
                -1.5,
                0.1 + 0.2,
                1.0 / 3.0,
                5e-324,
                -2.2250738585072014e-308,
                f64::MIN_POSITIVE,
                f64::MAX,
                f64::MIN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                1e16,
                1e22,
                f64::from_bits(0x4341_c379_37e0_7fff), // 9.999999999999998e15
                1e-5,
                123456789012345680.0,
                0.004800180485399673,
                -0.5235987755982988,
                2e-300,
            ];
            match self.below(4) {
                0 => SPECIAL[self.below(SPECIAL.len() as u64) as usize],
                1 => f64::from_bits(self.next()),
                // the map's measures: (0, 1), about 17 digits
                2 => (self.next() >> 11) as f64 / (1u64 << 53) as f64,
                _ => {
                    let e = self.below(40) as i32 - 20;
                    (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi(e)
                }
            }
        }

        fn count(&mut self) -> u32 {
            match self.below(5) {
                0 => self.below(10) as u32,
                1 => self.below(100) as u32,
                2 => self.below(100_000) as u32,
                3 => u32::MAX - self.below(3) as u32,
                _ => self.next() as u32,
            }
        }

        fn mode(&mut self) -> Option<ModeResult> {
            (self.below(4) != 0).then(|| ModeResult {
                n_full: self.count(),
                tolerant: self.below(2) == 0,
            })
        }

        fn row(&mut self) -> Row {
            let reachable = self.below(5) != 0;
            let wrench = (self.below(4) != 0).then(|| WrenchResult {
                feasible: self.below(2) == 0,
                scale: (self.below(3) != 0).then(|| self.float()),
                modes: [self.mode(), self.mode(), self.mode()],
            });
            Row {
                x: self.float(),
                y: self.float(),
                phi: self.float(),
                zrp: [self.float(), self.float(), self.float()],
                r: PoseResult {
                    reachable,
                    worst_sigma_min: self.float(),
                    min_relative_manipulability: self.float(),
                    n_full: self.count(),
                    all_single_full: self.below(2) == 0,
                    n_full_limited: (self.below(3) != 0).then(|| self.count()),
                    min_scale: (self.below(3) != 0).then(|| self.float()),
                    all_single_full_limited: (self.below(3) != 0).then(|| self.below(2) == 0),
                    modes: [self.mode(), self.mode(), self.mode()],
                    wrench,
                },
            }
        }
    }

    /// The line of `row` from the text of each cell (zmij's `format` of each float, the
    /// `Display` of each integer and bool) joined by commas: the columns of
    /// `columns_full` in the order and with the empty cells the map's CSV has always had.
    fn reference(
        row: &Row,
        limits: bool,
        modes: usize,
        zrp: bool,
        wrench: Option<usize>,
    ) -> String {
        let f = |v: f64| zmij::Buffer::new().format(v).to_string();
        let opt = |v: Option<String>| v.unwrap_or_default();
        let mut c = vec![f(row.x), f(row.y), f(row.phi)];
        if zrp {
            c.extend(row.zrp.map(f));
        }
        let r = &row.r;
        let pairs = |c: &mut Vec<String>, m: &[Option<ModeResult>], n: usize| {
            for m in m.iter().take(n) {
                match m {
                    Some(m) => c.extend([m.n_full.to_string(), m.tolerant.to_string()]),
                    None => c.extend([String::new(), String::new()]),
                }
            }
        };
        if r.reachable {
            c.extend([
                "true".to_string(),
                f(r.worst_sigma_min),
                f(r.min_relative_manipulability),
                r.n_full.to_string(),
                r.all_single_full.to_string(),
            ]);
            if limits {
                c.extend([
                    opt(r.n_full_limited.map(|n| n.to_string())),
                    opt(r.min_scale.map(f)),
                    opt(r.all_single_full_limited.map(|b| b.to_string())),
                ]);
            }
            pairs(&mut c, &r.modes, modes);
        } else {
            c.push("false".to_string());
            let empty = 4 + if limits { 3 } else { 0 } + 2 * modes;
            c.extend(std::iter::repeat_n(String::new(), empty));
        }
        if let Some(n) = wrench {
            match r.wrench.filter(|_| r.reachable) {
                Some(w) => {
                    c.extend([w.feasible.to_string(), opt(w.scale.map(f))]);
                    pairs(&mut c, &w.modes, n);
                }
                None => c.extend(std::iter::repeat_n(String::new(), 2 + 2 * n)),
            }
        }
        c.join(",") + "\n"
    }

    #[test]
    fn row_text_gives_the_line_of_the_cells_texts_on_random_rows_of_every_column_set() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for limits in [false, true] {
            // 250: unreachable lines longer than the buffer (`RowText::format_long`)
            for modes in [0, 1, 2, 3, 4, 250] {
                for zrp in [false, true] {
                    for wrench in [None, Some(0), Some(modes), Some(3)] {
                        let mut fmt = RowText::with_zrp(limits, modes, zrp).with_wrench(wrench);
                        let mut out = b"head".to_vec();
                        let mut want = "head".to_string();
                        for k in 0..600 {
                            let mut row = rng.row();
                            // grid rows: y and phi repeat, x comes back at its index
                            if k % 7 != 0 {
                                row.y = 0.125;
                                row.phi = -0.5235987755982988;
                            }
                            let ix = rng.below(6) as usize;
                            if k % 3 == 0 {
                                row.x = [0.5, -1.4924812030075187, 1e-7, 3.0, 0.0, -0.0][ix];
                            }
                            let line = reference(&row, limits, modes, zrp, wrench);
                            match k % 3 {
                                0 => fmt.format_at(ix, &row, &mut out),
                                1 => fmt.format_at(crate::map::X_CACHE + ix, &row, &mut out),
                                _ => fmt.format(&row, &mut out),
                            }
                            want.push_str(&line);
                            assert_eq!(
                                String::from_utf8_lossy(&out[out.len() - line.len()..]),
                                line,
                                "limits {limits} modes {modes} zrp {zrp} wrench {wrench:?}"
                            );
                        }
                        assert_eq!(String::from_utf8_lossy(&out), want);
                    }
                }
            }
        }
    }
}
