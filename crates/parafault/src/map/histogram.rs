//! Fixed-bin histograms of the per-pose measures of a map ([`Histogram`]): linear or in
//! log10, with under- and overflow counts and the exact count, sum
//! ([`super::accum::ExactSum`]), minimum and maximum of what was added, so that merging
//! the histograms of disjoint poses gives that of their union to the last bit, in any
//! order. The log bins of most values are found without a `log10` ([`LogEdges`]), and
//! a run of poses is added in one pass per histogram ([`RunHist`], [`RunCounts`]).

use serde::Serialize;

use super::accum::Words;
use super::exact_sum::{ExactSum, RunSum};
use super::PoseResult;

/// A fixed-bin histogram over `[lo, hi)`, linear or in log10, with under- and overflow
/// counts and the exact count, sum, minimum and maximum of what was added.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Histogram {
    /// Lower edge of the first bin (in log10 when `log`).
    pub lo: f64,
    /// Upper edge of the last bin (in log10 when `log`).
    pub hi: f64,
    /// Whether the bins are in log10 of the value.
    pub log: bool,
    /// Counts per bin.
    pub counts: Vec<u64>,
    /// Values below `lo` (and, for log bins, zeros).
    pub under: u64,
    /// Values at or above `hi`.
    pub over: u64,
    /// Number of values added.
    pub n: u64,
    /// Sum of the values, exact ([`ExactSum::value`] rounds it once).
    pub sum: ExactSum,
    /// Smallest value (`+inf` when empty).
    pub min: f64,
    /// Largest value (`-inf` when empty).
    pub max: f64,
    /// For log bins: the bin edges as values, to find the bin of most values without a
    /// `log10` ([`LogEdges`]; `None` for linear bins or edges out of the normal range).
    #[serde(skip)]
    edges: Option<Box<LogEdges>>,
}

/// Relative margin about a log bin edge within which [`Histogram::add`] takes `log10`:
/// `log10(1 + 1e-9)` = 4.3e-10 decades, some 10^5 times the rounding of
/// `(log10(x) - lo) / (hi - lo) * bins` (a few units of 1e-16 relative, on values of
/// at most 300 in magnitude).
const EDGE_MARGIN: f64 = 1e-9;

/// The edges of the log bins of a [`Histogram`] as values, for the bins it was made with
/// (`lo`, `hi` and the number of bins, checked at every add): edge k is
/// `10^(lo + k (hi - lo) / bins)`, `k = 0 ..= bins`, all normal floats. A value at least
/// `1 + EDGE_MARGIN` times edge k and below `1 - EDGE_MARGIN` times edge k + 1 has the
/// bin k of the `log10` formula (under the first edge: under; over the last: over): the
/// `log10` of the value and the formula's three roundings move it by less than a
/// hundred-thousandth of the margin. Values nearer an edge take the formula.
#[derive(Clone, Debug, PartialEq)]
struct LogEdges {
    /// `(lo, hi, bins)` the edges are of (bits of `lo` and `hi`).
    of: (u64, u64, usize),
    /// Per edge: `edge (1 + EDGE_MARGIN)`, below which the bin above may not hold.
    above: Vec<f64>,
    /// Per edge: `edge (1 - EDGE_MARGIN)`, at or past which the bin below may not hold.
    below: Vec<f64>,
    /// `bins / (hi - lo)`: bins per decade, for the first guess of the bin.
    per_decade: f64,
    /// `bins` as a float (the bound of the first guess).
    last: f64,
    /// Per range of values with the same exponent and top [`SUB_BITS`] mantissa bits (the
    /// top bits `first ..` of the value), the bin all of its values have by
    /// [`LogEdges::bin`]: 1 under, 2 over, `3 + k` bin k; 0 where the range holds values
    /// near an edge (then [`LogEdges::bin`]). Empty with more than 252 bins.
    table: Vec<u8>,
    /// Top bits (`bits >> (52 - SUB_BITS)`) of the first range of `table`.
    first: u64,
}

