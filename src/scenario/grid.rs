//! The sweep grid: the variables of `[sweep]`, their values, and the walk over their
//! Cartesian product.
//!
//! Point `index` of the grid is the mixed-radix number whose digits are the value indices
//! of the variables in declaration order, the last variable fastest. [`Grid::point`]
//! computes a point from its index; [`GridCursor`] walks consecutive indices without
//! divisions. Values are in the units of the fields that use them; a contact-mode variable
//! stores the index into its list of modes.

use crate::mechanics::contact::ContactMode;
use crate::mechanics::ik::Branch;

/// The largest grid this version accepts (points).
pub const MAX_GRID_POINTS: u64 = 1_000_000_000_000;

/// The values of one sweep variable.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SweepValues {
    /// `steps` points from `from` to `to`, both included.
    Range {
        /// First value.
        from: f64,
        /// Last value (exactly).
        to: f64,
        /// Number of points, ≥ 1.
        steps: u64,
    },
    /// An explicit list of numbers.
    Numbers(Vec<f64>),
    /// An explicit list of contact modes (a string variable).
    Modes(Vec<ContactMode>),
    /// An explicit list of inverse-kinematics branches (a string variable for `branch`).
    Branches(Vec<Branch>),
}

impl SweepValues {
    /// Number of values.
    pub fn len(&self) -> u64 {
        match self {
            SweepValues::Range { steps, .. } => *steps,
            SweepValues::Numbers(v) => v.len() as u64,
            SweepValues::Modes(v) => v.len() as u64,
            SweepValues::Branches(v) => v.len() as u64,
        }
    }

    /// Never empty after validation.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` as a number (a mode variable gives the index into its list). An index
    /// past the end of a list gives NaN, which every expression reports as non-finite.
    #[inline]
    pub fn value(&self, i: u64) -> f64 {
        match self {
            SweepValues::Range { from, to, steps } => {
                if i + 1 == *steps {
                    if *steps == 1 {
                        *from
                    } else {
                        *to
                    }
                } else {
                    from + (to - from) * (i as f64) / (steps.saturating_sub(1) as f64)
                }
            }
            SweepValues::Numbers(v) => v.get(i as usize).copied().unwrap_or(f64::NAN),
            SweepValues::Modes(_) | SweepValues::Branches(_) => i as f64,
        }
    }

    /// The branch of value `i`, for a branch variable with at least `i + 1` values.
    pub fn branch(&self, i: u64) -> Option<Branch> {
        match self {
            SweepValues::Branches(b) => b.get(usize::try_from(i).ok()?).copied(),
            _ => None,
        }
    }

    /// The string of value `i` of a string variable (a mode or a branch, as written in
    /// scenario files and outputs); `None` for numbers.
    pub fn label(&self, i: u64) -> Option<&'static str> {
        let i = usize::try_from(i).ok()?;
        match self {
            SweepValues::Modes(m) => m.get(i).map(|m| m.as_str()),
            SweepValues::Branches(b) => b.get(i).map(|b| b.as_str()),
            _ => None,
        }
    }

    /// Whether the values are strings (modes or branches).
    pub fn is_strings(&self) -> bool {
        matches!(self, SweepValues::Modes(_) | SweepValues::Branches(_))
    }

    /// The mode of value `i`, for a mode variable with at least `i + 1` values.
    pub fn mode(&self, i: u64) -> Option<ContactMode> {
        match self {
            SweepValues::Modes(m) => m.get(usize::try_from(i).ok()?).copied(),
            _ => None,
        }
    }
}

/// One sweep variable.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepVar {
    /// Its name (an identifier that is no constant or function name).
    pub name: String,
    /// Its values.
    pub values: SweepValues,
}

/// The grid: the Cartesian product of the variables in declaration order, the last fastest.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Grid {
    /// The variables.
    pub vars: Vec<SweepVar>,
}

impl Grid {
    /// Number of points (1 without variables).
    pub fn len(&self) -> u64 {
        self.vars.iter().map(|v| v.values.len()).product()
    }

    /// A grid always has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The variable values of point `index` (mixed radix, the last variable fastest) into
    /// `out`, which holds one value per variable (extra entries are left alone).
    #[inline]
    pub fn point(&self, mut index: u64, out: &mut [f64]) {
        for (var, slot) in self.vars.iter().zip(out.iter_mut()).rev() {
            let n = var.values.len().max(1);
            *slot = var.values.value(index % n);
            index /= n;
        }
    }

