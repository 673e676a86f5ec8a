//! The lake's ground-truth water: for each parameter a smooth seeded
//! background over the map, plus algae blooms that appear, drift with the
//! wind and fade over the mission (low dissolved oxygen, high pH, warmer,
//! lower ORP inside them). What the simulated probes read, and what a map
//! made from the samples is judged against (docs/environment.md, "Water").

use onboard::no_heap::water::Parameter;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// What the truth is made of; every draw comes from `seed`.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterSpec {
    pub seed: u64,
    /// Blooms over the mission.
    pub blooms: usize,
    /// Where the wind blows the blooms to, degrees clockwise from north.
    pub wind_deg: f64,
    /// How fast a bloom drifts, m/s (surface drift is a few % of the wind).
    pub drift_m_per_s: f64,
    /// The mission's length, s (blooms live inside it).
    pub mission_s: f64,
}

impl WaterSpec {
    /// Two blooms drifting north-east at 0.1 m/s over a 30-step mission of
    /// 15-minute steps.
    pub fn new(seed: u64) -> WaterSpec {
        WaterSpec {
            seed,
            blooms: 2,
            wind_deg: 45.0,
            drift_m_per_s: 0.1,
            mission_s: 30.0 * 900.0,
        }
    }
}

/// A parameter's background: its lake-wide mean and how much it varies.
/// Figures of a shallow, eutrophic subtropical lake (Ypacaraí's kind).
pub const fn background(p: Parameter) -> (f64, f64) {
    match p {
        Parameter::Temperature => (24.0, 1.2),
        Parameter::Ph => (7.6, 0.25),
        Parameter::DissolvedOxygen => (7.5, 0.7),
        Parameter::Orp => (250.0, 25.0),
        Parameter::Conductivity => (220.0, 35.0),
    }
}

/// What a bloom at full strength does at its centre.
pub const fn bloom_effect(p: Parameter) -> f64 {
    match p {
        Parameter::Temperature => 1.0,
        Parameter::Ph => 1.1,
        Parameter::DissolvedOxygen => -4.5,
        Parameter::Orp => -60.0,
        Parameter::Conductivity => 15.0,
    }
}

/// One plane wave of a background: `amp · cos(kx·x + ky·y + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wave {
    amp: f64,
    kx: f64,
    ky: f64,
    phase: f64,
}

/// One bloom: where and when it starts, how large it grows, when it
/// peaks and ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bloom {
    pub x_m: f64,
    pub y_m: f64,
    pub radius_m: f64,
    pub start_s: f64,
    pub end_s: f64,
}

impl Bloom {
    /// Its strength at `t_s`: 0 before its start and after its end,
    /// sin² in between (1 at the middle of its life).
    pub fn strength(&self, t_s: f64) -> f64 {
        if t_s <= self.start_s || t_s >= self.end_s {
            return 0.0;
        }
        let phase = (t_s - self.start_s) / (self.end_s - self.start_s);
        (std::f64::consts::PI * phase).sin().powi(2)
    }
}

/// The truth over a lake of `width_m` × `height_m` (x east from the west
/// edge, y south from the north edge, as rows and columns run).
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    spec: WaterSpec,
    waves: Vec<[Wave; 3]>,
    blooms: Vec<Bloom>,
    drift: (f64, f64),
}

impl Truth {
    pub fn new(width_m: f64, height_m: f64, spec: WaterSpec) -> Truth {
        let mut rng = Pcg64Mcg::seed_from_u64(spec.seed ^ 0x5741_5445_5221);
        let span = width_m.max(height_m).max(1.0);
        // Three waves a parameter, wavelengths from a half to two lake
        // spans: smooth at the scale of a cell, structured across the lake.
        let waves = Parameter::ALL
            .iter()
            .map(|&p| {
                let (_, sd) = background(p);
                [0, 1, 2].map(|_| {
                    let wavelength = span * rng.random_range(0.5..2.0);
                    let dir = rng.random_range(0.0..std::f64::consts::TAU);
                    let k = std::f64::consts::TAU / wavelength;
                    Wave {
                        // Three waves of amplitude sd·√(2/3) have sd overall.
                        amp: sd * (2.0f64 / 3.0).sqrt() * rng.random_range(0.6..1.4),
                        kx: k * dir.cos(),
                        ky: k * dir.sin(),
                        phase: rng.random_range(0.0..std::f64::consts::TAU),
                    }
                })
            })
            .collect();
        let blooms = (0..spec.blooms)
            .map(|_| {
                let start_s = rng.random_range(0.0..0.4) * spec.mission_s;
                let life = rng.random_range(0.4..0.6) * spec.mission_s;
                Bloom {
                    x_m: rng.random_range(0.15..0.85) * width_m,
                    y_m: rng.random_range(0.15..0.85) * height_m,
                    radius_m: span * rng.random_range(0.08..0.15),
                    start_s,
                    end_s: start_s + life,
                }
            })
            .collect();
        // Clockwise from north: east is +x, north is −y.
        let wind = spec.wind_deg.to_radians();
        let drift = (
            spec.drift_m_per_s * wind.sin(),
            -spec.drift_m_per_s * wind.cos(),
        );
        Truth {
            spec,
            waves,
            blooms,
            drift,
        }
    }

    pub fn spec(&self) -> &WaterSpec {
        &self.spec
    }

    pub fn blooms(&self) -> &[Bloom] {
        &self.blooms
    }