/// Mantissa bits of the ranges of [`LogEdges::table`]: 256 ranges per binade, each
/// 0.0017 decades wide (a bin of 80 over 8 decades is 0.1).
const SUB_BITS: u32 = 8;

/// Most ranges of [`LogEdges::table`] (bytes).
const MAX_TABLE: u64 = 1 << 16;

/// The bin of `t` (`log10` of the value for log bins) in bins `[lo, hi)` of `n` bins:
/// `Err(false)` under (or NaN), `Err(true)` at or over `hi`.
#[inline]
fn bin_of(t: f64, lo: f64, hi: f64, n: usize) -> Result<usize, bool> {
    bin_in(t, lo, hi, hi - lo, n as f64, n)
}

/// [`bin_of`] with `hi - lo` given as `width` and `n` as the float `bins` (a run of adds
/// computes them once).
#[inline(always)]
fn bin_in(t: f64, lo: f64, hi: f64, width: f64, bins: f64, n: usize) -> Result<usize, bool> {
    if t < lo || t.is_nan() {
        Err(false)
    } else if t >= hi {
        Err(true)
    } else {
        // `as i64`, then at least 0: the value of `as usize` (saturating, NaN to 0; the
        // quotient is not negative here) by one conversion instruction
        let b = (((t - lo) / width * bins) as i64).max(0) as usize;
        Ok(b.min(n.saturating_sub(1)))
    }
}

/// Whether `x` is positive and finite (its bits in 1 ..= those of the largest finite):
/// the values [`LogEdges`] bin.
#[inline(always)]
fn positive_finite(x: f64) -> bool {
    x.to_bits().wrapping_sub(1) < f64::MAX.to_bits()
}

/// Counts a value in `bin` of `counts`, or `under` / `over` (`Err(false)` / `Err(true)`).
#[inline(always)]
fn count_bin(bin: Result<usize, bool>, counts: &mut [u64], under: &mut u64, over: &mut u64) {
    match bin {
        Err(false) => *under += 1,
        Err(true) => *over += 1,
        Ok(b) => {
            if let Some(c) = counts.get_mut(b) {
                *c += 1;
            }
        }
    }
}

/// The log bin of `x` in bins `[lo, hi)` (log10) of `n` bins by its `log10` (zero and
/// negative values under).
fn log_bin(x: f64, lo: f64, hi: f64, n: usize) -> Result<usize, bool> {
    let t = if x > 0.0 {
        x.log10()
    } else {
        f64::NEG_INFINITY
    };
    bin_of(t, lo, hi, n)
}

impl LogEdges {
    /// The edges of the bins `[lo, hi)` of `n` bins when they are log bins (`log`);
    /// `None` for linear bins or when the edges are not all normal floats well within
    /// range (|lo|, |hi| <= 300, lo < hi).
    fn new(log: bool, lo: f64, hi: f64, n: usize) -> Option<Box<LogEdges>> {
        if !(log && lo < hi && lo >= -300.0 && hi <= 300.0) || n == 0 {
            return None;
        }
        let edge = |k: usize| 10f64.powf(lo + k as f64 * (hi - lo) / n as f64);
        let edges: Vec<f64> = (0..=n).map(edge).collect();
        if !edges.iter().all(|e| e.is_normal()) || !edges.windows(2).all(|w| w[0] < w[1]) {
            return None;
        }
        let mut e = LogEdges {
            of: (lo.to_bits(), hi.to_bits(), n),
            above: edges.iter().map(|e| e * (1.0 + EDGE_MARGIN)).collect(),
            below: edges.iter().map(|e| e * (1.0 - EDGE_MARGIN)).collect(),
            per_decade: n as f64 / (hi - lo),
            last: n as f64,
            table: Vec::new(),
            first: 0,
        };
        // The ranges from that of the first edge's margin to that of the last one's. A
        // range whose smallest and largest values have the same bin by `bin` has it for
        // every value in it: `bin` gives bin k exactly on [above[k], below[k + 1]), under
        // on [0, below[0]), over from above[n]: intervals.
        let top = |x: f64| x.to_bits() >> (52 - SUB_BITS);
        let (first, last) = (top(e.below[0]), top(e.above[n]));
        if n <= 252 && last - first < MAX_TABLE {
            let class = |x: f64| match e.bin(x, lo) {
                None => 0u8,
                Some(Err(false)) => 1,
                Some(Err(true)) => 2,
                Some(Ok(k)) => 3 + k as u8,
            };
            let table = (first..=last)
                .map(|t| {
                    let a = f64::from_bits(t << (52 - SUB_BITS));
                    let b = f64::from_bits(((t + 1) << (52 - SUB_BITS)) - 1);
                    let c = class(a);
                    if c == class(b) {
                        c
                    } else {
                        0
                    }
                })
                .collect();
            e.table = table;
            e.first = first;
        }
        Some(Box::new(e))
    }

