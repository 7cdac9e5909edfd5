//! The PETSc options of `chlmps run`: our own flags typed with one dash are refused (exit 2,
//! "did you mean --out?"), options that nothing read are warned about once and recorded in
//! `summary.json` (`petsc_options_unused`), options that PETSc rejects are bad input (exit 2,
//! one message from rank 0 naming where they came from, no traceback, no hang, the output
//! directory untouched), and `-help` prints PETSc's help without running the case.

mod common;

use common::{chlmps, mpirun, read_summary, repo_root, scratch_dir, write_case, Finished};
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(30);

fn lines_starting<'a>(text: &'a str, prefix: &str) -> Vec<&'a str> {
    text.lines().filter(|l| l.starts_with(prefix)).collect()
}

/// The one line of `finished`'s stderr that starts with `prefix`.
fn one_line<'a>(finished: &'a Finished, prefix: &str) -> &'a str {
    let lines = lines_starting(&finished.stderr, prefix);
    assert_eq!(
        lines.len(),
        1,
        "one `{prefix}` line: {}",
        finished.describe()
    );
    lines[0]
}

fn ended_cleanly(finished: &Finished, code: i32) {
    assert!(!finished.timed_out, "hung: {}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(code), "{}", finished.describe());
}

#[test]
fn our_own_flags_with_one_dash_are_refused_with_the_spelling_meant() {
    let dir = scratch_dir("options-one-dash");
    let out = dir.join("x");
    let out_str = out.display().to_string();
    for (typed, meant, extra) in [
        ("-out", "--out", out_str.as_str()),
        ("-max_steps", "--max-steps", "3"),
        ("-quiet", "--quiet", "-ppe_ksp_monitor"),
        ("-peer-timeout", "--peer-timeout", "5"),
    ] {
        let args = [
            "run",
            "cases/poisson.toml",
            typed,
            extra,
            "-ppe_ksp_tpye",
            "cg",
        ];
        let finished = mpirun(2, &args, LIMIT);
        ended_cleanly(&finished, 2);
        // printed by rank 0 only, though every rank finds it before MPI starts
        let message = one_line(&finished, "error");
        assert!(
            message.contains(&format!("did you mean {meant}?")) && message.contains(typed),
            "{message}"
        );
        assert!(!out.exists(), "{typed}: {} was created", out.display());
    }
    // not only in `run`: `chlmps plot RUN -out FILE` would have ignored -out
    let finished = chlmps(&["plot", &out_str, "-out", "p.png"], LIMIT);
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(
        finished.stderr.contains("did you mean --out?"),
        "{}",
        finished.describe()
    );
    // and PETSc options outside `run` are refused rather than ignored
    let finished = chlmps(
        &["check", "cases/poisson.toml", "-ppe_ksp_type", "cg"],
        LIMIT,
    );
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(
        finished.stderr.contains("apply to `chlmps run` only"),
        "{}",
        finished.describe()
    );
}

const UNUSED_WARNING: &str = "warning: PETSc options that nothing read";

/// Runs `case` on 2 ranks with `options`; returns the run and its output directory.
fn run_with(tag: &str, case: &str, extra: &[&str]) -> (Finished, std::path::PathBuf) {
    let out = scratch_dir(tag).join("out");
    let out_str = out.display().to_string();
    let mut args = vec!["run", case, "--out", &out_str, "--quiet"];
    args.extend_from_slice(extra);
    (mpirun(2, &args, LIMIT), out)
}

fn unused_in_summary(out: &Path) -> Vec<String> {
    let summary = read_summary(out);
    summary["petsc_options_unused"]
        .as_array()
        .unwrap_or_else(|| panic!("no petsc_options_unused array: {summary}"))
        .iter()
        .map(|v| v.as_str().expect("a string").to_string())
        .collect()
}

#[test]
fn options_nothing_read_are_warned_about_once_and_recorded() {
    // PETSc reads -log_view and -options_left only at PetscFinalize, -ppe_ksp_view and
    // -ppe_ksp_converged_reason at the end of KSPSolve: none of them is unused
    let (finished, out) = run_with(
        "options-unused-poisson",
        "cases/poisson.toml",
        &[
            "-ppe_ksp_tpye",
            "cg",
            "-log_view",
            "-options_left",
            "-ppe_ksp_view",
            "-ppe_ksp_converged_reason",
        ],
    );
    ended_cleanly(&finished, 0);
    let warning = one_line(&finished, UNUSED_WARNING);
    assert!(warning.ends_with(": -ppe_ksp_tpye"), "{warning}");
    assert_eq!(unused_in_summary(&out), ["-ppe_ksp_tpye"]);

    // a clean run: no warning, an empty list (hypre's type, named, is read where hypre runs)
    let (finished, out) = run_with(
        "options-unused-none",
        "cases/poisson.toml",
        &["-ppe_pc_hypre_type", "boomeramg"],
    );
    ended_cleanly(&finished, 0);
    assert!(lines_starting(&finished.stderr, UNUSED_WARNING).is_empty());
    assert!(unused_in_summary(&out).is_empty());

    // a flow run: hypre's options, its type too, are unused once GAMG is chosen (a warning,
    // not an error); -ppe_pc_reuse_extra_its is ours and read
    let (finished, out) = run_with(
        "options-unused-jet",
        "cases/jet-coarse.toml",
        &[
            "--max-steps",
            "2",
            "-ppe_pc_type",
            "gamg",
            "-ppe_pc_hypre_boomeramg_agg_nl",
            "1",
            "-ppe_pc_hypre_type",
            "boomeramg",
            "-ppe_pc_reuse_extra_its",
            "3",
        ],
    );
    ended_cleanly(&finished, 0);
    let warning = one_line(&finished, UNUSED_WARNING);
    assert!(
        warning.ends_with(": -ppe_pc_hypre_boomeramg_agg_nl -ppe_pc_hypre_type"),
        "{warning}"
    );
    assert_eq!(
        unused_in_summary(&out),
        ["-ppe_pc_hypre_boomeramg_agg_nl", "-ppe_pc_hypre_type"]
    );
}

#[test]
fn an_option_of_a_later_solver_is_not_reported_unused() {
    // a diffusion run with the HL Laplacian solves MPS and HL with CG before CHL with GMRES:
    // the GMRES option is read only after the first solve, by a later solver, and is not
    // unused (the check of a diffusion run waits for its end)
    let dir = scratch_dir("options-unused-diffusion");
    let text = std::fs::read_to_string(repo_root().join("cases/diffusion-L10.toml")).unwrap();
    assert_eq!(text.matches("laplacian = \"chl\"").count(), 1);
    let case = write_case(
        &dir,
        "hl.toml",
        &text.replace("laplacian = \"chl\"", "laplacian = \"hl\""),
    );
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let args = [
        "run",
        &case,
        "--out",
        &out_str,
        "--quiet",
        "-ppe_ksp_gmres_restart",
        "40",
        "-ppe_nosuch_option",
    ];
    let finished = mpirun(2, &args, LIMIT);
    ended_cleanly(&finished, 0);
    let warning = one_line(&finished, UNUSED_WARNING);
    assert!(warning.ends_with(": -ppe_nosuch_option"), "{warning}");
    assert_eq!(unused_in_summary(&out), ["-ppe_nosuch_option"]);
}

/// The poisson case with `[petsc] options = "{options}"`, written into `dir`.
fn poisson_with_case_options(dir: &Path, options: &str) -> String {
    let text = std::fs::read_to_string(repo_root().join("cases/poisson.toml")).expect("read");
    assert_eq!(text.matches("options = \"\"").count(), 1);
    write_case(
        dir,
        "poisson.toml",
        &text.replace("options = \"\"", &format!("options = \"{options}\"")),
    )
}

#[test]
fn options_petsc_rejects_are_bad_input_naming_their_source() {
    let dir = scratch_dir("options-rejected");
    let from_file = poisson_with_case_options(&dir, "-ppe_pc_type gamg -ppe_ksp_type nosuch");
    let shipped = "cases/poisson.toml".to_string();
    for (tag, case, options, petsc_says, names) in [
        (
            "bad-type",
            &shipped,
            &["-ppe_ksp_type", "nosuch"][..],
            "Unable to find requested KSP type nosuch",
            "-ppe_ksp_type nosuch from the command line",
        ),
        (
            "bad-number",
            &shipped,
            &["-ppe_ksp_rtol", "abc"],
            "Input string abc has no numeric value",
            "-ppe_ksp_rtol abc from the command line",
        ),
        (
            "bad-hypre-number",
            &shipped,
            &["-ppe_pc_hypre_boomeramg_strong_threshold", "x"],
            "Input string x has no numeric value",
            "-ppe_pc_hypre_boomeramg_strong_threshold x from the command line",
        ),
        (
            "bad-in-case-file",
            &from_file,
            &[],
            "Unable to find requested KSP type nosuch",
            "-ppe_ksp_type nosuch from",
        ),
    ] {
        // an earlier run's results in the output directory stay: nothing is written or
        // cleared before the options are accepted
        let out = dir.join(tag);
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("summary.json"), "{}\n").unwrap();
        let out_str = out.display().to_string();
        let mut args = vec!["run", case.as_str(), "--out", &out_str, "--quiet"];
        args.extend_from_slice(options);
        let finished = mpirun(2, &args, LIMIT);
        ended_cleanly(&finished, 2);
        let message = one_line(&finished, "error");
        for needle in [
            "error: PETSc rejected the pressure solver's options (prefix ppe_)",
            "KSPSetFromOptions failed",
            petsc_says,
            names,
            "options came from the command line: ",
            &format!("{case} [petsc] options: "),
        ] {
            assert!(
                message.contains(needle),
                "{tag}: `{needle}` not in {message}"
            );
        }
        // no traceback from either rank
        assert!(
            !finished.stderr.contains("PETSc error"),
            "{tag}: {}",
            finished.describe()
        );
        assert_eq!(
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "{}\n",
            "{tag}"
        );
    }
    // the case file's options are listed under it
    let finished = mpirun(
        2,
        &[
            "run",
            &from_file,
            "--out",
            &out_of(&dir),
            "-ppe_ksp_monitor",
        ],
        LIMIT,
    );
    ended_cleanly(&finished, 2);
    let message = one_line(&finished, "error");
    assert!(
        message.contains("command line: -ppe_ksp_monitor;")
            && message.contains(&format!(
                "{from_file} [petsc] options: -ppe_pc_type gamg -ppe_ksp_type nosuch"
            )),
        "{message}"
    );
}

