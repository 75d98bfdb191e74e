//! Point and mesh text formats (`[hull.format]`): parsing and writing strings only; the
//! command line does the reading and writing of files.
//!
//! Points: plain `x y z` lines (blank lines and `#` comments allowed), or Qhull's format as
//! `rbox` writes it (a dimension line, which may carry a comment after the number, then a count
//! line, then the points; dimension and count may also share one line). Meshes: Wavefront OBJ
//! (`v` and `f` lines; `f` may use `i/t/n` forms and negative indices; polygons are fanned), or
//! OFF, either standard (`OFF` header) or as `qconvex o` writes it (dimension line, then
//! `points facets ridges`).

use super::hull::MAX_POINTS;
use crate::num::vec::Vec3;

/// A parse failure: the 1-based line and what is wrong there. Displayed as
/// `line {line}: {message}`, or as the message alone for the whole input (line 0).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{message}", line_prefix(*.line))]
pub struct FormatError {
    /// 1-based line number (0: the whole input).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// What [`FormatError`]'s display puts before the message: `line N: `, or nothing for line 0.
fn line_prefix(line: usize) -> String {
    if line == 0 { String::new() } else { format!("line {line}: ") }
}

fn err(line: usize, message: impl Into<String>) -> FormatError {
    FormatError { line, message: message.into() }
}

/// Lines with comments stripped, numbered from 1, blank ones left out.
fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim())).filter(|(_, l)| !l.is_empty())
}

fn coord(line: usize, tok: &str) -> Result<f64, FormatError> {
    let v: f64 = tok.parse().map_err(|_| err(line, format!("`{tok}` is not a number")))?;
    if !v.is_finite() {
        return Err(err(line, format!("`{tok}` is not finite; coordinates must be finite numbers")));
    }
    Ok(v)
}

fn int(tok: &str) -> Option<usize> {
    tok.parse::<usize>().ok()
}

/// Parse a point file (plain or rbox format).
pub fn parse_points(text: &str) -> Result<Vec<Vec3>, FormatError> {
    let mut p = PointParser::new();
    for l in text.lines() {
        p.line(l)?;
    }
    p.finish()
}

/// [`parse_points`] a line at a time, for a caller that reads a large file in pieces (the
/// command line streams it, so the text is never held whole): [`PointParser::line`] for each
/// line in order, without its line ending, then [`PointParser::finish`]. The same points and
/// the same errors as [`parse_points`] on the whole text.
#[derive(Debug)]
pub struct PointParser {
    /// The most points it takes ([`MAX_POINTS`]; smaller only in this module's tests, where
    /// a limit of 4 billion points could not be reached).
    max_points: usize,
    /// Lines seen so far.
    line: usize,
    /// Where the header stands.
    state: HeaderState,
    /// `(count, line of the count)` from an rbox header.
    expect: Option<(usize, usize)>,
    pts: Vec<Vec3>,
}

impl Default for PointParser {
    fn default() -> PointParser {
        PointParser::new()
    }
}

/// How far [`PointParser`] is through an optional rbox header.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
enum HeaderState {
    /// No content line yet: the first one may be a header.
    #[default]
    First,
    /// The dimension line was line `.0`; the count line comes next.
    Count(usize),
    /// Points.
    Body,
}

impl PointParser {
    /// A parser that has seen no line.
    pub fn new() -> PointParser {
        PointParser::with_max_points(MAX_POINTS)
    }

    fn with_max_points(max_points: usize) -> PointParser {
        PointParser { max_points, line: 0, state: HeaderState::First, expect: None, pts: Vec::new() }
    }