    /// [`LogEdges::bin`] of `x > 0` (finite), by [`LogEdges::table`] where it knows the
    /// bin: values below its first range are under (below the first edge's margin),
    /// values past its last range over.
    #[inline]
    fn lookup(&self, x: f64, lo: f64) -> Option<Result<usize, bool>> {
        if self.table.is_empty() {
            return self.bin(x, lo);
        }
        let top = x.to_bits() >> (52 - SUB_BITS);
        match top.checked_sub(self.first) {
            None => Some(Err(false)),
            Some(i) => match usize::try_from(i).ok().and_then(|i| self.table.get(i)) {
                None => Some(Err(true)),
                Some(0) => self.bin(x, lo),
                Some(1) => Some(Err(false)),
                Some(2) => Some(Err(true)),
                Some(&c) => Some(Ok(usize::from(c - 3))),
            },
        }
    }

    /// The bin of `x > 0` (finite) as [`bin_of`] of its `log10`, or `None` when `x` is
    /// within the margin of an edge (then the caller takes the `log10`).
    #[inline]
    fn bin(&self, x: f64, lo: f64) -> Option<Result<usize, bool>> {
        let n = self.above.len() - 1;
        // log2(x) to within 0.09 from its bits (exponent and mantissa read as one fixed
        // point number), then log10: a first guess, then moved to the edges around x
        let log2 = x.to_bits() as i64 as f64 * (1.0 / (1u64 << 52) as f64) - 1023.0;
        let guess = (log2 * std::f64::consts::LOG10_2 - lo) * self.per_decade;
        // k: the edges k and k + 1 around x (k = -1: under the first; n: past the last)
        let mut k = (guess.clamp(-1.0, self.last) + 1.0) as isize - 1; // floor
        while k >= 0 && x < self.above[k as usize] {
            k -= 1;
        }
        while k < n as isize && x >= self.below[(k + 1) as usize] {
            k += 1;
        }
        // now above[k] <= x < below[k + 1] (where those edges exist) unless x is near an
        // edge: near the lower edge the second loop stops with x < above[k]
        if k >= 0 && x < self.above[k as usize] {
            return None;
        }
        Some(match k {
            -1 => Err(false),
            k if k as usize == n => Err(true),
            k => Ok(k as usize),
        })
    }
}