fn out_of(dir: &Path) -> String {
    dir.join("case-file-out").display().to_string()
}

#[test]
fn help_prints_petscs_help_and_does_not_run_the_case() {
    let dir = scratch_dir("options-help");
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let finished = mpirun(
        2,
        &["run", "cases/poisson.toml", "--out", &out_str, "-help"],
        LIMIT,
    );
    ended_cleanly(&finished, 0);
    let text = format!("{}{}", finished.stdout, finished.stderr);
    for needle in [
        "-ppe_ksp_type <now cg",
        "-ppe_pc_type <now hypre",
        "-ppe_ksp_rtol",
        "-ppe_pc_hypre_boomeramg_strong_threshold",
        "the case was not run",
    ] {
        assert!(
            text.contains(needle),
            "`{needle}` not in: {}",
            finished.describe()
        );
    }
    // once, from rank 0
    assert_eq!(
        text.matches("-ppe_ksp_rtol <").count(),
        1,
        "{}",
        finished.describe()
    );
    assert!(
        !text.contains("grid-poisson 64 x 64"),
        "the case ran: {}",
        finished.describe()
    );
    assert!(!out.exists(), "{} was created", out.display());
}

const SYMMETRIC_WARNING: &str = "warning: -ppe_ksp_type cg assumes a symmetric matrix";

