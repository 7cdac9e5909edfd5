//! A guard against a case that cannot fit in memory (typically a mistyped `d0`: 1e-5 for
//! 1e-2 makes a million times the particles): before anything is built, the particle count
//! the geometry will make is estimated from its sizes, and a run (or `check`) that would need
//! more than the host's available memory is bad input, with the figures, instead of every
//! rank building the whole initial state until the kernel kills it.
//!
//! Memory needed on a host: `N (run + ranks_on_host * build)` bytes, with `run` the
//! whole-run cost per particle over all ranks (1.6 KB measured at 10^6 particles, README
//! "Benchmarks"; taken as 2 KB) and `build` what every rank spends building the whole initial
//! state before it keeps its share (about 0.15 KB measured; taken as 0.2 KB). The count: the
//! fluid and wall lattice of a tank or dam break, the plate, inflow and jet column of a jet
//! (its fluid grows during the run: the column between inflow and plate is counted), the
//! drop's disk, the diffusion square's nodes. `CHLMPS_SKIP_MEMORY_CHECK=1` skips the guard.

use super::Failure;
use crate::case::{Case, Geometry, TankGeometry};
use std::f64::consts::PI;
use std::path::Path;

/// Bytes per particle over the whole run, all ranks together (measured 1.6 KB at 10^6).
const RUN_BYTES_PER_PARTICLE: f64 = 2048.0;
/// Bytes per particle that each rank spends building the whole initial state (measured
/// about 0.15 KB).
const BUILD_BYTES_PER_PARTICLE: f64 = 200.0;
/// The environment variable that skips the guard.
pub const SKIP: &str = "CHLMPS_SKIP_MEMORY_CHECK";

/// The number of particles the case's geometry makes at t = 0 (and, for a jet, once its
/// column has filled), estimated from its sizes; `None` without particles (grid Poisson).
pub fn estimated_particles(case: &Case) -> Option<f64> {
    let d0 = case.particles.d0?;
    let tank = |tank: &TankGeometry| {
        let layers = f64::from(tank.wall_layers + tank.dummy_layers);
        let fluid = (tank.water_column_width() / d0) * (tank.water_depth / d0);
        let walls = layers * (tank.length / d0 + 2.0 * layers) + 2.0 * layers * tank.height / d0;
        fluid + walls
    };
    Some(match &case.geometry {
        Geometry::Tank(geometry) => tank(geometry),
        Geometry::DamBreak(geometry) => tank(&geometry.tank()),
        Geometry::Jet(jet) => {
            let layers = f64::from(jet.wall_layers + jet.dummy_layers);
            let across = jet.jet_width / d0;
            jet.plate_length / d0 * layers
                + across * f64::from(jet.inflow_layers)
                + across * jet.plate_distance / d0
        }
        Geometry::EllipticalDrop(drop) => PI * (drop.radius / d0).powi(2),
        Geometry::UnitSquare(square) => f64::from(square.divisions + 1).powi(2),
        Geometry::GridPoisson(_) => return None,
    })
}

/// `MemAvailable` of `/proc/meminfo`, in bytes (`None` where there is none to read).
fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Bad input if the case at `path` would need more memory than this host has available with
/// `ranks_on_host` ranks on it (module docs).
pub fn check(case: &Case, path: &Path, ranks_on_host: usize) -> Result<(), Failure> {
    if std::env::var_os(SKIP).is_some() {
        return Ok(());
    }
    let (Some(particles), Some(available)) = (estimated_particles(case), available_memory()) else {
        return Ok(());
    };
    let needed =
        particles * (RUN_BYTES_PER_PARTICLE + ranks_on_host as f64 * BUILD_BYTES_PER_PARTICLE);
    if needed <= available {
        return Ok(());
    }
    let d0 = case.particles.d0.unwrap_or(f64::NAN);
    Err(Failure::Input(format!(
        "{}: particles.d0 = {d0} m makes about {particles:.1e} particles, which need about \
         {:.1} GB with {ranks_on_host} rank(s) on this host, and it has {:.1} GB available: \
         is d0 what you meant? ({SKIP}=1 skips this estimate)",
        path.display(),
        needed / 1e9,
        available / 1e9
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(file: &str) -> Case {
        Case::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("cases")
                .join(file),
        )
        .unwrap()
    }

    /// The estimate against the particles the geometry builds, for every shipped kind.
    #[test]
    fn the_estimate_is_within_a_tenth_of_the_built_count() {
        for (file, built) in [
            ("hydrostatic.toml", None),
            ("dambreak.toml", None),
            ("elliptical-drop.toml", None),
            ("diffusion-L10.toml", Some(121.0)),
        ] {
            let case = shipped(file);
            let estimate = estimated_particles(&case).unwrap();
            let built = built.unwrap_or_else(|| {
                crate::geometry::build_initial(&case)
                    .unwrap()
                    .particles
                    .len() as f64
            });
            assert!(
                (estimate / built - 1.0).abs() < 0.1,
                "{file}: estimate {estimate}, built {built}"
            );
        }
        assert!(estimated_particles(&shipped("poisson.toml")).is_none());
    }

    #[test]
    fn a_mistyped_d0_is_refused_with_the_figures() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hydrostatic.toml"),
        )
        .unwrap();
        let typo = text.replacen("d0 = 0.005 ", "d0 = 0.000005 ", 1);
        assert_ne!(typo, text);
        let case = Case::from_str(&typo, Path::new("typo.toml")).unwrap();
        let Err(Failure::Input(message)) = check(&case, Path::new("typo.toml"), 2) else {
            panic!("accepted about 10^9 particles");
        };
        assert!(
            message.starts_with("typo.toml: particles.d0 = 0.000005 m makes about"),
            "{message}"
        );
        assert!(check(&shipped("hydrostatic.toml"), Path::new("h.toml"), 2).is_ok());
    }
}
