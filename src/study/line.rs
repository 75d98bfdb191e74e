//! `[study.line]` what a laid line looks like, measured against the path the hand drew: its
//! width (the full width at half the peak of the mean opacity across the path), where its
//! centre lies (its distance from the path, station by station), and how much of the board it
//! covers (the opacity within the line). Values in, values out: the board's chalk and a path
//! go in, numbers come out.

use serde::Serialize;

use crate::model::{DEPOSIT_CELL_M, Deposits};

/// Spacing of the stations along the path and of the samples across it, m: half a deposit cell,
/// so every cell the line crosses is sampled.
pub const SAMPLE_M: f64 = DEPOSIT_CELL_M / 2.0;

/// The length of path over which a station's centre is averaged, m: a millimetre, about the
/// board's grain size five times, so a speck does not move the centre.
pub const CENTRE_WINDOW_M: f64 = 1.0e-3;

/// What a line is measured by (`[study.line]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineStats {
    /// Stations measured.
    pub stations: usize,
    /// Full width at half the peak of the mean cross profile, m.
    pub width_m: f64,
    /// The mean cross profile's peak opacity.
    pub peak_opacity: f64,
    /// The 95th percentile of the centre's distance from the path, m (stations that show chalk).
    pub centre_p95_m: f64,
    /// The largest minus the smallest signed offset of the centre from the path, m.
    pub centre_wander_m: f64,
    /// Mean signed offset of the centre from the path (left of the direction of travel is
    /// positive), m.
    pub centre_mean_m: f64,
    /// Mean opacity of the samples within the line (within half its width of the mean centre).
    pub mean_opacity: f64,
    /// Median of the same.
    pub median_opacity: f64,
    /// 10th percentile of the same: grain shows as a low value against the median.
    pub p10_opacity: f64,
    /// Stations whose profile shows no chalk (peak below 0.05): gaps.
    pub gap_stations: usize,
    /// Each station's peak opacity, along the path (for a dotted line's spacing).
    #[serde(skip)]
    pub station_peaks: Vec<f64>,
}

/// The opacity of the board's chalk at board point `uv`: that of the deposit cell holding it.
fn opacity_at(d: &Deposits, uv: [f64; 2]) -> f64 {
    let (i, j) = ((uv[0] / DEPOSIT_CELL_M).floor() as i64, (uv[1] / DEPOSIT_CELL_M).floor() as i64);
    d.cell_opacity(i, j)
}

/// Stations every [`SAMPLE_M`] of arc length along `path` between `from_m` and `to_m`: each its
/// point and the unit normal to its left.
fn stations(path: &[[f64; 2]], from_m: f64, to_m: f64) -> Vec<([f64; 2], [f64; 2])> {
    let mut out = Vec::new();
    let mut s0 = 0.0;
    let last = path.len().saturating_sub(2);
    for (n, w) in path.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if len == 0.0 {
            continue;
        }
        let (e, nrm) = ([(b[0] - a[0]) / len, (b[1] - a[1]) / len], [-(b[1] - a[1]) / len, (b[0] - a[0]) / len]);
        // each segment's own stations, from its start: its end belongs to the next, but the last's
        let mut k = 0usize;
        loop {
            let t = k as f64 * SAMPLE_M;
            if t > len || (t == len && n != last) || s0 + t > to_m {
                break;
            }
            if s0 + t >= from_m {
                out.push(([a[0] + t * e[0], a[1] + t * e[1]], nrm));
            }
            k += 1;
        }
        s0 += len;
    }
    out
}