    /// The index of the variable called `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }
}

/// Walks a grid in index order without divisions: the per-variable digits of the current
/// point are kept, and stepping to the next index updates only the variables that change.
#[derive(Clone, Debug, Default)]
pub struct GridCursor {
    index: Option<u64>,
    digits: Vec<u64>,
}

impl GridCursor {
    /// Sets `vars` (one value per variable) to the values of point `index`, stepping from
    /// the previous point when `index` follows it (the same values as [`Grid::point`]).
    #[inline]
    pub fn seek(&mut self, grid: &Grid, index: u64, vars: &mut [f64]) {
        let n = grid.vars.len().min(vars.len());
        if self.index.is_some_and(|i| i + 1 == index) && self.digits.len() == n {
            for k in (0..n).rev() {
                let values = &grid.vars[k].values;
                self.digits[k] += 1;
                if self.digits[k] < values.len() {
                    vars[k] = values.value(self.digits[k]);
                    break;
                }
                self.digits[k] = 0;
                vars[k] = values.value(0);
            }
        } else {
            self.digits.resize(n, 0);
            let mut rest = index;
            for k in (0..n).rev() {
                let values = &grid.vars[k].values;
                let len = values.len().max(1);
                self.digits[k] = rest % len;
                vars[k] = values.value(rest % len);
                rest /= len;
            }
        }
        self.index = Some(index);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid {
            vars: vec![
                SweepVar {
                    name: "a".into(),
                    values: SweepValues::Range {
                        from: 0.1,
                        to: 0.3,
                        steps: 3,
                    },
                },
                SweepVar {
                    name: "m".into(),
                    values: SweepValues::Modes(vec![ContactMode::Sliding, ContactMode::Rolling]),
                },
                SweepVar {
                    name: "b".into(),
                    values: SweepValues::Numbers(vec![1.0, 2.0, 5.0, 7.0]),
                },
            ],
        }
    }

    #[test]
    fn ranges_end_exactly_and_one_step_is_from() {
        let r = SweepValues::Range {
            from: 0.1,
            to: 0.7,
            steps: 7,
        };
        assert_eq!(r.value(0), 0.1);
        assert_eq!(r.value(6), 0.7);
        assert_eq!(r.len(), 7);
        let one = SweepValues::Range {
            from: -1.0,
            to: 1.0,
            steps: 1,
        };
        assert_eq!(one.value(0), -1.0);
    }

    #[test]
    fn out_of_range_values_do_not_panic() {
        assert!(SweepValues::Numbers(vec![1.0]).value(5).is_nan());
        let modes = SweepValues::Modes(vec![ContactMode::Rolling]);
        assert_eq!(modes.mode(0), Some(ContactMode::Rolling));
        assert_eq!(modes.mode(1), None);
        assert_eq!(SweepValues::Numbers(vec![1.0]).mode(0), None);
    }

    #[test]
    fn points_are_mixed_radix_with_the_last_variable_fastest() {
        let g = grid();
        assert_eq!(g.len(), 24);
        assert_eq!(Grid::default().len(), 1);
        let mut v = [0.0; 3];
        g.point(0, &mut v);
        assert_eq!(v, [0.1, 0.0, 1.0]);
        g.point(1, &mut v);
        assert_eq!(v, [0.1, 0.0, 2.0]);
        g.point(4, &mut v);
        assert_eq!(v, [0.1, 1.0, 1.0]);
        g.point(23, &mut v);
        assert_eq!(v, [0.3, 1.0, 7.0]);
        assert_eq!(g.position("m"), Some(1));
        assert_eq!(g.position("z"), None);
    }

    #[test]
    fn the_cursor_agrees_with_the_index_formula_in_any_order() {
        let g = grid();
        let mut cursor = GridCursor::default();
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        for i in (0..g.len()).chain([7, 8, 3, 23, 22, 0, 1]) {
            cursor.seek(&g, i, &mut a);
            g.point(i, &mut b);
            assert_eq!(a, b, "index {i}");
        }
    }

    #[test]
    fn short_output_buffers_do_not_panic() {
        let g = grid();
        let mut short = [0.0; 1];
        g.point(5, &mut short);
        GridCursor::default().seek(&g, 5, &mut short);
    }
}
