//! PNG plots of runs: every flow run's probes (`probes.png`, written at the end of the run)
//! and `chlmps plot RUN...`, which overlays runs (HL against CHL, as the paper's Figs. 3, 4,
//! 6, 7, 9 and 14) or, for §4.5 diffusion runs, draws Table 2's RMSE against L/D.
//!
//! Probe plots: one panel per probe, stacked; time on x (`t [s]`), the probe's quantity on y
//! with its unit (`p [Pa]`, `n/n0 [-]`, `|u| [m/s]`, `phi [-]`); one line per run, labelled
//! from its `summary.json` ([`legend_labels`]); the analytical pressure of the first run that
//! has one, drawn once, in black, on top: `rho |g_d(t)| (h - y)` in a tank, `rho U^2 / 2` on
//! a jet's plate, the exact field in the elliptical drop
//! ([`crate::scenarios::flow_probes::analytic_pressure`]). The y range spans
//! the 0.5 to 99.5 percentiles of the runs' samples (and the whole analytical curve), padded
//! by 5 %: the jets' pressure has isolated spikes of one sample that would otherwise flatten
//! the rest; a sample outside the range is clipped at the panel's edge, never dropped from
//! the statistics (those are in `summary.json`). `--smooth SECONDS` draws each run's centred
//! moving mean instead of its samples ([`moving_mean`], named in the legend), for the jets'
//! noisy pressure; the analytical curve is never smoothed.
//!
//! Text: `plotters` draws it with a font it is given. Chosen: its `ab_glyph` feature (pure
//! Rust rasteriser) with DejaVu Sans read at run time from Debian's `fonts-dejavu-core`
//! (`ci/deps` installs it; `CHLMPS_PLOT_FONT` names another TrueType file). The alternative,
//! the `ttf` feature, goes through font-kit to the system's fontconfig and freetype: two C
//! libraries and their -dev packages at build time, and a font lookup by name that differs
//! between machines. Here the only outside piece is one font file at a fixed path, and a
//! missing file is one clear error.

use super::plot_data::{legend_labels, read_probe_table, read_summary, ProbeTable, RunSummary};
use super::plot_draw::{draw_diffusion_chart, draw_panels, Curve, CurveStyle, Panel};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Why a plot could not be made.
#[derive(Clone, Debug)]
pub enum PlotError {
    /// Missing or malformed input (a run directory, a probe name, the font).
    Input(String),
    /// The PNG could not be drawn or written.
    Io(String),
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlotError::Input(message) | PlotError::Io(message) => f.write_str(message),
        }
    }
}

/// The environment variable that names the font file instead of [`DEFAULT_FONT`].
pub const FONT_VARIABLE: &str = "CHLMPS_PLOT_FONT";
/// DejaVu Sans as Debian's `fonts-dejavu-core` installs it.
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
/// The family name the drawing code asks for.
pub(super) const FONT_FAMILY: &str = "sans-serif";

/// Registers the font with `plotters` (once per process; the outcome is kept).
fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let (path, from_variable) = match std::env::var_os(FONT_VARIABLE) {
            Some(path) => (PathBuf::from(path), true),
            None => (PathBuf::from(DEFAULT_FONT), false),
        };
        let hint = if from_variable {
            format!("(from {FONT_VARIABLE})")
        } else {
            format!(
                "(install Debian's fonts-dejavu-core, e.g. by ci/deps, or set {FONT_VARIABLE} \
                 to a TrueType font file)"
            )
        };
        let bytes = std::fs::read(&path).map_err(|e| {
            format!(
                "{}: cannot read the font for the plot's text: {e} {hint}",
                path.display()
            )
        })?;
        // plotters keeps fonts for the life of the process: leaked once, deliberately.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FONT_FAMILY, plotters::style::FontStyle::Normal, bytes)
            .map_err(|_| format!("{}: not a TrueType/OpenType font {hint}", path.display()))
    })
    .clone()
    .map_err(PlotError::Input)
}

/// The y-axis label of a probe quantity, with its unit.
fn quantity_axis(quantity: &str) -> String {
    match quantity {
        "pressure" => "p [Pa]".to_string(),
        "pnd-ratio" => "n/n0 [-]".to_string(),
        "velocity" => "|u| [m/s]".to_string(),
        "surface-height" => "free surface y [m]".to_string(),
        "scalar" => "phi [-]".to_string(),
        other => format!("{other} [?]"),
    }
}

