//! VRML `Text` (ISO/IEC 14772-1 6.47, with `FontStyle` 6.20) drawn with a
//! TrueType/OpenType font the caller gives ([`crate::ExportOptions::font`]):
//! each glyph's outline flattened into polygons and triangulated, so the
//! text is plain triangles any glTF viewer shows.
//!
//! Layout as the standard gives it for horizontal, left-to-right,
//! top-to-bottom text: the glyphs lie in the `z = 0` plane facing `+z`;
//! `FontStyle.size` is the nominal height of a line (the font's ascent to
//! descent), lines are `size * spacing` apart; `justify` places the lines
//! along x (`BEGIN`/`FIRST`: starting at 0, `MIDDLE`: centred, `END`:
//! ending at 0) and, by its second value, along y (`FIRST`: the first
//! line's baseline at 0, `BEGIN`: its top, `MIDDLE`: the block centred,
//! `END`: the last line's bottom); `length[i]` stretches or squeezes line i
//! to that width and `maxExtent` squeezes every line wider than it. Texture
//! coordinates are the position over `size` (6.47: the font height is one
//! texture unit, `s` right, `t` up). One font serves every `family` and
//! `style`; vertical and right-to-left text is laid out horizontally
//! left-to-right (said in a warning).

use ab_glyph::{Font, FontRef, OutlineCurve};
use glam::{DVec2, Vec2, Vec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation as _};
use vrml_parser::{NodeId, SceneNode};

use crate::ExportError;
use crate::fields::*;
use crate::geometry::GeometryCtx;
use crate::mesh::{Mode, Prim};

/// Most glyphs one Text node draws (a bound against a hostile string; the
/// vertex budget bounds what they make).
const MAX_GLYPHS: usize = 1 << 16;

/// The Text node as triangles, with what was approximated in `warnings`;
/// `Ok(None)` (and a warning) when the font cannot be read.
pub(crate) fn text(
    cx: &GeometryCtx<'_>,
    id: NodeId,
    n: &SceneNode,
    font_bytes: &[u8],
    warnings: &mut Vec<String>,
) -> Result<Option<Prim>, ExportError> {
    let label = crate::label(cx.scene, id);
    let font = match FontRef::try_from_slice(font_bytes) {
        Ok(f) => f,
        Err(e) => {
            warnings.push(format!("{label}: left out: the font cannot be read ({e})"));
            return Ok(None);
        }
    };
    let style = node(n, "fontStyle").map(|s| cx.scene.node(s));
    let size = style.map_or(1.0, |s| f32_or(s, "size", 1.0));
    let size = if size > 0.0 && size.is_finite() {
        size
    } else {
        1.0
    };
    let spacing = style.map_or(1.0, |s| f32_or(s, "spacing", 1.0));
    let spacing = if spacing.is_finite() { spacing } else { 1.0 };
    let justify: Vec<String> = style.map_or(Vec::new(), |s| strings(s, "justify").to_vec());
    if let Some(s) = style
        && (!bool_or(s, "horizontal", true)
            || !bool_or(s, "leftToRight", true)
            || !bool_or(s, "topToBottom", true))
    {
        warnings.push(format!(
            "{label}: vertical or reversed text is laid out horizontally, left to right"
        ));
    }
    let lines = strings(n, "string");
    let glyphs: usize = lines.iter().map(|l| l.chars().count()).sum();
    if glyphs > MAX_GLYPHS {
        return Err(ExportError::Budget {
            what: "glyphs in one Text",
            limit: MAX_GLYPHS,
            at: label,
        });
    }
    let lengths = floats(n, "length");
    let max_extent = f32_or(n, "maxExtent", 0.0);

    // Font units to the Text's local units: the line height (ascent to
    // descent) is `size`.
    let height = font.ascent_unscaled() - font.descent_unscaled();
    let scale = if height > 0.0 { size / height } else { size };
    let ascent = font.ascent_unscaled() * scale;
    let descent = font.descent_unscaled() * scale;
    let step = size * spacing;

    let mut prim = Prim::empty(Mode::Triangles);
    prim.double_sided = true;
    let mut missing = 0usize;
    // Each line's glyph outlines (in local units, before justification)
    // and its advance width.
    let mut laid: Vec<(Vec<Vec<Vec<Vec2>>>, f32)> = Vec::new();
    for line in lines {
        let mut caret = 0.0f32;
        let mut shapes = Vec::new();
        let mut prev = None;
        for c in line.chars() {
            let g = font.glyph_id(c);
            if g.0 == 0 && !c.is_whitespace() {
                missing += 1;
            }
            if let Some(p) = prev {
                caret += font.kern_unscaled(p, g) * scale;
            }
            if let Some(outline) = font.outline(g) {
                let contours = contours(&outline.curves, font.units_per_em().unwrap_or(1000.0));
                shapes.push(
                    contours
                        .into_iter()
                        .map(|c| {
                            c.into_iter()
                                .map(|p| p * scale + Vec2::new(caret, 0.0))
                                .collect()
                        })
                        .collect(),
                );
            }
            caret += font.h_advance_unscaled(g) * scale;
            prev = Some(g);
        }
        laid.push((shapes, caret));
    }
    if missing > 0 {
        warnings.push(format!(
            "{label}: {missing} characters have no glyph in the font (drawn as its missing-glyph box)"
        ));
    }
    let count = laid.len();
    let first = justify.first().map_or("BEGIN", String::as_str);
    let second = justify.get(1).map_or("FIRST", String::as_str);
    let top = match second {
        "BEGIN" => -ascent,
        "MIDDLE" => ((count as f32 - 1.0) * step + ascent + descent) / 2.0 - ascent,
        "END" => (count as f32 - 1.0) * step - descent,
        _ => 0.0,
    };
    for (i, (shapes, width)) in laid.into_iter().enumerate() {
        // Stretch to `length[i]`, then squeeze to `maxExtent`.
        let mut sx = match lengths.get(i) {
            Some(&l) if l > 0.0 && width > 0.0 => l / width,
            _ => 1.0,
        };
        let mut w = width * sx;
        if max_extent > 0.0 && w > max_extent {
            sx *= max_extent / w;
            w = max_extent;
        }
        let x0 = match first {
            "MIDDLE" => -w / 2.0,
            "END" => -w,
            _ => 0.0,
        };
        let y = top - i as f32 * step;
        for glyph in shapes {
            let glyph: Vec<Vec<Vec2>> = glyph
                .into_iter()
                .map(|c| {
                    c.into_iter()
                        .map(|p| Vec2::new(x0 + p.x * sx, y + p.y))
                        .collect()
                })
                .collect();
            fill(&glyph, &mut prim, size, cx, id)?;
        }
    }
    Ok(Some(prim))
}

