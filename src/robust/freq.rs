//! Frequency grids, singular values of frequency responses, and peak search with
//! golden-section refinement (used for `||G1||_inf` and `sup_w mu(G1(jw))` of Table 1).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::model::C64;
use super::{check_positive, Result, RobustError};

/// Largest accepted grid: a million points is far beyond any useful sweep and keeps a typo in a
/// config file from exhausting memory.
const MAX_POINTS: usize = 1_000_000;

/// A logarithmically spaced frequency grid, `points` values from `omega_min_rad_s` to
/// `omega_max_rad_s` inclusive, spaced like MATLAB's `logspace`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrequencyGrid {
    /// Lowest frequency \[rad/s\], > 0.
    pub omega_min_rad_s: f64,
    /// Highest frequency \[rad/s\], > `omega_min_rad_s`.
    pub omega_max_rad_s: f64,
    /// Number of points, 2 to 1e6.
    pub points: usize,
}

impl Default for FrequencyGrid {
    /// 1e-5 to 1e3 rad/s, 100 points per decade: two decades below the slowest pole and beyond
    /// the fastest of the paper's loops (about 5e-4 to 0.07 rad/s).
    fn default() -> Self {
        Self {
            omega_min_rad_s: 1e-5,
            omega_max_rad_s: 1e3,
            points: 801,
        }
    }
}

impl FrequencyGrid {
    /// A validated grid.
    pub fn new(omega_min_rad_s: f64, omega_max_rad_s: f64, points: usize) -> Result<Self> {
        let grid = Self {
            omega_min_rad_s,
            omega_max_rad_s,
            points,
        };
        grid.validate()?;
        Ok(grid)
    }

    /// The grid on which the `||G1||_inf` row of Table 1 is reproduced to every printed digit:
    /// 200 points from 1e-3 to 10 rad/s (MATLAB's `logspace(-3, 1, 200)`).
    ///
    /// This grid is inferred, not published: the paper's values at `K_a` = 0.1 and 1 are the
    /// gains at exactly 1e-3 rad/s (the true peaks are at DC), and those at `K_a` = 10 and 12
    /// are the largest grid samples near the resonance, 7e-5 below the true peak.
    pub fn paper_table1() -> Self {
        Self {
            omega_min_rad_s: 1e-3,
            omega_max_rad_s: 10.0,
            points: 200,
        }
    }

    /// Checks positivity, ordering and the point count.
    pub fn validate(&self) -> Result<()> {
        check_positive("omega_min_rad_s", self.omega_min_rad_s)?;
        check_positive("omega_max_rad_s", self.omega_max_rad_s)?;
        if self.omega_min_rad_s >= self.omega_max_rad_s {
            return Err(RobustError::InvertedRange {
                low_field: "omega_min_rad_s",
                low: self.omega_min_rad_s,
                high_field: "omega_max_rad_s",
                high: self.omega_max_rad_s,
            });
        }
        if !(2..=MAX_POINTS).contains(&self.points) {
            return Err(RobustError::OutOfRange {
                field: "points",
                value: self.points as f64,
                reason: "a grid needs 2 to 1e6 points",
            });
        }
        Ok(())
    }

    /// The frequencies \[rad/s\], ascending; the last equals `omega_max_rad_s` exactly.
    pub fn omegas(&self) -> Result<Vec<f64>> {
        self.validate()?;
        let lo = self.omega_min_rad_s.log10();
        let hi = self.omega_max_rad_s.log10();
        let n = self.points;
        let step = (hi - lo) / (n - 1) as f64;
        Ok((0..n)
            .map(|i| {
                if i + 1 == n {
                    self.omega_max_rad_s
                } else if i == 0 {
                    self.omega_min_rad_s
                } else {
                    10f64.powf(lo + i as f64 * step)
                }
            })
            .collect())
    }
}

/// A peak of a frequency function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Frequency of the peak \[rad/s\].
    pub omega_rad_s: f64,
    /// Value at the peak.
    pub value: f64,
}

/// Singular values of a complex matrix, descending.
pub fn singular_values(m: &DMatrix<C64>) -> Result<Vec<f64>> {
    if m.is_empty() {
        return Ok(Vec::new());
    }
    let svd = m
        .clone()
        .try_svd(false, false, f64::EPSILON, 10_000)
        .ok_or(RobustError::NoConvergence("singular value decomposition"))?;
    let mut s: Vec<f64> = svd.singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    Ok(s)
}

/// Largest singular value `sigma_bar` of a complex matrix.
pub fn sigma_max(m: &DMatrix<C64>) -> Result<f64> {
    match m.shape() {
        (1, 1) => Ok(m[(0, 0)].norm()),
        (2, 2) => {
            // sigma_bar^2 is the larger root of s^2 - |M|_F^2 s + |det M|^2: no cancellation on
            // the + branch, and ten times cheaper than an SVD inside the mu and peak searches.
            let f2 = m.iter().map(|v| v.norm_sqr()).sum::<f64>();
            let det = (m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)]).norm();
            let disc = ((f2 - 2.0 * det) * (f2 + 2.0 * det)).max(0.0).sqrt();
            Ok((0.5 * (f2 + disc)).sqrt())
        }
        _ => Ok(singular_values(m)?.first().copied().unwrap_or(0.0)),
    }
}

const INV_PHI: f64 = 0.618_033_988_749_894_8;

