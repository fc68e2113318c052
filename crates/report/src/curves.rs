//! Learning curves over seeds: each seed's tests interpolated onto a common grid, their mean and a
//! bootstrap band.

use super::stats::{self, BOOTSTRAP_SEED};

/// Grid points from 0 to the right end of the axis (both included).
pub const CURVE_POINTS: usize = 101;

/// Bootstrap resamples per grid point (fewer than the tables' 10,000: 101 points per arm).
pub const CURVE_RESAMPLES: usize = 1000;

/// A seed's curve at `x`: linear between its points (sorted by x), `None` outside
/// `[first x, last x]` (no extrapolation).
#[must_use]
pub fn interpolate(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    let (first, last) = (curve.first()?, curve.last()?);
    if x < first.0 || x > last.0 {
        return None;
    }
    let i = curve.partition_point(|p| p.0 <= x);
    if i == 0 || i == curve.len() {
        // x equals the first point's x (only possible when all points share it) or the last's.
        return Some(if i == 0 { first.1 } else { last.1 });
    }
    let ((x0, y0), (x1, y1)) = (curve[i - 1], curve[i]);
    Some(if x1 > x0 {
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    } else {
        y1
    })
}

/// Mean and 95 % band of several seeds' curves on a grid, as drawable pieces: a piece breaks
/// where too few seeds have data (one for the mean, two for the band).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Band {
    /// Pieces of the mean curve, `(x, mean)`.
    pub mean: Vec<Vec<(f64, f64)>>,
    /// Pieces of the band, `(x, lo, hi)`.
    pub band: Vec<Vec<(f64, f64, f64)>>,
}

/// The mean across `curves` at [`CURVE_POINTS`] points from 0 to `x_max`, each over the seeds with
/// data there, and its bootstrap band ([`CURVE_RESAMPLES`] resamples).
#[must_use]
pub fn band(curves: &[Vec<(f64, f64)>], x_max: f64) -> Band {
    let mut out = Band::default();
    let (mut mean_piece, mut band_piece) = (Vec::new(), Vec::new());
    for k in 0..CURVE_POINTS {
        let x = x_max * k as f64 / (CURVE_POINTS - 1) as f64;
        let ys: Vec<f64> = curves.iter().filter_map(|c| interpolate(c, x)).collect();
        match stats::mean(&ys) {
            Some(m) => mean_piece.push((x, m)),
            None => flush(&mut mean_piece, &mut out.mean),
        }
        // The same resamples at every grid point (common random numbers): with few seeds the
        // percentile picks different resample means from point to point otherwise, and the band
        // flickers with notches that mean nothing.
        match stats::bootstrap_mean_ci(&ys, CURVE_RESAMPLES, BOOTSTRAP_SEED) {
            Some(ci) => band_piece.push((x, ci.lo, ci.hi)),
            None => flush(&mut band_piece, &mut out.band),
        }
    }
    flush(&mut mean_piece, &mut out.mean);
    flush(&mut band_piece, &mut out.band);
    out
}

fn flush<T>(piece: &mut Vec<T>, pieces: &mut Vec<Vec<T>>) {
    if !piece.is_empty() {
        pieces.push(std::mem::take(piece));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_never_extrapolates() {
        let c = [(1.0, 0.2), (2.0, 0.4), (4.0, 0.8)];
        assert_eq!(interpolate(&c, 0.5), None);
        assert_eq!(interpolate(&c, 4.5), None);
        assert_eq!(interpolate(&c, 1.0), Some(0.2));
        assert_eq!(interpolate(&c, 4.0), Some(0.8));
        assert!((interpolate(&c, 1.5).unwrap() - 0.3).abs() < 1e-12);
        assert!((interpolate(&c, 3.0).unwrap() - 0.6).abs() < 1e-12);
        assert_eq!(interpolate(&[], 1.0), None);
    }

    #[test]
    fn seeds_contribute_only_where_they_have_data() {
        // Seed a covers [10, 100], seed b [10, 50]. Grid step 1 on [0, 100].
        let a = vec![(10.0, 0.2), (100.0, 0.2)];
        let b = vec![(10.0, 0.6), (50.0, 0.6)];
        let band = band(&[a, b], 100.0);
        assert_eq!(band.mean.len(), 1);
        let mean = &band.mean[0];
        assert_eq!(mean.first().unwrap().0, 10.0);
        assert_eq!(mean.last().unwrap().0, 100.0);
        let at = |x: f64| mean.iter().find(|p| (p.0 - x).abs() < 1e-9).unwrap().1;
        assert!((at(30.0) - 0.4).abs() < 1e-12);
        assert!((at(80.0) - 0.2).abs() < 1e-12); // only seed a
        // The band needs two seeds: [10, 50] only, and it spans the two values.
        assert_eq!(band.band.len(), 1);
        let (x0, x1) = (band.band[0].first().unwrap().0, band.band[0].last().unwrap().0);
        assert_eq!((x0, x1), (10.0, 50.0));
        assert!(
            band.band[0]
                .iter()
                .all(|&(_, lo, hi)| lo >= 0.2 - 1e-12 && hi <= 0.6 + 1e-12 && lo < hi)
        );
    }
}