/// What the analytical column of probe `name` is (from the run's statistics: a jet's
/// pressure probe has a steady value, an elliptical drop's results its figures).
fn analytic_label(summary: &RunSummary, name: &str) -> String {
    let jet = summary
        .probe_statistics(name)
        .is_some_and(|p| !p["steady"].is_null());
    let gauge = summary
        .probe_statistics(name)
        .is_some_and(|p| p["quantity"] == "surface-height");
    if jet {
        "analytic: ρU²/2 (Bernoulli)".to_string()
    } else if gauge {
        "linear theory: h + η(x, t)".to_string()
    } else if summary.json["results"]["elliptical_drop"].is_object() {
        "exact: elliptical drop (Monaghan 1994)".to_string()
    } else {
        "analytic: ρ|g_d(t)|(h − y)".to_string()
    }
}

/// The part of the runs to plot: `t` in `[from, to]` (each end open when `None`), and
/// optionally, instead of the samples, their moving mean over `smooth` seconds.
#[derive(Clone, Copy, Debug, Default)]
pub struct TimeWindow {
    pub from: Option<f64>,
    pub to: Option<f64>,
    pub smooth: Option<f64>,
}

/// The centred moving mean of `values` over `width` seconds of `times` (ascending): sample
/// `i` becomes the mean of the finite samples with `|t_j - t_i| <= width / 2`.
pub fn moving_mean(times: &[f64], values: &[f64], width: f64) -> Vec<f64> {
    let half = 0.5 * width;
    let (mut low, mut high) = (0, 0);
    let (mut sum, mut count) = (0.0, 0usize);
    let mut out = Vec::with_capacity(values.len());
    for &t in times {
        while high < times.len() && times[high] <= t + half {
            if values[high].is_finite() {
                sum += values[high];
                count += 1;
            }
            high += 1;
        }
        while times[low] < t - half {
            if values[low].is_finite() {
                sum -= values[low];
                count -= 1;
            }
            low += 1;
        }
        out.push(if count > 0 {
            sum / count as f64
        } else {
            f64::NAN
        });
    }
    out
}

impl TimeWindow {
    fn contains(&self, t: f64) -> bool {
        self.from.is_none_or(|from| t >= from) && self.to.is_none_or(|to| t <= to)
    }
}

