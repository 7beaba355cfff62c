//! Where things are on the object's outline: the report of `graspopt outline` (`docs/scenario.md#where-things-are-graspopt-outline-and-its-pieces`,
//! "Outlines: where things are on them") and the `object` block of `analyze` (the mass, centre
//! of gravity and inertia the analysis used, with the outline's area, perimeter and centroid).
//!
//! **Frames and units.** Σo, metres, radians, kg, kg·m². The arc-length parameter `s` runs
//! counter-clockwise (interior on the left) from the shape's start point, as a fraction of the
//! perimeter; a piece's range is given as fractions (`s`, the start larger than the end for the
//! piece that wraps through `s = 0`) and, in the text, in metres of arc length. The inertia is
//! about the outline's centroid: the uniform shape's polar moment times mass / area (kg·m²); where
//! the scenario gives no mass (neither `mass` nor `density`, or 0) it is the polar moment per
//! unit mass (m², J/A) and the report says so.
//!
//! Nothing here computes geometry: the numbers are [`Outline`]'s, built once by the shape layer.

use crate::mechanics::shape::{Outline, PieceInfo};
use crate::model::Object;
use crate::scenario::{Scenario, Shortest};
use serde::Serialize;
use std::fmt::Write as _;

/// One listed piece of the outline (JSON `pieces[i]`).
#[derive(Clone, Debug, Serialize)]
pub struct PieceReport {
    /// Its number: `at = { piece = index, t }`.
    pub index: usize,
    /// `line`, `arc`, `fillet`, `ellipse`, `cubic` or `quadratic`.
    pub kind: &'static str,
    /// `s` at its start and end (fractions; start > end where it wraps through `s = 0`).
    pub s: [f64; 2],
    /// Its length (m).
    pub length: f64,
    /// Its first point (Σo, m).
    pub start: [f64; 2],
    /// Its last point (Σo, m).
    pub end: [f64; 2],
    /// Arc length from `s = 0` to its start (m; text only).
    #[serde(skip)]
    pub sigma: f64,
}

/// A sharp corner (JSON `corners[i]`).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CornerReport {
    /// Where it is.
    pub s: f64,
    /// The signed turn of the tangent there (rad; > 0 a convex corner, < 0 a reflex one).
    pub turn: f64,
}

/// The report of `graspopt outline`.
#[derive(Clone, Debug, Serialize)]
pub struct OutlineReport {
    /// Scenario name.
    pub name: String,
    /// The grid point whose outline this is (0 unless `--index N`).
    pub index: u64,
    /// The sweep-variable values of that point.
    pub point: serde_json::Map<String, serde_json::Value>,
    /// The perimeter (m).
    pub perimeter: f64,
    /// The area (m²).
    pub area: f64,
    /// The object's mass (kg), null where the scenario gives none (no `mass` or `density`, or 0).
    pub mass: Option<f64>,
    /// The centroid of the uniform shape (Σo, m).
    pub centroid: [f64; 2],
    /// The inertia about the centroid: kg·m² with a mass, else per unit mass (m²).
    pub inertia: f64,
    /// Whether `inertia` is per unit mass (no mass given).
    pub inertia_per_unit_mass: bool,
    /// The pieces in traversal order from the one containing `s = 0`.
    pub pieces: Vec<PieceReport>,
    /// The sharp corners, by `s`.
    pub corners: Vec<CornerReport>,
    /// For a rectangle or polygon: the piece of each edge K (`at = { edge = K, t }`), in edge
    /// order; empty for other shapes.
    pub edges: Vec<usize>,
    /// The boundary point at `s = 0` (Σo, m; text only). Not the first piece's start where that
    /// piece wraps through `s = 0` (a polygon's edge 0, whose middle it is).
    #[serde(skip)]
    pub origin: [f64; 2],
}

fn v2(v: &crate::math::geometry::Vec2) -> [f64; 2] {
    [v.x, v.y]
}

fn piece(index: usize, p: &PieceInfo) -> PieceReport {
    PieceReport {
        index,
        kind: p.kind.as_str(),
        s: p.s,
        length: p.length,
        start: v2(&p.start),
        end: v2(&p.end),
        sigma: p.sigma,
    }
}

/// A number for reading: at most 12 significant digits, exponent form outside [1e-4, 1e16).
fn num(x: f64) -> String {
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    // `-0` reads as a sign error.
    Shortest(if rounded == 0.0 { 0.0 } else { rounded }).to_string()
}

/// A point of the outline for reading, with each coordinate below 1e-12 of the outline's size
/// (`scale`, its perimeter) written as 0: the rounding residue of a symmetric shape's centroid
/// (`-1.39e-19` for a shape symmetric about the x axis) says nothing. JSON keeps the values.
fn pair(p: [f64; 2], scale: f64) -> String {
    let snap = |x: f64| if x.abs() <= 1e-12 * scale { 0.0 } else { x };
    format!("[{}, {}]", num(snap(p[0])), num(snap(p[1])))
}

