//! A parameter's field over the lake from its samples: Gaussian-process
//! regression (`friedrich`; a squared-exponential kernel, its length
//! scale, amplitude and the noise fitted by the marginal likelihood, a
//! constant prior fitted to the data) with its uncertainty, and inverse
//! distance weighting, the baseline a GP must beat. Both estimate at any
//! points (the water cells' centres), in metres.

use friedrich::gaussian_process::GaussianProcess;
use friedrich::kernel::SquaredExp;
use friedrich::prior::ConstantPrior;

/// One sample of a parameter: where (metres, x east, y south of the map's
/// north-west corner) and what was read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub x_m: f64,
    pub y_m: f64,
    pub value: f64,
}

/// How an estimate was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Gaussian-process regression, with what the marginal likelihood
    /// chose: the kernel's length scale (m) and standard deviation, and
    /// the noise's standard deviation, in the parameter's unit.
    GaussianProcess {
        length_scale_m: f64,
        amplitude: f64,
        noise: f64,
    },
    /// Inverse distance weighting with this power of the distance.
    InverseDistance { power: f64 },
}

/// An estimate at the requested points.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub method: Method,
    pub mean: Vec<f64>,
    /// One standard deviation of the estimate (the GP's); NaN for inverse
    /// distance, which has none.
    pub sd: Vec<f64>,
}

/// Why no estimate could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    #[error("no samples with a value to estimate from")]
    NoSamples,
    #[error("a sample that is not a finite number at a finite place")]
    NotFinite,
    #[error("the Gaussian-process fit failed: {0}")]
    Fit(String),
}

fn check(samples: &[Observation]) -> Result<(), EstimateError> {
    if samples.is_empty() {
        return Err(EstimateError::NoSamples);
    }
    if samples
        .iter()
        .any(|s| !(s.x_m.is_finite() && s.y_m.is_finite() && s.value.is_finite()))
    {
        return Err(EstimateError::NotFinite);
    }
    Ok(())
}

/// Inverse distance weighting: at each point the mean of the samples
/// weighted by 1/d^power (a sample within a metre of the point decides it).
pub fn inverse_distance(
    samples: &[Observation],
    points: &[(f64, f64)],
    power: f64,
) -> Result<Estimate, EstimateError> {
    check(samples)?;
    let mean = points
        .iter()
        .map(|&(x, y)| {
            let (mut num, mut den) = (0.0, 0.0);
            for s in samples {
                let d = ((s.x_m - x).powi(2) + (s.y_m - y).powi(2)).sqrt().max(1.0);
                let w = d.powf(-power);
                num += w * s.value;
                den += w;
            }
            num / den
        })
        .collect();
    Ok(Estimate {
        method: Method::InverseDistance { power },
        mean,
        sd: vec![f64::NAN; points.len()],
    })
}

/// Gaussian-process regression of `samples`, predicted at `points`.
/// Distances are fitted in km and values standardised, so that the
/// optimiser starts near its defaults whatever the lake and the unit.
pub fn gaussian_process(
    samples: &[Observation],
    points: &[(f64, f64)],
) -> Result<Estimate, EstimateError> {
    check(samples)?;
    let n = samples.len() as f64;
    let centre = samples.iter().map(|s| s.value).sum::<f64>() / n;
    let spread = (samples
        .iter()
        .map(|s| (s.value - centre).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    if samples.len() < 3 || spread < 1e-12 {
        // Nothing to fit: the mean, as certain as the samples agree.
        return Ok(Estimate {
            method: Method::GaussianProcess {
                length_scale_m: f64::NAN,
                amplitude: 0.0,
                noise: spread,
            },
            mean: vec![centre; points.len()],
            sd: vec![spread; points.len()],
        });
    }
    let inputs: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| vec![s.x_m / 1000.0, s.y_m / 1000.0])
        .collect();
    let outputs: Vec<f64> = samples
        .iter()
        .map(|s| (s.value - centre) / spread)
        .collect();
    let targets: Vec<Vec<f64>> = points
        .iter()
        .map(|&(x, y)| vec![x / 1000.0, y / 1000.0])
        .collect();
    // friedrich panics where its Cholesky factorisation fails; a small
    // epsilon on the diagonal makes it infallible, and the fit is fenced
    // so that no sample set can take the shore station down.
    let fitted = std::panic::catch_unwind(|| {
        let gp = GaussianProcess::builder(inputs, outputs)
            .set_kernel(SquaredExp::default())
            .set_prior(ConstantPrior::new(0.0))
            .set_noise(0.1)
            .set_cholesky_epsilon(Some(1e-9))
            .fit_kernel()
            .fit_prior()
            .train();
        let (mean, var) = gp.predict_mean_variance(&targets);
        (gp.kernel, gp.noise, mean, var)
    });
    let (kernel, noise, mean, var) = fitted.map_err(|e| {
        let what = e
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| e.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic in the optimiser".into());
        EstimateError::Fit(what)
    })?;
    if mean.iter().chain(&var).any(|v| !v.is_finite()) {
        return Err(EstimateError::Fit(
            "a prediction that is not a number".into(),
        ));
    }
    Ok(Estimate {
        method: Method::GaussianProcess {
            length_scale_m: kernel.ls.abs() * 1000.0,
            amplitude: kernel.ampl.abs().sqrt() * spread,
            noise: noise.abs() * spread,
        },
        mean: mean.iter().map(|m| centre + m * spread).collect(),
        sd: var.iter().map(|v| v.max(0.0).sqrt() * spread).collect(),
    })
}

/// The samples averaged per cell of a `cell_m` grid: one observation per
/// cell at the mean position and value of its samples. A map's cost is
/// then bounded by the lake's cells, whatever the number of readings (a
/// boat logging en route once a second gives tens of thousands), and
/// repeated readings of a cell count as one better one.
pub fn per_cell(samples: &[Observation], cell_m: f64) -> Vec<Observation> {
    let mut cells: std::collections::BTreeMap<(i64, i64), (f64, f64, f64, f64)> =
        std::collections::BTreeMap::new();
    for s in samples {
        let key = (
            (s.y_m / cell_m).floor() as i64,
            (s.x_m / cell_m).floor() as i64,
        );
        let e = cells.entry(key).or_insert((0.0, 0.0, 0.0, 0.0));
        e.0 += s.x_m;
        e.1 += s.y_m;
        e.2 += s.value;
        e.3 += 1.0;
    }
    cells
        .values()
        .map(|&(x, y, v, n)| Observation {
            x_m: x / n,
            y_m: y / n,
            value: v / n,
        })
        .collect()
}

/// Root-mean-square error and coefficient of determination of `estimate`
/// against `truth` (the same points); R² is 1 − SSE / SST around the
/// truth's own mean (negative: worse than that mean).
pub fn rmse_r2(estimate: &[f64], truth: &[f64]) -> (f64, f64) {
    let n = truth.len().min(estimate.len()) as f64;
    if n == 0.0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = truth.iter().sum::<f64>() / n;
    let sse: f64 = estimate
        .iter()
        .zip(truth)
        .map(|(e, t)| (e - t).powi(2))
        .sum();
    let sst: f64 = truth.iter().map(|t| (t - mean).powi(2)).sum();
    let r2 = if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN };
    ((sse / n).sqrt(), r2)
}
