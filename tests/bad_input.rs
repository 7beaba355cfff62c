//! Bad input: every kind gets exit code 2 and one message that names the file, the field as a
//! path and the value, and never a panic.

mod common;

use assert_cmd::Command;
use common::{check, rejects};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const BASE: &str = include_str!("../scenarios/paper_ex1_sliding.toml");

/// The base scenario with `from` replaced by `to` in the table of its first finger, where it
/// must occur exactly once.
fn edit(from: &str, to: &str) -> String {
    let fingers: Vec<usize> = BASE.match_indices("[[finger]]").map(|(at, _)| at).collect();
    assert_eq!(fingers.len(), 2, "the base scenario has two fingers");
    let (first, rest) = BASE.split_at(fingers[1]);
    common::edit(first, from, to) + rest
}

#[test]
fn the_base_scenario_is_valid() {
    assert_eq!(check("ok.toml", BASE), (0, String::new()));
}

#[test]
fn toml_syntax_error_with_line() {
    rejects(
        "syntax.toml",
        &edit("normal = 0\n", "normal = = 0\n"),
        &["line 14", "TOML syntax error"],
    );
}

/// A table that the format has once, written as an array of tables (`[[finger.contact]]`),
/// is named as such; it read "finger[0].contact[0]: expected an array, found a table".
#[test]
fn an_array_of_tables_for_one_table_says_so() {
    rejects(
        "contacts.toml",
        &edit("[finger.contact]\n", "[[finger.contact]]\n"),
        &[
            "finger[0].contact: expected one table `[finger.contact]`, found an array of tables \
             `[[finger.contact]]`: write `[finger.contact]` (line 12)",
        ],
    );
    let text = BASE.replacen("[[finger]]", "[[object]]\nmass = 1\n\n[[finger]]", 1);
    rejects(
        "objects.toml",
        &text,
        &["object: expected one table `[object]`, found an array of tables `[[object]]`"],
    );
}

/// A finger name with a line break would split the CSV header over two lines.
#[test]
fn a_finger_name_with_a_control_character_is_refused() {
    rejects(
        "newline.toml",
        &edit("name = \"f1\"", "name = \"f\\n1\""),
        &[
            "finger[0].name: must not contain a control character",
            "(got \"f\\n1\")",
        ],
    );
}

#[test]
fn unknown_key_suggests_the_nearest() {
    rejects(
        "typo.toml",
        &edit("curvature = 100", "curvatur = 100"),
        &[
            "finger[0].contact",
            "unknown key `curvatur`",
            "did you mean `curvature`",
        ],
    );
    rejects(
        "typo2.toml",
        &format!("{BASE}\n[object]\nmas = 1\n"),
        &["object", "unknown key `mas`", "did you mean `mass`"],
    );
}

#[test]
fn missing_values() {
    rejects(
        "missing.toml",
        &edit("tip_radius = 0.005\n", ""),
        &["finger[0]", "missing key `tip_radius`"],
    );
    rejects(
        "noforce.toml",
        &edit("force = [3, 0]", ""),
        &["finger[0]", "missing `force`"],
    );
    rejects(
        "nocurv.toml",
        &edit("curvature = 100\n", ""),
        &["finger[0].contact", "`curvature`", "`radius`"],
    );
}

#[test]
fn finger_joint_counts_must_agree() {
    // Fingers may have any n ≥ 2 joints (`docs/scenario.md` "Fingers of more than two joints"):
    // the lists must agree in length, and one joint is an error.
    rejects(
        "joints3.toml",
        &edit("links = [0.03, 0.03]", "links = [0.03, 0.03, 0.02]"),
        &["finger[0].angles", "has 2 entries but `links` has 3"],
    );
    rejects(
        "joints1.toml",
        &edit("angles = [\"pi/4\", \"pi/2\"]", "angles = [\"pi/4\"]"),
        &["finger[0].angles", "has 1 entries but `links` has 2"],
    );
    let general = edit(
        "links = [0.03, 0.03]\nangles = [\"pi/4\", \"pi/2\"]",
        "joints = [{ q = 0.1 }]\ntip = [0.03, 0]",
    );
    rejects(
        "joints_general.toml",
        &general,
        &["finger[0].joints", "at least two joints", "found 1"],
    );
}