/// The closed contours of a glyph outline in font units (curves flattened
/// into segments about a 64th of an em long, at most 16 per curve).
fn contours(curves: &[OutlineCurve], em: f32) -> Vec<Vec<Vec2>> {
    let v = |p: ab_glyph::Point| Vec2::new(p.x, p.y);
    let pieces = |len: f32| ((len / (em / 64.0)).ceil() as usize).clamp(1, 16);
    let mut out: Vec<Vec<Vec2>> = Vec::new();
    let mut last: Option<Vec2> = None;
    for c in curves {
        let (start, points): (Vec2, Vec<Vec2>) = match *c {
            OutlineCurve::Line(a, b) => (v(a), vec![v(b)]),
            OutlineCurve::Quad(a, b, c) => {
                let (a, b, c) = (v(a), v(b), v(c));
                let n = pieces(a.distance(b) + b.distance(c));
                let pts = (1..=n)
                    .map(|k| {
                        let t = k as f32 / n as f32;
                        a * (1.0 - t) * (1.0 - t) + b * 2.0 * t * (1.0 - t) + c * t * t
                    })
                    .collect();
                (a, pts)
            }
            OutlineCurve::Cubic(a, b, c, d) => {
                let (a, b, c, d) = (v(a), v(b), v(c), v(d));
                let n = pieces(a.distance(b) + b.distance(c) + c.distance(d));
                let pts = (1..=n)
                    .map(|k| {
                        let t = k as f32 / n as f32;
                        let u = 1.0 - t;
                        a * u * u * u + b * 3.0 * u * u * t + c * 3.0 * u * t * t + d * t * t * t
                    })
                    .collect();
                (a, pts)
            }
        };
        if last != Some(start) || out.is_empty() {
            out.push(vec![start]);
        }
        let contour = out.last_mut().expect("a contour was just pushed");
        contour.extend(points);
        last = contour.last().copied();
    }
    for c in &mut out {
        // Closed: the last point repeats the first.
        if c.len() > 1 && c.first() == c.last() {
            c.pop();
        }
    }
    out.retain(|c| c.len() >= 3);
    out
}

/// The winding number of the contours around `p` (TrueType fills by the
/// nonzero rule: an outer contour counts ±1, a hole in it takes it back).
fn winding(contours: &[Vec<DVec2>], p: DVec2) -> i32 {
    let mut w = 0;
    for c in contours {
        for (i, &a) in c.iter().enumerate() {
            let b = c[(i + 1) % c.len()];
            if a.y <= p.y {
                if b.y > p.y && (b - a).perp_dot(p - a) > 0.0 {
                    w += 1;
                }
            } else if b.y <= p.y && (b - a).perp_dot(p - a) < 0.0 {
                w -= 1;
            }
        }
    }
    w
}