impl Histogram {
    /// `bins` equal bins from `lo` to `hi` (log10 of the value when `log`).
    pub fn new(lo: f64, hi: f64, bins: usize, log: bool) -> Self {
        Histogram {
            lo,
            hi,
            log,
            counts: vec![0; bins.max(1)],
            under: 0,
            over: 0,
            n: 0,
            sum: ExactSum::default(),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            edges: LogEdges::new(log, lo, hi, bins.max(1)),
        }
    }

    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.min = lower(self.min, x);
        self.max = higher(self.max, x);
        self.add_sum_and_bin(x);
    }

    /// [`Histogram::add`] but for the count, minimum and maximum (a [`RunExtremes`] folds
    /// those): the exact sum and the bin of `x`.
    #[inline]
    fn add_sum_and_bin(&mut self, x: f64) {
        self.add_sum_and_bin_with(x, self.edges_current());
    }

    /// Whether [`Histogram::edges`] are those of the histogram's bins (`lo`, `hi` and the
    /// bin count, pub fields that may have changed since they were made).
    fn edges_current(&self) -> bool {
        self.edges.as_ref().is_some_and(|e| e.of == self.of())
    }

    /// [`Histogram::add_sum_and_bin`] with [`Histogram::edges_current`] given (a run of
    /// adds checks it once: the bins do not change within it).
    #[inline(always)]
    fn add_sum_and_bin_with(&mut self, x: f64, edges_current: bool) {
        self.sum.add(x);
        let n = self.counts.len();
        let bin = if self.log {
            // the edges as values where they are those of these bins and x is not near one
            let fast = match &self.edges {
                Some(e) if edges_current && positive_finite(x) => e.lookup(x, self.lo),
                _ => None,
            };
            match fast {
                Some(b) => b,
                None => self.log_bin(x),
            }
        } else {
            bin_of(x, self.lo, self.hi, n)
        };
        count_bin(bin, &mut self.counts, &mut self.under, &mut self.over);
    }

    /// Whether the bins are one per integer `0 ..= bins - 1` (linear, `lo = -0.5`, `hi =
    /// bins - 0.5`, as the `n_full` histograms): then [`bin_of`] puts an integer `k` in
    /// bin `k` below `bins` and over at or past it, so [`RunCounts`] counts it without a
    /// float. (`t - lo = k + 0.5` is exact; the division by `bins` and the product by
    /// `bins` round it by less than `(k + 0.5) 2^-52 < 0.5`, so the floor is `k`; for
    /// `k >= bins`, `k >= hi`.)
    pub(super) fn integer_bins(&self) -> bool {
        let n = self.counts.len();
        !self.log
            && n < 1 << 32
            && self.lo.to_bits() == (-0.5f64).to_bits()
            && self.hi.to_bits() == (n as f64 - 0.5).to_bits()
    }

    /// `(lo, hi, bins)` of [`LogEdges::of`].
    fn of(&self) -> (u64, u64, usize) {
        (self.lo.to_bits(), self.hi.to_bits(), self.counts.len())
    }

    /// The log bin of `x` by its `log10` (zero and negative values under).
    fn log_bin(&self, x: f64) -> Result<usize, bool> {
        log_bin(x, self.lo, self.hi, self.counts.len())
    }

    /// Adds the counts of another histogram with the same bins.
    pub fn merge(&mut self, o: &Histogram) {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
        self.under += o.under;
        self.over += o.over;
        self.n += o.n;
        self.sum.merge(&o.sum);
        self.min = lower(self.min, o.min);
        self.max = higher(self.max, o.max);
    }

    /// Mean of the values (the exact sum rounded once, over the count), `None` when
    /// empty: the same bits whatever the order the values or partial histograms came in.
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum.value() / self.n as f64)
    }
}

/// The count, minimum and maximum of the values a run of poses adds to one [`Histogram`]
/// (by [`RunHist`]), folded in registers and added once by [`RunExtremes::finish`]:
/// [`lower`] and [`higher`] are order independent (a minimum of the run's minimum is the
/// minimum of the values), so the histogram is the one of [`Histogram::add`] per value,
/// to the bit. The minimum and maximum are kept as [`order_key`]s, without a branch.
#[derive(Clone, Copy)]
struct RunExtremes {
    n: u64,
    /// [`order_key`] of the smallest value (of `+inf` when none).
    min: i64,
    /// [`order_key`] of the largest value (of `-inf` when none).
    max: i64,
}

/// The key of `x` in the total order of [`f64::total_cmp`] (-NaN < -inf < ... < -0 <
/// +0 < ... < +inf < +NaN) as an `i64`: on values that are not NaN, the order of
/// [`lower`] and [`higher`] (-0 below +0). Its own inverse ([`from_order_key`]).
#[inline(always)]
fn order_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

/// The value of an [`order_key`].
#[inline]
fn from_order_key(k: i64) -> f64 {
    f64::from_bits((k ^ (((k >> 63) as u64) >> 1) as i64) as u64)
}

