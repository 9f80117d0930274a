//! The exact sum of `f64` values ([`ExactSum`]): a fixed-point integer over enough limbs
//! for every finite float, so that sums of the same values in any order, and merges of
//! partial sums, are the same number to the last bit. The histogram means of a map's
//! statistics ([`super::accum::Histogram`]) are sums of this kind, which is why a map
//! merged from parts in any order has the statistics of a single run.

use serde::Serialize;

use super::accum::Words;

/// Limbs of an [`ExactSum`]: every finite `f64` is an integer multiple of 2^-1074 below
/// 2^1024, so 2098 bits hold one, 64 more hold the sum of 2^64 of them, and a sign bit:
/// 34 x 64 = 2176 bits.
const LIMBS: usize = 34;

/// Buckets of the pending sums of an [`ExactSum`]: one per sign and biased exponent of
/// an `f64` (its top 12 bits).
const BUCKETS: usize = 1 << 12;

/// Adds an [`ExactSum`] holds in its pending buckets before it carries them into its
/// limbs: each adds a mantissa below 2^53 to one `u64`, so 2^11 of them stay below 2^64.
const PENDING: u32 = 1 << 11;

/// The exact sum of `f64` values: a fixed-point integer in units of 2^-1074 (the smallest
/// subnormal), in two's complement over 34 64-bit limbs, so that adding is
/// associative and commutative: the sum of the same values in any order, and any merge
/// of partial sums, is the same integer to the last bit. Non-finite values (never added
/// by a map: its measures are finite) are kept apart, in an `f64` whose IEEE sum of
/// infinities and NaNs is itself order independent.
///
/// [`ExactSum::add`] does not carry through the limbs at every value: it adds the
/// mantissa into one `u64` per sign and exponent (exact: the 2^11 values between two
/// carries cannot overflow it) and carries those into the limbs every 2^11 adds. Every reading (value, words, equality, hash, merge) sees the carried sum, the
/// same integer as a carry per add.
#[derive(Clone)]
pub struct ExactSum {
    limbs: [u64; LIMBS],
    /// The sum of the non-finite values added (bits; 0.0 when none).
    special: u64,
    /// Per sign and biased exponent (the top 12 bits of the value), the sum of the
    /// mantissas (with the implicit bit) of the values added since the last carry.
    pending: Box<[u64; BUCKETS]>,
    /// Bit g: buckets `64 g .. 64 g + 64` may hold a pending sum.
    touched: u64,
    /// Values added to `pending` since the last carry (below [`PENDING`]).
    n_pending: u32,
}

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum {
            limbs: [0; LIMBS],
            special: 0f64.to_bits(),
            pending: Box::new([0; BUCKETS]),
            touched: 0,
            n_pending: 0,
        }
    }
}

impl PartialEq for ExactSum {
    fn eq(&self, o: &ExactSum) -> bool {
        self.special == o.special && self.carried() == o.carried()
    }
}

impl Eq for ExactSum {}

impl std::hash::Hash for ExactSum {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.carried().hash(h);
        self.special.hash(h);
    }
}

impl std::fmt::Debug for ExactSum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExactSum")
            .field("value", &self.value())
            .field("limbs", &self.carried())
            .field("special", &f64::from_bits(self.special))
            .finish()
    }
}

