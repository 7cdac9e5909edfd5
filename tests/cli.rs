//! The command itself: `--version`, `--help`, `check` on the shipped cases, and PETSc's own
//! `-help` reaching PETSc through `chlmps run`, which then stops without running the case,
//! and 2-rank runs whose case file or `CHLMPS_*` variables only rank 0 sees.

mod common;

use common::{chlmps, mpirun, mpirun_ranks_apart, mpirun_with_env, scratch_dir, RankSetting};
use std::path::{Path, PathBuf};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(60);

#[test]
fn version_prints_the_crate_version() {
    let finished = chlmps(&["--version"], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    assert_eq!(
        finished.stdout.trim(),
        format!("chlmps {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn help_lists_the_subcommands_and_the_petsc_options() {
    let finished = chlmps(&["--help"], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let help = &finished.stdout;
    let commands: Vec<&str> = help
        .lines()
        .filter_map(|l| l.strip_prefix("  ")?.split_whitespace().next())
        .collect();
    for command in ["run", "check", "operators"] {
        assert!(
            commands.contains(&command),
            "`{command}` not listed:\n{help}"
        );
    }
    for needle in ["PETSc options", "ppe_", "-ppe_ksp_type", "-help"] {
        assert!(help.contains(needle), "`{needle}` not in the help:\n{help}");
    }
}

#[test]
fn an_unknown_subcommand_is_bad_input() {
    let finished = chlmps(&["frobnicate"], LIMIT);
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(
        finished.stderr.contains("frobnicate"),
        "{}",
        finished.describe()
    );
}

#[test]
fn check_accepts_the_poisson_and_diffusion_cases() {
    for (case, needles) in [
        ("cases/poisson.toml", ["unknowns: 3969", "cg + hypre"]),
        ("cases/diffusion-L10.toml", ["unknowns 81", "gmres + hypre"]),
        (
            "cases/diffusion-L100.toml",
            ["unknowns 9801", "gmres + hypre"],
        ),
    ] {
        let finished = chlmps(&["check", case], LIMIT);
        assert_eq!(finished.code, Some(0), "{case}: {}", finished.describe());
        assert!(
            finished.stdout.starts_with(&format!("{case}: valid")),
            "{case}: {}",
            finished.describe()
        );
        for needle in needles {
            assert!(finished.stdout.contains(needle), "{case}: `{needle}`");
        }
        assert!(
            finished.stderr.is_empty(),
            "{case}: {}",
            finished.describe()
        );
    }
}

#[test]
fn petsc_help_reaches_petsc_and_the_case_is_not_run() {
    let dir = scratch_dir("cli-petsc-help");
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let finished = mpirun(
        1,
        &["run", "cases/poisson.toml", "--out", &out_str, "-help"],
        LIMIT,
    );
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let text = format!("{}{}", finished.stdout, finished.stderr);
    // PETSc prints each option it reads with its current value
    for needle in [
        "-ppe_ksp_type <now cg",
        "-ppe_pc_type <now hypre",
        "-ppe_ksp_rtol",
    ] {
        assert!(text.contains(needle), "`{needle}` not in PETSc's help");
    }
    assert!(text.contains("the case was not run"), "{text}");
    assert!(!out.exists(), "-help wrote {}", out.display());
}

/// method.md's lattice figures at `re` (in d0), by direct sums over the regular square
/// lattice with its kernel (`w = (1-s)^4 (1+4s)`, s = r/re, and its derivatives), for
/// phi = |r - r_i|^2 (exact Laplacian 4): the neighbour count (0 < r <= re), n0, C0 (the
/// isotropic C_i = [-(1/n0) sum (w'/r) r_ij r_ij^T]^-1, its xx entry) and the relative errors
/// of MPS, HL, CHL and its two study variants. With C = c I, method.md's CHL pair coefficient
/// `[(w'' - 4w'/r) Q + (w'/r) tr C] / n0` is `c (w'' - 2w'/r) / n0`; the variants (4 -> 3,
/// 4 -> 1) give `c (w'' - w'/r) / n0` and `c (w'' + w'/r) / n0`.
fn lattice_figures(re: f64) -> (usize, f64, f64, [f64; 5]) {
    let reach = re.ceil() as i32;
    let (mut count, mut n0, mut moment_xx, mut w_r2) = (0, 0.0, 0.0, 0.0);
    let (mut hl, mut chl, mut hessian_only) = (0.0, 0.0, 0.0);
    for i in -reach..=reach {
        for j in -reach..=reach {
            let (x, y) = (f64::from(i), f64::from(j));
            let r = x.hypot(y);
            if r == 0.0 || r > re {
                continue;
            }
            let s = r / re;
            let w = (1.0 - s).powi(4) * (1.0 + 4.0 * s);
            let dw = -20.0 * s * (1.0 - s).powi(3) / re;
            let d2w = 20.0 * (1.0 - s).powi(2) * (4.0 * s - 1.0) / (re * re);
            count += 1;
            n0 += w;
            w_r2 += w * r * r;
            moment_xx -= dw / r * x * x;
            // phi_ij = r^2
            hl += (d2w - dw / r) * r * r;
            chl += (d2w - 2.0 * dw / r) * r * r;
            hessian_only += (d2w + dw / r) * r * r;
        }
    }
    let c0 = n0 / moment_xx;
    let lambda = w_r2 / n0;
    let mps = 2.0 * 2.0 / (lambda * n0) * w_r2;
    let error = |laplacian: f64| laplacian / 4.0 - 1.0;
    let errors = [
        error(mps),
        error(hl / n0),
        error(c0 * chl / n0),
        error(c0 * hl / n0),
        error(c0 * hessian_only / n0),
    ];
    (count, n0, c0, errors)
}

/// Asserts that `printed` (a number as the report prints it, sign and trailing ` I` allowed)
/// is `value` rounded to its printed digits.
fn assert_prints(printed: &str, value: f64, what: &str) {
    let number = printed.trim().trim_end_matches(" I");
    let decimals = number.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let parsed: f64 = number
        .parse()
        .unwrap_or_else(|_| panic!("{what}: `{printed}`"));
    let half_unit = 0.5 * 10f64.powi(-decimals);
    assert!(
        (parsed - value).abs() <= half_unit * (1.0 + 1e-9) + 1e-12,
        "{what}: printed {printed}, the lattice sum gives {value}"
    );
}

/// The cells of the Markdown row of `text` whose first cells are `first`.
fn markdown_row<'a>(text: &'a str, first: &[&str]) -> Vec<&'a str> {
    text.lines()
        .filter(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(str::trim)
                .collect::<Vec<_>>()
        })
        .find(|cells| cells.len() > first.len() && cells[..first.len()] == *first)
        .unwrap_or_else(|| panic!("no row {first:?} in:\n{text}"))
}

#[test]
fn operators_prints_the_lattice_table_and_the_accuracy_report() {
    let finished = chlmps(&["operators", "--markdown"], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let text = &finished.stdout;
    // method.md's lattice table, computed live, against the lattice sums made here
    let schemes = ["mps", "hl", "chl", "chl-no-eq25", "chl-hessian-only"];
    for re in ["2.4", "9.6"] {
        let (count, n0, c0, errors) = lattice_figures(re.parse().unwrap());
        let row = markdown_row(text, &[re]);
        assert_eq!(row.len(), 9, "{row:?}");
        assert_eq!(row[1], count.to_string(), "re = {re}: neighbours");
        assert_prints(row[2], n0, &format!("re = {re}: n0"));
        assert!(row[3].ends_with(" I"), "{row:?}");
        assert_prints(row[3], c0, &format!("re = {re}: C0"));
        for (k, scheme) in schemes.iter().enumerate() {
            assert_prints(row[4 + k], errors[k], &format!("re = {re}: {scheme}"));
        }
    }
    // method.md's own figures at re = 2.4 d0 (20 neighbours, n0 = 1.631489, C0 = 0.6548,
    // HL +2.043, CHL +1.493): the sums above are its formulas
    let (count, n0, c0, errors) = lattice_figures(2.4);
    assert_eq!(count, 20);
    assert!(
        (n0 - 1.631489).abs() < 5e-7 && (c0 - 0.6548).abs() < 5e-5,
        "{n0} {c0}"
    );
    assert!((errors[1] - 2.043).abs() < 5e-4 && (errors[2] - 1.493).abs() < 5e-4);
    let accuracy: Vec<&str> = text
        .lines()
        .filter(|l| {
            l.starts_with("| ") && (l.contains(" | quadratic |") || l.contains(" | smooth |"))
        })
        .collect();
    assert_eq!(accuracy.len(), 5 * 2 * 2 * 2, "{text}");
    // every interior target of the regular cloud sees the full lattice: the quadratic's
    // scale bias and rms error there are the lattice error at re = 2.4 d0 (4 digits)
    for (k, scheme) in schemes.iter().enumerate() {
        let row = markdown_row(text, &[scheme, "quadratic", "regular", "interior"]);
        assert_prints(row[5], errors[k], &format!("{scheme}: scale bias"));
        assert_prints(
            row[6],
            errors[k].abs(),
            &format!("{scheme}: rms rel. error"),
        );
        assert_eq!(row[7], "0", "{scheme}: C fallbacks on the regular lattice");
    }

    let plain = chlmps(&["operators"], LIMIT);
    assert_eq!(plain.code, Some(0), "{}", plain.describe());
    assert!(
        !plain.stdout.lines().any(|l| l.starts_with('|')),
        "plain text has no Markdown table"
    );
    // the plain table prints the same figures as the Markdown one
    for re in ["2.4", "9.6"] {
        let plain_row = plain
            .stdout
            .lines()
            .find(|l| l.starts_with(&format!("{re} ")))
            .unwrap_or_else(|| panic!("re = {re} row"));
        let cells: Vec<&str> = plain_row.split_whitespace().collect();
        let markdown: Vec<String> = markdown_row(text, &[re])
            .iter()
            .flat_map(|c| c.split_whitespace().map(str::to_string))
            .collect();
        assert_eq!(cells, markdown, "re = {re}");
    }
}

/// `[launcher] chlmps run cases/jet-coarse.toml --max-steps STEPS --out OUT` on one rank
/// (no mpirun), progress as plain lines on a piped stdout, stderr `stderr`; returns the child
/// and its stdout with the first progress line read (the run has taken a step).
fn one_rank_jet(
    launcher: &[&str],
    steps: usize,
    out: &std::path::Path,
    stderr: std::process::Stdio,
) -> (
    std::process::Child,
    std::io::BufReader<std::process::ChildStdout>,
) {
    let (program, rest) = match launcher.split_first() {
        Some((first, rest)) => (first.to_string(), rest),
        None => (common::chlmps_binary().to_string(), &[][..]),
    };
    let mut command = std::process::Command::new(program);
    command.args(rest);
    if !launcher.is_empty() {
        command.arg(common::chlmps_binary());
    }
    let steps = steps.to_string();
    let mut child = command
        .args([
            "run",
            "cases/jet-coarse.toml",
            "--max-steps",
            &steps,
            "--out",
        ])
        .arg(out)
        .env("CHLMPS_PROGRESS", "lines")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .current_dir(common::repo_root())
        .stdout(std::process::Stdio::piped())
        .stderr(stderr)
        .spawn()
        .expect("start chlmps");
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    std::io::BufRead::read_line(&mut stdout, &mut first).unwrap();
    assert!(first.starts_with("step"), "{first}");
    (child, stdout)
}

/// A run whose stdout is closed early (piped into `head`, a `less` that was quit) goes on to
/// its end: no abort on SIGPIPE (PETSc's signal handler is off), no panic on the failed write.
#[test]
fn a_run_goes_on_when_its_stdout_is_closed() {
    let dir = scratch_dir("cli-closed-stdout");
    let out = dir.join("out");
    let (mut child, stdout) = one_rank_jet(&[], 300, &out, std::process::Stdio::piped());
    // the first progress line read, the pipe is closed, as `head -1` does
    drop(stdout);
    let (status, timed_out, _) = common::wait_with_limit(&mut child, LIMIT, false);
    let mut stderr = String::new();
    let _ = std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr);
    assert!(!timed_out, "{stderr}");
    assert_eq!(status.code(), Some(0), "{stderr}");
    let summary = common::read_summary(&out);
    assert_eq!(summary["status"], "stopped-at-step-limit");
    assert_eq!(summary["steps"], 300);
}

/// Under `nohup` (SIGHUP ignored when the run starts) a hang-up does not stop the run.
#[test]
fn a_run_under_nohup_ignores_a_hang_up() {
    let dir = scratch_dir("cli-nohup");
    let out = dir.join("out");
    let (mut child, mut stdout) = one_rank_jet(&["nohup"], 1500, &out, std::process::Stdio::null());
    let hang_up = std::process::Command::new("kill")
        .args(["-HUP", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(hang_up.success());
    let rest = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut text);
        text
    });
    let (status, timed_out, _) = common::wait_with_limit(&mut child, LIMIT, false);
    let rest = rest.join().unwrap_or_default();
    assert!(!timed_out && status.code() == Some(0), "{status:?}: {rest}");
    let summary = common::read_summary(&out);
    assert_eq!(summary["status"], "stopped-at-step-limit", "{rest}");
    assert_eq!(summary["steps"], 1500);
}

