//! `draw`: the picture of a point (or of the best one) as an SVG file.

use super::*;

/// Command-line options of `draw`.
#[derive(Clone, Debug, Default)]
pub struct DrawArgs {
    /// The grid point.
    pub point: PointChoice,
    /// The eigenvector of the displaced outline, 1..=3 (default 1, the weakest).
    pub mode: Option<u64>,
    /// SVG path (default `results/<name>.svg`).
    pub output: Option<PathBuf>,
    /// `--set NAME=VALUE`, in the order given.
    pub set: Vec<String>,
    /// `--robust-worst`: the worst perturbation of `[select] robust` beside the point.
    pub robust_worst: bool,
}

/// `graspopt draw`: writes the SVG picture of one grid point.
pub fn draw(
    path: &Path,
    args: &DrawArgs,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let (scenario, _) = load_warning(path, err)?;
    let point_error = |source| CommandError::Point {
        file: path.to_path_buf(),
        source,
    };
    let mode = graspopt::present::draw::ModeIndex::new(args.mode.unwrap_or(1))
        .map_err(|e| point_error(e.into()))?;
    if args.robust_worst && scenario.robust().is_none() {
        return Err(CommandError::Usage(format!(
            "--robust-worst draws the worst perturbation of [select] robust, which {} does not have",
            path.display()
        )));
    }
    let chosen = choose_point(&scenario, args.point, &args.set, err).map_err(point_error)?;
    let place = &chosen.place;
    let title = format!("{}, {place}", scenario.name);
    let svg = if args.robust_worst {
        let vars = (!chosen.on_grid).then_some(&chosen.vars[..]);
        match graspopt::present::draw::draw_robust_worst(&scenario, chosen.index, vars, place, mode)
        {
            Some((nominal, worst, j)) => {
                let worst_title = format!("{}, worst perturbation {j} of {place}", scenario.name);
                graspopt::present::draw::svg::to_svg_pair(
                    (&nominal, &title),
                    (&worst, &worst_title),
                    &format!("{title} and its worst perturbation"),
                )
            }
            None => {
                return Err(CommandError::Usage(format!(
                    "--robust-worst: {} has no robust measure at {place}",
                    path.display()
                )))
            }
        }
    } else {
        let picture = if chosen.on_grid {
            graspopt::present::draw::draw_point(&scenario, chosen.index, mode)
        } else {
            graspopt::present::draw::draw_values(
                &scenario,
                chosen.index,
                &chosen.vars,
                &chosen.place,
                mode,
            )
        };
        graspopt::present::draw::to_svg(&picture, &title)
    };
    let svg_path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.svg", scenario.name)));
    not_the_scenario(&svg_path, path, "picture")?;
    ensure_parent(&svg_path)?;
    write_output(&svg_path, svg.as_bytes())?;
    writeln!(
        summary_stream(&svg_path, out, err),
        "draw {}: {place}{}, eigenvector {} → {}",
        scenario.name,
        if args.robust_worst {
            " beside its worst perturbation"
        } else {
            ""
        },
        mode.get(),
        svg_path.display()
    )
    .map_err(|e| CommandError::io("<stdout>", e))
}
