//! Summary statistics and paired tests for the ablation (model.md §8).
//!
//! * [`mean_sd`]: mean and sample standard deviation (divisor n − 1).
//! * [`paired_t_test`]: two-sided paired t-test of `a` against `b` on the differences
//!   `d_k = a_k − b_k`: t = mean(d) / (sd(d) / √n), df = n − 1,
//!   p = 2 · P(T_df > |t|) from the Student t distribution of `statrs`. It also gives
//!   the paired Cohen's d, d_z = mean(d) / sd(d) (sd with n − 1), the standardised mean
//!   difference of paired samples; [`paired_cohens_d`] gives it alone.
//!
//! The results equal `scipy.stats.ttest_rel(a, b)` (statistic, pvalue, df) and
//! `d.mean() / d.std(ddof=1)` to 1e-10 on the examples of the tests.
//!
//! # Rules for degenerate samples
//!
//! * Fewer than two values (pairs): no test, `None` (the sample sd needs n ≥ 2).
//!   [`mean_sd`] of one value has `sd = NaN`; of none, `None`.
//! * Zero variance of the differences: as scipy, the ratio is taken literally.
//!   A constant nonzero difference gives t = d_z = ±∞ and p = 0; identical samples
//!   (all differences 0) give t = d_z = p = NaN ("no evidence either way").
//! * NaN or infinite inputs are an error naming the position ([`Error::NonFiniteSample`]);
//!   samples of different lengths are [`Error::Length`]. Callers drop missing values
//!   (and their partner) before calling.

use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::error::{Error, Result};

/// Mean and sample standard deviation of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSd {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (divisor n − 1); NaN when n = 1.
    pub sd: f64,
}

/// The outcome of a paired two-sided t-test of `a` against `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedTest {
    /// Number of pairs.
    pub n: usize,
    /// Mean of the differences a − b.
    pub mean_diff: f64,
    /// Sample standard deviation of the differences (divisor n − 1).
    pub sd_diff: f64,
    /// t statistic, mean_diff / (sd_diff / √n).
    pub t: f64,
    /// Degrees of freedom, n − 1.
    pub df: f64,
    /// Two-sided p value, 2 · P(T_df > |t|).
    pub p: f64,
    /// Paired Cohen's d, mean_diff / sd_diff.
    pub d_z: f64,
}

fn check_finite(what: &'static str, xs: &[f64]) -> Result<()> {
    match xs.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFiniteSample { what, index, value: xs[index] }),
        None => Ok(()),
    }
}

/// Two-pass mean and sample sd of finite values (n ≥ 1).
fn moments(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let ss: f64 = xs.iter().map(|x| (x - mean) * (x - mean)).sum();
    let sd = if xs.len() < 2 { f64::NAN } else { (ss / (n - 1.0)).sqrt() };
    (mean, sd)
}

/// Mean and sample sd of `xs`; `None` for an empty sample, `sd = NaN` for one value.
///
/// ```
/// let m = analysis::stats::mean_sd(&[1.0, 2.0, 3.0]).unwrap().unwrap();
/// assert_eq!((m.n, m.mean, m.sd), (3, 2.0, 1.0));
/// ```
pub fn mean_sd(xs: &[f64]) -> Result<Option<MeanSd>> {
    check_finite("x", xs)?;
    if xs.is_empty() {
        return Ok(None);
    }
    let (mean, sd) = moments(xs);
    Ok(Some(MeanSd { n: xs.len(), mean, sd }))
}

fn differences(a: &[f64], b: &[f64]) -> Result<Vec<f64>> {
    if a.len() != b.len() {
        return Err(Error::Length { what: "paired sample b", got: b.len(), expected: a.len() });
    }
    check_finite("a", a)?;
    check_finite("b", b)?;
    Ok(a.iter().zip(b).map(|(x, y)| x - y).collect())
}

/// Paired two-sided t-test and d_z of `a` against `b` (pairs `(a[k], b[k])`); `None`
/// with fewer than two pairs. See the module docs for zero variance.
///
/// ```
/// // Differences 1, 2, 3: mean 2, sd 1, t = 2√3, df 2, p = 1 − √(6/7), d_z = 2.
/// let r = analysis::stats::paired_t_test(&[1.0, 2.0, 3.0], &[0.0; 3]).unwrap().unwrap();
/// assert!((r.t - 2.0 * 3f64.sqrt()).abs() < 1e-12 && (r.p - (1.0 - (6.0f64 / 7.0).sqrt())).abs() < 1e-12);
/// ```
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Result<Option<PairedTest>> {
    let d = differences(a, b)?;
    if d.len() < 2 {
        return Ok(None);
    }
    let n = d.len();
    let (mean_diff, sd_diff) = moments(&d);
    let df = (n - 1) as f64;
    let t = mean_diff / (sd_diff / (n as f64).sqrt());
    let p = if t.is_nan() {
        f64::NAN
    } else {
        let dist = StudentsT::new(0.0, 1.0, df).expect("df >= 1 is a valid Student t");
        (2.0 * dist.sf(t.abs())).min(1.0)
    };
    Ok(Some(PairedTest { n, mean_diff, sd_diff, t, df, p, d_z: mean_diff / sd_diff }))
}