/// A Krylov method that assumes a symmetric matrix, chosen for a case whose pressure matrix
/// is not (CHL), runs with one warning from rank 0 that says why it is wrong and what is
/// right; a method fit for it, or CG on a symmetric matrix, gets no such warning.
#[test]
fn a_symmetric_method_on_a_non_symmetric_matrix_is_warned_about() {
    let (finished, _) = run_with(
        "options-cg-on-chl",
        "cases/jet-coarse.toml",
        &["--max-steps", "1", "-ppe_ksp_type", "cg"],
    );
    ended_cleanly(&finished, 0);
    let warning = one_line(&finished, SYMMETRIC_WARNING);
    assert!(
        warning.contains("is not") && warning.contains("BiCGStab (bcgs)"),
        "{warning}"
    );
    for (tag, case, extra) in [
        (
            "options-bcgs-on-chl",
            "cases/jet-coarse.toml",
            ["--max-steps", "1", "-ppe_ksp_type", "bcgs"],
        ),
        (
            "options-cg-on-poisson",
            "cases/poisson.toml",
            ["-ppe_ksp_type", "cg", "-ppe_ksp_rtol", "1e-8"],
        ),
    ] {
        let (finished, _) = run_with(tag, case, &extra);
        ended_cleanly(&finished, 0);
        assert!(
            !finished.stderr.contains("assumes a symmetric matrix"),
            "{tag}: {}",
            finished.describe()
        );
    }
}
