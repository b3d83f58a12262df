//! Comparisons of histories `(t, value)`, sorted by time: a simulated surge front or probe
//! pressure against another run's or a measured one. Pure functions of the series, in whatever
//! consistent units the caller gives (the cases and the study's reference pass SI or
//! Froude-scaled values); they know nothing of cases or files.

/// RMS of `(x_sim - x_exp) / a` over the experimental points `(t, x)` up to the time the
/// simulated front first reaches `wall` (or its end), skipping measured points at or past
/// `wall`, with the simulated front interpolated linearly in time. `None` without points.
pub fn front_error(
    simulated: &[(f64, f64)],
    experiment: &[(f64, f64)],
    a: f64,
    wall: f64,
) -> Option<f64> {
    let end = simulated.last()?.0;
    let wall_time = simulated
        .iter()
        .find(|(_, x)| *x >= wall)
        .map_or(end, |(t, _)| *t);
    let (mut sum_sq, mut n) = (0.0, 0usize);
    for &(t, x_exp) in experiment {
        if t > wall_time || x_exp >= wall {
            continue;
        }
        sum_sq += ((interpolate(simulated, t) - x_exp) / a).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum_sq / n as f64).sqrt())
}

/// The history's value at `t`, linear between samples, held at its ends.
fn interpolate(series: &[(f64, f64)], t: f64) -> f64 {
    let k = series.partition_point(|(ts, _)| *ts < t);
    match k {
        0 => series[0].1,
        k if k >= series.len() => series[series.len() - 1].1,
        k => {
            let (t0, x0) = series[k - 1];
            let (t1, x1) = series[k];
            x0 + (x1 - x0) * (t - t0) / (t1 - t0)
        }
    }
}

/// The mean of the samples with `|t - at| <= half`, `None` when there are none.
pub fn window_mean(series: &[(f64, f64)], at: f64, half: f64) -> Option<f64> {
    let lo = series.partition_point(|(t, _)| *t < at - half);
    let hi = series.partition_point(|(t, _)| *t <= at + half);
    (hi > lo).then(|| series[lo..hi].iter().map(|(_, v)| v).sum::<f64>() / (hi - lo) as f64)
}

/// The mean of a history's samples with `from <= t <= to`; `None` when the history holds none
/// there (it ends before `from`, or stops short of `to`: a mean over part of the span would not
/// be the same quantity).
pub fn span_mean(series: &[(f64, f64)], from: f64, to: f64) -> Option<f64> {
    if series.last().is_none_or(|(t, _)| *t < to) {
        return None;
    }
    window_mean(series, 0.5 * (from + to), 0.5 * (to - from))
}

/// A history's mean over `from..=to` over the measured one's there, less 1 (`None` where either
/// has no samples over the whole span, or the measured mean is not positive).
pub fn span_mean_error(
    run: &[(f64, f64)],
    measured: &[(f64, f64)],
    from: f64,
    to: f64,
) -> Option<f64> {
    match (span_mean(run, from, to), span_mean(measured, from, to)) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b - 1.0),
        _ => None,
    }
}

/// The moving mean of a history over `window`, at each of its samples.
pub fn moving_mean(series: &[(f64, f64)], window: f64) -> Vec<(f64, f64)> {
    series
        .iter()
        .filter_map(|&(t, _)| Some((t, window_mean(series, t, 0.5 * window)?)))
        .collect()
}

/// How far a pressure history departs from a reference one: the RMS, over the reference's
/// samples from its first non-zero pressure (the flow's arrival at the probe) to the end of the
/// shorter history, of the difference of the two histories' moving means over `window`,
/// divided by `scale`. The moving mean is what makes two impact histories comparable: a weakly
/// compressible fluid's wall pressure rings at the acoustic period, so single samples of two
/// good runs differ by their peak height. `None` when the reference never sees the flow or the
/// run ends before it arrives.
pub fn probe_deviation(
    run: &[(f64, f64)],
    reference: &[(f64, f64)],
    window: f64,
    scale: f64,
) -> Option<f64> {
    let arrival = reference.iter().find(|(_, p)| *p != 0.0)?.0;
    let end = run.last()?.0.min(reference.last()?.0);
    let half = 0.5 * window;
    let (mut sum_sq, mut n) = (0.0, 0usize);
    for &(t, _) in reference.iter().filter(|(t, _)| *t >= arrival && *t <= end) {
        let (Some(a), Some(b)) = (window_mean(run, t, half), window_mean(reference, t, half))
        else {
            continue;
        };
        sum_sq += ((a - b) / scale).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum_sq / n as f64).sqrt())
}