#[test]
fn non_finite_numbers() {
    rejects(
        "nan.toml",
        &edit("curvature = 100", "curvature = nan"),
        &["finger[0].contact.curvature", "finite", "NaN"],
    );
    rejects(
        "inf.toml",
        &edit("tip_radius = 0.005", "tip_radius = inf"),
        &["finger[0].tip_radius", "finite", "inf"],
    );
    rejects(
        "div0.toml",
        &edit("curvature = 100", "curvature = \"1/0\""),
        &["finger[0].contact.curvature", "\"1/0\"", "division by zero"],
    );
    rejects(
        "domain.toml",
        &edit("normal = 0\n", "normal = \"sqrt(-1)\"\n"),
        &["finger[0].contact.normal", "\"sqrt(-1)\"", "domain"],
    );
}

#[test]
fn curvatures_that_do_not_touch() {
    rejects(
        "kappa.toml",
        &edit("curvature = 100", "curvature = -300"),
        &["finger[0].contact.curvature", "κo + κf", "-300", "200"],
    );
    rejects(
        "kappa_r.toml",
        &edit("curvature = 100", "radius = -0.004"),
        &["finger[0].contact.radius", "κo + κf"],
    );
}

#[test]
fn stiffness_not_symmetric_positive_definite() {
    rejects(
        "spd.toml",
        &edit("stiffness = [1, 1]", "stiffness = [[1, 2], [2, 1]]"),
        &[
            "finger[0].stiffness",
            "symmetric positive definite",
            "[[1, 2], [2, 1]]",
        ],
    );
    rejects(
        "asym.toml",
        &edit("stiffness = [1, 1]", "stiffness = [[1, 0.1], [0.2, 1]]"),
        &["finger[0].stiffness", "symmetric"],
    );
    rejects(
        "neg.toml",
        &edit("stiffness = [1, 1]", "stiffness = [-1, 1]"),
        &["finger[0].stiffness", "positive definite"],
    );
}

#[test]
fn duplicate_finger_names() {
    rejects(
        "dup.toml",
        &common::edit(BASE, "name = \"f2\"", "name = \"f1\""),
        &["finger[1].name", "duplicate finger name `f1`"],
    );
}

#[test]
fn fixed_base_that_misses_its_contact_says_by_how_far() {
    rejects(
        "base.toml",
        &edit(
            "links = [0.03, 0.03]",
            "base = [0.025, -0.04, 0]\nlinks = [0.03, 0.03]",
        ),
        &["finger[0].base", "misses its contact by 2.426e-3 m"],
    );
    // The derived base of Example 1 finger 1 is (0.025, -0.03·√2): as a fixed base it is accepted.
    let ok = edit(
        "links = [0.03, 0.03]",
        "base = [0.025, \"-0.03*sqrt(2)\", 0]\nlinks = [0.03, 0.03]",
    );
    assert_eq!(check("base_ok.toml", &ok).0, 0);
}

#[test]
fn unknown_names_in_expressions() {
    rejects(
        "name.toml",
        &edit("\"pi/2\"]", "\"pi/2 + thta\"]"),
        &[
            "finger[0].angles[1]",
            "unknown name `thta`",
            "\"pi/2 + thta\"",
        ],
    );
    let with_sweep = format!(
        "{}\n[sweep]\ntheta = {{ from = 0.1, to = 0.2, steps = 3 }}\n",
        edit("\"pi/2\"]", "\"pi/2 + thta\"]")
    );
    rejects(
        "name2.toml",
        &with_sweep,
        &["unknown name `thta`", "did you mean `theta`"],
    );
}

#[test]
fn bad_sweeps() {
    let sweep = |s: &str| {
        format!(
            "{}\n[sweep]\n{s}\n",
            edit("force = [3, 0]", "force = [\"fx\", 0]")
        )
    };
    rejects(
        "steps0.toml",
        &sweep("fx = { from = 0, to = 1, steps = 0 }"),
        &["sweep.fx.steps", "≥ 1", "0"],
    );
    rejects(
        "empty.toml",
        &sweep("fx = { values = [] }"),
        &["sweep.fx.values", "empty"],
    );
    rejects("huge.toml", &sweep("fx = { from = 0, to = 1, steps = 1000000 }\na = { from = 0, to = 1, steps = 1000000 }\nb = { from = 0, to = 1, steps = 1000000 }"), &["sweep", "more than"]);
    rejects(
        "mixed.toml",
        &sweep("fx = { values = [1, \"rolling\"] }"),
        &["sweep.fx.values[0]", "not mixed"],
    );
    rejects(
        "reserved.toml",
        &sweep("pi = { values = [1, 2] }"),
        &["sweep.pi", "identifier"],
    );
    rejects(
        "both.toml",
        &sweep("fx = { from = 0, to = 1, steps = 2, values = [1] }"),
        &["sweep.fx", "either"],
    );
    rejects(
        "badmode.toml",
        &edit("mode = \"sliding\"", "mode = \"slidng\""),
        &[
            "finger[0].contact.mode",
            "\"slidng\"",
            "did you mean `sliding`",
        ],
    );
    let modevar = format!(
        "{}\n[sweep]\nm = {{ values = [\"sliding\", \"rolling\"] }}\n",
        edit("force = [3, 0]", "force = [\"m\", 0]")
    );
    rejects(
        "modevar.toml",
        &modevar,
        &["finger[0].force[0]", "contact-mode variable"],
    );
}