/// Triangulates one glyph (its contours, holes included) into `prim`: a
/// constrained Delaunay triangulation of every contour edge, the triangles
/// whose centre the contours wind around kept.
fn fill(
    glyph: &[Vec<Vec2>],
    prim: &mut Prim,
    size: f32,
    cx: &GeometryCtx<'_>,
    id: NodeId,
) -> Result<(), ExportError> {
    let contours: Vec<Vec<DVec2>> = glyph
        .iter()
        .map(|c| c.iter().map(|p| p.as_dvec2()).collect())
        .collect();
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    for c in &contours {
        let mut handles = Vec::with_capacity(c.len());
        for p in c {
            if !p.is_finite() {
                return Ok(());
            }
            match cdt.insert(Point2::new(p.x, p.y)) {
                Ok(h) => handles.push(h),
                Err(_) => return Ok(()),
            }
        }
        for i in 0..handles.len() {
            let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
            if a != b {
                // An edge crossing an earlier one (an overlapping outline) is
                // left out rather than let spade panic; the winding test
                // below still decides inside from the outline itself.
                let _ = cdt.try_add_constraint(a, b);
            }
        }
    }
    let base = prim.positions.len() as u32;
    let mut index_of = vec![u32::MAX; cdt.num_vertices()];
    let mut next = base;
    let mut tris = Vec::new();
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let p = vs.map(|v| DVec2::new(v.position().x, v.position().y));
        let centre = (p[0] + p[1] + p[2]) / 3.0;
        if (p[1] - p[0]).perp_dot(p[2] - p[0]).abs() < 1e-12 || winding(&contours, centre) == 0 {
            continue;
        }
        let mut t = [0u32; 3];
        for (k, v) in vs.iter().enumerate() {
            let h = v.fix().index();
            if index_of[h] == u32::MAX {
                index_of[h] = next;
                next += 1;
            }
            t[k] = index_of[h];
        }
        tris.push(t);
    }
    cx.budget(id, (prim.positions.len() + (next - base) as usize) as u128)?;
    let mut placed = vec![Vec2::ZERO; (next - base) as usize];
    for v in cdt.vertices() {
        let i = index_of[v.fix().index()];
        if i != u32::MAX {
            placed[(i - base) as usize] = Vec2::new(v.position().x as f32, v.position().y as f32);
        }
    }
    for p in placed {
        prim.positions.push(p.extend(0.0));
        prim.normals.push(Vec3::Z);
        prim.source_point.push(0);
        if cx.textured {
            // 6.47: the font height is one texture unit; glTF's v runs down.
            prim.uvs.push(Vec2::new(p.x / size, 1.0 - p.y / size));
        }
    }
    // spade's faces turn counter-clockwise seen from +z: fronts face +z.
    for t in tris {
        prim.indices.extend(t);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shoelace(c: &[Vec2]) -> f64 {
        (0..c.len())
            .map(|i| {
                let (a, b) = (c[i].as_dvec2(), c[(i + 1) % c.len()].as_dvec2());
                a.perp_dot(b)
            })
            .sum::<f64>()
            / 2.0
    }

    /// Glyphs with holes (o, B, 8, @) and without (l, T) are filled exactly:
    /// the triangles' area is the outline's (outer contours less holes, by
    /// the shoelace formula), and every triangle faces +z.
    #[test]
    fn glyphs_fill_their_outline_holes_left_open() {
        let path = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) => {
                facekit_test_support::skip_or_fail(
                    "glyphs_fill_their_outline_holes_left_open",
                    &format!("{path}: {e} (run scripts/install-test-deps)"),
                    facekit_test_support::in_ci(),
                );
                return;
            }
        };
        let font = FontRef::try_from_slice(&bytes).unwrap();
        let scene = vrml_parser::Scene::default();
        let cx = GeometryCtx {
            scene: &scene,
            textured: false,
            segments: 16,
            max_vertices: 1 << 20,
            keep_mesh: false,
            font: None,
            lent: None,
        };
        for c in ['o', 'B', '8', '@', 'l', 'T', 'g'] {
            let outline = font.outline(font.glyph_id(c)).unwrap();
            let glyph = contours(&outline.curves, font.units_per_em().unwrap());
            let want: f64 = glyph.iter().map(|c| shoelace(c)).sum::<f64>().abs();
            let mut prim = Prim::empty(Mode::Triangles);
            fill(&glyph, &mut prim, 1.0, &cx, NodeId(0)).unwrap();
            let mut got = 0.0f64;
            for t in prim.indices.chunks(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| prim.positions[i as usize].as_dvec3());
                let z = (b - a).cross(c - a).z / 2.0;
                assert!(z > 0.0, "{c}: a triangle faces -z");
                got += z;
            }
            assert!(
                (got - want).abs() < want * 1e-9 + 1e-6,
                "{c}: triangles cover {got}, the outline {want}"
            );
        }
    }
}
