//! Plots: a flow run writes `probes.png` (one 1000 x 420 panel per probe), `chlmps plot`
//! overlays runs, and bad input (no `probes.csv`, a malformed one, an unknown probe, no font)
//! is a clear error naming the file, with exit code 2; a run whose plot fails still completes.

mod common;

use common::{chlmps, mpirun_with_env, read_summary, scratch_dir, write_case};
use std::path::{Path, PathBuf};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(300);
/// The colours of the first and second run (src/output/plot_draw.rs, Okabe-Ito).
const FIRST_RUN: [u8; 3] = [0, 114, 178];
const SECOND_RUN: [u8; 3] = [213, 94, 0];

/// cases/hydrostatic.toml at d0 = 10 mm for 20 ms with the Laplacian `scheme`, no snapshots.
fn short_hydrostatic(dir: &Path, scheme: &str) -> String {
    let text = std::fs::read_to_string(common::repo_root().join("cases/hydrostatic.toml"))
        .expect("read cases/hydrostatic.toml");
    let edited: Vec<String> = text
        .lines()
        .map(|line| {
            if line.starts_with("end = ") {
                "end = 0.02".to_string()
            } else if line.starts_with("d0 = ") {
                "d0 = 0.01".to_string()
            } else if line.starts_with("laplacian = ") {
                format!("laplacian = \"{scheme}\"")
            } else if line.starts_with("snapshots = ") {
                "snapshots = false".to_string()
            } else {
                line.to_string()
            }
        })
        .collect();
    write_case(
        dir,
        &format!("hydrostatic-{scheme}.toml"),
        &edited.join("\n"),
    )
}

/// Runs the short hydrostatic case on `ranks` ranks into `dir/NAME`; returns the directory.
fn run(dir: &Path, scheme: &str, ranks: usize, env: &[(&str, &str)]) -> (PathBuf, String) {
    let case = short_hydrostatic(dir, scheme);
    let out = dir.join(format!("run-{scheme}"));
    let out_arg = out.display().to_string();
    let finished = mpirun_with_env(ranks, env, &["run", &case, "--out", &out_arg], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    assert_eq!(read_summary(&out)["status"], "complete");
    (out, finished.stderr)
}

/// Decodes the PNG `path`: (width, height, RGB pixels).
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG header");
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).expect("a PNG frame");
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{}: {:?}", path.display(), info.color_type);
    let pixels = buffer[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, pixels)
}

fn count(pixels: &[[u8; 3]], colour: [u8; 3]) -> usize {
    pixels.iter().filter(|&&p| p == colour).count()
}

#[test]
fn a_flow_run_writes_a_probe_plot_of_its_size_with_its_line() {
    let dir = scratch_dir("plots-run");
    let (out, _) = run(&dir, "chl", 2, &[]);
    let (width, height, pixels) = decode(&out.join("probes.png"));
    // Two probes (A pressure, B pnd-ratio): two panels of 1000 x 420.
    assert_eq!((width, height), (1000, 840));
    let white = count(&pixels, [255, 255, 255]);
    assert!(white > pixels.len() / 2, "mostly background: {white}");
    assert!(
        count(&pixels, FIRST_RUN) > 500,
        "the run's line is drawn: {} pixels",
        count(&pixels, FIRST_RUN)
    );
    assert_eq!(count(&pixels, SECOND_RUN), 0, "one run, one colour");
}

#[test]
fn plot_overlays_two_runs_on_one_probe() {
    let dir = scratch_dir("plots-overlay");
    let (hl, _) = run(&dir, "hl", 1, &[]);
    let (chl, _) = run(&dir, "chl", 1, &[]);
    let image = dir.join("overlay.png");
    let finished = chlmps(
        &[
            "plot",
            &hl.display().to_string(),
            &chl.display().to_string(),
            "--probe",
            "A",
            "--from",
            "0.005",
            "--out",
            &image.display().to_string(),
        ],
        LIMIT,
    );
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let (width, height, pixels) = decode(&image);
    assert_eq!((width, height), (1000, 420), "one panel");
    assert!(count(&pixels, FIRST_RUN) > 200, "HL is drawn");
    assert!(count(&pixels, SECOND_RUN) > 200, "CHL is drawn");

    // Every probe by default: two panels.
    let both = dir.join("both.png");
    let finished = chlmps(
        &[
            "plot",
            &hl.display().to_string(),
            &chl.display().to_string(),
            "--out",
            &both.display().to_string(),
        ],
        LIMIT,
    );
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    assert_eq!(decode(&both).1, 840);

    // An unknown probe names the file and the probes there are.
    let finished = chlmps(
        &[
            "plot",
            &hl.display().to_string(),
            "--probe",
            "Z",
            "--out",
            &dir.join("z.png").display().to_string(),
        ],
        LIMIT,
    );
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(
        finished.stderr.contains("probes.csv") && finished.stderr.contains("no probe named `Z`"),
        "{}",
        finished.describe()
    );
    assert!(finished.stderr.contains("A, B"), "{}", finished.describe());
}