impl RunExtremes {
    fn new() -> Self {
        RunExtremes {
            n: 0,
            min: order_key(f64::INFINITY),
            max: order_key(f64::NEG_INFINITY),
        }
    }

    /// [`lower`] and [`higher`] of `x` into the run's minimum and maximum: by the keys,
    /// NaN left out (it never replaces a kept value there, and the kept values here
    /// start at the infinities, never NaN).
    #[inline(always)]
    fn add(&mut self, x: f64) {
        self.n += 1;
        let k = order_key(x);
        let nan = x.is_nan();
        self.min = self.min.min(if nan { i64::MAX } else { k });
        self.max = self.max.max(if nan { i64::MIN } else { k });
    }

    fn finish(self, n: &mut u64, min: &mut f64, max: &mut f64) {
        *n += self.n;
        *min = lower(*min, from_order_key(self.min));
        *max = higher(*max, from_order_key(self.max));
    }
}

/// How a [`RunHist`] finds the bin of a value, chosen once per run.
#[derive(Clone, Copy)]
enum RunBins<'a> {
    /// Log bins with current edges and a table ([`LogEdges::lookup`] without its
    /// `Option`s: the table's class, the edges or `log10` where it has none).
    Table(&'a LogEdges),
    /// Linear bins: [`bin_of`] with `hi - lo` and the bin count as a float hoisted.
    Linear { width: f64, bins: f64 },
    /// Log bins by the edges where they are current ([`LogEdges::bin`]), else `log10`.
    Log(Option<&'a LogEdges>),
}

/// The log bin of `x` in bins `[lo, hi)` of `n` bins by the edges `e` (given for `x > 0`
/// finite) and, near an edge or without them, by `log10` ([`log_bin`]).
#[inline(never)]
fn near_edge(x: f64, e: Option<&LogEdges>, lo: f64, hi: f64, n: usize) -> Result<usize, bool> {
    e.and_then(|e| e.bin(x, lo))
        .unwrap_or_else(|| log_bin(x, lo, hi, n))
}

/// The adds of a run of values to one float [`Histogram`] ([`Histogram::add`] per value,
/// to the bit): its parts borrowed apart, the count, minimum and maximum folded
/// ([`RunExtremes`]), the exact sum's pending state in locals ([`RunSum`]) and the way
/// to the bin chosen once ([`RunBins`]).
pub(super) struct RunHist<'a> {
    lo: f64,
    hi: f64,
    counts: &'a mut [u64],
    under: &'a mut u64,
    over: &'a mut u64,
    n: &'a mut u64,
    min: &'a mut f64,
    max: &'a mut f64,
    ext: RunExtremes,
    sum: RunSum<'a>,
    bins: RunBins<'a>,
}

impl<'a> RunHist<'a> {
    pub(super) fn new(h: &'a mut Histogram) -> Self {
        let current = h.edges_current();
        let Histogram {
            lo,
            hi,
            log,
            counts,
            under,
            over,
            n,
            sum,
            min,
            max,
            edges,
        } = h;
        let bins = match (edges.as_deref(), *log) {
            (_, false) => RunBins::Linear {
                width: *hi - *lo,
                bins: counts.len() as f64,
            },
            (Some(e), true) if current && !e.table.is_empty() => RunBins::Table(e),
            (Some(e), true) if current => RunBins::Log(Some(e)),
            (_, true) => RunBins::Log(None),
        };
        RunHist {
            lo: *lo,
            hi: *hi,
            counts,
            under,
            over,
            n,
            min,
            max,
            ext: RunExtremes::new(),
            sum: RunSum::new(sum),
            bins,
        }
    }

