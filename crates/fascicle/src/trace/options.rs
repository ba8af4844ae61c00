//! Options of the tracing stage (`fascicle trace`, the `[trace]` table of a config file).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::options::OptionName;

/// More seeds than this are refused whatever the memory estimate.
pub const MAX_SEEDS: usize = 100_000_000;

/// How seeds are placed (`--seeding`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedingMethod {
    /// `--seeds N` spread uniformly by area over the origin faces.
    Area,
    /// `--seeds N` with density proportional to the flux through the origin faces: every
    /// fascicle carries the same share of the flux, and no seed is wasted where no field line
    /// leaves the origin (the sides of a tendon attached over its length).
    #[default]
    Flux,
    /// The paper's regular `--grid NXxNY` over the origin, points off the origin dropped.
    Grid,
    /// `--seeds N` through the volume, each traced both ways.
    Volume,
}

crate::named_choices!(SeedingMethod, "seeding method", [
    Area => "area": "Seeds spread evenly by area over the origin faces",
    Flux => "flux": "Seed density proportional to the flux: equal cross-section per fascicle",
    Grid => "grid": "The paper's regular grid over the origin, points off the origin dropped",
    Volume => "volume": "Seeds through the volume, each traced both ways (even coverage)",
]);

/// Parses a grid size `NXxNY` (e.g. `20x30`; `X` and `*` also separate). Both counts must
/// be at least 1.
pub fn parse_grid(spec: &str) -> Result<[usize; 2]> {
    let bad = || {
        Error::input(format!(
            "invalid grid '{spec}': expected NXxNY with two positive integers, e.g. 20x20"
        ))
    };
    let mut parts = spec.trim().split(['x', 'X', '*']);
    let (Some(a), Some(b), None) = (parts.next(), parts.next(), parts.next()) else {
        return Err(bad());
    };
    let nx: usize = a.trim().parse().map_err(|_| bad())?;
    let ny: usize = b.trim().parse().map_err(|_| bad())?;
    if nx == 0 || ny == 0 {
        return Err(bad());
    }
    Ok([nx, ny])
}

/// Options of [`super::trace`]. Lengths are in the mesh's units (mm); `None` takes the default
/// derived from the mesh's mean edge length `h` or its bounding-box diagonal `D`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TraceOptions {
    pub seeding: SeedingMethod,
    /// Number of seeds for area, flux and volume seeding.
    pub seeds: usize,
    /// Grid size `[nx, ny]` for grid seeding.
    pub grid: [usize; 2],
    /// Local error tolerance per integration step, mm (default `1e-3 h`).
    pub tolerance_mm: Option<f64>,
    /// Largest distance between consecutive fascicle points, mm (default `h`).
    pub max_segment_mm: Option<f64>,
    /// Largest integration step, mm (default `2 h`).
    pub max_step_mm: Option<f64>,
    /// Length after which a line stops as too long, mm (default `5 D`).
    pub max_length_mm: Option<f64>,
    /// Step attempts after which a line stops as too long (per direction).
    pub max_steps: usize,
    /// Steepest angle to the free surface, degrees, at which a line that crosses it slides
    /// along it rather than leaving the volume.
    pub max_slide_angle_deg: f64,
    /// Remove the normal part of the recovered gradient at the free surface before tracing
    /// (the zero-flux condition the exact field satisfies; see
    /// [`super::boundary_gradient`]). On by default: where a head tapers into a wedge thinner
    /// than the cells (the whole triceps' second head), the recovered gradient points out of
    /// the wall and lines leave the volume there (6 of 1000 lines off, none on; 39 and 18 of
    /// 5000), and no input measured loses a line with it. Off traces the recovered gradient
    /// as it is.
    pub tangential_boundary: bool,
    /// Seed of the deterministic jitter of the seeding.
    pub random_seed: u64,
    /// Memory the fascicles may take, bytes; a larger request is refused up front.
    pub memory_limit_bytes: u64,
}

impl TraceOptions {
    /// Checks the option values: at least one and at most [`MAX_SEEDS`] seeds (`seeds`, or the
    /// `grid` of grid seeding), lengths positive and finite, a slide angle from 0 to 90
    /// degrees and a step limit of at least 1.
    pub fn validate(&self) -> Result<()> {
        let (count, option) = match self.seeding {
            SeedingMethod::Grid => {
                let [nx, ny] = self.grid;
                if nx == 0 || ny == 0 {
                    let problem = format!("needs two counts of at least 1, not {nx}x{ny}");
                    return Err(Error::option(OptionName::Grid, problem));
                }
                (nx.saturating_mul(ny), OptionName::Grid)
            }
            _ => (self.seeds, OptionName::Seeds),
        };
        if count == 0 {
            return Err(Error::option(option, "must ask for at least 1 fascicle"));
        }
        if count > MAX_SEEDS {
            let problem = format!("asks for {count} seeds; at most {MAX_SEEDS} are supported");
            return Err(Error::option(option, problem));
        }
        for (option, value) in [
            (OptionName::TraceTolerance, self.tolerance_mm),
            (OptionName::MaxSegment, self.max_segment_mm),
            (OptionName::MaxStep, self.max_step_mm),
            (OptionName::MaxLength, self.max_length_mm),
        ] {
            if let Some(x) = value {
                if !(x.is_finite() && x > 0.0) {
                    let problem = format!("must be a positive length in mm, not {x}");
                    return Err(Error::option(option, problem));
                }
            }
        }
        let angle = self.max_slide_angle_deg;
        if !(0.0..=90.0).contains(&angle) {
            let problem = format!("must be between 0 and 90 degrees, not {angle}");
            return Err(Error::option(OptionName::MaxSlideAngle, problem));
        }
        if self.max_steps == 0 {
            return Err(Error::option(OptionName::MaxSteps, "must be at least 1"));
        }
        Ok(())
    }
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions {
            seeding: SeedingMethod::Flux,
            seeds: 1000,
            grid: [20, 20],
            tolerance_mm: None,
            max_segment_mm: None,
            max_step_mm: None,
            max_length_mm: None,
            max_steps: 100_000,
            max_slide_angle_deg: 60.0,
            tangential_boundary: true,
            random_seed: 0,
            memory_limit_bytes: 4 << 30,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_specs_parse_and_bad_ones_are_explained() {
        assert_eq!(parse_grid("20x30").unwrap(), [20, 30]);
        assert_eq!(parse_grid(" 7X7 ").unwrap(), [7, 7]);
        for bad in ["", "20", "0x5", "3x-1", "1x2x3", "axb"] {
            let msg = parse_grid(bad).unwrap_err().to_string();
            assert!(msg.contains("NXxNY"), "{bad}: {msg}");
        }
    }

    #[test]
    fn options_read_from_toml_with_defaults() {
        let o: TraceOptions = toml::from_str("seeding = \"flux\"\nseeds = 50\n").unwrap();
        assert_eq!(o.seeding, SeedingMethod::Flux);
        assert_eq!(o.seeds, 50);
        assert_eq!(o.grid, [20, 20]);
        assert!(toml::from_str::<TraceOptions>("sedes = 5").is_err());
    }
}