impl OutlineReport {
    /// The report of `outline`: the outline at grid point `index`, whose sweep values are
    /// `point` (as `analyze` reports them, `report::point_values`), with the object's `mass`
    /// there (0 for none).
    pub fn new(
        scenario: &Scenario,
        index: u64,
        point: serde_json::Map<String, serde_json::Value>,
        outline: &Outline,
        mass: f64,
    ) -> OutlineReport {
        let mp = outline.mass_properties();
        let with_mass = mass > 0.0;
        let per_mass = mp.polar_inertia / mp.area;
        let edges = (0..outline.edge_count())
            .filter_map(|k| outline.edge_piece(k))
            .collect();
        OutlineReport {
            name: scenario.name.clone(),
            index,
            point,
            perimeter: outline.perimeter(),
            area: mp.area,
            mass: with_mass.then_some(mass),
            centroid: v2(&mp.centroid),
            inertia: if with_mass { mass * per_mass } else { per_mass },
            inertia_per_unit_mass: !with_mass,
            pieces: outline
                .pieces()
                .iter()
                .enumerate()
                .map(|(k, p)| piece(k, p))
                .collect(),
            corners: outline
                .corners()
                .iter()
                .zip(outline.corner_turns())
                .map(|(&s, &turn)| CornerReport { s, turn })
                .collect(),
            edges,
            origin: v2(&outline.at(0.0).point()),
        }
    }

    /// The text form.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "graspopt outline: {}", self.name);
        if !self.point.is_empty() {
            let vals: Vec<String> = self
                .point
                .iter()
                .map(|(k, v)| match v.as_f64() {
                    Some(x) => format!("{k} = {}", num(x)),
                    None => format!("{k} = {v}"),
                })
                .collect();
            let _ = writeln!(s, "  grid point {}: {}", self.index, vals.join(", "));
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "perimeter  {} m", num(self.perimeter));
        let _ = writeln!(s, "area       {} m²", num(self.area));
        match self.mass {
            Some(m) => {
                let _ = writeln!(s, "mass       {} kg", num(m));
            }
            None => {
                let _ = writeln!(
                    s,
                    "mass       none (no `mass`, and no `density` or `density = 0`: no mass)"
                );
            }
        }
        let _ = writeln!(s, "centroid   {} m", pair(self.centroid, self.perimeter));
        if self.inertia_per_unit_mass {
            let _ = writeln!(
                s,
                "inertia    {} m² per unit mass, about the centroid (no mass given: multiply by \
                 the mass for kg·m²)",
                num(self.inertia)
            );
        } else {
            let _ = writeln!(
                s,
                "inertia    {} kg·m² about the centroid (the uniform shape)",
                num(self.inertia)
            );
        }
        let _ = writeln!(
            s,
            "\nPieces (s counter-clockwise, interior on the left, from s = 0 at {}; \
             at = {{ piece = K, t }}):",
            pair(self.origin, self.perimeter)
        );
        let _ = writeln!(
            s,
            "  {:>3}  {:<9} {:>16} {:>16} {:>16} {:>16} {:>16}  {:<32} end",
            "K", "kind", "s from", "s to", "from (m)", "to (m)", "length (m)", "start"
        );
        for p in &self.pieces {
            let to_m = p.s[1] * self.perimeter;
            let _ = writeln!(
                s,
                "  {:>3}  {:<9} {:>16} {:>16} {:>16} {:>16} {:>16}  {:<32} {}",
                p.index,
                p.kind,
                num(p.s[0]),
                num(p.s[1]),
                num(p.sigma),
                num(to_m),
                num(p.length),
                pair(p.start, self.perimeter),
                pair(p.end, self.perimeter)
            );
        }
        if !self.edges.is_empty() {
            let list: Vec<String> = self
                .edges
                .iter()
                .enumerate()
                .map(|(k, p)| format!("{k} → piece {p}"))
                .collect();
            let _ = writeln!(
                s,
                "\nEdges (at = {{ edge = K, t }}: the straight part, t counter-clockwise): {}",
                list.join(", ")
            );
        }
        if self.corners.is_empty() {
            let _ = writeln!(s, "\nCorners: none");
        } else {
            let _ = writeln!(
                s,
                "\nCorners (the tangent turns by more than corner_angle; turn > 0 convex):"
            );
            for c in &self.corners {
                let _ = writeln!(
                    s,
                    "  s = {:<15} ({} m)   turn = {} rad",
                    num(c.s),
                    num(c.s * self.perimeter),
                    num(c.turn)
                );
            }
        }
        s
    }
}

/// The mass properties `analyze` used at a point (JSON `object`), wherever a shape is given.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectReport {
    /// The mass (kg; 0: no gravity term).
    pub mass: f64,
    /// The centre of gravity the analysis used (Σo, m).
    pub com: [f64; 2],
    /// The inertia about the centre of gravity (kg·m²) the modal outputs used; null where
    /// there is none (no mass, or no `inertia` and no shape to take it from).
    pub inertia: Option<f64>,
    /// The outline's area (m²).
    pub area: f64,
    /// The outline's perimeter (m).
    pub perimeter: f64,
    /// The outline's centroid (Σo, m).
    pub centroid: [f64; 2],
}

impl ObjectReport {
    /// The object block of the point `vars` whose grasp holds `object`, on `outline`.
    pub fn new(
        scenario: &Scenario,
        object: &Object,
        outline: &Outline,
        vars: &[f64],
    ) -> ObjectReport {
        let mp = outline.mass_properties();
        ObjectReport {
            mass: object.mass,
            com: v2(&object.com),
            inertia: scenario.inertia(object, Some(outline), vars),
            area: mp.area,
            perimeter: outline.perimeter(),
            centroid: v2(&mp.centroid),
        }
    }

    /// The text form (a short block).
    pub fn to_text(&self) -> String {
        let inertia = self.inertia.map_or_else(
            || "none".to_owned(),
            |i| format!("{} kg·m² about it", num(i)),
        );
        format!(
            "\nObject: mass {} kg, centre of gravity {} m, inertia {inertia}\n  outline: area {} m², \
             perimeter {} m, centroid {} m\n",
            num(self.mass),
            pair(self.com, self.perimeter),
            num(self.area),
            num(self.perimeter),
            pair(self.centroid, self.perimeter)
        )
    }
}
