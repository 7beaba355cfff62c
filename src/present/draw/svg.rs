//! The SVG writer: the model→picture transform ([`View`]) and the bytes of a self-contained
//! SVG (no scripts, no external fonts or images) for a [`Picture`].
//!
//! Picture coordinates are SVG user units (one pixel at 100 %), x to the right and y
//! **down**; model coordinates are Σb in metres, y up. [`View::fit`] chooses the scale and the
//! offset so that the whole picture fits a drawing area of at most [`DRAW_W`]×[`DRAW_H`] px
//! with a margin; the caption, the contact table (one text per cell, in columns as wide as
//! their widest cell, [`table_columns`]) and the scale bar (in mm) sit below it. Labels and the
//! centre-of-rotation marker do not widen the view ([`drawing_box`]). Stroke widths are in
//! pixels: since the view scales every grasp to the same drawing size, they are in effect
//! proportional to the grasp's size as well.
//!
//! The SVG is written by hand with `std::fmt::Write`: the document is a few dozen elements of
//! four kinds (path, circle, text, rect), and plain writing keeps every number's formatting
//! (two decimals) under control, which the byte-for-byte check of the shipped pictures needs.

use super::labels::{arrow_head, FONT};
use super::picture::{bounds, Item, Picture, Role, Shape, Table};
use crate::math::geometry::Vec2;
use std::fmt::Write as _;

/// Largest width of the drawing area (px).
pub const DRAW_W: f64 = 720.0;
/// Largest height of the drawing area (px).
pub const DRAW_H: f64 = 560.0;
/// Margin around the drawing area (px).
pub const MARGIN: f64 = 40.0;
/// Width of the whole SVG (px).
pub const WIDTH: f64 = DRAW_W + 2.0 * MARGIN;
/// Height of one caption line (px).
pub const LINE: f64 = 18.0;
/// The fill of a closed object outline.
pub const OBJECT_FILL: &str = "#dedede";
/// Font size of the caption and its table (px; the first caption line is 2 px larger).
pub const CAPTION_FONT: f64 = 12.0;

/// The map from model coordinates (Σb, m, y up) to picture coordinates (px, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Pixels per metre.
    pub scale: f64,
    /// Picture position of the model origin.
    pub offset: Vec2,
    /// Height of the drawing area including its margins (px); the caption starts here.
    pub drawing_height: f64,
}

impl View {
    /// The view that fits every primitive of `picture` into the drawing area, centred.
    pub fn fit(picture: &Picture) -> View {
        View::fit_items(&picture.items, picture.size)
    }

    /// The view that fits `items` of a picture of grasp size `size` (see [`drawing_box`]).
    pub fn fit_items(items: &[Item], size: f64) -> View {
        let (lo, hi) = drawing_box(items, size);
        let (w, h) = (hi.x - lo.x, hi.y - lo.y);
        let scale = (DRAW_W / w).min(DRAW_H / h);
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            DRAW_W / size
        };
        let dh = h * scale;
        let centre = (lo + hi) / 2.0;
        let offset = Vec2::new(
            WIDTH / 2.0 - centre.x * scale,
            MARGIN + dh / 2.0 + centre.y * scale,
        );
        View {
            scale,
            offset,
            drawing_height: dh + 2.0 * MARGIN,
        }
    }

    /// The model point (Σb, m) at picture point `p` (px).
    pub fn to_model(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            (p.x - self.offset.x) / self.scale,
            (self.offset.y - p.y) / self.scale,
        )
    }

    /// Picture coordinates (px) of a model point.
    pub fn to_px(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            self.offset.x + p.x * self.scale,
            self.offset.y - p.y * self.scale,
        )
    }

    /// A model length in pixels.
    pub fn len_px(&self, l: f64) -> f64 {
        l * self.scale
    }
}

/// The box (Σb, m) that the view fits into the drawing area: the smallest box around the
/// finite extent of `items` (text labels and the centre-of-rotation marker do not count, see
/// [`Item`]), grown by 2 % of the grasp size `size` on every side.
pub fn drawing_box(items: &[Item], size: f64) -> (Vec2, Vec2) {
    let mut pts = Vec::new();
    for it in items {
        it.extent(&mut pts);
    }
    pts.retain(|p| p.x.is_finite() && p.y.is_finite());
    let (lo, hi) = if pts.is_empty() {
        (Vec2::zeros(), Vec2::zeros())
    } else {
        bounds(&pts)
    };
    let pad = Vec2::new(0.02 * size, 0.02 * size);
    (lo - pad, hi + pad)
}