/// A measured quantity over repeated experiments: pointwise percentile curves against time,
/// each `(t, value)` sorted by time, on one clock.
#[derive(Debug, Clone)]
pub struct Band {
    pub low: Vec<(f64, f64)>,
    pub median: Vec<(f64, f64)>,
    pub high: Vec<(f64, f64)>,
}

/// A probe's history against a measured [`Band`] (see [`against_band`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BandScores {
    /// Simulated minus measured arrival (time units of the series): the first sample at or
    /// above the threshold in each.
    pub arrival_error: Option<f64>,
    /// RMS of the run's moving mean against the median's, from the measured arrival on.
    pub rms: Option<f64>,
    /// The share of those samples whose moving mean lies within the band's (low to high).
    pub share_in_band: Option<f64>,
}

/// The first time a history reaches `threshold`.
pub fn arrival(series: &[(f64, f64)], threshold: f64) -> Option<f64> {
    series
        .iter()
        .find(|(_, v)| *v >= threshold)
        .map(|(t, _)| *t)
}

/// Scores a probe's history against a measured band: the arrival error (first samples at or
/// above `threshold`), then, at each of the run's samples from the measured arrival to the end
/// of the shorter history, the run's moving mean over `window` against the band's curves'
/// moving means over the same window: their RMS difference from the median and the share
/// within low to high. Means over the same window on both sides, so neither is smoothed more
/// than the other. A run that never arrives gets no arrival error, and no RMS or share when it
/// ends before the measured arrival.
pub fn against_band(run: &[(f64, f64)], band: &Band, window: f64, threshold: f64) -> BandScores {
    let measured = arrival(&band.median, threshold);
    let arrival_error = match (arrival(run, threshold), measured) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    let (Some(start), Some(run_end), Some(band_end)) = (measured, run.last(), band.median.last())
    else {
        return BandScores {
            arrival_error,
            ..BandScores::default()
        };
    };
    let end = run_end.0.min(band_end.0);
    let half = 0.5 * window;
    let (mut sum_sq, mut inside, mut n) = (0.0, 0usize, 0usize);
    for &(t, _) in run.iter().filter(|(t, _)| *t >= start && *t <= end) {
        let means = (
            window_mean(run, t, half),
            window_mean(&band.median, t, half),
            window_mean(&band.low, t, half),
            window_mean(&band.high, t, half),
        );
        let (Some(p), Some(median), Some(low), Some(high)) = means else {
            continue;
        };
        sum_sq += (p - median).powi(2);
        inside += usize::from(p >= low && p <= high);
        n += 1;
    }
    BandScores {
        arrival_error,
        rms: (n > 0).then(|| (sum_sq / n as f64).sqrt()),
        share_in_band: (n > 0).then(|| inside as f64 / n as f64),
    }
}

/// A probe's history against one measured history (see [`against_measurement`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MeasuredScores {
    /// Simulated minus measured arrival (time units of the series): the first sample at or
    /// above the threshold in each.
    pub arrival_error: Option<f64>,
    /// The run's first peak over the measured one, less 1: the largest moving mean up to the
    /// peak's horizon, in each.
    pub peak_error: Option<f64>,
    /// RMS of the run's moving mean against the measured one's, from the measured arrival to
    /// the end of the shorter history.
    pub rms: Option<f64>,
}