    /// Take the next line of the input (without its line ending).
    pub fn line(&mut self, raw: &str) -> Result<(), FormatError> {
        self.line += 1;
        let ln = self.line;
        let l = raw.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            return Ok(());
        }
        match self.state {
            HeaderState::First => {
                self.state = HeaderState::Body;
                let toks: Vec<&str> = l.split_whitespace().collect();
                let numeric = |t: &&str| t.parse::<f64>().is_ok();
                // rbox header: one integer (optionally followed by words), or "dimension count"
                let header =
                    int(toks[0]).is_some() && (toks.len() == 1 || !numeric(&toks[1]) || (toks.len() == 2 && int(toks[1]).is_some()));
                if !header {
                    return self.point(ln, l);
                }
                let dim = int(toks[0]).expect("checked");
                if dim != 3 {
                    return Err(err(ln, format!("dimension {dim}: only 3-dimensional points are supported")));
                }
                if toks.len() == 2 && int(toks[1]).is_some() {
                    self.count(int(toks[1]).expect("checked"), ln)
                } else {
                    self.state = HeaderState::Count(ln);
                    Ok(())
                }
            }
            HeaderState::Count(_) => {
                self.state = HeaderState::Body;
                let ct: Vec<&str> = l.split_whitespace().collect();
                match (ct.len(), int(ct[0])) {
                    (1, Some(n)) => self.count(n, ln),
                    _ => Err(err(ln, format!("`{l}`: expected the point count (one non-negative integer)"))),
                }
            }
            HeaderState::Body => self.point(ln, l),
        }
    }

    /// The header's point count, on line `ln`.
    fn count(&mut self, count: usize, ln: usize) -> Result<(), FormatError> {
        if count > self.max_points {
            return Err(err(ln, format!("point count {count}: at most {} points", self.max_points)));
        }
        self.expect = Some((count, ln));
        self.pts.reserve(count.min(1 << 24));
        Ok(())
    }

    /// A point line `l`, line `ln`.
    fn point(&mut self, ln: usize, l: &str) -> Result<(), FormatError> {
        let mut it = l.split_whitespace();
        let (Some(x), Some(y), Some(z), None) = (it.next(), it.next(), it.next(), it.next()) else {
            return Err(err(ln, format!("`{l}`: expected three coordinates `x y z`")));
        };
        self.pts.push(Vec3::new(coord(ln, x)?, coord(ln, y)?, coord(ln, z)?));
        if self.pts.len() > self.max_points {
            return Err(err(ln, format!("more than {} points", self.max_points)));
        }
        Ok(())
    }

    /// The points, once every line has been given.
    pub fn finish(self) -> Result<Vec<Vec3>, FormatError> {
        if let HeaderState::Count(ln) = self.state {
            return Err(err(ln + 1, "missing the point count after the dimension line"));
        }
        if let Some((count, cl)) = self.expect
            && count != self.pts.len()
        {
            return Err(err(cl, format!("the header says {count} points but {} follow", self.pts.len())));
        }
        Ok(self.pts)
    }
}

/// A triangle mesh as read from a file: its own vertex list and triangles (0-based).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex coordinates.
    pub vertices: Vec<Vec3>,
    /// Triangles; polygons are fanned from their first vertex.
    pub faces: Vec<[u32; 3]>,
    /// The faces index the input points directly (Qhull's `i` output: no vertex list).
    pub indexes_points: bool,
}

/// Parse an OBJ or OFF mesh.
pub fn parse_mesh(text: &str) -> Result<Mesh, FormatError> {
    let all: Vec<(usize, &str)> = content_lines(text).collect();
    let lines = all.iter().copied();
    let Some(&(_, first)) = all.first() else { return Err(err(0, "empty mesh file")) };
    let toks: Vec<&str> = first.split_whitespace().collect();
    if toks.len() == 1
        && let Some(n) = int(toks[0])
        && n.checked_add(1) == Some(all.len())
        && all[1..].iter().all(|(_, l)| l.split_whitespace().all(|t| int(t).is_some()))
    {
        return parse_facet_indices(&all[1..]);
    }
    if toks[0] == "OFF" || (toks.len() == 1 && int(toks[0]).is_some()) { parse_off(lines, toks[0] == "OFF") } else { parse_obj(lines) }
}

/// Qhull's `i` output: a facet count, then one line of input-point indices (0-based) per facet.
fn parse_facet_indices(lines: &[(usize, &str)]) -> Result<Mesh, FormatError> {
    let mut m = Mesh { indexes_points: true, ..Mesh::default() };
    for &(ln, l) in lines {
        let idx: Vec<usize> = l.split_whitespace().map(|t| int(t).expect("checked")).collect();
        if idx.iter().any(|&i| i >= MAX_POINTS) {
            return Err(err(ln, "vertex index out of range"));
        }
        push_polygon(&mut m, ln, &idx)?;
    }
    Ok(m)
}