impl ExactSum {
    /// Adds `x` exactly.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let bits = x.to_bits();
        // sign and biased exponent: the bucket
        let top = (bits >> 52) as usize;
        let exp = top & 0x7ff;
        if exp == 0x7ff {
            self.special = (f64::from_bits(self.special) + x).to_bits();
            return;
        }
        // the mantissa, with the implicit bit of a normal value
        let m = (bits & ((1u64 << 52) - 1)) | (u64::from(exp != 0) << 52);
        if let Some(slot) = self.pending.get_mut(top) {
            *slot += m;
        }
        self.touched |= 1 << (top / 64);
        self.n_pending += 1;
        if self.n_pending >= PENDING {
            self.carry();
        }
    }

    /// Adds the integer `v` exactly: as its high and low 32 bits, each an exact `f64`
    /// (the same fixed-point integer as adding `v` ones, or any integers summing to `v`).
    pub fn add_integer(&mut self, v: u64) {
        let (hi, lo) = (v >> 32 << 32, v & 0xffff_ffff);
        if hi != 0 {
            self.add(hi as f64);
        }
        if lo != 0 {
            self.add(lo as f64);
        }
    }

    /// Carries the pending sums into the limbs.
    #[cold]
    #[inline(never)]
    fn carry(&mut self) {
        carry_and_clear(&mut self.limbs, &mut self.pending, self.touched);
        self.touched = 0;
        self.n_pending = 0;
    }

    /// The limbs with the pending sums carried in.
    fn carried(&self) -> [u64; LIMBS] {
        let mut limbs = self.limbs;
        carry_into(&mut limbs, &self.pending, self.touched);
        limbs
    }

    /// Adds the two words `w` at limbs `limb`, `limb + 1`, carrying upwards (modulo
    /// 2^2176: two's complement). `limb` is at most 2045 / 64 = 31, so both are limbs.
    fn add_at(limbs: &mut [u64; LIMBS], limb: usize, w: [u64; 2]) {
        let (s0, c0) = limbs[limb].overflowing_add(w[0]);
        limbs[limb] = s0;
        let (s1, c1) = limbs[limb + 1].overflowing_add(w[1]);
        let (s1, c2) = s1.overflowing_add(u64::from(c0));
        limbs[limb + 1] = s1;
        let mut carry = c1 || c2;
        for slot in limbs.iter_mut().skip(limb + 2) {
            if !carry {
                break;
            }
            (*slot, carry) = slot.overflowing_add(1);
        }
    }

    /// Subtracts the two words `w` at limbs `limb`, `limb + 1`, borrowing upwards.
    fn sub_at(limbs: &mut [u64; LIMBS], limb: usize, w: [u64; 2]) {
        let (s0, b0) = limbs[limb].overflowing_sub(w[0]);
        limbs[limb] = s0;
        let (s1, b1) = limbs[limb + 1].overflowing_sub(w[1]);
        let (s1, b2) = s1.overflowing_sub(u64::from(b0));
        limbs[limb + 1] = s1;
        let mut borrow = b1 || b2;
        for slot in limbs.iter_mut().skip(limb + 2) {
            if !borrow {
                break;
            }
            (*slot, borrow) = slot.overflowing_sub(1);
        }
    }

    /// Adds another exact sum (exactly).
    pub fn merge(&mut self, o: &ExactSum) {
        let mut carry = 0u64;
        for (a, &b) in self.limbs.iter_mut().zip(&o.carried()) {
            let (s1, c1) = a.overflowing_add(b);
            let (s2, c2) = s1.overflowing_add(carry);
            *a = s2;
            carry = u64::from(c1) + u64::from(c2);
        }
        if o.special != 0f64.to_bits() {
            self.special = (f64::from_bits(self.special) + f64::from_bits(o.special)).to_bits();
        }
    }

    /// The sum as the nearest `f64` (ties to even; inf past `f64::MAX`; the IEEE sum of
    /// the non-finite values when any was added). Below 2^-1022 (a subnormal sum) the
    /// result may be one unit in the last place from the nearest; it is the same for the
    /// same values in any order in every case.
    pub fn value(&self) -> f64 {
        let special = f64::from_bits(self.special);
        if special != 0.0 {
            return special;
        }
        let mut mag = self.carried();
        let negative = mag[LIMBS - 1] >> 63 == 1;
        if negative {
            // two's complement: invert and add one
            let mut carry = 1u64;
            for w in mag.iter_mut() {
                let (s, c) = (!*w).overflowing_add(carry);
                *w = s;
                carry = u64::from(c);
            }
        }
        let Some(top_limb) = mag.iter().rposition(|&w| w != 0) else {
            return 0.0;
        };
        // the highest set bit and the 64 bits below it from there, the rest as a sticky bit
        let top = 64 * top_limb + 63 - mag[top_limb].leading_zeros() as usize;
        let v = if top < 64 {
            scale(mag[0] as f64, -1074)
        } else {
            let lo_bit = top - 63;
            let (l, off) = (lo_bit / 64, lo_bit % 64);
            let mut w = mag[l] >> off;
            if off > 0 {
                w |= mag[l + 1] << (64 - off);
            }
            let rest_nonzero =
                mag[..l].iter().any(|&x| x != 0) || (off > 0 && mag[l] & ((1u64 << off) - 1) != 0);
            w |= u64::from(rest_nonzero);
            scale(w as f64, lo_bit as i32 - 1074)
        };
        if negative {
            -v
        } else {
            v
        }
    }

    /// The sum as words (limbs, then the bits of the non-finite sum), for
    /// [`MapStats::encode`].
    pub(super) fn encode(&self, w: &mut Vec<u64>) {
        w.extend_from_slice(&self.carried());
        w.push(self.special);
    }

    pub(super) fn decode(w: &mut Words<'_>) -> Option<Self> {
        let mut s = ExactSum::default();
        for l in s.limbs.iter_mut() {
            *l = w.next()?;
        }
        s.special = w.next()?;
        Some(s)
    }
}