/// The `q`-quantile (0 to 1) of `v` (sorted in place; nearest rank).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// `[study.line]` measure the line laid along `path` (board coordinates, m) between arc lengths
/// `from_m` and `to_m`, sampling up to `half_span_m` either side of it. None when no station
/// shows chalk.
pub fn measure(d: &Deposits, path: &[[f64; 2]], from_m: f64, to_m: f64, half_span_m: f64) -> Option<LineStats> {
    let st = stations(path, from_m, to_m);
    let n_across = (half_span_m / SAMPLE_M).round() as i64;
    let offsets: Vec<f64> = (-n_across..=n_across).map(|k| k as f64 * SAMPLE_M).collect();
    let mut mean = vec![0.0; offsets.len()];
    let mut centres = Vec::new();
    let mut gaps = 0;
    let mut rows = Vec::with_capacity(st.len());
    let mut station_peaks = Vec::with_capacity(st.len());
    for (p, nrm) in &st {
        let row: Vec<f64> = offsets.iter().map(|&o| opacity_at(d, [p[0] + o * nrm[0], p[1] + o * nrm[1]])).collect();
        let peak = row.iter().copied().fold(0.0, f64::max);
        if peak < 0.05 {
            gaps += 1;
        }
        station_peaks.push(peak);
        for (s, a) in mean.iter_mut().zip(&row) {
            *s += a / st.len() as f64;
        }
        rows.push(row);
    }
    // each station's centre: the opacity-weighted mean offset of the window of stations
    // around it (CENTRE_WINDOW_M of path), so the board's grain does not move it
    let half = (CENTRE_WINDOW_M / SAMPLE_M / 2.0).round() as usize;
    for k in 0..rows.len() {
        let (lo, hi) = (k.saturating_sub(half), (k + half + 1).min(rows.len()));
        let (mut w, mut m) = (0.0, 0.0);
        for row in &rows[lo..hi] {
            for (o, a) in offsets.iter().zip(row) {
                w += a;
                m += a * o;
            }
        }
        if w > 0.0 && rows[k].iter().copied().fold(0.0, f64::max) >= 0.05 {
            centres.push(m / w);
        }
    }
    if centres.is_empty() {
        return None;
    }
    let (peak_k, peak) = mean.iter().copied().enumerate().fold((0, 0.0), |b, (k, a)| if a > b.1 { (k, a) } else { b });
    let half = peak / 2.0;
    let cross = |k: usize, j: usize| offsets[k] + (offsets[j] - offsets[k]) * (half - mean[k]) / (mean[j] - mean[k]);
    let mut lo = offsets[0];
    for k in (1..=peak_k).rev() {
        if mean[k - 1] < half {
            lo = cross(k - 1, k);
            break;
        }
    }
    let mut hi = offsets[offsets.len() - 1];
    for k in peak_k..offsets.len() - 1 {
        if mean[k + 1] < half {
            hi = cross(k, k + 1);
            break;
        }
    }
    let centre_mean = centres.iter().sum::<f64>() / centres.len() as f64;
    let mut inside: Vec<f64> = rows
        .iter()
        .flat_map(|row| offsets.iter().zip(row).filter(|(o, _)| (**o - (lo + hi) / 2.0).abs() <= (hi - lo) / 2.0).map(|(_, a)| *a))
        .collect();
    let mean_opacity = if inside.is_empty() { 0.0 } else { inside.iter().sum::<f64>() / inside.len() as f64 };
    let mut abs_c: Vec<f64> = centres.iter().map(|c| c.abs()).collect();
    let wander = centres.iter().copied().fold(f64::NEG_INFINITY, f64::max) - centres.iter().copied().fold(f64::INFINITY, f64::min);
    Some(LineStats {
        stations: st.len(),
        width_m: hi - lo,
        peak_opacity: peak,
        centre_p95_m: quantile(&mut abs_c, 0.95),
        centre_wander_m: wander,
        centre_mean_m: centre_mean,
        mean_opacity,
        median_opacity: quantile(&mut inside.clone(), 0.5),
        p10_opacity: quantile(&mut inside, 0.1),
        gap_stations: gaps,
        station_peaks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A board with chalk of opacity `a` in the cells whose centres lie within `half_w` of the
    /// line v = `v0`, for u in [0, 0.02].
    fn band(v0: f64, half_w: f64, volume: f64) -> Deposits {
        let c = DEPOSIT_CELL_M;
        let mut cells = Vec::new();
        for i in 0..200 {
            for j in -100..100 {
                if (((j as f64) + 0.5) * c - v0).abs() <= half_w {
                    cells.push(((i, j), volume));
                }
            }
        }
        Deposits::with_cells(cells)
    }

    /// `[study.line]` a band 2 mm wide (20 whole cells) reads 2 mm wide, centred where it is
    /// laid, opaque as its cells, with no gaps; a path beside it reads its offset.
    #[test]
    fn a_band_reads_its_width_and_centre() {
        let v = 1e-14;
        let d = band(0.0, 1.0e-3, v);
        let a = d.cell_opacity(0, 0);
        let s = measure(&d, &[[0.0, 0.0], [0.02, 0.0]], 0.002, 0.018, 0.005).unwrap();
        assert!((s.width_m - 2.0e-3).abs() <= SAMPLE_M, "{s:?}");
        assert!(s.centre_p95_m <= SAMPLE_M && s.centre_wander_m <= 1e-12, "{s:?}");
        assert!((s.mean_opacity - a).abs() < 1e-12 && (s.p10_opacity - a).abs() < 1e-12 && s.gap_stations == 0, "{s:?}");
        assert!((320..=321).contains(&s.stations), "{}", s.stations);
        // the same band measured from a path 0.5 mm to its right: the centre is 0.5 mm left
        let s = measure(&d, &[[0.0, -0.5e-3], [0.02, -0.5e-3]], 0.002, 0.018, 0.005).unwrap();
        assert!((s.centre_mean_m - 0.5e-3).abs() <= SAMPLE_M && (s.centre_p95_m - 0.5e-3).abs() <= SAMPLE_M, "{s:?}");
        // a path along nothing
        assert!(measure(&d, &[[0.0, 0.05], [0.02, 0.05]], 0.0, 0.02, 0.005).is_none());
    }

    /// `[study.line]` stations follow a polyline by arc length, each with the normal to the left
    /// of its segment.
    #[test]
    fn stations_follow_the_path() {
        let st = stations(&[[0.0, 0.0], [1e-3, 0.0], [1e-3, 1e-3]], 0.0, 2e-3);
        assert!(st.len() >= 40 && st.len() <= 41, "{}", st.len());
        assert_eq!(st[0], ([0.0, 0.0], [-0.0, 1.0]));
        let turn = st.iter().position(|s| s.1 == [-1.0, 0.0]).unwrap();
        assert!((19..=21).contains(&turn) && st[turn].0 == [1e-3, 0.0], "{turn} {:?}", st[turn]);
        assert!((2..=3).contains(&stations(&[[0.0, 0.0], [1e-3, 0.0]], 0.5e-3, 0.6e-3).len()));
    }
}