fn push_polygon(m: &mut Mesh, ln: usize, idx: &[usize]) -> Result<(), FormatError> {
    if idx.len() < 3 {
        return Err(err(ln, format!("a face needs at least 3 vertices; got {}", idx.len())));
    }
    for i in 1..idx.len() - 1 {
        m.faces.push([idx[0] as u32, idx[i] as u32, idx[i + 1] as u32]);
    }
    Ok(())
}

fn parse_obj<'a>(lines: impl Iterator<Item = (usize, &'a str)>) -> Result<Mesh, FormatError> {
    let mut m = Mesh::default();
    for (ln, l) in lines {
        let mut it = l.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<&str> = it.collect();
                if c.len() != 3 && c.len() != 4 {
                    return Err(err(ln, format!("`{l}`: a vertex is `v x y z`")));
                }
                m.vertices.push(Vec3::new(coord(ln, c[0])?, coord(ln, c[1])?, coord(ln, c[2])?));
            }
            Some("f") => {
                let mut idx = Vec::new();
                for t in it {
                    let head = t.split('/').next().unwrap_or("");
                    let i: i64 = head.parse().map_err(|_| err(ln, format!("`{t}` is not a vertex index")))?;
                    let n = m.vertices.len() as i64;
                    let j = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || j < 0 || j >= n {
                        return Err(err(
                            ln,
                            format!("vertex index {i} is out of range: {n} vertices are defined so far (1 to {n}, or -1 to -{n})"),
                        ));
                    }
                    idx.push(j as usize);
                }
                push_polygon(&mut m, ln, &idx)?;
            }
            Some("vn" | "vt" | "vp" | "o" | "g" | "s" | "usemtl" | "mtllib" | "l" | "p") => {}
            Some(k) => return Err(err(ln, format!("`{k}`: not an OBJ statement this reader knows (v, f)"))),
            None => {}
        }
    }
    Ok(m)
}

fn parse_off<'a>(mut lines: impl Iterator<Item = (usize, &'a str)>, standard: bool) -> Result<Mesh, FormatError> {
    let (hl, header) = lines.next().expect("peeked");
    if !standard && int(header) != Some(3) {
        return Err(err(hl, format!("dimension {header}: only 3-dimensional meshes are supported")));
    }
    let (cl, counts) = lines.next().ok_or_else(|| err(hl + 1, "missing the `vertices faces edges` count line"))?;
    let c: Vec<usize> =
        counts.split_whitespace().map(|t| int(t).ok_or_else(|| err(cl, format!("`{t}` is not a count")))).collect::<Result<_, _>>()?;
    if c.len() < 2 {
        return Err(err(cl, "expected `vertices faces [edges]`"));
    }
    let (nv, nf) = (c[0], c[1]);
    if nv > MAX_POINTS {
        return Err(err(cl, format!("{nv} vertices: at most {MAX_POINTS}")));
    }
    let mut m = Mesh { vertices: Vec::with_capacity(nv.min(1 << 24)), ..Mesh::default() };
    for _ in 0..nv {
        let (ln, l) = lines.next().ok_or_else(|| err(0, format!("the header says {nv} vertices but fewer follow")))?;
        let t: Vec<&str> = l.split_whitespace().collect();
        if t.len() != 3 {
            return Err(err(ln, format!("`{l}`: a vertex is `x y z`")));
        }
        m.vertices.push(Vec3::new(coord(ln, t[0])?, coord(ln, t[1])?, coord(ln, t[2])?));
    }
    for _ in 0..nf {
        let (ln, l) = lines.next().ok_or_else(|| err(0, format!("the header says {nf} faces but fewer follow")))?;
        let t: Vec<usize> =
            l.split_whitespace().map(|t| int(t).ok_or_else(|| err(ln, format!("`{t}` is not an index")))).collect::<Result<_, _>>()?;
        let Some((&k, rest)) = t.split_first() else { return Err(err(ln, "empty face line")) };
        if rest.len() < k {
            return Err(err(ln, format!("the face says {k} vertices but lists {}", rest.len())));
        }
        // colour values may follow the indices
        if let Some(&bad) = rest[..k].iter().find(|&&i| i >= nv) {
            return Err(err(ln, format!("vertex index {bad} is out of range 0 to {}", nv.saturating_sub(1))));
        }
        push_polygon(&mut m, ln, &rest[..k])?;
    }
    Ok(m)
}