/// Maximises `f` on `[lo, hi]` by golden-section search to interval width `tol`; returns
/// `(x, f(x))` of the best point evaluated. Exact for unimodal `f`, a local search otherwise.
pub fn golden_max<F>(mut f: F, lo: f64, hi: f64, tol: f64) -> Result<(f64, f64)>
where
    F: FnMut(f64) -> Result<f64>,
{
    let (mut a, mut b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let mut f1 = f(x1)?;
    let mut f2 = f(x2)?;
    let mut best = if f1 >= f2 { (x1, f1) } else { (x2, f2) };
    // 200 iterations shrink any bracket by 1e-42: the loop ends on `tol` in practice.
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - INV_PHI * (b - a);
            f1 = f(x1)?;
            if f1 > best.1 {
                best = (x1, f1);
            }
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (b - a);
            f2 = f(x2)?;
            if f2 > best.1 {
                best = (x2, f2);
            }
        }
    }
    Ok(best)
}

/// Minimises `f` on `[lo, hi]` by golden-section search (see [`golden_max`]).
pub fn golden_min<F>(mut f: F, lo: f64, hi: f64, tol: f64) -> Result<(f64, f64)>
where
    F: FnMut(f64) -> Result<f64>,
{
    let (x, v) = golden_max(|x| f(x).map(|v| -v), lo, hi, tol)?;
    Ok((x, -v))
}

/// How many local grid maxima are refined: the largest few, since a lower grid maximum can
/// hide a taller peak between samples only if it is nearly as tall.
const REFINED_PEAKS: usize = 4;

/// The peak of `f(omega)` over `omegas` (ascending, rad/s). With `refine`, the largest interior
/// local maxima are polished by golden-section search in `log10(omega)` between their grid
/// neighbours, so the result does not depend on the grid spacing near the peak. A maximum at an
/// end of the grid is returned as is: the supremum may then lie outside the grid.
pub fn peak_over<F>(mut f: F, omegas: &[f64], refine: bool) -> Result<Peak>
where
    F: FnMut(f64) -> Result<f64>,
{
    if omegas.is_empty() {
        return Err(RobustError::OutOfRange {
            field: "omegas",
            value: 0.0,
            reason: "needs at least one frequency",
        });
    }
    let values = omegas.iter().map(|&w| f(w)).collect::<Result<Vec<f64>>>()?;
    peak_of_samples(f, omegas, &values, refine)
}

/// As [`peak_over`], with the grid values already computed (`values[i] = f(omegas[i])`).
pub fn peak_of_samples<F>(mut f: F, omegas: &[f64], values: &[f64], refine: bool) -> Result<Peak>
where
    F: FnMut(f64) -> Result<f64>,
{
    if omegas.is_empty() || omegas.len() != values.len() {
        return Err(RobustError::Dimension(format!(
            "{} frequencies and {} values",
            omegas.len(),
            values.len()
        )));
    }
    let mut best = Peak {
        omega_rad_s: omegas[0],
        value: values[0],
    };
    for (&w, &v) in omegas.iter().zip(values) {
        if v > best.value {
            best = Peak {
                omega_rad_s: w,
                value: v,
            };
        }
    }
    if !refine || omegas.len() < 3 {
        return Ok(best);
    }
    let mut maxima: Vec<usize> = (1..omegas.len() - 1)
        .filter(|&i| values[i] >= values[i - 1] && values[i] >= values[i + 1])
        .collect();
    maxima.sort_by(|&i, &j| values[j].total_cmp(&values[i]));
    for &i in maxima.iter().take(REFINED_PEAKS) {
        let lo = omegas[i - 1].log10();
        let hi = omegas[i + 1].log10();
        let (t, v) = golden_max(|t| f(10f64.powf(t)), lo, hi, 1e-10)?;
        if v > best.value {
            best = Peak {
                omega_rad_s: 10f64.powf(t),
                value: v,
            };
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_matches_logspace_and_rejects_bad_input() {
        let w = FrequencyGrid::paper_table1().omegas().unwrap();
        assert_eq!(w.len(), 200);
        assert_eq!(w[0], 1e-3);
        assert_eq!(w[199], 10.0);
        let ratio = (w[1] / w[0]).log10();
        assert!((ratio - 4.0 / 199.0).abs() < 1e-12);
        assert!(FrequencyGrid::new(1.0, 0.1, 10).is_err());
        assert!(FrequencyGrid::new(0.0, 1.0, 10).is_err());
        assert!(FrequencyGrid::new(0.1, 1.0, 1).is_err());
    }

    #[test]
    fn refinement_finds_a_peak_between_samples() {
        // A resonance-like bump at 0.2 rad/s, 0.2 decade from the nearest sample.
        let f = |w: f64| Ok(1.0 / (1.0 + 50.0 * (w.log10() - 0.2f64.log10()).powi(2)));
        let grid = FrequencyGrid::new(1e-2, 10.0, 7).unwrap().omegas().unwrap();
        let coarse = peak_over(f, &grid, false).unwrap();
        let fine = peak_over(f, &grid, true).unwrap();
        assert!(coarse.value < 0.95);
        assert!((fine.value - 1.0).abs() < 1e-12);
        assert!((fine.omega_rad_s / 0.2 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn golden_section_finds_parabola_vertex() {
        let (x, v) = golden_min(|x| Ok((x - 1.25).powi(2) + 3.0), -10.0, 10.0, 1e-12).unwrap();
        assert!((x - 1.25).abs() < 1e-6);
        assert!((v - 3.0).abs() < 1e-12);
    }
}