/// Carries the pending sums of the groups `touched` into `limbs` ([`carry_into`]) and
/// clears them.
#[cold]
#[inline(never)]
fn carry_and_clear(limbs: &mut [u64; LIMBS], pending: &mut [u64; BUCKETS], touched: u64) {
    carry_into(limbs, pending, touched);
    for g in Groups(touched) {
        if let Some(b) = pending.get_mut(64 * g..64 * g + 64) {
            b.fill(0);
        }
    }
}

/// [`ExactSum::add`] over a run of values with the sum's pending state (touched groups,
/// adds since the carry) in locals, written back by [`RunSum::finish`]: the same
/// buckets, carries and limbs as an [`ExactSum::add`] per value.
pub(super) struct RunSum<'a> {
    limbs: &'a mut [u64; LIMBS],
    special: &'a mut u64,
    pending: &'a mut [u64; BUCKETS],
    touched_at: &'a mut u64,
    n_at: &'a mut u32,
    touched: u64,
    n: u32,
}

impl<'a> RunSum<'a> {
    pub(super) fn new(s: &'a mut ExactSum) -> Self {
        let ExactSum {
            limbs,
            special,
            pending,
            touched,
            n_pending,
        } = s;
        RunSum {
            touched: *touched,
            n: *n_pending,
            limbs,
            special,
            pending,
            touched_at: touched,
            n_at: n_pending,
        }
    }

    /// [`ExactSum::add`] of `x`.
    #[inline(always)]
    pub(super) fn add(&mut self, x: f64) {
        let bits = x.to_bits();
        let top = (bits >> 52) as usize;
        let exp = top & 0x7ff;
        if exp == 0x7ff {
            *self.special = (f64::from_bits(*self.special) + x).to_bits();
            return;
        }
        let m = (bits & ((1u64 << 52) - 1)) | (u64::from(exp != 0) << 52);
        if let Some(slot) = self.pending.get_mut(top) {
            *slot += m;
        }
        self.touched |= 1 << (top / 64);
        self.n += 1;
        if self.n >= PENDING {
            carry_and_clear(self.limbs, self.pending, self.touched);
            self.touched = 0;
            self.n = 0;
        }
    }

    pub(super) fn finish(self) {
        *self.touched_at = self.touched;
        *self.n_at = self.n;
    }
}

/// The set bits of a word, lowest first.
struct Groups(u64);

impl Iterator for Groups {
    type Item = usize;
    fn next(&mut self) -> Option<usize> {
        if self.0 == 0 {
            return None;
        }
        let g = self.0.trailing_zeros() as usize;
        self.0 &= self.0 - 1;
        Some(g)
    }
}

/// Adds the pending sums of an [`ExactSum`] (per sign and biased exponent, in the groups
/// of 64 buckets `touched`) into `limbs`, exactly (two's complement, as a carry per value
/// would): the sum `s` of the mantissas of exponent `e` is `s 2^(max(e, 1) - 1075)`, i.e.
/// `s << (max(e, 1) - 1)` in units of 2^-1074, below 2^64 shifted by less than 64 bits
/// within its first limb.
fn carry_into(limbs: &mut [u64; LIMBS], pending: &[u64; BUCKETS], touched: u64) {
    for g in Groups(touched) {
        for top in 64 * g..64 * g + 64 {
            let Some(&s) = pending.get(top) else {
                continue;
            };
            if s == 0 {
                continue;
            }
            let shift = (top & 0x7ff).max(1) - 1;
            let wide = u128::from(s) << (shift % 64);
            let w = [wide as u64, (wide >> 64) as u64];
            if top >> 11 == 1 {
                ExactSum::sub_at(limbs, shift / 64, w);
            } else {
                ExactSum::add_at(limbs, shift / 64, w);
            }
        }
    }
}

/// 2^e for a normal exponent `e` in -1022 ..= 1023.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((e.clamp(-1022, 1023) + 1023) as u64) << 52)
}