/// Which vertices an OBJ written by [`write_obj`] lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjVertices {
    /// Every input point, in input order (face index i + 1 is input point i).
    All,
    /// Only the hull's vertices, ascending by input index.
    Hull,
}

/// An OBJ of `faces` over `points`; `comments` become leading `#` lines. Coordinates are written
/// as shortest round-trip decimals, so reading them back gives the same f64 values.
pub fn write_obj(points: &[Vec3], faces: &[[u32; 3]], which: ObjVertices, comments: &[String]) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(64 * faces.len() + 48 * points.len().min(1 << 20));
    for c in comments {
        for l in c.lines() {
            let _ = writeln!(s, "# {l}");
        }
    }
    let map: Vec<u32> = match which {
        ObjVertices::All => {
            let _ = writeln!(s, "# v lines: every input point in input order (v number = input point number)");
            for p in points {
                let _ = writeln!(s, "v {:?} {:?} {:?}", p[0], p[1], p[2]);
            }
            (1..=points.len() as u32).collect()
        }
        ObjVertices::Hull => {
            let mut used = vec![false; points.len()];
            for &v in faces.iter().flatten() {
                used[v as usize] = true;
            }
            let _ = writeln!(s, "# v lines: only the hull's vertices, ascending by input point number");
            let mut map = vec![0u32; points.len()];
            let mut k = 0;
            for (i, p) in points.iter().enumerate() {
                if used[i] {
                    k += 1;
                    map[i] = k;
                    let _ = writeln!(s, "v {:?} {:?} {:?}", p[0], p[1], p[2]);
                }
            }
            map
        }
    };
    let _ = writeln!(s, "# f lines: counter-clockwise seen from outside");
    for f in faces {
        let _ = writeln!(s, "f {} {} {}", map[f[0] as usize], map[f[1] as usize], map[f[2] as usize]);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[hull.format]`: plain and rbox point files, with the errors a user would make.
    #[test]
    fn point_files() {
        let plain = "# a comment\n0 0 0\n\n1 0 0 # trailing\n0 1 0\n0 0 1\n";
        assert_eq!(parse_points(plain).unwrap().len(), 4);
        let rbox = "3 rbox 4 D3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
        assert_eq!(parse_points(rbox).unwrap(), parse_points(plain).unwrap());
        assert_eq!(parse_points("3 2\n1 2 3\n4 5 6\n").unwrap(), vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)]);
        assert_eq!(parse_points("3\n3\n1 2 3\n").unwrap_err().line, 2);
        assert_eq!(parse_points("2 rbox\n1\n1 2\n").unwrap_err().line, 1);
        let e = parse_points("0 0 0\n1 nan 0\n").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        assert!(parse_points("0 0 0\n1 1\n").unwrap_err().message.contains("three coordinates"));
        assert_eq!(parse_points("").unwrap(), Vec::<Vec3>::new());
    }

    /// `[hull.input.range]` `[hull.format]` the point limit is inclusive, with an rbox count and without one (a
    /// parser limited to 3 points here: the real limit is 4 billion).
    #[test]
    fn the_point_limit_is_inclusive() {
        let read = |text: &str| {
            let mut p = PointParser::with_max_points(3);
            text.lines().try_for_each(|l| p.line(l)).and_then(|()| p.finish())
        };
        assert_eq!(read("0 0 0\n1 0 0\n0 1 0\n").unwrap().len(), 3);
        let e = read("0 0 0\n1 0 0\n0 1 0\n0 0 1\n").unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (4, "more than 3 points"));
        assert_eq!(read("3 3\n0 0 0\n1 0 0\n0 1 0\n").unwrap().len(), 3);
        let e = read("3 4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n").unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (1, "point count 4: at most 3 points"));
        assert_eq!(PointParser::new().max_points, MAX_POINTS);
    }

    /// `[hull.format]` an OBJ file may open with a statement of one word (`g`, a group without
    /// a name): it is read as OBJ, not as Qhull's OFF (whose first line is its dimension).
    #[test]
    fn an_obj_may_open_with_a_one_word_statement() {
        let m = parse_mesh("g\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!((m.vertices.len(), m.faces.len()), (3, 1));
    }

    /// `[hull.format]`: OBJ and OFF meshes; written OBJ reads back exactly.
    #[test]
    fn mesh_files() {
        let pts =
            vec![Vec3::new(0.1, 0.0, 0.0), Vec3::new(1.0, 1e-300, 0.0), Vec3::new(0.0, 1.0, -0.0), Vec3::new(0.0, 0.0, 3.0000000000000004)];
        let faces = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let obj = write_obj(&pts, &faces, ObjVertices::All, &["made by a test".into()]);
        let m = parse_mesh(&obj).unwrap();
        assert_eq!(m.vertices, pts);
        assert_eq!(m.faces, faces);
        let m = parse_mesh(&write_obj(&pts, &faces[..1], ObjVertices::Hull, &[])).unwrap();
        assert_eq!(m.vertices.len(), 3);
        let quad = parse_mesh("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2//2 3 -1\n").unwrap();
        assert_eq!(quad.faces, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(parse_mesh("v 0 0 0\nf 1 2 3\n").unwrap_err().message.contains("out of range"));
        // a negative index counts back from the last vertex: -3 of 3 is the first, -4 is none
        assert_eq!(parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").unwrap().faces, vec![[0, 1, 2]]);
        let e = parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n").unwrap_err();
        assert!(e.message.contains("vertex index -4 is out of range"), "{e}");
        assert!(parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").unwrap_err().message.contains("vertex index 0 is out of range"));
        let off = "3\n4 2 5\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n";
        assert_eq!(parse_mesh(off).unwrap().faces.len(), 3);
        let qi = parse_mesh("2\n0 1 2\n3 2 1 0\n").unwrap();
        assert!(qi.indexes_points);
        assert_eq!(qi.faces, vec![[0, 1, 2], [3, 2, 1], [3, 1, 0]]);
        let std_off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert_eq!(parse_mesh(std_off).unwrap().faces, vec![[0, 1, 2]]);
        assert_eq!(parse_mesh("OFF\n3 1 0\n0 0 0\n").unwrap_err().line, 0);
        // the edge count is optional; the face count is not
        assert_eq!(parse_mesh("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap().faces, vec![[0, 1, 2]]);
        assert!(parse_mesh("OFF\n3\n0 0 0\n").unwrap_err().message.contains("expected `vertices faces [edges]`"));
        // a missing count line is reported at the line after the header, where it belongs
        let e = parse_mesh("OFF\n").unwrap_err();
        assert_eq!((e.line, e.message.contains("count line")), (2, true), "{e}");
    }

    /// `[hull.input.range]` faces index points with `u32` and `u32::MAX` means "no face", so a
    /// hull has at most `u32::MAX - 1` points, indexed 0 to `u32::MAX - 2`: a Qhull `i` index
    /// or an OFF vertex count past that is refused where it is read.
    #[test]
    fn indices_stop_below_the_no_face_mark() {
        let last = u64::from(u32::MAX) - 2;
        assert_eq!(parse_mesh(&format!("1\n0 1 {last}\n")).unwrap().faces, vec![[0, 1, u32::MAX - 2]]);
        let e = parse_mesh(&format!("1\n0 1 {}\n", last + 1)).unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (2, "vertex index out of range"));
        let e = parse_mesh(&format!("OFF\n{} 1 0\n", last + 2)).unwrap_err();
        assert_eq!((e.line, e.message), (2, format!("{} vertices: at most {}", last + 2, last + 1)));
        // one fewer passes the count and fails only for want of the vertices
        assert!(parse_mesh(&format!("OFF\n{} 1 0\n", last + 1)).unwrap_err().message.contains("fewer follow"));
    }
}