/// The colour (`#rrggbb`) of a role.
pub fn colour(role: Role) -> &'static str {
    match role {
        Role::Object => "#202020",
        Role::Displaced => "#d62728",
        Role::ObjectFrame => "#505050",
        Role::Com => "#000000",
        Role::Link => "#8c8c8c",
        Role::Base => "#5a5a5a",
        Role::Joint => "#1f5fbf",
        Role::Slider => "#1f5fbf",
        Role::Tip => "#2ca02c",
        Role::Cone => "#ff7f0e",
        Role::Force => "#e06000",
        Role::Contact => "#7b2fbf",
        Role::Motion => "#d62728",
        Role::Label => "#303030",
        Role::Failed => "#d4007a",
        Role::Target => "#d4007a",
        Role::Centre => "#d62728",
        Role::Tolerance => "#17becf",
    }
}

/// The colour of a role as RGB bytes.
pub fn rgb(role: Role) -> [u8; 3] {
    let c = colour(role);
    let byte = |i: usize| u8::from_str_radix(&c[i..i + 2], 16).unwrap_or(0);
    [byte(1), byte(3), byte(5)]
}

/// Stroke width (px) of a role.
pub fn stroke_width(role: Role) -> f64 {
    match role {
        Role::Object => 2.5,
        Role::Displaced => 2.0,
        Role::Link | Role::Failed => 6.0,
        Role::Target => 1.8,
        Role::Tip => 3.0,
        Role::Force => 2.5,
        Role::Motion => 1.6,
        Role::Cone => 1.0,
        Role::Tolerance => 12.0,
        _ => 1.5,
    }
}