/// One panel per probe (or only `only`), the runs overlaid, the analytic curve once: from the
/// longest of the runs of the first run's case (a run cut short, listed first, would end it
/// early; another case's analytic value is not this one's). The title names every case.
fn probe_panels(
    tables: &[ProbeTable],
    summaries: &[RunSummary],
    labels: &[String],
    only: Option<&str>,
    window: TimeWindow,
) -> Result<Vec<Panel>, PlotError> {
    let end = tables
        .iter()
        .filter_map(|t| t.times.last().copied())
        .fold(0.0, f64::max);
    let (from, to) = (window.from.unwrap_or(0.0), window.to.unwrap_or(end));
    if let Some(width) = window.smooth.filter(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(PlotError::Input(format!(
            "--smooth {width}: the averaging window must be a positive number of seconds"
        )));
    }
    if from.partial_cmp(&to) != Some(std::cmp::Ordering::Less) {
        return Err(PlotError::Input(format!(
            "the time window [{from}, {to}] s is empty (the runs end at {end} s)"
        )));
    }
    let zip_points = |times: &[f64], values: &[f64]| -> Vec<(f64, f64)> {
        times
            .iter()
            .copied()
            .zip(values.iter().copied())
            .filter(|&(t, _)| window.contains(t))
            .collect()
    };
    let first = &tables[0];
    let names: Vec<String> = match only {
        Some(name) => vec![name.to_string()],
        None => first.probes.iter().map(|p| p.name.clone()).collect(),
    };
    let mut panels = Vec::new();
    for name in &names {
        let mut curves = Vec::new();
        // (the analytic curve, the time its run reaches)
        let mut analytic: Option<(Curve, f64)> = None;
        let mut quantity = None;
        for ((table, summary), label) in tables.iter().zip(summaries).zip(labels) {
            let probe = table.probe(name).ok_or_else(|| {
                let known: Vec<&str> = table.probes.iter().map(|p| p.name.as_str()).collect();
                PlotError::Input(format!(
                    "{}: no probe named `{name}` (its probes: {})",
                    table.path.display(),
                    known.join(", ")
                ))
            })?;
            match &quantity {
                None => quantity = Some(probe.quantity.clone()),
                Some(q) if *q != probe.quantity => {
                    return Err(PlotError::Input(format!(
                        "{}: probe `{name}` records {}, the first run's records {q}",
                        table.path.display(),
                        probe.quantity
                    )))
                }
                Some(_) => {}
            }
            let (label, values) = match window.smooth {
                Some(width) => (
                    format!("{label}, mean over {width} s"),
                    moving_mean(&table.times, &probe.values, width),
                ),
                None => (label.clone(), probe.values.clone()),
            };
            curves.push(Curve {
                label,
                points: zip_points(&table.times, &values),
                style: CurveStyle::Run(curves.len()),
            });
            let reach = table.times.last().copied().unwrap_or(0.0);
            let same_case = summary.case_name == summaries[0].case_name;
            let longer = analytic
                .as_ref()
                .is_none_or(|(_, longest)| reach > *longest);
            if let (Some(values), true, true) = (probe.analytic.as_ref(), same_case, longer) {
                let curve = Curve {
                    label: analytic_label(summary, name),
                    points: zip_points(&table.times, values),
                    style: CurveStyle::Analytic,
                };
                analytic = Some((curve, reach));
            }
        }
        curves.extend(analytic.map(|(curve, _)| curve));
        let quantity = quantity.unwrap_or_default();
        let mut cases: Vec<&str> = Vec::new();
        for summary in summaries {
            if !cases.contains(&summary.case_name.as_str()) {
                cases.push(&summary.case_name);
            }
        }
        panels.push(Panel {
            title: format!("{}: probe {name} ({quantity})", cases.join(" / ")),
            x_label: "t [s]".to_string(),
            y_label: quantity_axis(&quantity),
            curves,
            x_range: Some((from, to)),
        });
    }
    Ok(panels)
}

/// The name of a run's own plot, in its output directory.
pub const RUN_PLOT: &str = "probes.png";

/// Width of every plot, and the height of one probe panel (pixels).
const WIDTH: u32 = 1000;
const PANEL_HEIGHT: u32 = 420;

/// The pixel size of a probe plot with `panels` panels.
pub fn probe_plot_size(panels: usize) -> (u32, u32) {
    (WIDTH, PANEL_HEIGHT * panels.max(1) as u32)
}

/// Plots the probes of the flow run in `dir` (its `probes.csv`, and `summary`, the summary
/// it is about to write: the plot is drawn before `summary.json`, which marks a finished run)
/// into `dir/probes.png`; returns that path.
pub fn write_run_plot(dir: &Path, summary: serde_json::Value) -> Result<PathBuf, PlotError> {
    let out = dir.join(RUN_PLOT);
    let summary = RunSummary::from_json(dir.join("summary.json"), summary)?;
    plot_summaries(
        &[dir.to_path_buf()],
        vec![summary],
        &out,
        None,
        TimeWindow::default(),
    )?;
    Ok(out)
}

/// `chlmps plot`: overlays the runs in `dirs` into `out` (every probe, or only `probe`, over
/// `window`), or, if they are all diffusion runs, draws the steady-state RMSE of HL and CHL
/// against L/D with the paper's Table 2.
pub fn plot_runs(
    dirs: &[PathBuf],
    out: &Path,
    probe: Option<&str>,
    window: TimeWindow,
) -> Result<(), PlotError> {
    if dirs.is_empty() {
        return Err(PlotError::Input("no run directories given".to_string()));
    }
    let summaries = dirs
        .iter()
        .map(|dir| read_summary(dir))
        .collect::<Result<Vec<_>, _>>()?;
    plot_summaries(dirs, summaries, out, probe, window)
}