#[test]
fn bad_plot_input_names_the_file() {
    let dir = scratch_dir("plots-bad");
    let (good, _) = run(&dir, "chl", 1, &[]);
    let plot = |runs: &[&Path], env: &[(&str, &str)]| {
        let mut args = vec!["plot".to_string()];
        args.extend(runs.iter().map(|r| r.display().to_string()));
        args.extend([
            "--out".to_string(),
            dir.join("bad.png").display().to_string(),
        ]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut command = std::process::Command::new(common::chlmps_binary());
        command.args(&args).envs(env.iter().copied());
        let output = command.output().expect("run chlmps plot");
        (
            output.status.code(),
            String::from_utf8_lossy(&output.stderr).to_string(),
        )
    };

    // Another image format than the PNG the plot is: refused, nothing written.
    let jpeg = dir.join("plot.jpg");
    let output = std::process::Command::new(common::chlmps_binary())
        .args(["plot", &good.display().to_string(), "--out"])
        .arg(&jpeg)
        .output()
        .expect("run chlmps plot");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("name it FILE.png"), "{stderr}");
    assert!(!jpeg.exists(), "{} written", jpeg.display());

    // A finished run's summary without its probes.csv.
    let no_series = dir.join("no-series");
    std::fs::create_dir_all(&no_series).unwrap();
    std::fs::copy(good.join("summary.json"), no_series.join("summary.json")).unwrap();
    let (code, stderr) = plot(&[&good, &no_series], &[]);
    assert_eq!(code, Some(2), "{stderr}");
    let missing = no_series.join("probes.csv").display().to_string();
    assert!(stderr.contains(&missing), "names {missing}: {stderr}");
    assert!(!dir.join("bad.png").exists(), "no plot written");

    // An empty directory: no summary.json.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, stderr) = plot(&[&empty], &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(&empty.join("summary.json").display().to_string()),
        "{stderr}"
    );

    // A malformed number: file, line and column.
    let malformed = dir.join("malformed");
    std::fs::create_dir_all(&malformed).unwrap();
    std::fs::copy(good.join("summary.json"), malformed.join("summary.json")).unwrap();
    let text = std::fs::read_to_string(good.join("probes.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let cells: Vec<&str> = lines[3].split(',').collect();
    lines[3] = format!("{},oops,{}", cells[0], cells[2..].join(","));
    std::fs::write(malformed.join("probes.csv"), lines.join("\n")).unwrap();
    let (code, stderr) = plot(&[&malformed], &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("probes.csv: line 4, column 2: `oops` is not a number"),
        "{stderr}"
    );

    // No font: the error names the file and what to install.
    let (code, stderr) = plot(&[&good], &[("CHLMPS_PLOT_FONT", "/nonexistent/font.ttf")]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("/nonexistent/font.ttf"), "{stderr}");
}

#[test]
fn a_run_whose_plot_fails_still_completes_with_a_warning() {
    let dir = scratch_dir("plots-no-font");
    let (out, stderr) = run(
        &dir,
        "chl",
        1,
        &[("CHLMPS_PLOT_FONT", "/nonexistent/font.ttf")],
    );
    assert!(
        stderr.contains("warning: no probe plot") && stderr.contains("/nonexistent/font.ttf"),
        "{stderr}"
    );
    assert!(out.join("probes.csv").exists());
    assert!(!out.join("probes.png").exists());
}

#[test]
fn diffusion_runs_plot_as_rmse_against_l_over_d() {
    let dir = scratch_dir("plots-diffusion");
    let out = dir.join("diffusion-L10");
    let out_arg = out.display().to_string();
    let finished = mpirun_with_env(
        1,
        &[],
        &[
            "run",
            "cases/diffusion-L10.toml",
            "--out",
            &out_arg,
            "--quiet",
        ],
        LIMIT,
    );
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    assert!(
        !out.join("probes.png").exists(),
        "not a flow run: no probe plot"
    );
    let image = dir.join("table2.png");
    let finished = chlmps(
        &["plot", &out_arg, "--out", &image.display().to_string()],
        LIMIT,
    );
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let (width, height, pixels) = decode(&image);
    assert_eq!((width, height), (900, 600));
    assert!(count(&pixels, FIRST_RUN) > 50, "HL's points are drawn");
    assert!(count(&pixels, SECOND_RUN) > 50, "CHL's points are drawn");
    // A probe selection makes no sense for it.
    let finished = chlmps(
        &[
            "plot",
            &out_arg,
            "--probe",
            "centre",
            "--out",
            &image.display().to_string(),
        ],
        LIMIT,
    );
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
}

/// A dam break with a probe draws its probes.png as the other flow cases do (one 1000 x 420
/// panel); cases/dambreak.toml itself, without probes, draws none and says nothing about it.
#[test]
fn a_dam_break_plots_its_probes_and_one_without_probes_plots_nothing() {
    let dir = scratch_dir("plots-dam-break");
    let probe = "[[probes]]\nname = \"wall\"\nposition = [0.584, 0.01]\nquantity = \"pressure\"\n\
                 sampling = \"nearest-wall\"\n\n[output]";
    let with_probe = common::edited_case("dambreak.toml", &[("[output]", probe)]);
    for (name, text) in [
        ("with-probe", with_probe),
        ("without", common::edited_case("dambreak.toml", &[])),
    ] {
        let case = write_case(&dir, &format!("{name}.toml"), &text);
        let out = dir.join(name);
        let out_arg = out.display().to_string();
        let args = ["run", &case, "--out", &out_arg, "--max-steps", "5"];
        let finished = mpirun_with_env(2, &[], &args, LIMIT);
        assert_eq!(finished.code, Some(0), "{}", finished.describe());
        assert!(out.join("probes.csv").exists(), "{name}");
        assert!(
            !finished.stderr.contains("warning"),
            "{name}: {}",
            finished.describe()
        );
        if name == "with-probe" {
            let (width, height, _) = decode(&out.join("probes.png"));
            assert_eq!((width, height), (1000, 420));
        } else {
            assert!(!out.join("probes.png").exists(), "no probe, no plot");
        }
    }
}
