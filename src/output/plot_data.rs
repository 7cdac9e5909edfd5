//! What the plots read: a run directory's `probes.csv` (time series of every probe, with the
//! analytical pressure beside it, [`crate::scenarios::flow_probes::write_probe_csv`]) and its
//! `summary.json` (the scheme and case that label the run, the figures of a diffusion run).
//!
//! Every error names the file, and the line and column where there is one.

use super::plot::PlotError;
use std::path::{Path, PathBuf};

/// One probe of a run: its samples and, for pressure probes that have one, the analytical
/// value at the same times.
#[derive(Clone, Debug)]
pub struct ProbeColumn {
    pub name: String,
    /// The quantity as `probes.csv` names it: `pressure`, `pnd-ratio`, `velocity`, `surface-height`, `scalar`.
    pub quantity: String,
    pub values: Vec<f64>,
    pub analytic: Option<Vec<f64>>,
}

/// `probes.csv` of one run.
#[derive(Clone, Debug)]
pub struct ProbeTable {
    pub path: PathBuf,
    pub times: Vec<f64>,
    pub probes: Vec<ProbeColumn>,
}

impl ProbeTable {
    pub fn probe(&self, name: &str) -> Option<&ProbeColumn> {
        self.probes.iter().find(|p| p.name == name)
    }
}

/// Reads `path` (`probes.csv`): a header `time,NAME.QUANTITY[,NAME.analytic],...`, then one
/// row of numbers per sample.
pub fn read_probe_table(path: &Path) -> Result<ProbeTable, PlotError> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| PlotError::Input(format!("{shown}: cannot read the probe series: {e}")))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| PlotError::Input(format!("{shown}: empty file (no header line)")))?
        .split(',')
        .collect();
    if header.first() != Some(&"time") {
        return Err(PlotError::Input(format!(
            "{shown}: line 1: the first column must be `time`, found `{}`",
            header.first().unwrap_or(&"")
        )));
    }
    // Which probe (and whether its analytical column) each column after `time` holds.
    let mut probes: Vec<ProbeColumn> = Vec::new();
    let mut slots: Vec<(usize, bool)> = Vec::new();
    for (column, name) in header.iter().enumerate().skip(1) {
        let Some((probe, kind)) = name.rsplit_once('.') else {
            return Err(PlotError::Input(format!(
                "{shown}: line 1, column {}: `{name}` is not PROBE.QUANTITY",
                column + 1
            )));
        };
        if kind == "analytic" {
            let Some(k) = probes.iter().position(|p| p.name == probe) else {
                return Err(PlotError::Input(format!(
                    "{shown}: line 1, column {}: `{name}` comes before the probe's own column",
                    column + 1
                )));
            };
            probes[k].analytic = Some(Vec::new());
            slots.push((k, true));
        } else {
            probes.push(ProbeColumn {
                name: probe.to_string(),
                quantity: kind.to_string(),
                values: Vec::new(),
                analytic: None,
            });
            slots.push((probes.len() - 1, false));
        }
    }
    if probes.is_empty() {
        return Err(PlotError::Input(format!(
            "{shown}: line 1: no probe columns after `time`"
        )));
    }
    let mut times = Vec::new();
    for (index, line) in lines.enumerate() {
        let number = index + 2;
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(PlotError::Input(format!(
                "{shown}: line {number}: {} values, the header has {} columns",
                cells.len(),
                header.len()
            )));
        }
        let parse = |column: usize| {
            cells[column].trim().parse::<f64>().map_err(|_| {
                PlotError::Input(format!(
                    "{shown}: line {number}, column {}: `{}` is not a number",
                    column + 1,
                    cells[column]
                ))
            })
        };
        times.push(parse(0)?);
        for (slot, &(k, analytic)) in slots.iter().enumerate() {
            let value = parse(slot + 1)?;
            let probe = &mut probes[k];
            match (analytic, probe.analytic.as_mut()) {
                (true, Some(column)) => column.push(value),
                _ => probe.values.push(value),
            }
        }
    }
    if times.is_empty() {
        return Err(PlotError::Input(format!(
            "{shown}: no samples (only the header line)"
        )));
    }
    Ok(ProbeTable {
        path: path.to_path_buf(),
        times,
        probes,
    })
}