/// The presentation attributes of a role's shapes.
fn style(role: Role, closed: bool) -> String {
    let c = colour(role);
    let w = stroke_width(role);
    match role {
        Role::Displaced => {
            format!(r#"fill="none" stroke="{c}" stroke-width="{w}" stroke-dasharray="7 5""#)
        }
        Role::Target => {
            format!(r#"fill="none" stroke="{c}" stroke-width="{w}" stroke-dasharray="4 3""#)
        }
        // A filled outline is light, so that what is drawn on it (the frame, the centre of
        // gravity, the displaced outline) reads.
        Role::Object if closed => {
            format!(r#"fill="{OBJECT_FILL}" stroke="{c}" stroke-width="{w}""#)
        }
        Role::Link | Role::Failed if !closed => format!(
            r#"fill="none" stroke="{c}" stroke-width="{w}" stroke-linecap="round" stroke-linejoin="round""#
        ),
        Role::Base | Role::Slider | Role::Joint | Role::Contact | Role::Failed => {
            format!(r#"fill="{c}" stroke="white" stroke-width="1""#)
        }
        Role::Cone => format!(r#"fill="{c}" fill-opacity="0.18" stroke="{c}" stroke-width="{w}""#),
        Role::Tolerance => format!(
            r#"fill="none" stroke="{c}" stroke-opacity="0.55" stroke-width="{w}" stroke-linecap="butt" stroke-linejoin="round""#
        ),
        Role::Tip => format!(r#"fill="white" fill-opacity="0.6" stroke="{c}" stroke-width="{w}""#),
        _ if closed => format!(r#"fill="{c}" stroke="{c}" stroke-width="{w}""#),
        _ => format!(
            r#"fill="none" stroke="{c}" stroke-width="{w}" stroke-linecap="round" stroke-linejoin="round""#
        ),
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn path_data(view: &View, points: &[Vec2], closed: bool) -> String {
    let mut d = String::new();
    for (i, p) in points.iter().enumerate() {
        let q = view.to_px(*p);
        let _ = write!(
            d,
            "{}{:.2} {:.2}",
            if i == 0 { "M" } else { " L" },
            q.x,
            q.y
        );
    }
    if closed {
        d.push_str(" Z");
    }
    d
}

/// Whether every picture coordinate of `item` under `view` is finite (the picture layer leaves
/// out items with non-finite model coordinates; this keeps the document free of them even if
/// the map itself overflowed), and an empty path (`d=" Z"` is no path) out as well.
fn drawable(view: &View, item: &Item) -> bool {
    let ok = |p: Vec2| {
        let q = view.to_px(p);
        q.x.is_finite() && q.y.is_finite()
    };
    match &item.shape {
        Shape::Polyline { points, .. } => !points.is_empty() && points.iter().all(|p| ok(*p)),
        Shape::Arrow { points, head } => {
            !points.is_empty() && points.iter().all(|p| ok(*p)) && view.len_px(*head).is_finite()
        }
        Shape::Circle { centre, radius } => ok(*centre) && view.len_px(*radius).is_finite(),
        Shape::Text { at, .. } => ok(*at),
    }
}

/// Writes one item.
fn item(out: &mut String, view: &View, item: &Item) {
    if !drawable(view, item) {
        return;
    }
    match &item.shape {
        Shape::Polyline { points, closed } => {
            let _ = writeln!(
                out,
                r#"<path d="{}" {}/>"#,
                path_data(view, points, *closed),
                style(item.role, *closed)
            );
        }
        Shape::Circle { centre, radius } => {
            let c = view.to_px(*centre);
            let r = view.len_px(*radius);
            if item.role == Role::Com {
                // The centre-of-gravity symbol: a ring with two filled quarters.
                let k = colour(Role::Com);
                let _ = writeln!(
                    out,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="{r:.2}" fill="white" stroke="{k}" stroke-width="1.5"/>"#,
                    c.x, c.y
                );
                let _ = writeln!(
                    out,
                    r#"<path d="M{x:.2} {y:.2} L{xr:.2} {y:.2} A{r:.2} {r:.2} 0 0 0 {x:.2} {yt:.2} Z M{x:.2} {y:.2} L{xl:.2} {y:.2} A{r:.2} {r:.2} 0 0 0 {x:.2} {yb:.2} Z" fill="{k}"/>"#,
                    x = c.x,
                    y = c.y,
                    xr = c.x + r,
                    xl = c.x - r,
                    yt = c.y - r,
                    yb = c.y + r,
                );
            } else if item.role == Role::Centre {
                // The centre of rotation: a ring with a cross that reaches past it.
                let k = colour(Role::Centre);
                let e = 1.6 * r;
                let _ = writeln!(
                    out,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="{r:.2}" fill="white" fill-opacity="0.7" stroke="{k}" stroke-width="1.5"/>"#,
                    c.x, c.y
                );
                let _ = writeln!(
                    out,
                    r#"<path d="M{:.2} {y:.2} L{:.2} {y:.2} M{x:.2} {:.2} L{x:.2} {:.2}" fill="none" stroke="{k}" stroke-width="1.5"/>"#,
                    c.x - e,
                    c.x + e,
                    c.y - e,
                    c.y + e,
                    x = c.x,
                    y = c.y,
                );
            } else {
                let _ = writeln!(
                    out,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="{r:.2}" {}/>"#,
                    c.x,
                    c.y,
                    style(item.role, true)
                );
            }
        }
        Shape::Arrow { points, head } => {
            let Some([tip, a, b]) = arrow_head(view, points, *head) else {
                return;
            };
            let n = points.len();
            let px: Vec<Vec2> = points.iter().map(|p| view.to_px(*p)).collect();
            let u = (tip - px[n - 2]).normalize();
            let h = view.len_px(*head).max(4.0);
            let c = colour(item.role);
            // The shaft stops inside the head, so the head's point stays sharp.
            let mut d = String::new();
            for (i, q) in px.iter().enumerate() {
                let q = if i == n - 1 { tip - u * (0.6 * h) } else { *q };
                let _ = write!(
                    d,
                    "{}{:.2} {:.2}",
                    if i == 0 { "M" } else { " L" },
                    q.x,
                    q.y
                );
            }
            let _ = writeln!(out, r#"<path d="{d}" {}/>"#, style(item.role, false));
            let _ = writeln!(
                out,
                r#"<path d="M{:.2} {:.2} L{:.2} {:.2} L{:.2} {:.2} Z" fill="{c}"/>"#,
                tip.x, tip.y, a.x, a.y, b.x, b.y
            );
        }
        Shape::Text { at, text } => {
            let p = view.to_px(*at);
            let _ = writeln!(
                out,
                r#"<text x="{:.2}" y="{:.2}" font-size="{FONT}" fill="{}" text-anchor="middle" dominant-baseline="central">{}</text>"#,
                p.x,
                p.y,
                colour(item.role),
                escape(text)
            );
        }
    }
}

/// The left edge (px) of each column of a caption table: the columns follow each other with
/// 14 px between them, each as wide as its widest cell (the width estimated as for labels,
/// [`super::labels::CHAR_WIDTH`] em per character).
pub fn table_columns(table: &Table) -> Vec<(f64, usize)> {
    let columns = table.header.len();
    let mut x = MARGIN;
    (0..columns)
        .map(|c| {
            let at = x;
            let widest = std::iter::once(&table.header)
                .chain(table.rows.iter().map(|r| &r.cells))
                .filter_map(|cells| cells.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0);
            x += widest as f64 * super::labels::CHAR_WIDTH * CAPTION_FONT + 14.0;
            (at, c)
        })
        .collect()
}

/// A round length (1, 2 or 5 × 10^k mm) near a fifth of the drawing width.
pub fn scale_bar_mm(view: &View) -> f64 {
    let target_mm = 0.2 * DRAW_W / view.scale * 1e3;
    let e = target_mm.log10().floor();
    let base = 10f64.powf(e);
    let m = target_mm / base;
    let step = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    step * base
}

fn mm_label(mm: f64) -> String {
    if !(1e-6..=1e9).contains(&mm) {
        format!("{mm:e} mm")
    } else if mm >= 1.0 {
        format!("{mm:.0} mm")
    } else {
        let decimals = (-mm.log10().floor()) as usize;
        format!("{mm:.decimals$} mm")
    }
}

/// The height (px) of [`to_svg`]'s document of `picture` drawn through `view`: the drawing,
/// then the caption and the contact table.
fn svg_height(picture: &Picture, view: &View) -> f64 {
    let rows = picture.caption.len() + picture.table.lines();
    view.drawing_height + LINE * (rows as f64 + 1.0) + 16.0
}

/// Two pictures side by side in one SVG document (`draw --robust-worst`: the nominal grasp
/// and its worst perturbation): each drawn as [`to_svg`] draws it, with its own title, the
/// first at x = 0 and the second to its right.
pub fn to_svg_pair(left: (&Picture, &str), right: (&Picture, &str), title: &str) -> String {
    let height =
        svg_height(left.0, &View::fit(left.0)).max(svg_height(right.0, &View::fit(right.0)));
    let width = 2.0 * WIDTH;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}">"#
    );
    let _ = writeln!(out, "<title>{}</title>", escape(title));
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{width:.0}" height="{height:.0}" fill="white"/>"#
    );
    for (k, (picture, title)) in [left, right].into_iter().enumerate() {
        let inner = to_svg(picture, title);
        // The same document nested at its place: an `<svg>` element takes x like a `<g>`.
        let x = k as f64 * WIDTH;
        out.push_str(&inner.replacen("<svg ", &format!(r#"<svg x="{x:.0}" y="0" "#), 1));
    }
    out.push_str("</svg>\n");
    out
}

/// The SVG document of `picture`, with `title` as its `<title>`.
pub fn to_svg(picture: &Picture, title: &str) -> String {
    let view = View::fit(picture);
    let caption_top = view.drawing_height;
    let rows = picture.caption.len() + picture.table.lines();
    let height = svg_height(picture, &view);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH:.0}" height="{height:.0}" viewBox="0 0 {WIDTH:.0} {height:.0}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">"#
    );
    let _ = writeln!(out, "<title>{}</title>", escape(title));
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{WIDTH:.0}" height="{height:.0}" fill="white"/>"#
    );
    for it in &picture.items {
        item(&mut out, &view, it);
    }
    let _ = writeln!(
        out,
        r##"<line x1="{MARGIN:.0}" y1="{y:.2}" x2="{x2:.2}" y2="{y:.2}" stroke="#c8c8c8" stroke-width="1"/>"##,
        y = caption_top - 0.5 * MARGIN,
        x2 = WIDTH - MARGIN
    );
    for (i, line) in picture.caption.iter().enumerate() {
        let _ = writeln!(
            out,
            r##"<text x="{MARGIN:.0}" y="{:.2}" font-size="{}" fill="#202020">{}</text>"##,
            caption_top + LINE * i as f64,
            if i == 0 {
                CAPTION_FONT + 2.0
            } else {
                CAPTION_FONT
            },
            escape(line)
        );
    }
    // The contact table: one text per cell, in columns as wide as their widest cell; the
    // header bold, a failed finger's row in the warning colour.
    let top = caption_top + LINE * picture.caption.len() as f64;
    let table = &picture.table;
    for (x, column) in table_columns(table) {
        let rows = std::iter::once((&table.header, false))
            .chain(table.rows.iter().map(|r| (&r.cells, r.failed)));
        for (r, (cells, failed)) in rows.enumerate() {
            let Some(cell) = cells.get(column) else {
                continue;
            };
            let _ = writeln!(
                out,
                r##"<text x="{x:.2}" y="{:.2}" font-size="{CAPTION_FONT}" fill="{}"{}>{}</text>"##,
                top + LINE * r as f64,
                if failed {
                    colour(Role::Failed)
                } else {
                    "#202020"
                },
                if r == 0 { r#" font-weight="bold""# } else { "" },
                escape(cell)
            );
        }
    }
    // The scale bar, on the last row.
    let mm = scale_bar_mm(&view);
    let len = view.len_px(mm * 1e-3);
    let y = caption_top + LINE * rows as f64;
    let (x0, x1) = (MARGIN, MARGIN + len);
    let _ = writeln!(
        out,
        r##"<path d="M{x0:.2} {a:.2} L{x0:.2} {b:.2} M{x0:.2} {y:.2} L{x1:.2} {y:.2} M{x1:.2} {a:.2} L{x1:.2} {b:.2}" fill="none" stroke="#202020" stroke-width="1.5"/>"##,
        a = y - 5.0,
        b = y + 5.0
    );
    let _ = writeln!(
        out,
        r##"<text x="{:.2}" y="{:.2}" font-size="12" fill="#202020" dominant-baseline="central">{}</text>"##,
        x1 + 8.0,
        y,
        mm_label(mm)
    );
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::present::draw::picture::Item;

    fn picture_of(points: Vec<Vec2>, size: f64) -> Picture {
        Picture {
            items: vec![Item {
                role: Role::Object,
                shape: Shape::Polyline {
                    points,
                    closed: false,
                },
            }],
            caption: vec!["a".to_owned()],
            table: Table::default(),
            size,
            force_scale: None,
            displacement: None,
            centre: None,
        }
    }

    #[test]
    fn the_view_fits_the_drawing_area_with_y_up() {
        for (a, b) in [
            (Vec2::new(-0.05, 0.0), Vec2::new(0.05, 0.01)),
            (Vec2::new(3.0, -2.0), Vec2::new(3.001, 5.0)),
        ] {
            let pic = picture_of(vec![a, b], (b - a).norm());
            let v = View::fit(&pic);
            let (pa, pb) = (v.to_px(a), v.to_px(b));
            for p in [pa, pb] {
                assert!(
                    p.x >= MARGIN - 1e-9 && p.x <= WIDTH - MARGIN + 1e-9,
                    "{p:?}"
                );
                assert!(p.y >= MARGIN - 1e-9 && p.y <= v.drawing_height - MARGIN + 1e-9);
            }
            assert!(pb.y < pa.y, "model y up is picture y down");
            assert!(((pb.x - pa.x) - v.len_px(b.x - a.x)).abs() < 1e-9);
        }
    }

    #[test]
    fn scale_bars_are_round() {
        for size in [1e-3, 0.07, 0.5, 20.0] {
            let pic = picture_of(vec![Vec2::zeros(), Vec2::new(size, 0.0)], size);
            let v = View::fit(&pic);
            let mm = scale_bar_mm(&v);
            let m = mm / 10f64.powf(mm.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|r| (m - r).abs() < 1e-9), "{mm}");
            let px = v.len_px(mm * 1e-3);
            assert!(
                (0.08 * DRAW_W..=0.21 * DRAW_W).contains(&px),
                "{mm} mm is {px} px"
            );
        }
    }

    #[test]
    fn an_empty_path_is_left_out() {
        let pic = picture_of(vec![Vec2::zeros(), Vec2::new(0.1, 0.0)], 0.1);
        let v = View::fit(&pic);
        for closed in [false, true] {
            let empty = Item {
                role: Role::Object,
                shape: Shape::Polyline {
                    points: vec![],
                    closed,
                },
            };
            let mut out = String::new();
            item(&mut out, &v, &empty);
            assert_eq!(out, "");
            item(&mut out, &v, &pic.items[0]);
            assert!(out.starts_with(r#"<path d="M"#), "{out}");
        }
    }

    #[test]
    fn colours_are_rgb() {
        assert_eq!(rgb(Role::Tip), [0x2c, 0xa0, 0x2c]);
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }
}