/// `x` 2^e, in steps that stay within the normal exponents (exact but where the result
/// is subnormal or overflows).
fn scale(mut x: f64, mut e: i32) -> f64 {
    while e > 1023 {
        x *= pow2(1023);
        e -= 1023;
    }
    while e < -1022 {
        x *= pow2(-1022);
        e += 1022;
    }
    x * pow2(e)
}

impl Serialize for ExactSum {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.value())
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A small deterministic generator (xorshift) of values of many magnitudes.
    pub(crate) fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let mant = (s >> 11) as f64 / (1u64 << 53) as f64;
                let exp = (s % 61) as i32 - 30;
                let sign = if s & (1 << 5) != 0 { -1.0 } else { 1.0 };
                sign * mant * 2f64.powi(exp)
            })
            .collect()
    }

    fn exact(xs: &[f64]) -> ExactSum {
        let mut e = ExactSum::default();
        for &x in xs {
            e.add(x);
        }
        e
    }

    /// The sum as a carry through the limbs at every value (the accumulation before the
    /// pending per-limb sums): the reference of the pending one.
    fn carried_per_add(xs: &[f64]) -> ([u64; LIMBS], u64) {
        let mut limbs = [0u64; LIMBS];
        let mut special = 0f64;
        for &x in xs {
            if !x.is_finite() {
                special += x;
                continue;
            }
            let bits = x.to_bits();
            let exp = ((bits >> 52) & 0x7ff) as usize;
            let frac = bits & ((1u64 << 52) - 1);
            let (m, shift) = if exp == 0 {
                (frac, 0)
            } else {
                (frac | (1u64 << 52), exp - 1)
            };
            let wide = u128::from(m) << (shift % 64);
            let w = [wide as u64, (wide >> 64) as u64];
            if x.is_sign_negative() {
                ExactSum::sub_at(&mut limbs, shift / 64, w);
            } else {
                ExactSum::add_at(&mut limbs, shift / 64, w);
            }
        }
        (limbs, special.to_bits())
    }

    /// Values of every kind: subnormals, the largest finite, the largest mantissa at each
    /// shift of a limb, signed zeros, cancelling pairs.
    pub(crate) fn adversarial(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let sign = if s >> 63 == 1 { -1.0 } else { 1.0 };
            let x = match s % 8 {
                // any bits: every exponent, subnormals included
                0 | 1 => f64::from_bits(s & !(0x7ffu64 << 52) | (((s >> 20) % 2047) << 52)),
                2 => sign * f64::from_bits(s & ((1u64 << 52) - 1)), // subnormal
                3 => sign * f64::MAX,
                4 => sign * f64::from_bits(((s >> 12) % 2046 + 1) << 52 | ((1u64 << 52) - 1)),
                5 => sign * 0.0,
                _ => {
                    let v = f64::from_bits(s >> 2);
                    if v.is_finite() {
                        out.push(-v);
                    }
                    v
                }
            };
            if x.is_finite() {
                out.push(x);
            }
        }
        out.truncate(n);
        out
    }

    #[test]
    fn pending_sums_carry_to_the_limbs_of_a_carry_per_add() {
        // several carries of the pending sums (PENDING adds each) and a part pending
        for (n, seed) in [(0, 1), (1, 2), (2047, 3), (2048, 4), (2049, 5), (9000, 6)] {
            for xs in [values(n, seed), adversarial(n, seed)] {
                let e = exact(&xs);
                let (limbs, special) = carried_per_add(&xs);
                assert_eq!((e.carried(), e.special), (limbs, special), "{n} {seed}");
                let r = ExactSum {
                    limbs,
                    ..ExactSum::default()
                };
                assert_eq!(e.value().to_bits(), r.value().to_bits());
                assert_eq!(e, r);
                let (mut we, mut wr) = (Vec::new(), Vec::new());
                e.encode(&mut we);
                r.encode(&mut wr);
                assert_eq!(we, wr);
                // merges of parts with pending sums, and of a carried sum
                let cut = n / 3;
                let mut a = exact(&xs[..cut]);
                a.merge(&exact(&xs[cut..]));
                assert_eq!(a, e);
                let mut b = exact(&xs[cut..]);
                b.merge(&r);
                b.merge(&exact(&xs[..cut]));
                let mut twice = e.clone();
                twice.merge(&e);
                assert_eq!(b, twice);
            }
        }
    }

    #[test]
    fn pending_sums_of_the_largest_values_at_one_limb_do_not_overflow() {
        // the largest mantissa at the highest shift within a limb, many times one sign,
        // then the other: the pending u64 of its exponent at its bound, and its carry of
        // 2^64 shifted by 63 bits within its limb
        for exp in [64u64, 1024, 1984] {
            let big = f64::from_bits(exp << 52 | ((1u64 << 52) - 1));
            for sign in [1.0, -1.0] {
                let xs: Vec<f64> = std::iter::repeat_n(sign * big, 3 * PENDING as usize + 7)
                    .chain(std::iter::repeat_n(-sign * big, PENDING as usize - 1))
                    .collect();
                let e = exact(&xs);
                assert_eq!(e.carried(), carried_per_add(&xs).0);
                // 2 PENDING + 8 of them is exact (a power of two times big)
                assert_eq!(e.value(), sign * big * (2 * PENDING + 8) as f64);
            }
        }
    }

    #[test]
    fn an_exact_sum_does_not_depend_on_the_order_where_a_float_sum_does() {
        let xs = values(2000, 0x9e3779b97f4a7c15);
        let mut rev = xs.clone();
        rev.reverse();
        let naive = |v: &[f64]| v.iter().fold(0.0, |a, &b| a + b);
        // the float sum changes with the order (the bug this type removes) ...
        assert_ne!(naive(&xs).to_bits(), naive(&rev).to_bits());
        // ... the exact one does not, nor when merged from parts split anywhere
        let want = exact(&xs);
        assert_eq!(exact(&rev), want);
        for cut in [1, 700, 1999] {
            let mut a = exact(&xs[cut..]);
            a.merge(&exact(&xs[..cut]));
            assert_eq!(a, want);
        }
        // and it is the sum: within a unit in the last place of a compensated (two-sum)
        // reference
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for &x in &xs {
            let t = s + x;
            c += if s.abs() >= x.abs() {
                (s - t) + x
            } else {
                (x - t) + s
            };
            s = t;
        }
        let r = s + c;
        assert!(
            (want.value() - r).abs() <= f64::EPSILON * r.abs(),
            "{} {r}",
            want.value()
        );
    }

    #[test]
    fn an_exact_sum_is_exact_where_floats_round() {
        let mut e = ExactSum::default();
        for x in [1e16, 1.0, -1e16, 1.0] {
            e.add(x);
        }
        assert_eq!(e.value(), 2.0); // the float sum in this order is 0 or 1
        let mut e = ExactSum::default();
        e.add(f64::MAX);
        e.add(f64::MAX);
        assert_eq!(e.value(), f64::INFINITY);
        e.add(-f64::MAX);
        assert_eq!(e.value(), f64::MAX);
        let mut t = ExactSum::default();
        t.add(5e-324);
        t.add(5e-324);
        assert_eq!(t.value(), 1e-323);
        t.add(-3.0);
        assert_eq!(t.value(), -3.0);
        assert_eq!(ExactSum::default().value(), 0.0);
        let mut n = ExactSum::default();
        n.add(f64::INFINITY);
        n.add(1.0);
        assert_eq!(n.value(), f64::INFINITY);
        // ties to even: 2^53 + 1 is halfway between 2^53 and 2^53 + 2
        let mut h = ExactSum::default();
        h.add(9007199254740992.0);
        h.add(1.0);
        assert_eq!(h.value(), 9007199254740992.0);
        h.add(2f64.powi(-60)); // past halfway: rounds up
        assert_eq!(h.value(), 9007199254740994.0);
    }

    #[test]
    fn an_integer_adds_as_the_powers_of_two_it_is_made_of() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut vs = vec![
            0,
            1,
            u64::MAX,
            1 << 53,
            (1 << 53) + 1,
            u32::MAX as u64,
            1 << 63,
        ];
        for _ in 0..200 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            vs.push(s >> (s % 64));
        }
        let mut all = (ExactSum::default(), ExactSum::default());
        for &v in &vs {
            let mut a = ExactSum::default();
            a.add_integer(v);
            let mut b = ExactSum::default();
            for bit in (0..64).filter(|b| v >> b & 1 == 1) {
                b.add((1u64 << bit) as f64);
            }
            assert_eq!(a, b, "{v}");
            assert_eq!(a.value(), v as f64);
            all.0.add_integer(v);
            all.1.merge(&b);
        }
        assert_eq!(all.0, all.1);
    }
}