/// What `summary.json` says about a run, for the legends and the diffusion chart.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub path: PathBuf,
    pub case_name: String,
    /// e.g. `MPS-HS-CHL-ECS-GC`.
    pub scheme: String,
    pub json: serde_json::Value,
}

impl RunSummary {
    /// The Laplacian of a flow run's scheme name (`HL`, `CHL`, ...), if it names one.
    pub fn laplacian(&self) -> Option<String> {
        let names = crate::operators::LaplacianScheme::ALL.map(|s| s.name().to_uppercase());
        // Longest name first: `CHL-NO-EQ25` before `CHL`.
        let mut sorted: Vec<&String> = names.iter().collect();
        sorted.sort_by_key(|n| std::cmp::Reverse(n.len()));
        // The name starts with the method, `MPS-`, then `HS-` (or `HS(div u)-`) if on, then
        // the Laplacian.
        let upper = self.scheme.to_uppercase();
        let scheme = format!("-{}-", upper.strip_prefix("MPS-").unwrap_or(&upper));
        sorted
            .into_iter()
            .find(|n| scheme.contains(&format!("-{n}-")))
            .cloned()
    }

    /// The statistics object of probe `name` in `results.probes`, if any.
    pub fn probe_statistics(&self, name: &str) -> Option<&serde_json::Value> {
        self.json["results"]["probes"]
            .as_array()?
            .iter()
            .find(|p| p["name"] == name)
    }

    /// Whether this is a §4.5 diffusion run (its results hold the steady solves).
    pub fn is_diffusion(&self) -> bool {
        self.json["results"]["divisions"].is_u64() && self.json["results"]["steady"].is_array()
    }
}

/// Reads `dir/summary.json`.
pub fn read_summary(dir: &Path) -> Result<RunSummary, PlotError> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        PlotError::Input(format!(
            "{}: cannot read the run's summary (not a finished run?): {e}",
            path.display()
        ))
    })?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| PlotError::Input(format!("{}: not valid JSON: {e}", path.display())))?;
    RunSummary::from_json(path, json)
}

impl RunSummary {
    /// The summary `json` of a run, as `path` (its `summary.json`, to name in messages)
    /// holds it or will hold it.
    pub fn from_json(path: PathBuf, json: serde_json::Value) -> Result<RunSummary, PlotError> {
        let field = |name: &str| {
            json[name].as_str().map(str::to_string).ok_or_else(|| {
                PlotError::Input(format!(
                    "{}: field `{name}` is missing or not a string",
                    path.display()
                ))
            })
        };
        let (case_name, scheme) = (field("case_name")?, field("scheme")?);
        Ok(RunSummary {
            path,
            case_name,
            scheme,
            json,
        })
    }
}