    /// Where `bloom` is at `t_s`: its start, drifted with the wind since.
    pub fn bloom_centre(&self, bloom: &Bloom, t_s: f64) -> (f64, f64) {
        let dt = (t_s - bloom.start_s).max(0.0);
        (bloom.x_m + self.drift.0 * dt, bloom.y_m + self.drift.1 * dt)
    }

    /// How much of each bloom's full effect reaches `(x_m, y_m)` at `t_s`
    /// (a Gaussian of its radius around its centre, times its strength).
    pub fn bloom_share(&self, x_m: f64, y_m: f64, t_s: f64) -> f64 {
        self.blooms
            .iter()
            .map(|b| {
                let (cx, cy) = self.bloom_centre(b, t_s);
                let r2 = (x_m - cx).powi(2) + (y_m - cy).powi(2);
                b.strength(t_s) * (-r2 / (2.0 * b.radius_m.powi(2))).exp()
            })
            .sum()
    }

    /// `parameter` at `(x_m, y_m)` at `t_s` since the mission began.
    pub fn value(&self, parameter: Parameter, x_m: f64, y_m: f64, t_s: f64) -> f64 {
        let (mean, _) = background(parameter);
        let waves: f64 = self.waves[parameter.index()]
            .iter()
            .map(|w| w.amp * (w.kx * x_m + w.ky * y_m + w.phase).cos())
            .sum();
        let v = mean + waves + bloom_effect(parameter) * self.bloom_share(x_m, y_m, t_s);
        // Physical bounds: no negative oxygen or conductivity; pH in 0..14.
        match parameter {
            Parameter::DissolvedOxygen | Parameter::Conductivity => v.max(0.0),
            Parameter::Ph => v.clamp(0.0, 14.0),
            _ => v,
        }
    }

    /// `parameter` at the centre of each cell of a `rows` × `cols` grid of
    /// `cell_m` cells, row-major.
    pub fn grid(
        &self,
        parameter: Parameter,
        rows: usize,
        cols: usize,
        cell_m: f64,
        t_s: f64,
    ) -> Vec<f64> {
        (0..rows * cols)
            .map(|i| {
                let (r, c) = ((i / cols) as f64 + 0.5, (i % cols) as f64 + 0.5);
                self.value(parameter, c * cell_m, r * cell_m, t_s)
            })
            .collect()
    }
}

/// The water of a mission of `steps` steps of `step_ms` from `seed` over
/// `map` (what both of the simulator's mission runners put their boats'
/// probes in).
pub fn mission_truth(
    map: &onboard::no_heap::world::Map,
    seed: u64,
    steps: u32,
    step_ms: u64,
) -> Truth {
    let cell = f64::from(map.cell_size_m());
    Truth::new(
        map.cols() as f64 * cell,
        map.rows() as f64 * cell,
        WaterSpec {
            mission_s: f64::from(steps) * step_ms as f64 / 1000.0,
            ..WaterSpec::new(seed)
        },
    )
}

/// The seed of boat `boat`'s probe noise in a mission of seed `seed`.
pub fn probe_seed(seed: u64, boat: u8) -> u64 {
    seed ^ (0x5052_4f42 + u64::from(boat))
}

/// Pictures of the truth on `map` (named `map_name`): each of
/// `parameters` at the start, the middle and the end of the mission, on
/// one colour range per parameter (its extremes over the three times), the
/// blooms' centres marked. Returns the files written.
pub fn write_pictures(
    dir: &std::path::Path,
    map: &onboard::no_heap::world::Map,
    map_name: &str,
    truth: &Truth,
    parameters: &[Parameter],
) -> Result<Vec<std::path::PathBuf>, crate::error::SimError> {
    std::fs::create_dir_all(dir).map_err(crate::error::SimError::io(dir))?;
    let cell = f64::from(map.cell_size_m());
    let end = truth.spec().mission_s;
    let times = [0.0, end / 2.0, end];
    let mut written = Vec::new();
    for &p in parameters {
        let grids: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                let mut g = truth.grid(p, map.rows(), map.cols(), cell, t);
                for (i, v) in g.iter_mut().enumerate() {
                    if !map.is_water_index(i) {
                        *v = f64::NAN;
                    }
                }
                g
            })
            .collect();
        let finite = grids.iter().flatten().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        for (k, (&t, grid)) in times.iter().zip(&grids).enumerate() {
            let centres: Vec<(f64, f64)> = truth
                .blooms()
                .iter()
                .filter(|b| b.strength(t) > 0.05)
                .map(|b| {
                    let (x, y) = truth.bloom_centre(b, t);
                    (y / cell, x / cell)
                })
                .collect();
            let title = format!(
                "True {} at {:.1} h of {:.1} h",
                p.label(),
                t / 3600.0,
                end / 3600.0
            );
            let subtitle = format!(
                "map {map_name} · water seed {} · {} bloom(s) drifting to {}° at {} m/s",
                truth.spec().seed,
                truth.spec().blooms,
                truth.spec().wind_deg,
                truth.spec().drift_m_per_s
            );
            let unit = shore::plot::parameter_axis(p);
            let path = dir.join(format!("truth_{}_{k}.svg", p.name()));
            shore::plot::write_field(
                &path,
                map,
                &shore::plot::Field {
                    title: &title,
                    subtitle: &subtitle,
                    unit: &unit,
                    values: grid,
                    range: (lo, hi),
                    points: &centres,
                    points_label: "bloom centre",
                    notes: &[],
                },
            )?;
            written.push(path);
        }
    }
    Ok(written)
}
