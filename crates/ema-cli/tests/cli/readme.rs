//! The README's results are the ones `ema reproduce` gives: its Table 2
//! and its two figures are compared with a fresh run of the README's main
//! command (switching fidelity, seed 0), so a change that moves a result
//! cannot leave the README showing the old one. The same run checks that
//! `ema reproduce` writes every file it promises.
//!
//! After a change that moves a result on purpose, refresh the README's
//! table and figures with
//! `EMA_BLESS=1 cargo test --release -p ema-cli --test cli readme`,
//! and say why in the commit and in `docs/campaign.md`.

use std::path::PathBuf;
use std::sync::OnceLock;

use crate::util::{Run, ema_in, project_file};

/// The README's figures: where they are, and which file of
/// `ema-report/figures/` each one is.
const README_FIGURES: [(&str, &str); 2] = [
    ("docs/figures/fm1_fm2_ptm.svg", "fm1_fm2_ptm.svg"),
    ("docs/figures/fm3_fm4_ptm.svg", "fm3_fm4_ptm.svg"),
];

/// The first line of the README's results table.
const TABLE_HEAD: &str = "| monitor | FM1 1st |";

/// One run of `ema reproduce` with its defaults, shared by this module's
/// tests: its output directory and what it printed.
fn default_campaign() -> &'static (PathBuf, Run) {
    static RUN: OnceLock<(PathBuf, Run)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("readme-campaign");
        // A clean directory: nothing of an earlier run may pass for this one.
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the campaign's directory");
        let run = ema_in(&dir, ["reproduce"]).ok();
        (dir.join("ema-report"), run)
    })
}

fn blessing() -> bool {
    std::env::var_os("EMA_BLESS").is_some_and(|v| v == "1")
}

/// The README's results table: from its head line to the last `|` line.
fn readme_table(readme: &str) -> Option<(usize, usize)> {
    let start = readme.find(TABLE_HEAD)?;
    let mut end = start;
    for line in readme[start..].split_inclusive('\n') {
        if !line.starts_with('|') {
            break;
        }
        end += line.len();
    }
    Some((start, end))
}

#[test]
fn the_readme_table_is_the_one_reproduce_gives() {
    let (out, _) = default_campaign();
    let fresh = std::fs::read_to_string(out.join("table2.md")).expect("table2.md is written");
    let path = project_file("README.md");
    let readme = std::fs::read_to_string(&path).expect("the README");
    let (start, end) = readme_table(&readme).expect("the README has the results table");
    if blessing() {
        let updated = format!("{}{fresh}{}", &readme[..start], &readme[end..]);
        std::fs::write(&path, updated).expect("update the README");
        return;
    }
    assert_eq!(
        &readme[start..end],
        fresh,
        "the README's Table 2 is not what `ema reproduce` gives today: refresh it \
         (see this test's module doc) and update the text around it"
    );
}

#[test]
fn the_readme_figures_are_the_ones_reproduce_draws() {
    let (out, _) = default_campaign();
    for (readme_path, name) in README_FIGURES {
        let fresh = std::fs::read(out.join("figures").join(name)).expect("the figure is drawn");
        let path = project_file(readme_path);
        if blessing() {
            std::fs::create_dir_all(path.parent().expect("a directory")).expect("docs/figures");
            std::fs::write(&path, &fresh).expect("update the figure");
            continue;
        }
        let shown = std::fs::read(&path).unwrap_or_default();
        assert!(
            shown == fresh,
            "{readme_path} is not the {name} that `ema reproduce` draws today: refresh it \
             (see this test's module doc)"
        );
    }
    let readme = std::fs::read_to_string(project_file("README.md")).expect("the README");
    for (readme_path, _) in README_FIGURES {
        assert!(
            readme.contains(&format!("]({readme_path})")),
            "the README shows {readme_path}"
        );
    }
}