/// Legend labels for `summaries`, one each, all different: the Laplacian (`HL`, `CHL`) when
/// that tells the runs apart, else the case and the scheme, else that and the directory.
pub fn legend_labels(summaries: &[RunSummary], dirs: &[PathBuf]) -> Vec<String> {
    let distinct = |labels: &[String]| {
        let mut sorted = labels.to_vec();
        sorted.sort();
        sorted.dedup();
        sorted.len() == labels.len()
    };
    let by_laplacian: Vec<String> = summaries
        .iter()
        .map(|s| s.laplacian().unwrap_or_else(|| s.scheme.clone()))
        .collect();
    if distinct(&by_laplacian) {
        return by_laplacian;
    }
    let by_case: Vec<String> = summaries
        .iter()
        .map(|s| format!("{} {}", s.case_name, s.scheme))
        .collect();
    if distinct(&by_case) {
        return by_case;
    }
    by_case
        .into_iter()
        .zip(dirs)
        .map(|(label, dir)| format!("{label} ({})", dir.display()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(case_name: &str, scheme: &str) -> RunSummary {
        RunSummary {
            path: PathBuf::from("summary.json"),
            case_name: case_name.to_string(),
            scheme: scheme.to_string(),
            json: serde_json::Value::Null,
        }
    }

    #[test]
    fn the_laplacian_is_read_from_the_scheme_name() {
        let laplacian = |scheme: &str| summary("c", scheme).laplacian();
        assert_eq!(laplacian("MPS-HS-HL-ECS-GC").as_deref(), Some("HL"));
        assert_eq!(laplacian("MPS-HS-CHL-ECS-GC").as_deref(), Some("CHL"));
        assert_eq!(laplacian("MPS-CHL").as_deref(), Some("CHL"));
        assert_eq!(laplacian("MPS-MPS-GC").as_deref(), Some("MPS"));
        assert_eq!(
            laplacian("MPS-HS-CHL-NO-EQ25-ECS-GC").as_deref(),
            Some("CHL-NO-EQ25")
        );
        assert_eq!(laplacian("5-point finite differences"), None);
    }

    #[test]
    fn legends_fall_back_until_the_runs_are_told_apart() {
        let dirs = [PathBuf::from("a"), PathBuf::from("b")];
        let hl_chl = [summary("tank", "MPS-HS-HL"), summary("tank", "MPS-HS-CHL")];
        assert_eq!(legend_labels(&hl_chl, &dirs), ["HL", "CHL"]);
        let two_cases = [summary("tank", "MPS-CHL"), summary("jet", "MPS-CHL")];
        assert_eq!(
            legend_labels(&two_cases, &dirs),
            ["tank MPS-CHL", "jet MPS-CHL"]
        );
        let same = [summary("tank", "MPS-CHL"), summary("tank", "MPS-CHL")];
        assert_eq!(
            legend_labels(&same, &dirs),
            ["tank MPS-CHL (a)", "tank MPS-CHL (b)"]
        );
    }

    fn table(text: &str) -> Result<ProbeTable, PlotError> {
        let dir = std::env::temp_dir().join(format!("chlmps-plot-data-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("probes-{}.csv", text.len()));
        std::fs::write(&path, text).unwrap();
        let result = read_probe_table(&path);
        let _ = std::fs::remove_file(&path);
        result
    }

    #[test]
    fn probes_csv_columns_go_to_their_probe() {
        let t = table("time,A.pressure,A.analytic,B.pnd-ratio\n0.1,10,11,1.0\n0.2,12,13,0.99\n")
            .unwrap();
        assert_eq!(t.times, [0.1, 0.2]);
        let a = t.probe("A").unwrap();
        assert_eq!(
            (a.quantity.as_str(), &a.values[..]),
            ("pressure", &[10.0, 12.0][..])
        );
        assert_eq!(a.analytic.as_deref(), Some(&[11.0, 13.0][..]));
        let b = t.probe("B").unwrap();
        assert_eq!(
            (b.values.as_slice(), b.analytic.is_none()),
            (&[1.0, 0.99][..], true)
        );
    }

    #[test]
    fn malformed_probes_csv_is_named_with_line_and_column() {
        let error = |text: &str| table(text).unwrap_err().to_string();
        assert!(error("").contains("empty file"));
        assert!(error("t,A.pressure\n1,2\n").contains("line 1: the first column must be `time`"));
        assert!(error("time,A.analytic,A.pressure\n").contains("before the probe's own column"));
        assert!(error("time,A.pressure\n").contains("no samples"));
        assert!(error("time,A.pressure\n1,2\n3\n").contains("line 3: 1 values"));
        assert!(error("time,A.pressure\n1,x\n").contains("line 2, column 2: `x` is not a number"));
    }
}