    /// [`Histogram::add`] of the values `f(r)` of the reachable results `rs`, by a loop
    /// per way to the bin ([`RunBins`], chosen once), then [`RunHist::finish`].
    pub(super) fn add_reachable<'r>(
        mut self,
        rs: impl Iterator<Item = &'r PoseResult>,
        f: impl Fn(&PoseResult) -> f64,
    ) {
        let rs = rs.filter(|r| r.reachable);
        match self.bins {
            RunBins::Table(e) => {
                for r in rs {
                    let x = f(r);
                    self.fold(x);
                    let b = self.table_bin(x, e);
                    self.count(b);
                }
            }
            RunBins::Linear { width, bins } => {
                for r in rs {
                    let x = f(r);
                    self.fold(x);
                    let b = self.linear_bin(x, width, bins);
                    self.count(b);
                }
            }
            RunBins::Log(e) => {
                for r in rs {
                    let x = f(r);
                    self.fold(x);
                    let e = e.filter(|_| positive_finite(x));
                    let b = self.near_edge(x, e);
                    self.count(b);
                }
            }
        }
        self.finish();
    }

    /// The count, minimum, maximum and exact sum of [`Histogram::add`] of `x`.
    #[inline(always)]
    fn fold(&mut self, x: f64) {
        self.ext.add(x);
        self.sum.add(x);
    }

    /// The bin of `x` by [`LogEdges::lookup`] (its table, the edges, `log10`). The table's
    /// classes are read here again rather than through `lookup`'s `Option`: that form
    /// cost 12 more instructions per pose in W1 (callgrind), on the hot path of a run.
    #[inline(always)]
    fn table_bin(&self, x: f64, e: &LogEdges) -> Result<usize, bool> {
        if positive_finite(x) {
            let top = x.to_bits() >> (52 - SUB_BITS);
            if top < e.first {
                Err(false)
            } else {
                let class = usize::try_from(top - e.first)
                    .ok()
                    .and_then(|i| e.table.get(i));
                match class {
                    None => Err(true),
                    Some(1) => Err(false),
                    Some(2) => Err(true),
                    Some(0) => self.near_edge(x, Some(e)),
                    Some(&c) => Ok(usize::from(c - 3)),
                }
            }
        } else {
            self.near_edge(x, None)
        }
    }

    /// [`bin_of`] of `x` with `hi - lo` = `width` and the bin count as `bins`.
    #[inline(always)]
    fn linear_bin(&self, x: f64, width: f64, bins: f64) -> Result<usize, bool> {
        bin_in(x, self.lo, self.hi, width, bins, self.counts.len())
    }

    /// Counts a value in `bin` (under, over or a bin).
    #[inline(always)]
    fn count(&mut self, bin: Result<usize, bool>) {
        count_bin(bin, self.counts, self.under, self.over);
    }

    /// [`near_edge`] of `x` in these bins (a call by value: the run's state stays in
    /// registers).
    #[inline(always)]
    fn near_edge(&self, x: f64, e: Option<&LogEdges>) -> Result<usize, bool> {
        near_edge(x, e, self.lo, self.hi, self.counts.len())
    }

    fn finish(self) {
        self.ext.finish(self.n, self.min, self.max);
        self.sum.finish();
    }
}

/// Integer values added to a [`Histogram`] with [`Histogram::integer_bins`] by a run of
/// poses: each counted in its bin at once, their count, integer sum, minimum and maximum
/// kept here and added once by [`RunCounts::finish`] (the sum by
/// [`ExactSum::add_integer`]: the exact sum of integers is their integer sum, so the
/// histogram is the one of [`Histogram::add`] per value, to the bit).
#[derive(Clone, Copy)]
pub(super) struct RunCounts {
    n: u64,
    sum: u64,
    min: u32,
    max: u32,
}

impl RunCounts {
    pub(super) fn new() -> Self {
        RunCounts {
            n: 0,
            sum: 0,
            min: u32::MAX,
            max: 0,
        }
    }

    /// Counts `k` in its bin of `h` (which has [`Histogram::integer_bins`]).
    #[inline]
    pub(super) fn add(&mut self, k: u32, h: &mut Histogram) {
        match h.counts.get_mut(k as usize) {
            Some(c) => *c += 1,
            None => h.over += 1,
        }
        self.n += 1;
        let (s, overflow) = self.sum.overflowing_add(u64::from(k));
        if overflow {
            h.sum.add_integer(self.sum);
            self.sum = u64::from(k);
        } else {
            self.sum = s;
        }
        self.min = self.min.min(k);
        self.max = self.max.max(k);
    }