#[test]
fn reproduce_writes_every_promised_file() {
    let (out, run) = default_campaign();
    // The terminal: Table 2 in the paper's layout, titled by its reading of
    // eq. 11, and the report's path.
    assert!(
        run.stdout
            .starts_with("Table 2 (speed_limit_reading = capped): detection latency"),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("FM1 1st"), "{}", run.stdout);
    assert!(
        run.stdout
            .lines()
            .any(|l| l.starts_with("report: ") && l.ends_with("report.html")),
        "{}",
        run.stdout
    );

    // Table 2 under the other reading of eq. 11, on the terminal too.
    assert!(
        run.stdout
            .contains("Table 2 (speed_limit_reading = per_volt): detection latency"),
        "{}",
        run.stdout
    );
    let other =
        std::fs::read_to_string(out.join("table2_per_volt.csv")).expect("table2_per_volt.csv");
    assert_eq!(other.lines().count(), 15, "{other}");
    let other_md =
        std::fs::read_to_string(out.join("table2_per_volt.md")).expect("table2_per_volt.md");
    assert!(other_md.starts_with(TABLE_HEAD), "{other_md}");

    let table2 = std::fs::read_to_string(out.join("table2.csv")).expect("table2.csv");
    let mut lines = table2.lines();
    assert_eq!(
        lines.next(),
        Some(
            "case,monitor,detected,latency_s,latency_from_injection_s,paper_latency_s,max_count_ratio"
        )
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 14, "{table2}");
    for case in [
        "normal", "fm1_1st", "fm1_2nd", "fm2_1st", "fm2_2nd", "fm3", "fm4",
    ] {
        for monitor in ["olm", "ilm"] {
            assert!(
                rows.iter()
                    .any(|r| r.starts_with(&format!("{case},{monitor},"))),
                "no row {case},{monitor} in\n{table2}"
            );
        }
    }

    let table1 = std::fs::read_to_string(out.join("table1.csv")).expect("table1.csv");
    assert!(
        table1.starts_with("parameter,unit,olm,ilm,derivation\n"),
        "{table1}"
    );
    assert!(table1.contains("u_th"), "{table1}");

    let mut figures: Vec<String> = std::fs::read_dir(out.join("figures"))
        .expect("figures/")
        .map(|e| {
            e.expect("an entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    figures.sort();
    assert_eq!(figures.len(), 10, "{figures:?}");
    assert!(figures.contains(&"fault_matrix.svg".to_string()));
    assert!(figures.iter().all(|f| f.ends_with(".svg")), "{figures:?}");

    for case in ["normal", "fm1", "fm2", "fm3", "fm4"] {
        let d = out.join("data").join(case);
        let parquet = std::fs::read(d.join("timeseries.parquet")).expect("the case's data");
        assert!(parquet.starts_with(b"PAR1") && parquet.ends_with(b"PAR1"));
        let summary = std::fs::read_to_string(d.join("summary.json")).expect("summary.json");
        assert!(summary.contains("\"seed\""), "{summary}");
    }

    // One self-contained page: figures inline, nothing fetched.
    let html = std::fs::read_to_string(out.join("report.html")).expect("report.html");
    assert_eq!(html.matches("<svg").count(), 10);
    assert!(html.contains("<h2>The detection and isolation matrix</h2>"));

    // The detection and isolation matrix, as `ema faults` writes it: a
    // row per fault and one for normal operation, which no monitor flags.
    let matrix = std::fs::read_to_string(out.join("fault_matrix.csv")).expect("fault_matrix.csv");
    assert!(
        matrix.starts_with(
            "fault,ptm_detected,ptm_latency_s,isolated_as,isolation_latency_s,final_mode,correct,"
        ),
        "{matrix}"
    );
    let none = matrix
        .lines()
        .find(|l| l.starts_with("none,"))
        .expect("a row for normal operation");
    assert!(none.contains(",normal,true"), "{none}");
    assert!(
        run.stdout.contains("0 monitor flags in normal operation"),
        "{}",
        run.stdout
    );
    for external in [
        "src=\"http",
        "href=\"http",
        "<link",
        "<script src",
        "@import",
    ] {
        assert!(!html.contains(external), "report.html has {external}");
    }
    assert!(html.contains("ema reproduce"), "the command is shown");
    assert!(
        html.contains("<h2>Table 2 (speed_limit_reading = per_volt)</h2>"),
        "the second Table 2 is in the report"
    );
    assert!(
        html.contains(env!("CARGO_PKG_VERSION")),
        "the version is shown"
    );

    // Nothing half-written left behind.
    let leftovers: Vec<_> = walk(out)
        .into_iter()
        .filter(|p| p.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Every file below `dir`.
fn walk(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).expect("a directory") {
        let p = e.expect("an entry").path();
        if p.is_dir() {
            files.extend(walk(&p));
        } else {
            files.push(p);
        }
    }
    files
}
