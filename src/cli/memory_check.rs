//! A guard against a case that cannot fit in memory (typically a mistyped `d0`: 1e-5 for
//! 1e-2 makes a million times the particles): before anything is built, the particle count
//! the geometry will make is estimated from its sizes, and a run (or `check`) that would need
//! more than the host's available memory is bad input, with the figures, instead of a run
//! that the kernel kills once it has exhausted the host.
//!
//! Memory needed on a host by a run: `N (run * ranks_on_host / ranks + holders * build)`
//! bytes, with `run` the whole-run cost per particle over all ranks (1.6 KB measured at 10^6
//! particles, README "Benchmarks"; taken as 2 KB), shared by the hosts in proportion to their
//! ranks, and `build` what a rank spends holding the whole initial state before it has its
//! share (about 0.05 KB per particle measured at 8 ranks; taken as 0.2 KB), for the `holders`
//! on the host: rank 0 alone (it builds the particles or the diffusion lattice, or reads a
//! restart's checkpoint, and sends each rank its share); by `check`, which builds that state
//! once and runs nothing, `N build`. The count: the fluid and wall lattice of a tank or dam
//! break, the plate, inflow, jet column and the two sheets along the plate of a
//! developed jet (18 240 + 25 600 at 2.5 mm for `jet.toml`; 21 440 in the bench's state at
//! t = 0.45 s, before the sheets reach the plate's ends), the drop's disk, the diffusion
//! square's nodes. `CHLMPS_SKIP_MEMORY_CHECK=1` skips the guard (under `mpirun`, as rank 0
//! sees it).

use super::Failure;
use crate::case::{Case, Geometry, TankGeometry};
use crate::output::stderr_line;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::f64::consts::PI;
use std::path::Path;

/// Bytes per particle over the whole run, all ranks together (measured 1.6 KB at 10^6).
const RUN_BYTES_PER_PARTICLE: f64 = 2048.0;
/// Bytes per particle that a rank spends holding the whole initial state (measured about
/// 0.05 KB at 8 ranks).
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
            // the plate, the inflow, the column below it and, developed, the two sheets of
            // W/2 along the rest of the plate
            let sheets = (jet.plate_length - jet.jet_width).max(0.0) / d0 * across / 2.0;
            jet.plate_length / d0 * layers
                + across * f64::from(jet.inflow_layers)
                + across * jet.plate_distance / d0
                + sheets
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

/// Who asks: a run with `ranks_on_host` of its `ranks` on this host, `holders` of which hold
/// the whole initial state at the start (module docs), or `check`.
#[derive(Clone, Copy, Debug)]
pub enum Asker {
    Run {
        ranks_on_host: usize,
        ranks: usize,
        holders: usize,
    },
    Check,
}

/// Bad input if the case at `path` would need more memory than this host has available
/// (module docs), unless `CHLMPS_SKIP_MEMORY_CHECK` is set to anything but `0`.
pub fn check(case: &Case, path: &Path, asker: Asker) -> Result<(), Failure> {
    check_unless(case, path, asker, skips(std::env::var(SKIP).ok()))
}

/// Whether `CHLMPS_SKIP_MEMORY_CHECK`'s value (`None`: unset) skips the guard.
fn skips(value: Option<String>) -> bool {
    value.is_some_and(|value| !value.is_empty() && value != "0")
}

/// [`check`], skipped if `skip`.
fn check_unless(case: &Case, path: &Path, asker: Asker, skip: bool) -> Result<(), Failure> {
    match available_memory() {
        Some(available) if !skip => verdict(case, path, asker, available),
        _ => Ok(()),
    }
}

/// [`check`] on every rank of `world`, each for its own host (the ranks of a host counted by
/// `MPI_Comm_split_type`, and rank 0 alone holding the whole initial state), skipped as
/// `CHLMPS_SKIP_MEMORY_CHECK` in rank 0's environment says: all stop together if any
/// refuses. Rank 0 reports the failure, and where rank 0's host has room the refusing ranks
/// say why. Collective.
pub fn check_every_host(
    world: &SimpleCommunicator,
    case: &Case,
    path: &Path,
) -> Result<(), Failure> {
    let rank0 = world.rank() == 0;
    let host = world.split_shared(world.rank());
    let mut first_rank_on_host = 0;
    host.all_reduce_into(
        &world.rank(),
        &mut first_rank_on_host,
        SystemOperation::min(),
    );
    let ranks_on_host = host.size() as usize;
    let asker = Asker::Run {
        ranks_on_host,
        ranks: world.size() as usize,
        holders: usize::from(first_rank_on_host == 0),
    };
    let skip = skips(crate::first_rank::var(world, SKIP));
    let memory = check_unless(case, path, asker, skip);
    let max_over_ranks = |flag: bool| {
        let mut max = 0;
        world.all_reduce_into(&i32::from(flag), &mut max, SystemOperation::max());
        max > 0
    };
    let (any_refuses, rank0_refuses) = (
        max_over_ranks(memory.is_err()),
        max_over_ranks(rank0 && memory.is_err()),
    );
    if let (Err(refusal), false) = (&memory, rank0_refuses) {
        let host = mpi::environment::processor_name().unwrap_or_default();
        stderr_line(&format!(
            "error (rank {}, host {host}): {refusal}",
            world.rank()
        ));
    }
    if !any_refuses {
        return Ok(());
    }
    Err(memory.err().filter(|_| rank0).unwrap_or_else(|| {
        Failure::Input(format!(
            "{}: ranks on other hosts have too little memory for the case (their messages \
             above)",
            path.display()
        ))
    }))
}