#[test]
fn bad_select_and_forces() {
    rejects(
        "scale.toml",
        &format!("{BASE}\n[select]\nscale = [1, 0, 1]\n"),
        &["select.scale[1]", "> 0"],
    );
    rejects(
        "assign.toml",
        &format!("{BASE}\n[forces]\nassign = \"min_nrom\"\ngrip = 1\n"),
        &["forces.assign", "did you mean `min_norm`"],
    );
    rejects(
        "grip.toml",
        &format!("{BASE}\n[forces]\nassign = \"min_norm\"\n"),
        &["forces", "missing `grip`"],
    );
    rejects(
        "grip0.toml",
        &format!("{BASE}\n[forces]\nassign = \"min_norm\"\ngrip = 0\n"),
        &["forces.grip", "> 0"],
    );
    rejects(
        "limit.toml",
        &format!("{BASE}\n[forces]\nassign = \"min_max\"\ngrip = 2\nlimit = 1\n"),
        &["forces.limit", "≥ grip"],
    );
    rejects(
        "margin.toml",
        &format!("{BASE}\n[forces]\nassign = \"max_margin\"\ngrip = 1\nlimit = 5\n"),
        &["forces.assign", "rolling contact"],
    );
}

#[test]
fn missing_file_is_an_io_error() {
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["check", "no/such/file.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("no/such/file.toml") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn bad_usage_exits_2() {
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["analyze"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args([
            "analyze",
            "scenarios/paper_ex1_sliding.toml",
            "--format",
            "xml",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args([
            "sweep",
            "scenarios/paper_ex1_sliding.toml",
            "--shard",
            "3/3",
            "--no-csv",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard 3/3"));
}

/// The bytes that [`garbage_never_panics`] writes into the base scenario.
const GARBAGE: &[u8] = b"=[]{}\"0.-xe,\n#";

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: RngSeed::Fixed(0x9E37_79B9_7F4A_7C15), ..ProptestConfig::default() })]

    /// The base scenario with four bytes overwritten by TOML punctuation is accepted or
    /// rejected (exit 0 or 2, no panic: see `check`), never anything else.
    #[test]
    fn garbage_never_panics(
        edits in prop::collection::vec((0..BASE.len(), 0..GARBAGE.len()), 4),
    ) {
        let mut text: Vec<u8> = BASE.as_bytes().to_vec();
        for (pos, byte) in edits {
            text[pos] = GARBAGE[byte];
        }
        let (code, stderr) = check("garbage.toml", &String::from_utf8_lossy(&text));
        prop_assert!(code == 0 || code == 2, "exit {}: {}", code, stderr);
    }
}

/// A file that is not UTF-8 (a description saved as Latin-1) is a bad scenario, exit 2,
/// naming the line and byte; not an I/O failure (exit 1).
#[test]
fn a_file_that_is_not_utf8_is_exit_2_naming_line_and_byte() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.toml");
    let mut bytes = edit("name = \"f1\"", "name = \"f1\"").into_bytes();
    bytes.extend_from_slice(b"# caf\xe9\n");
    std::fs::write(&path, &bytes).unwrap();
    let out = Command::cargo_bin("graspopt")
        .unwrap()
        .args(["check", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = bytes.iter().filter(|&&b| b == b'\n').count();
    assert!(
        err.contains(&format!(
            "line {line}: not UTF-8 text (byte {}",
            bytes.len() - 2
        )),
        "{err}"
    );
    assert!(err.contains("latin1.toml"), "{err}");
}

/// An endless or huge input (a device given by mistake) is refused once it passes 256 MiB,
/// exit 2 naming the file; it was read until memory ran out.
#[test]
fn an_endless_file_is_refused_at_256_mib() {
    for file in ["/dev/zero", "/dev/urandom"] {
        let out = Command::cargo_bin("graspopt")
            .unwrap()
            .args(["check", file])
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{file}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!(
                "{file}: the file is larger than 256 MiB, the most a scenario file may hold"
            )),
            "{err}"
        );
    }
}