    pub(super) fn finish(self, h: &mut Histogram) {
        if self.n == 0 {
            return;
        }
        h.n += self.n;
        h.sum.add_integer(self.sum);
        h.min = lower(h.min, f64::from(self.min));
        h.max = higher(h.max, f64::from(self.max));
    }
}

/// The smaller of `a` and `x`, ignoring NaN and taking -0 below +0, so that the minimum
/// of the same values is the same bits in any order.
fn lower(a: f64, x: f64) -> f64 {
    if x < a || (x == a && x.is_sign_negative()) || a.is_nan() {
        x
    } else {
        a
    }
}

/// The larger, as [`lower`].
fn higher(a: f64, x: f64) -> f64 {
    if x > a || (x == a && x.is_sign_positive()) || a.is_nan() {
        x
    } else {
        a
    }
}

impl Histogram {
    pub(super) fn encode(&self, w: &mut Vec<u64>) {
        w.extend([self.lo.to_bits(), self.hi.to_bits(), self.log as u64]);
        w.push(self.counts.len() as u64);
        w.extend_from_slice(&self.counts);
        w.extend([
            self.under,
            self.over,
            self.n,
            self.min.to_bits(),
            self.max.to_bits(),
        ]);
        self.sum.encode(w);
    }
    pub(super) fn decode(w: &mut Words<'_>) -> Option<Self> {
        let (lo, hi, log) = (w.f()?, w.f()?, w.next()? != 0);
        let n = w.len(1 << 24)?;
        let counts = (0..n).map(|_| w.next()).collect::<Option<Vec<_>>>()?;
        let (under, over, n, min, max) = (w.next()?, w.next()?, w.next()?, w.f()?, w.f()?);
        // The extremes of what was added are never NaN (`lower` and `higher` skip NaN
        // from the infinities), and the run form relies on it (`RunExtremes::finish`):
        // words with a NaN there are not statistics of this version.
        if min.is_nan() || max.is_nan() {
            return None;
        }
        Some(Histogram {
            edges: LogEdges::new(log, lo, hi, counts.len()),
            lo,
            hi,
            log,
            counts,
            under,
            over,
            n,
            sum: ExactSum::decode(w)?,
            min,
            max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_bins_by_the_edges_are_the_bins_of_log10() {
        let step = |x: f64, k: i64| f64::from_bits((x.to_bits() as i64 + k) as u64);
        for (lo, hi, bins) in [
            (-6.0, 2.0, 80),
            (-3.0, 0.0, 7),
            (0.5, 1.7, 1000),
            (-300.0, 300.0, 13),
            (-20.0, 20.0, 3),
            (-1.0, 1.0, 1),
        ] {
            let h = Histogram::new(lo, hi, bins, true);
            let e = h.edges.as_deref().expect("edges of normal range");
            // a table where the bins are few and the range narrow
            assert_eq!(e.table.is_empty(), bins > 252 || hi - lo > 100.0);
            if !e.table.is_empty() {
                // every range of the table at its two ends and its middle
                for (i, &c) in e.table.iter().enumerate() {
                    let t = (e.first + i as u64) << (52 - SUB_BITS);
                    for b in [
                        t,
                        t + (1 << (51 - SUB_BITS)),
                        t + (1 << (52 - SUB_BITS)) - 1,
                    ] {
                        let x = f64::from_bits(b);
                        if c != 0 {
                            assert_eq!(e.lookup(x, lo), Some(h.log_bin(x)), "{x:e}");
                        }
                    }
                }
                // most ranges know their bin
                let known = e.table.iter().filter(|&&c| c != 0).count();
                assert!(
                    known * 10 > e.table.len() * 9,
                    "{known} of {}",
                    e.table.len()
                );
            }
            let mut xs = vec![0.0, -0.0, -1.0, 5e-324, 1e-310, f64::MIN_POSITIVE, f64::MAX];
            // every edge (as powf and as the decimal text of the power of ten) and the
            // floats around it and around the margins
            for k in 0..=bins {
                let p = lo + k as f64 * (hi - lo) / bins as f64;
                let decimal: f64 = format!("1e{p}").parse().unwrap_or(1.0);
                for c in [
                    10f64.powf(p),
                    decimal,
                    e.above[k],
                    e.below[k],
                    10f64.powf(p) * (1.0 + EDGE_MARGIN),
                ] {
                    for d in -70..=70 {
                        xs.push(step(c, d));
                    }
                }
            }
            // values uniform in log over the bins and a decade beyond
            let mut s = 0x2545f4914f6cdd1du64;
            for _ in 0..20_000 {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let u = (s >> 11) as f64 / (1u64 << 53) as f64;
                xs.push(10f64.powf(lo - 1.0 + u * (hi - lo + 2.0)));
            }
            let mut fast = 0;
            let mut a = Histogram::new(lo, hi, bins, true);
            let mut r = Histogram::new(lo, hi, bins, true);
            r.edges = None;
            for &x in &xs {
                let want = h.log_bin(x);
                if x > 0.0 && x.is_finite() {
                    if let Some(b) = e.bin(x, lo) {
                        assert_eq!(b, want, "{x:e} in ({lo}, {hi}, {bins})");
                        fast += 1;
                    }
                    if let Some(b) = e.lookup(x, lo) {
                        assert_eq!(b, want, "table: {x:e} in ({lo}, {hi}, {bins})");
                    }
                }
                // and through add: the same counts as the formula
                a.add(x);
                r.add(x);
            }
            assert_eq!(
                a,
                Histogram {
                    edges: a.edges.clone(),
                    ..r
                }
            );
            // most values take the edges, not log10 (only those near an edge do not)
            assert!(fast > 20_000 - 20_000 / 100, "{fast} of {}", xs.len());
        }
        // bins changed after the histogram was made: the edges are not used
        let mut h = Histogram::new(-6.0, 2.0, 80, true);
        h.lo = -5.0;
        h.add(2e-6);
        assert_eq!((h.under, h.counts.iter().sum::<u64>()), (1, 0));
        // out of the normal range: no edges
        assert!(Histogram::new(-400.0, 2.0, 8, true).edges.is_none());
        assert!(Histogram::new(0.0, 1.0, 8, false).edges.is_none());
    }

    #[test]
    fn words_of_a_histogram_with_a_nan_extreme_are_refused() {
        let mut h = Histogram::new(-3.0, 1.0, 8, true);
        for x in [0.5, f64::NAN, 1e-2, 0.0] {
            h.add(x);
        }
        assert!(!h.min.is_nan() && !h.max.is_nan());
        let mut w = Vec::new();
        h.encode(&mut w);
        assert_eq!(Histogram::decode(&mut Words(&w)), Some(h));
        // lo, hi, log, the bin count, the bins, under, over, n, then min and max
        let at = 4 + 8 + 3;
        for k in [at, at + 1] {
            let mut bad = w.clone();
            bad[k] = f64::NAN.to_bits();
            assert_eq!(Histogram::decode(&mut Words(&bad)), None, "word {k}");
        }
    }

    #[test]
    fn integer_bins_put_every_integer_in_its_bin_by_the_formula() {
        for n in (1..=300).chain([1000, 4095, 65_537, 1 << 20, (1 << 31) + 3]) {
            let h = Histogram::new(-0.5, n as f64 - 0.5, n, false);
            assert!(h.integer_bins());
            let ks = (0..n.min(400)).chain((n.saturating_sub(400)..n + 3).rev());
            for k in ks {
                let want = if k < n { Ok(k) } else { Err(true) };
                assert_eq!(bin_of(k as f64, h.lo, h.hi, n), want, "{k} of {n}");
            }
        }
        // not one bin per integer: the general path
        assert!(!Histogram::new(-0.5, 9.5, 11, false).integer_bins());
        assert!(!Histogram::new(0.0, 10.0, 10, false).integer_bins());
        assert!(!Histogram::new(-0.5, 9.5, 10, true).integer_bins());
    }
}