/// Scores a history against a measured one, both moving-meaned over the same `window`: the
/// arrival error (first samples at or above `threshold`), the first peak (the largest moving
/// mean at or before `peak_until`) relative to the measured one, and the RMS difference of the
/// moving means at the run's samples from the measured arrival to the end of the shorter
/// history. A run that never arrives gets no arrival error; nothing is scored where the
/// measurement has no arrival or no peak.
pub fn against_measurement(
    run: &[(f64, f64)],
    measured: &[(f64, f64)],
    window: f64,
    threshold: f64,
    peak_until: f64,
) -> MeasuredScores {
    let half = 0.5 * window;
    let measured_arrival = arrival(measured, threshold);
    let arrival_error = match (arrival(run, threshold), measured_arrival) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    let peak = |series: &[(f64, f64)]| {
        series
            .iter()
            .filter(|(t, _)| *t <= peak_until)
            .filter_map(|&(t, _)| window_mean(series, t, half))
            .reduce(f64::max)
    };
    let peak_error = match (peak(run), peak(measured)) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b - 1.0),
        _ => None,
    };
    let rms = match (measured_arrival, run.last(), measured.last()) {
        (Some(start), Some(run_end), Some(measured_end)) => {
            let end = run_end.0.min(measured_end.0);
            let (mut sum_sq, mut n) = (0.0, 0usize);
            for &(t, _) in run.iter().filter(|(t, _)| *t >= start && *t <= end) {
                if let (Some(a), Some(b)) =
                    (window_mean(run, t, half), window_mean(measured, t, half))
                {
                    sum_sq += (a - b).powi(2);
                    n += 1;
                }
            }
            (n > 0).then(|| (sum_sq / n as f64).sqrt())
        }
        _ => None,
    };
    MeasuredScores {
        arrival_error,
        peak_error,
        rms,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn band_of(median: &[(f64, f64)], half_width: f64) -> Band {
        let shifted = |d: f64| median.iter().map(|&(t, v)| (t, v + d)).collect();
        Band {
            low: shifted(-half_width),
            median: median.to_vec(),
            high: shifted(half_width),
        }
    }

    /// A pulse arriving at `t0`: zero before, then `1 + a sin(2 pi t / period)` until 1.
    fn pulse(t0: f64, a: f64, dt: f64) -> Vec<(f64, f64)> {
        (0..=(1.0 / dt).round() as usize)
            .map(|k| k as f64 * dt)
            .map(|t| {
                let v = if t < t0 {
                    0.0
                } else {
                    1.0 + a * (2.0 * std::f64::consts::PI * t / 0.01).sin()
                };
                (t, v)
            })
            .collect()
    }

    /// A history against one measurement: itself scores zero; a copy late by `d` and scaled
    /// by `k` scores an arrival error of `d`, a peak error of `k - 1` and an RMS of the scaled
    /// difference where the pulse is flat; the peak's horizon excludes a later, higher peak.
    #[test]
    fn a_late_and_high_copy_scores_its_lateness_and_height() {
        let measured = pulse(0.4, 0.0, 1e-3);
        let same = against_measurement(&measured, &measured, 0.004, 0.5, 2.0);
        assert_eq!(same.arrival_error, Some(0.0));
        assert_eq!(same.peak_error, Some(0.0));
        assert_eq!(same.rms, Some(0.0));
        let late: Vec<_> = pulse(0.45, 0.0, 1e-3)
            .into_iter()
            .map(|(t, v)| (t, 1.25 * v))
            .collect();
        let s = against_measurement(&late, &measured, 0.004, 0.5, 2.0);
        assert!((s.arrival_error.unwrap() - 0.05).abs() < 1.5e-3, "{s:?}");
        assert!((s.peak_error.unwrap() - 0.25).abs() < 1e-12, "{s:?}");
        // 0.05 s of the 0.6 s scored the pulse is missing (1 against 0), the rest 0.25 high.
        let expected = ((0.05 * 1.0 + 0.55 * 0.0625) / 0.6f64).sqrt();
        assert!(
            (s.rms.unwrap() - expected).abs() < 0.02,
            "{s:?} against {expected}"
        );
        let mut later_peak = measured.clone();
        later_peak.push((1.5, 10.0));
        let horizon = against_measurement(&later_peak, &measured, 0.004, 0.5, 1.2);
        assert_eq!(horizon.peak_error, Some(0.0));
        let never: Vec<_> = measured.iter().map(|&(t, _)| (t, 0.0)).collect();
        let none = against_measurement(&never, &measured, 0.004, 0.5, 2.0);
        assert_eq!(none.arrival_error, None);
        assert_eq!(none.peak_error, Some(-1.0));
    }

    /// The measured curve scored against itself, sampled coarser: no arrival error beyond the
    /// sampling, no RMS beyond what the coarse means miss, wholly inside its band.
    #[test]
    fn the_measurement_against_itself_scores_zero() {
        let fine = pulse(0.4, 0.0, 5e-5);
        let coarse = pulse(0.4, 0.0, 1e-3);
        let s = against_band(&coarse, &band_of(&fine, 0.2), 0.004, 0.5);
        assert!(s.arrival_error.expect("arrives").abs() <= 1e-3);
        assert!(s.rms.expect("scored") < 0.05, "{s:?}");
        assert_eq!(s.share_in_band, Some(1.0));
    }

    /// Shifted and offset histories: the arrival error is the shift, the RMS the offset, the
    /// share in band is one inside the band and zero outside.
    #[test]
    fn shifts_and_offsets_are_measured() {
        let band = band_of(&pulse(0.4, 0.0, 5e-5), 0.2);
        let late: Vec<_> = pulse(0.41, 0.0, 1e-3);
        let s = against_band(&late, &band, 0.004, 0.5);
        assert!(
            (s.arrival_error.expect("arrives") - 0.01).abs() < 1e-4,
            "{s:?}"
        );
        for (offset, share) in [(0.1, 1.0), (0.3, 0.0)] {
            let high: Vec<_> = pulse(0.4, 0.0, 1e-3)
                .into_iter()
                .map(|(t, v)| (t, if v > 0.0 { v + offset } else { v }))
                .collect();
            let s = against_band(&high, &band, 0.004, 0.5);
            // Away from the arrival's window the difference is the offset.
            assert!(
                (s.rms.expect("scored") - offset).abs() < 0.05 * offset + 0.03,
                "{s:?}"
            );
            let got = s.share_in_band.expect("scored");
            assert!((got - share).abs() < 0.02, "offset {offset}: {got}");
        }
    }

    /// Ringing faster than the window averages out: a run oscillating about the median by
    /// twice the band's half-width at a period of a quarter of the window (sampled ten times a
    /// period) stays in the band
    /// nearly always, while without the means (a window shorter than the sampling) it would
    /// leave it at every swing.
    #[test]
    fn the_window_averages_ringing_faster_than_itself() {
        let band = band_of(&pulse(0.4, 0.0, 5e-5), 0.1);
        let ringing: Vec<_> = (0..=10_000)
            .map(|k| k as f64 * 1e-4)
            .map(|t| {
                let v = if t < 0.4 {
                    0.0
                } else {
                    1.0 + 0.2 * (2.0 * std::f64::consts::PI * t / 0.001).sin()
                };
                (t, v)
            })
            .collect();
        let averaged = against_band(&ringing, &band, 0.004, 0.5);
        assert!(
            averaged.share_in_band.expect("scored") > 0.95,
            "{averaged:?}"
        );
        let raw = against_band(&ringing, &band, 1e-4, 0.5);
        assert!(raw.share_in_band.expect("scored") < 0.8, "{raw:?}");
    }

    /// A run that ends before the measured arrival has an arrival error only if it arrived.
    #[test]
    fn a_run_ending_before_arrival_is_not_scored() {
        let band = band_of(&pulse(0.4, 0.0, 5e-5), 0.1);
        let short: Vec<_> = pulse(0.4, 0.0, 1e-3).into_iter().take(100).collect();
        let s = against_band(&short, &band, 0.004, 0.5);
        assert_eq!(s, BandScores::default());
    }

    /// The front error stops where the simulated front first reaches the wall: a front parked
    /// just short of a wall it reached is scored up to then.
    #[test]
    fn the_front_error_stops_at_the_wall() {
        let experiment: Vec<_> = (0..=10).map(|k| (k as f64 * 0.1, k as f64 * 0.1)).collect();
        let on_time = experiment.clone();
        assert!(front_error(&on_time, &experiment, 1.0, 2.0).expect("points") < 1e-15);
        // Ahead by 0.1 until the wall at 0.6, then parked there.
        let ahead: Vec<_> = experiment
            .iter()
            .map(|&(t, x)| (t, (x + 0.1).min(0.6)))
            .collect();
        let e = front_error(&ahead, &experiment, 1.0, 0.6).expect("points");
        assert!((e - 0.1).abs() < 1e-12, "{e}");
    }

    /// A history against itself deviates by zero; against a copy shifted by a constant `d`
    /// by `d / scale`, whatever the window; a sine of period T averaged over whole periods
    /// vanishes, so a ringing on top of a shared mean is not counted, while with a window
    /// much shorter than T it is counted nearly in full (RMS of a sine: amplitude / sqrt 2).
    #[test]
    fn probe_deviation_compares_moving_means() {
        let dt = 1e-3;
        let base: Vec<(f64, f64)> = (0..600)
            .map(|k| {
                let t = k as f64 * dt;
                (t, if t < 0.2 { 0.0 } else { 3000.0 * (1.0 - t) })
            })
            .collect();
        assert_eq!(probe_deviation(&base, &base, 0.04, 1000.0), Some(0.0));
        let shifted: Vec<_> = base.iter().map(|(t, p)| (*t, p + 500.0)).collect();
        let d = probe_deviation(&shifted, &base, 0.04, 1000.0).unwrap();
        assert!((d - 0.5).abs() < 1e-12, "{d}");
        let period = 0.01;
        let ringing: Vec<_> = base
            .iter()
            .map(|(t, p)| {
                (
                    *t,
                    p + 800.0 * (2.0 * std::f64::consts::PI * t / period).sin(),
                )
            })
            .collect();
        let whole_periods = probe_deviation(&ringing, &base, 4.0 * period, 1000.0).unwrap();
        assert!(whole_periods < 0.03, "{whole_periods}");
        let short = probe_deviation(&ringing, &base, 0.0, 1000.0).unwrap();
        assert!((short - 0.8 / 2f64.sqrt()).abs() < 0.01, "{short}");
        // The comparison starts where the flow reaches the probe in the reference.
        let late: Vec<_> = base
            .iter()
            .map(|(t, p)| (*t, if *t < 0.3 { 0.0 } else { *p }))
            .collect();
        assert!(probe_deviation(&late, &base, 0.0, 1000.0).unwrap() > 0.5);
        assert_eq!(probe_deviation(&base, &[(0.0, 0.0); 3], 0.04, 1000.0), None);
    }
}