/// Runs `cases/hydrostatic.toml` for 5 steps on 2 ranks with `CHLMPS_FINAL_STATE` twice,
/// into `dir/both` as usual (both ranks in the repository, with the variable) and into
/// `dir/apart` with the ranks set `apart`; both must succeed. Returns the two directories.
fn both_and_apart(dir: &Path, apart: [RankSetting; 2]) -> (PathBuf, PathBuf) {
    let (both, split) = (dir.join("both"), dir.join("apart"));
    let (both_out, split_out) = (both.display().to_string(), split.display().to_string());
    fn args(out: &str) -> [&str; 7] {
        let case = "cases/hydrostatic.toml";
        ["run", case, "--quiet", "--max-steps", "5", "--out", out]
    }
    let finished = mpirun_with_env(2, &FINAL_STATE, &args(&both_out), LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let finished = mpirun_ranks_apart(&apart, &args(&split_out), LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    (both, split)
}

const FINAL_STATE: [(&str, &str); 1] = [("CHLMPS_FINAL_STATE", "1")];

/// Whether `name` holds the same bytes in `a` and in `b`.
fn same_file(a: &Path, b: &Path, name: &str) -> bool {
    let read = |dir: &Path| std::fs::read(dir.join(name)).expect(name);
    read(a) == read(b)
}

/// Rank 0 alone reads the case file and sends its text to the other ranks: a 2-rank run whose
/// rank 1 starts in a directory without the (relative) case file runs, and gives the same
/// bytes as a run in which both ranks see it. (When every rank read the file, rank 1 stopped
/// on it while rank 0 went on, and the job hung.)
#[test]
fn a_run_needs_its_case_file_on_rank_0_only() {
    let dir = scratch_dir("case-on-rank-0");
    let blind = dir.join("no-case-here");
    std::fs::create_dir_all(&blind).expect("create directory");
    let root = common::repo_root();
    let (both, apart) = both_and_apart(
        &dir,
        [
            RankSetting {
                dir: &root,
                env: &FINAL_STATE,
            },
            RankSetting {
                dir: &blind,
                env: &FINAL_STATE,
            },
        ],
    );
    for name in ["probes.csv", "final-state.csv"] {
        assert!(same_file(&both, &apart, name), "{name} differs");
    }
}

/// Every rank takes the `CHLMPS_*` variables from rank 0's environment: with
/// `CHLMPS_FINAL_STATE` in rank 0's only, the run writes the same final-state.csv as with it
/// in both (when each rank read its own, rank 0 went into the gather alone and the job hung),
/// and `CHLMPS_FAIL_AT=1:2` in rank 1's only fails nothing (rank 1 would fail step 2 if it
/// took its own).
#[test]
fn the_chlmps_variables_are_rank_0s() {
    let dir = scratch_dir("variables-of-rank-0");
    let root = common::repo_root();
    let (both, apart) = both_and_apart(
        &dir,
        [
            RankSetting {
                dir: &root,
                env: &FINAL_STATE,
            },
            RankSetting {
                dir: &root,
                env: &[("CHLMPS_FAIL_AT", "1:2")],
            },
        ],
    );
    assert_eq!(common::read_summary(&apart)["steps"], 5);
    assert!(same_file(&both, &apart, "final-state.csv"));
}