/// [`check`] against `available` bytes.
fn verdict(case: &Case, path: &Path, asker: Asker, available: f64) -> Result<(), Failure> {
    let Some(particles) = estimated_particles(case) else {
        return Ok(());
    };
    let (per_particle, who) = match asker {
        Asker::Run {
            ranks_on_host,
            ranks,
            holders,
        } => (
            RUN_BYTES_PER_PARTICLE * ranks_on_host as f64 / ranks.max(1) as f64
                + holders as f64 * BUILD_BYTES_PER_PARTICLE,
            format!("{ranks_on_host} of the run's {ranks} rank(s) on this host"),
        ),
        Asker::Check => (BUILD_BYTES_PER_PARTICLE, "check's build".to_string()),
    };
    let needed = particles * per_particle;
    if needed <= available {
        return Ok(());
    }
    let d0 = case.particles.d0.unwrap_or(f64::NAN);
    Err(Failure::Input(format!(
        "{}: particles.d0 = {d0} m makes about {particles:.1e} particles, which need about \
         {:.1} GB for {who}, and it has {:.1} GB available: is d0 what you meant? \
         ({SKIP}=1 skips this estimate)",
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

    /// The estimate against the particles the geometry builds (for a jet, those it has once
    /// developed are not built: its t = 0 count is a lower bound).
    #[test]
    fn the_estimate_is_within_a_tenth_of_the_built_count() {
        for file in [
            "hydrostatic.toml",
            "dambreak.toml",
            "elliptical-drop.toml",
            "diffusion-L10.toml",
            "diffusion-L100.toml",
        ] {
            let case = shipped(file);
            let estimate = estimated_particles(&case).unwrap();
            let built = match &case.geometry {
                Geometry::UnitSquare(square) => crate::scenarios::diffusion::build_lattice(square)
                    .particles
                    .len(),
                _ => crate::geometry::build_initial(&case)
                    .unwrap()
                    .particles
                    .len(),
            } as f64;
            assert!(
                (estimate / built - 1.0).abs() < 0.1,
                "{file}: estimate {estimate}, built {built}"
            );
        }
        let jet = shipped("jet.toml");
        let at_start = crate::geometry::build_initial(&jet)
            .unwrap()
            .particles
            .len() as f64;
        // the bench's developed jet (t = 0.45 s, README "Scaling of the §4.3 jet") holds 21 440
        let estimate = estimated_particles(&jet).unwrap();
        assert!(estimate > 21_440.0 && estimate > at_start, "{estimate}");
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
        let run = Asker::Run {
            ranks_on_host: 2,
            ranks: 2,
            holders: 2,
        };
        let gigabytes = 24e9;
        let Err(Failure::Input(message)) = verdict(&case, Path::new("typo.toml"), run, gigabytes)
        else {
            panic!("accepted about 10^9 particles");
        };
        assert!(
            message.starts_with("typo.toml: particles.d0 = 0.000005 m makes about"),
            "{message}"
        );
        assert!(verdict(&case, Path::new("typo.toml"), Asker::Check, gigabytes).is_err());
        let fine = shipped("hydrostatic.toml");
        assert!(verdict(&fine, Path::new("h.toml"), run, gigabytes).is_ok());
        // a host with 1 of 64 ranks carries 1/64 of the run: 2.4 10^7 particles fit in 24 GB
        // there (2 KB / 64 + 0.2 KB per particle: 5.6 GB), not on a host with all 64 if each
        // held the whole state, but if only rank 0 does (a fresh run: 54 GB / 24)
        let big = Case::from_str(
            &text.replacen("d0 = 0.005 ", "d0 = 0.00005 ", 1),
            Path::new("b"),
        )
        .unwrap();
        let spread = Asker::Run {
            ranks_on_host: 1,
            ranks: 64,
            holders: 1,
        };
        assert!(verdict(&big, Path::new("b"), spread, gigabytes).is_ok());
        let packed = Asker::Run {
            ranks_on_host: 64,
            ranks: 64,
            holders: 64,
        };
        assert!(verdict(&big, Path::new("b"), packed, gigabytes).is_err());
        let fresh = Asker::Run {
            ranks_on_host: 64,
            ranks: 64,
            holders: 1,
        };
        assert!(verdict(&big, Path::new("b"), fresh, 60e9).is_ok());
        assert!(verdict(&big, Path::new("b"), packed, 60e9).is_err());
    }
}