/// [`plot_runs`] with each run's summary already read (`summaries[k]` is `dirs[k]`'s).
fn plot_summaries(
    dirs: &[PathBuf],
    summaries: Vec<RunSummary>,
    out: &Path,
    probe: Option<&str>,
    window: TimeWindow,
) -> Result<(), PlotError> {
    let diffusion = summaries.iter().filter(|s| s.is_diffusion()).count();
    if diffusion == summaries.len() {
        if probe.is_some()
            || window.from.is_some()
            || window.to.is_some()
            || window.smooth.is_some()
        {
            return Err(PlotError::Input(
                "--probe, --from, --to, --smooth: diffusion runs are plotted as RMSE against \
                 L/D, not against time"
                    .to_string(),
            ));
        }
        ensure_font()?;
        return draw_diffusion_chart(out, &summaries);
    }
    if diffusion > 0 {
        let odd = summaries
            .iter()
            .find(|s| s.is_diffusion())
            .expect("counted");
        return Err(PlotError::Input(format!(
            "{}: a diffusion run cannot be overlaid on flow runs' probes",
            odd.path.display()
        )));
    }
    let tables = dirs
        .iter()
        .map(|dir| read_probe_table(&dir.join("probes.csv")))
        .collect::<Result<Vec<_>, _>>()?;
    let labels = legend_labels(&summaries, dirs);
    let panels = probe_panels(&tables, &summaries, &labels, probe, window)?;
    ensure_font()?;
    draw_panels(out, &panels, probe_plot_size(panels.len()))
}

#[cfg(test)]
mod tests {
    use super::{moving_mean, probe_panels, CurveStyle, TimeWindow};
    use crate::output::plot_data::{ProbeColumn, ProbeTable, RunSummary};

    /// A run of `case` sampled at t = 0, 0.1, ... up to `samples`, its pressure probe A at
    /// `value` against the analytical 1000.
    fn run(case: &str, samples: usize, value: f64) -> (ProbeTable, RunSummary) {
        let times: Vec<f64> = (0..samples).map(|k| 0.1 * k as f64).collect();
        let table = ProbeTable {
            path: format!("{case}/probes.csv").into(),
            probes: vec![ProbeColumn {
                name: "A".into(),
                quantity: "pressure".into(),
                values: vec![value; samples],
                analytic: Some(vec![1000.0; samples]),
            }],
            times,
        };
        let json = serde_json::json!({"case_name": case, "scheme": "MPS-HS-CHL-ECS-GC"});
        let summary = RunSummary::from_json(format!("{case}/summary.json").into(), json).unwrap();
        (table, summary)
    }

    fn analytic_end_and_title(runs: &[(ProbeTable, RunSummary)]) -> (f64, String) {
        let (tables, summaries): (Vec<_>, Vec<_>) = runs.iter().cloned().unzip();
        let labels: Vec<String> = (0..runs.len()).map(|k| format!("run {k}")).collect();
        let window = TimeWindow::default();
        let panel = probe_panels(&tables, &summaries, &labels, None, window).unwrap()[0].clone();
        let analytic: Vec<_> = panel
            .curves
            .iter()
            .filter(|c| matches!(c.style, CurveStyle::Analytic))
            .collect();
        assert_eq!(analytic.len(), 1, "one analytic curve");
        (analytic[0].points.last().unwrap().0, panel.title)
    }

    #[test]
    fn the_analytic_curve_is_the_longest_run_of_the_first_runs_case() {
        // a run cut short listed first: the analytic curve still covers the longer one
        let (end, title) = analytic_end_and_title(&[run("tank", 4, 990.0), run("tank", 9, 1010.0)]);
        assert!((end - 0.8).abs() < 1e-12, "{end}");
        assert_eq!(title, "tank: probe A (pressure)");
        // another case's analytic value, however long, is not the first run's
        let (end, title) = analytic_end_and_title(&[run("tank", 4, 990.0), run("other", 9, 1.0)]);
        assert!((end - 0.3).abs() < 1e-12, "{end}");
        assert_eq!(title, "tank / other: probe A (pressure)");
    }

    #[test]
    fn the_moving_mean_is_centred_and_skips_missing_samples() {
        let times = [0.0, 1.0, 2.0, 3.0, 4.0];
        let values = [0.0, 3.0, f64::NAN, 9.0, 12.0];
        let mean = moving_mean(&times, &values, 2.0);
        // Windows [-1,1], [0,2], [1,3], [2,4], [3,5]; the NaN at t = 2 is left out.
        assert_eq!(mean, [1.5, 1.5, 6.0, 10.5, 10.5]);
        assert_eq!(moving_mean(&times, &values, 0.1)[1], 3.0);
        assert!(moving_mean(&times, &values, 0.1)[2].is_nan());
    }
}
