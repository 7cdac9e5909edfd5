//! `chlmps plot RUN... [--out FILE.png] [--probe NAME]` (see [`crate::output::plot`]). No MPI,
//! no PETSc: it reads finished runs' `probes.csv` and `summary.json`.

use crate::output::plot::{plot_runs, PlotError, TimeWindow};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// Output directories of finished runs (`chlmps run --out DIR`), overlaid in this order.
    #[arg(required = true, value_name = "RUN")]
    runs: Vec<PathBuf>,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png", default_value = "plot.png")]
    out: PathBuf,
    /// Only this probe (default: every probe of the first run, one panel each).
    #[arg(long, value_name = "NAME")]
    probe: Option<String>,
    /// Only the samples from this time on (s).
    #[arg(long, value_name = "SECONDS")]
    from: Option<f64>,
    /// Only the samples up to this time (s).
    #[arg(long, value_name = "SECONDS")]
    to: Option<f64>,
    /// Draw each run's centred moving mean over this many seconds instead of its samples.
    #[arg(long, value_name = "SECONDS")]
    smooth: Option<f64>,
}

/// Runs `chlmps plot`; returns the exit code (2 bad input, 1 the PNG could not be written).
pub fn plot_command(args: &PlotArgs) -> i32 {
    // the backend picks the image format from the extension: anything but .png would
    // silently write another format under the name asked for
    let is_png = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        eprintln!(
            "error: --out {}: the plot is a PNG, name it FILE.png",
            args.out.display()
        );
        return 2;
    }
    // the image backend would report a missing directory in its own Debug form
    let parent = args.out.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(parent) = parent.filter(|p| !p.is_dir()) {
        eprintln!(
            "error: --out {}: the directory {} does not exist",
            args.out.display(),
            parent.display()
        );
        return 1;
    }
    let window = TimeWindow {
        from: args.from,
        to: args.to,
        smooth: args.smooth,
    };
    match plot_runs(&args.runs, &args.out, args.probe.as_deref(), window) {
        Ok(()) => {
            crate::say!("plot: {}", args.out.display());
            0
        }
        Err(error) => {
            eprintln!("error: {error}");
            match error {
                PlotError::Input(_) => 2,
                PlotError::Io(_) => 1,
            }
        }
    }
}