/// Paired Cohen's d, d_z = mean(a − b) / sd(a − b); `None` with fewer than two pairs.
pub fn paired_cohens_d(a: &[f64], b: &[f64]) -> Result<Option<f64>> {
    let d = differences(a, b)?;
    if d.len() < 2 {
        return Ok(None);
    }
    let (mean, sd) = moments(&d);
    Ok(Some(mean / sd))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-10;

    fn close(got: f64, want: f64, what: &str) {
        assert!((got - want).abs() <= TOL, "{what}: got {got:.17e}, want {want:.17e}");
    }

    fn check(a: &[f64], b: &[f64], t: f64, p: f64, df: f64, d_z: f64) {
        let r = paired_t_test(a, b).unwrap().unwrap();
        close(r.t, t, "t");
        close(r.p, p, "p");
        close(r.df, df, "df");
        close(r.d_z, d_z, "d_z");
        close(paired_cohens_d(a, b).unwrap().unwrap(), d_z, "paired_cohens_d");
    }

    /// Closed forms of the t distribution with 1 and 2 degrees of freedom, by hand:
    /// df = 1: P(|T| > t) = 1 − (2/π)·atan(t); df = 2: P(|T| > t) = 1 − t/√(t² + 2).
    #[test]
    fn closed_form_small_df() {
        // d = (1, 3): mean 2, sd √2, t = 2 / (√2/√2) = 2, d_z = √2.
        check(&[1.0, 3.0], &[0.0, 0.0], 2.0, 1.0 - 2.0 / std::f64::consts::PI * 2f64.atan(), 1.0, 2f64.sqrt());
        // d = (1, 2, 3): mean 2, sd 1, t = 2√3, p = 1 − 2√3/√14 = 1 − √(6/7), d_z = 2.
        let t = 2.0 * 3f64.sqrt();
        check(&[2.0, 4.0, 6.0], &[1.0, 2.0, 3.0], t, 1.0 - (6.0f64 / 7.0).sqrt(), 2.0, 2.0);
    }

    /// Reference numbers from scipy 1.17.1 (numpy 2.4.6):
    /// `r = scipy.stats.ttest_rel(a, b)`, `d = np.array(a) - np.array(b)`,
    /// `d.mean() / d.std(ddof=1)`, printed with `repr`.
    #[test]
    fn against_scipy() {
        check(
            &[1.2, 3.4, 2.2, 5.1, 4.0],
            &[1.0, 2.9, 2.5, 4.2, 3.1],
            1.9369919939163724,
            0.12480803477179936,
            4.0,
            0.8662491540539736,
        );
        check(
            &[0.031, 0.027, 0.035, 0.029, 0.033, 0.030, 0.028, 0.034],
            &[0.041, 0.039, 0.036, 0.044, 0.040, 0.038, 0.043, 0.037],
            -4.858327333723546,
            0.0018386760372183493,
            7.0,
            -1.717678101449939,
        );
        check(
            &[10.0, 12.5, 9.75, 11.0, 10.5, 13.25],
            &[10.25, 12.0, 10.5, 11.5, 10.0, 13.0],
            -0.19104017997521752,
            0.8560092340671522,
            5.0,
            -0.07799182688479127,
        );
    }

    /// scipy: `a = np.array([1.2, 3.4, 2.2, 5.1, 4.0])`, `a.mean()`, `a.std(ddof=1)`.
    #[test]
    fn mean_and_sd() {
        let m = mean_sd(&[1.2, 3.4, 2.2, 5.1, 4.0]).unwrap().unwrap();
        assert_eq!(m.n, 5);
        close(m.mean, 3.1799999999999997, "mean");
        close(m.sd, 1.5238110119040351, "sd");
        let one = mean_sd(&[4.5]).unwrap().unwrap();
        assert_eq!(one.mean, 4.5);
        assert!(one.sd.is_nan());
        assert_eq!(mean_sd(&[]).unwrap(), None);
    }

    #[test]
    fn degenerate_samples() {
        assert_eq!(paired_t_test(&[1.0], &[2.0]).unwrap(), None);
        assert_eq!(paired_t_test(&[], &[]).unwrap(), None);
        assert_eq!(paired_cohens_d(&[1.0], &[2.0]).unwrap(), None);
        // Constant nonzero difference (exact in binary): t = +inf, p = 0 (scipy: inf, 0.0).
        let r = paired_t_test(&[1.5, 2.5, 3.5], &[1.0, 2.0, 3.0]).unwrap().unwrap();
        assert_eq!((r.t, r.p, r.d_z), (f64::INFINITY, 0.0, f64::INFINITY));
        let r = paired_t_test(&[1.0, 2.0, 3.0], &[1.5, 2.5, 3.5]).unwrap().unwrap();
        assert_eq!((r.t, r.p, r.d_z), (f64::NEG_INFINITY, 0.0, f64::NEG_INFINITY));
        // Identical samples: NaN throughout.
        let r = paired_t_test(&[1.0, 2.0], &[1.0, 2.0]).unwrap().unwrap();
        assert!(r.t.is_nan() && r.p.is_nan() && r.d_z.is_nan());
        assert_eq!(r.mean_diff, 0.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        let e = paired_t_test(&[1.0, 2.0], &[1.0]).unwrap_err().to_string();
        assert!(e.contains("has 1 entries, expected 2"), "{e}");
        let e = paired_t_test(&[1.0, f64::NAN], &[1.0, 2.0]).unwrap_err().to_string();
        assert_eq!(e, "a[1] = NaN is not finite");
        let e = mean_sd(&[f64::INFINITY]).unwrap_err().to_string();
        assert_eq!(e, "x[0] = inf is not finite");
    }
}
