//! `outline`: the pieces, ranges of `s`, corners and mass properties of the object's outline.

use super::*;

/// `graspopt outline`: the outline of grid point `index` (its own where a shape value is
/// swept) with its mass properties, pieces and corners. A scenario without `[object.shape]`,
/// an index outside the grid, or a point where the swept shape is no valid outline is exit 2.
pub fn outline(
    path: &Path,
    format: Format,
    index: u64,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), CommandError> {
    let (scenario, _) = load_warning(path, err)?;
    let index = resolve_point(&scenario, PointChoice::Index(index), err).map_err(|source| {
        CommandError::Point {
            file: path.to_path_buf(),
            source,
        }
    })?;
    let Some(shape) = scenario.object.shape.as_ref() else {
        return Err(CommandError::Usage(format!(
            "{}: outline: the scenario has no [object.shape]",
            path.display()
        )));
    };
    let mut vars = vec![0.0; scenario.grid.vars.len()];
    scenario.grid.point(index, &mut vars);
    let at_point = |problem: String| {
        CommandError::Usage(format!(
            "{}: outline --index {index}: {problem}",
            path.display()
        ))
    };
    // The point's outline: the scenario's, or built from the point's shape values.
    let mut values = Vec::new();
    let outline = match shape.values_at(&vars, &mut values) {
        None => shape.outline.clone(),
        Some(Err(e)) => return Err(at_point(format!("object.shape: {e}"))),
        Some(Ok(())) => std::sync::Arc::new(
            graspopt::mechanics::shape::Outline::with_options(
                &shape.spec.with_values(&values),
                &shape.options,
            )
            .map_err(|e| {
                at_point(format!(
                    "{}: the shape is not a valid outline at this point: {e}",
                    e.key()
                        .map_or("object.shape".to_owned(), |k| format!("object.shape.{k}"))
                ))
            })?,
        ),
    };
    let mass = scenario
        .mass_at(&vars, Some(&outline))
        .map_err(|e| at_point(e.to_string()))?;
    let report = graspopt::present::outline_report::OutlineReport::new(
        &scenario,
        index,
        graspopt::present::report::point_values(&scenario, &vars),
        &outline,
        mass,
    );
    let text = match format {
        Format::Json => {
            serde_json::to_string_pretty(&report).expect("the report serialises") + "\n"
        }
        Format::Text => report.to_text(),
    };
    out.write_all(text.as_bytes())
        .map_err(|e| CommandError::io("<stdout>", e))
}
