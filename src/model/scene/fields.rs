//! The machinery behind the scene's one table of keys (`super::table`): the kinds of value a key
//! can hold with their ranges, how each kind is read from TOML, checked, written back and
//! described, and the `section!` macro that turns one table entry into a struct field, a parse
//! step, a range check, a TOML line and a JSON Schema property.

use std::ops::Range;

use serde::Serialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::model::limits::{
    MAX_DIRECTION_COMPONENT, MAX_FORCE_N, MAX_IDS, MAX_KEYFRAME_TIME_S, MAX_KEYFRAMES, MAX_STROKE_POINTS, MAX_STROKES, MIN_DIRECTION_NORM,
    ids_fit,
};
use crate::num::vec::{Vec3, norm};

/// A float range: `[min, max]`, or `(min, max]` when `min_open`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatRange {
    /// Lower bound.
    pub min: f64,
    /// Whether the lower bound is excluded.
    pub min_open: bool,
    /// Upper bound (included).
    pub max: f64,
}

impl FloatRange {
    /// `(min, max]`.
    pub const fn open(min: f64, max: f64) -> FloatRange {
        FloatRange { min, min_open: true, max }
    }

    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64) -> FloatRange {
        FloatRange { min, min_open: false, max }
    }

    fn contains(&self, x: f64) -> bool {
        let lo = if self.min_open { x > self.min } else { x >= self.min };
        x.is_finite() && lo && x <= self.max
    }
}

/// An integer range `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntRange {
    /// Lower bound.
    pub min: i64,
    /// Upper bound.
    pub max: i64,
}

impl IntRange {
    /// `[min, max]`.
    pub const fn new(min: i64, max: i64) -> IntRange {
        IntRange { min, max }
    }
}

/// The kind and allowed range of one key: what `chalk schema`, the error messages and
/// `spec/` say about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A finite float in its range.
    Float(FloatRange),
    /// An integer in its range.
    Int(IntRange),
    /// Three finite floats, each of magnitude at most the bound.
    Vec3 {
        /// Bound on each component's magnitude.
        max_abs: f64,
    },
    /// Three finite floats, not all zero, each of magnitude at most
    /// [`MAX_DIRECTION_COMPONENT`]; normalised on parse.
    Direction,
    /// One of the listed strings.
    Choice(&'static [&'static str]),
    /// `true` or `false`.
    Bool,
    /// Applied-force keyframes `[t_s, fx_n, fy_n, fz_n]`.
    Keyframes,
    /// A list of particle ids.
    IdList,
    /// A list of finite floats, each in the range.
    FloatList(FloatRange),
    /// Strokes: a list of polylines of board points `[u, v]`, each coordinate of magnitude at
    /// most the bound.
    Strokes {
        /// Bound on each coordinate's magnitude.
        max_abs: f64,
    },
}

fn fmt_num(x: f64) -> String {
    format!("{x}")
}

impl Kind {
    /// What is allowed, in words, with the unit.
    pub fn range_text(&self, unit: &str) -> String {
        let u = if unit.is_empty() { String::new() } else { format!(" {unit}") };
        match *self {
            Kind::Float(r) => {
                format!("a finite number in {}{}, {}]{u}", if r.min_open { "(" } else { "[" }, fmt_num(r.min), fmt_num(r.max))
            }
            Kind::Int(r) => format!("an integer in [{}, {}]", r.min, r.max),
            Kind::Vec3 { max_abs } if max_abs == f64::MAX => format!("an array of 3 finite numbers{u}"),
            Kind::Vec3 { max_abs } => format!("an array of 3 finite numbers, each in [-{0}, {0}]{u}", fmt_num(max_abs)),
            Kind::Direction => format!("an array of 3 finite numbers, not all zero, each in [-{0:e}, {0:e}]", MAX_DIRECTION_COMPONENT),
            Kind::Choice(c) => format!("one of {}", c.iter().map(|s| format!("\"{s}\"")).collect::<Vec<_>>().join(", ")),
            Kind::Bool => "true or false".to_string(),
            Kind::Keyframes => format!(
                "an array of 1 to {MAX_KEYFRAMES} arrays [t_s, fx_n, fy_n, fz_n]: finite, t in [0, {:e}] strictly increasing, each force component in [-{:e}, {:e}] N",
                MAX_KEYFRAME_TIME_S, MAX_FORCE_N, MAX_FORCE_N
            ),
            Kind::IdList => format!("an array of at most {MAX_IDS} particle ids, integers in [0, {}]", u32::MAX),
            Kind::FloatList(r) => format!(
                "an array of at most {MAX_IDS} finite numbers, each in {}{}, {}]{u}",
                if r.min_open { "(" } else { "[" },
                fmt_num(r.min),
                fmt_num(r.max)
            ),
            Kind::Strokes { max_abs } => format!(
                "an array of 1 to {MAX_STROKES} strokes, each an array of 1 or more points [u, v], at most {MAX_STROKE_POINTS} points in all, each coordinate in [-{0}, {0}]{u}",
                fmt_num(max_abs)
            ),
        }
    }
}

/// What is wrong with a value: the whole of it, or one element (its index into the array).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Offense {
    /// The element at fault, for arrays; `None`: the value as a whole.
    pub part: Option<usize>,
    /// The message (it includes the allowed range).
    pub message: String,
}

impl Offense {
    fn whole(message: String) -> Offense {
        Offense { part: None, message }
    }
}

/// A value one key can hold: read from TOML, checked against its range, written back.
pub(crate) trait FieldValue: Sized + Clone + Serialize {
    /// The range the value is checked against.
    type Range: Copy;
    /// The kind, for messages and the schema.
    fn kind(range: Self::Range) -> Kind;
    /// Read the value from TOML; `allowed` is the range in words, for messages.
    fn from_toml(v: &DeValue<'_>, range: Self::Range, allowed: &str) -> Result<Self, Offense>;
    /// Check a value (parsed or built in code) against its range.
    fn check(&self, range: Self::Range, allowed: &str) -> Result<(), Offense>;
    /// The value as a TOML 1.0 literal that reads back to the same value.
    fn to_toml(&self) -> String;
    /// Whether the key is written out (an absent optional value is not).
    fn present(&self) -> bool {
        true
    }
}

/// How a TOML value is shown in a message: its literal, or its type.
pub(super) fn describe(v: &DeValue<'_>) -> String {
    match v {
        DeValue::Float(f) => f.as_str().to_string(),
        DeValue::Integer(i) => i.to_string(),
        DeValue::String(s) if s.chars().count() > MAX_SHOWN_VALUE_CHARS => {
            format!("\"{}...\" (a string of {} characters)", s.chars().take(MAX_SHOWN_VALUE_CHARS).collect::<String>(), s.chars().count())
        }
        DeValue::String(s) => format!("\"{s}\""),
        DeValue::Boolean(b) => b.to_string(),
        other => format!("a {}", other.type_str()),
    }
}

fn must_be(allowed: &str, v: &DeValue<'_>) -> Offense {
    Offense::whole(format!("must be {allowed}; got {}", describe(v)))
}

fn must_be_value(allowed: &str, got: &str) -> Offense {
    const SHOWN: usize = 80;
    let got = if got.chars().count() > SHOWN { format!("{}...", got.chars().take(SHOWN).collect::<String>()) } else { got.to_string() };
    Offense::whole(format!("must be {allowed}; got {got}"))
}

/// A TOML number (integers are accepted where floats are expected).
pub(super) fn number(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()).ok().map(|x| x as f64),
        _ => None,
    }
}

fn integer(v: &DeValue<'_>) -> Option<i64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()).ok(),
        _ => None,
    }
}

fn array<'a, 'i>(v: &'a DeValue<'i>) -> Option<&'a [Spanned<DeValue<'i>>]> {
    match v {
        DeValue::Array(a) => Some(a),
        _ => None,
    }
}

/// The span of element `part` of an array value, or of the value itself.
pub(super) fn part_span(v: &Spanned<DeValue<'_>>, part: Option<usize>) -> Range<usize> {
    match (part, v.get_ref()) {
        (Some(k), DeValue::Array(a)) if k < a.len() => a[k].span(),
        _ => v.span(),
    }
}

impl FieldValue for f64 {
    type Range = FloatRange;
    fn kind(range: FloatRange) -> Kind {
        Kind::Float(range)
    }
    fn from_toml(v: &DeValue<'_>, range: FloatRange, allowed: &str) -> Result<f64, Offense> {
        match number(v) {
            Some(x) if range.contains(x) => Ok(x),
            _ => Err(must_be(allowed, v)),
        }
    }
    fn check(&self, range: FloatRange, allowed: &str) -> Result<(), Offense> {
        if range.contains(*self) { Ok(()) } else { Err(must_be_value(allowed, &format!("{self}"))) }
    }
    fn to_toml(&self) -> String {
        format!("{self:?}")
    }
}

macro_rules! int_field {
    ($t:ty) => {
        impl FieldValue for $t {
            type Range = IntRange;
            fn kind(range: IntRange) -> Kind {
                Kind::Int(range)
            }
            fn from_toml(v: &DeValue<'_>, range: IntRange, allowed: &str) -> Result<$t, Offense> {
                match integer(v) {
                    Some(x) if x >= range.min && x <= range.max => <$t>::try_from(x).map_err(|_| must_be(allowed, v)),
                    _ => Err(must_be(allowed, v)),
                }
            }
            fn check(&self, range: IntRange, allowed: &str) -> Result<(), Offense> {
                match i64::try_from(*self) {
                    Ok(x) if x >= range.min && x <= range.max => Ok(()),
                    _ => Err(must_be_value(allowed, &self.to_string())),
                }
            }
            fn to_toml(&self) -> String {
                self.to_string()
            }
        }
    };
}
int_field!(u32);
int_field!(u64);

/// A bound on the magnitude of each component of a vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxAbs(pub f64);

fn triple(v: &DeValue<'_>, max_abs: f64, allowed: &str) -> Result<[f64; 3], Offense> {
    let a = array(v).filter(|a| a.len() == 3).ok_or_else(|| must_be(allowed, v))?;
    let mut out = [0.0; 3];
    for (k, (o, e)) in out.iter_mut().zip(a).enumerate() {
        match number(e.get_ref()) {
            Some(x) if x.is_finite() && x.abs() <= max_abs => *o = x,
            _ => {
                return Err(Offense {
                    part: Some(k),
                    message: format!("must be {allowed}; component {} is out of range", describe(e.get_ref())),
                });
            }
        }
    }
    Ok(out)
}

fn check_triple(a: &[f64; 3], max_abs: f64, allowed: &str) -> Result<(), Offense> {
    match a.iter().position(|x| !(x.is_finite() && x.abs() <= max_abs)) {
        Some(k) => Err(Offense { part: Some(k), message: format!("must be {allowed}; component {} is out of range", a[k]) }),
        None => Ok(()),
    }
}

fn toml_triple(a: &[f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2])
}

impl FieldValue for [f64; 3] {
    type Range = MaxAbs;
    fn kind(range: MaxAbs) -> Kind {
        Kind::Vec3 { max_abs: range.0 }
    }
    fn from_toml(v: &DeValue<'_>, range: MaxAbs, allowed: &str) -> Result<[f64; 3], Offense> {
        triple(v, range.0, allowed)
    }
    fn check(&self, range: MaxAbs, allowed: &str) -> Result<(), Offense> {
        check_triple(self, range.0, allowed)
    }
    fn to_toml(&self) -> String {
        toml_triple(self)
    }
}

/// A direction (`chalk.axis`, `board.normal`): three finite numbers, not all zero, as given,
/// and the unit vector they give, each component divided by their norm (`[scene.ranges]`). It
/// can only be made by normalising, so a scene built in code cannot hold a direction that is not
/// one. The canonical TOML writes the components as given, so a rewritten scene normalises
/// exactly as the original did (normalising a unit vector again can change its last bit); the
/// scene hash and the model use the unit vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Direction {
    given: [f64; 3],
    unit: [f64; 3],
}

/// `[trace.scene_hash]` a direction is hashed as its unit vector.
impl Serialize for Direction {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.unit.serialize(s)
    }
}

/// Why a vector has no direction.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DirectionError {
    /// A component is not finite or exceeds [`MAX_DIRECTION_COMPONENT`] in magnitude.
    #[error("component {0} is out of range")]
    Component(f64),
    /// The norm is below [`MIN_DIRECTION_NORM`] (or NaN): zero, or too short to give a
    /// direction.
    #[error("a zero vector, or one shorter than {MIN_DIRECTION_NORM:e}, has no direction")]
    Zero,
}

impl Direction {
    /// Normalise `v`: each component divided by `norm(v)` (`[num.arith]`).
    pub fn new(v: [f64; 3]) -> Result<Direction, DirectionError> {
        if let Some(&x) = v.iter().find(|x| !(x.is_finite() && x.abs() <= MAX_DIRECTION_COMPONENT)) {
            return Err(DirectionError::Component(x));
        }
        let n = norm(&Vec3::new(v[0], v[1], v[2]));
        if n.is_nan() || n < MIN_DIRECTION_NORM {
            return Err(DirectionError::Zero);
        }
        Ok(Direction { given: v, unit: [v[0] / n, v[1] / n, v[2] / n] })
    }

    /// The unit vector.
    pub fn get(&self) -> [f64; 3] {
        self.unit
    }

    /// The components as given, before normalising.
    pub fn given(&self) -> [f64; 3] {
        self.given
    }

    /// The unit vector as a `Vec3`.
    pub fn vec3(&self) -> Vec3 {
        Vec3::from(self.unit)
    }
}

impl FieldValue for Direction {
    type Range = ();
    fn kind(_: ()) -> Kind {
        Kind::Direction
    }
    fn from_toml(v: &DeValue<'_>, _: (), allowed: &str) -> Result<Direction, Offense> {
        let raw = triple(v, MAX_DIRECTION_COMPONENT, allowed)?;
        Direction::new(raw).map_err(|_| {
            let n = norm(&Vec3::new(raw[0], raw[1], raw[2]));
            let why = if raw.iter().all(|&x| x == 0.0) {
                "a zero vector has no direction".to_string()
            } else {
                format!("its norm {n:e} is below {MIN_DIRECTION_NORM:e}: too short to give a direction")
            };
            Offense::whole(format!("must be {allowed}; got {} ({why})", describe(v)))
        })
    }
    fn check(&self, _: (), _: &str) -> Result<(), Offense> {
        Ok(())
    }
    fn to_toml(&self) -> String {
        toml_triple(&self.given)
    }
}

impl FieldValue for bool {
    type Range = ();
    fn kind(_: ()) -> Kind {
        Kind::Bool
    }
    fn from_toml(v: &DeValue<'_>, _: (), allowed: &str) -> Result<bool, Offense> {
        match v {
            DeValue::Boolean(b) => Ok(*b),
            _ => Err(must_be(allowed, v)),
        }
    }
    fn check(&self, _: (), _: &str) -> Result<(), Offense> {
        Ok(())
    }
    fn to_toml(&self) -> String {
        self.to_string()
    }
}

/// A closed set of names: an enum written as a string in the scene file.
pub(super) trait Choice: Sized + Copy + 'static {
    /// Every value, in declaration order.
    const ALL: &'static [Self];
    /// Every name, in the same order.
    const NAMES: &'static [&'static str];
    /// The scene-file spelling.
    fn as_str(self) -> &'static str;
    /// The value named `s`.
    fn from_name(s: &str) -> Option<Self> {
        Self::NAMES.iter().position(|n| *n == s).map(|i| Self::ALL[i])
    }
}

/// Declares an enum whose values are written as strings in the scene file, with its
/// [`Choice`] and [`FieldValue`] implementations and a kebab-case serde form.
macro_rules! choice {
    ($(#[$meta:meta])* pub enum $name:ident { $($(#[$vmeta:meta])* $variant:ident = $text:literal,)+ }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
        pub enum $name {
            $($(#[$vmeta])* #[serde(rename = $text)] $variant,)+
        }
        impl $crate::model::scene::fields::Choice for $name {
            const ALL: &'static [Self] = &[$($name::$variant),+];
            const NAMES: &'static [&'static str] = &[$($text),+];
            fn as_str(self) -> &'static str {
                match self { $($name::$variant => $text,)+ }
            }
        }
        impl $name {
            /// The scene-file spelling.
            pub fn as_str(self) -> &'static str {
                <Self as $crate::model::scene::fields::Choice>::as_str(self)
            }
        }
        impl $crate::model::scene::fields::FieldValue for $name {
            type Range = ();
            fn kind(_: ()) -> $crate::model::scene::fields::Kind {
                $crate::model::scene::fields::Kind::Choice(<Self as $crate::model::scene::fields::Choice>::NAMES)
            }
            fn from_toml(v: &toml::de::DeValue<'_>, _: (), allowed: &str) -> Result<Self, $crate::model::scene::fields::Offense> {
                $crate::model::scene::fields::choice_from_toml(v, allowed)
            }
            fn check(&self, _: (), _: &str) -> Result<(), $crate::model::scene::fields::Offense> {
                Ok(())
            }
            fn to_toml(&self) -> String {
                format!("\"{}\"", self.as_str())
            }
        }
    };
}
pub(crate) use choice;

/// Read a [`Choice`] from a TOML string.
pub(super) fn choice_from_toml<C: Choice>(v: &DeValue<'_>, allowed: &str) -> Result<C, Offense> {
    match v {
        DeValue::String(s) => C::from_name(s).ok_or_else(|| must_be(allowed, v)),
        _ => Err(must_be(allowed, v)),
    }
}

/// One applied-force keyframe row is valid: finite, time in range, forces in range.
fn keyframe_ok(q: &[f64; 4]) -> bool {
    q.iter()
        .enumerate()
        .all(|(j, x)| x.is_finite() && if j == 0 { (0.0..=MAX_KEYFRAME_TIME_S).contains(x) } else { x.abs() <= MAX_FORCE_N })
}

fn keyframe_order(out: &[[f64; 4]], k: usize, q: &[f64; 4]) -> Result<(), Offense> {
    match out.last() {
        Some(prev) if q[0] <= prev[0] => Err(Offense {
            part: Some(k),
            message: format!("row {k}: time {} is not after the previous row's {}; times must strictly increase", q[0], prev[0]),
        }),
        _ => Ok(()),
    }
}

impl FieldValue for Vec<[f64; 4]> {
    type Range = ();
    fn kind(_: ()) -> Kind {
        Kind::Keyframes
    }
    fn from_toml(v: &DeValue<'_>, _: (), allowed: &str) -> Result<Self, Offense> {
        let rows = array(v).filter(|a| !a.is_empty() && a.len() <= MAX_KEYFRAMES).ok_or_else(|| must_be(allowed, v))?;
        let mut out: Vec<[f64; 4]> = Vec::with_capacity(rows.len());
        for (k, row) in rows.iter().enumerate() {
            let parsed = array(row.get_ref()).filter(|r| r.len() == 4).and_then(|r| {
                let mut q = [0.0; 4];
                for (o, e) in q.iter_mut().zip(r) {
                    *o = number(e.get_ref())?;
                }
                keyframe_ok(&q).then_some(q)
            });
            let q = parsed.ok_or_else(|| Offense { part: Some(k), message: format!("row {k} is invalid: must be {allowed}") })?;
            keyframe_order(&out, k, &q)?;
            out.push(q);
        }
        Ok(out)
    }
    fn check(&self, _: (), allowed: &str) -> Result<(), Offense> {
        if self.is_empty() || self.len() > MAX_KEYFRAMES {
            return Err(must_be_value(allowed, &format!("{} rows", self.len())));
        }
        for (k, q) in self.iter().enumerate() {
            if !keyframe_ok(q) {
                return Err(Offense { part: Some(k), message: format!("row {k} is invalid: must be {allowed}") });
            }
            keyframe_order(&self[..k], k, q)?;
        }
        Ok(())
    }
    fn to_toml(&self) -> String {
        let rows: Vec<String> = self.iter().map(|k| format!("[{:?}, {:?}, {:?}, {:?}]", k[0], k[1], k[2], k[3])).collect();
        format!("[{}]", rows.join(", "))
    }
}

impl FieldValue for Vec<u32> {
    type Range = ();
    fn kind(_: ()) -> Kind {
        Kind::IdList
    }
    fn from_toml(v: &DeValue<'_>, _: (), allowed: &str) -> Result<Self, Offense> {
        let items = array(v).filter(|a| ids_fit(a.len())).ok_or_else(|| must_be(allowed, v))?;
        items
            .iter()
            .enumerate()
            .map(|(k, e)| {
                integer(e.get_ref()).and_then(|x| u32::try_from(x).ok()).ok_or_else(|| Offense {
                    part: Some(k),
                    message: format!("item {k} ({}) is not an id: must be {allowed}", describe(e.get_ref())),
                })
            })
            .collect()
    }
    fn check(&self, _: (), allowed: &str) -> Result<(), Offense> {
        if ids_fit(self.len()) { Ok(()) } else { Err(must_be_value(allowed, &format!("{} ids", self.len()))) }
    }
    fn to_toml(&self) -> String {
        format!("[{}]", self.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", "))
    }
}

impl FieldValue for Vec<f64> {
    type Range = FloatRange;
    fn kind(range: FloatRange) -> Kind {
        Kind::FloatList(range)
    }
    fn from_toml(v: &DeValue<'_>, range: FloatRange, allowed: &str) -> Result<Self, Offense> {
        let items = array(v).filter(|a| ids_fit(a.len())).ok_or_else(|| must_be(allowed, v))?;
        items
            .iter()
            .enumerate()
            .map(|(k, e)| match number(e.get_ref()) {
                Some(x) if range.contains(x) => Ok(x),
                _ => Err(Offense {
                    part: Some(k),
                    message: format!("item {k} ({}) is out of range: must be {allowed}", describe(e.get_ref())),
                }),
            })
            .collect()
    }
    fn check(&self, range: FloatRange, allowed: &str) -> Result<(), Offense> {
        if !ids_fit(self.len()) {
            return Err(must_be_value(allowed, &format!("{} numbers", self.len())));
        }
        match self.iter().position(|x| !range.contains(*x)) {
            Some(k) => Err(Offense { part: Some(k), message: format!("item {k} ({}) is out of range: must be {allowed}", self[k]) }),
            None => Ok(()),
        }
    }
    fn to_toml(&self) -> String {
        format!("[{}]", self.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "))
    }
}

fn stroke_point(e: &DeValue<'_>, max_abs: f64) -> Option<[f64; 2]> {
    let a = array(e).filter(|a| a.len() == 2)?;
    let u = number(a[0].get_ref())?;
    let v = number(a[1].get_ref())?;
    [u, v].iter().all(|x| x.is_finite() && x.abs() <= max_abs).then_some([u, v])
}

/// Strokes (`[hand.strokes]`): polylines of board points.
impl FieldValue for Vec<Vec<[f64; 2]>> {
    type Range = MaxAbs;
    fn kind(range: MaxAbs) -> Kind {
        Kind::Strokes { max_abs: range.0 }
    }
    fn from_toml(v: &DeValue<'_>, range: MaxAbs, allowed: &str) -> Result<Self, Offense> {
        let strokes = array(v).filter(|a| !a.is_empty() && a.len() <= MAX_STROKES).ok_or_else(|| must_be(allowed, v))?;
        let mut out = Vec::with_capacity(strokes.len());
        let mut total = 0usize;
        for (k, s) in strokes.iter().enumerate() {
            let bad = || Offense { part: Some(k), message: format!("stroke {k} is invalid: must be {allowed}") };
            let pts = array(s.get_ref()).filter(|p| !p.is_empty()).ok_or_else(bad)?;
            total += pts.len();
            if total > MAX_STROKE_POINTS {
                return Err(bad());
            }
            out.push(pts.iter().map(|p| stroke_point(p.get_ref(), range.0)).collect::<Option<Vec<_>>>().ok_or_else(bad)?);
        }
        Ok(out)
    }
    fn check(&self, range: MaxAbs, allowed: &str) -> Result<(), Offense> {
        if self.is_empty() || self.len() > MAX_STROKES || self.iter().map(Vec::len).sum::<usize>() > MAX_STROKE_POINTS {
            return Err(must_be_value(allowed, &format!("{} strokes", self.len())));
        }
        let ok = |p: &[f64; 2]| p.iter().all(|x| x.is_finite() && x.abs() <= range.0);
        match self.iter().position(|s| s.is_empty() || !s.iter().all(ok)) {
            Some(k) => Err(Offense { part: Some(k), message: format!("stroke {k} is invalid: must be {allowed}") }),
            None => Ok(()),
        }
    }
    fn to_toml(&self) -> String {
        let strokes: Vec<String> = self
            .iter()
            .map(|s| format!("[{}]", s.iter().map(|p| format!("[{:?}, {:?}]", p[0], p[1])).collect::<Vec<_>>().join(", ")))
            .collect();
        format!("[{}]", strokes.join(", "))
    }
}

impl<T: FieldValue> FieldValue for Option<T> {
    type Range = T::Range;
    fn kind(range: T::Range) -> Kind {
        T::kind(range)
    }
    fn from_toml(v: &DeValue<'_>, range: T::Range, allowed: &str) -> Result<Self, Offense> {
        T::from_toml(v, range, allowed).map(Some)
    }
    fn check(&self, range: T::Range, allowed: &str) -> Result<(), Offense> {
        self.as_ref().map_or(Ok(()), |x| x.check(range, allowed))
    }
    fn to_toml(&self) -> String {
        self.as_ref().map_or_else(String::new, T::to_toml)
    }
    fn present(&self) -> bool {
        self.is_some()
    }
}

/// What a key takes when the scene leaves it out.
#[derive(Debug, Clone, PartialEq)]
pub enum Absent {
    /// This value (as JSON, for the schema).
    Default(serde_json::Value),
    /// A value derived from other keys (the doc says how).
    Derived,
    /// Nothing: the key is required when its section is present.
    Required,
    /// Nothing: the key is optional and has no value when left out.
    Unset,
}

/// One key of the scene file, as `chalk schema` and `spec/scene-keys.md` describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldInfo {
    /// `section.key`.
    pub key: &'static str,
    /// Kind and allowed range.
    pub kind: Kind,
    /// Unit (empty for none).
    pub unit: &'static str,
    /// What it means.
    pub doc: &'static str,
    /// What it takes when left out.
    pub absent: Absent,
}

impl FieldInfo {
    /// The allowed range in words.
    pub fn range_text(&self) -> String {
        self.kind.range_text(self.unit)
    }
}

/// The schema's view of a default: a value, unless it is an unset optional (JSON null).
pub(super) fn absent_default<T: FieldValue>(value: &T) -> Absent {
    match serde_json::to_value(value).expect("scene values serialise") {
        serde_json::Value::Null => Absent::Unset,
        v => Absent::Default(v),
    }
}

/// Declares one section of the scene: its struct (fields documented), and from the same table
/// its key list (`FIELDS`), its parser, its range check and its TOML writer. Each entry is
/// `/// doc`, optional attributes, `pub name: Type = default { expr }` (or `derived { expr }`,
/// an expression of earlier keys, or `required`), `range R, unit "u";`.
macro_rules! section {
    (
        $(#[$smeta:meta])*
        pub struct $name:ident in $sec:literal {
            $(
                #[doc = $doc:literal]
                $(#[$fmeta:meta])*
                pub $field:ident : $ty:ty = $mode:ident $({ $default:expr })?, range $range:expr, unit $unit:literal;
            )*
        }
    ) => {
        $(#[$smeta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize)]
        pub struct $name {
            $(
                #[doc = $doc]
                #[doc = ""]
                #[doc = concat!("Scene key `", $sec, ".", stringify!($field), "`", $crate::model::scene::fields::unit_doc!($unit), ".")]
                $(#[$fmeta])*
                pub $field: $ty,
            )*
        }

        impl $name {
            /// The section's name in the scene file.
            pub const SECTION: &'static str = $sec;

            /// Every key of the section, in file order.
            pub fn fields() -> Vec<$crate::model::scene::fields::FieldInfo> {
                #[allow(unused_variables, clippy::redundant_clone)]
                let d = $name::default_values();
                vec![$(
                    $crate::model::scene::fields::FieldInfo {
                        key: concat!($sec, ".", stringify!($field)),
                        kind: <$ty as $crate::model::scene::fields::FieldValue>::kind($range),
                        unit: $unit,
                        doc: $doc.trim_ascii(),
                        absent: $crate::model::scene::fields::absent_info!(d.$field, $mode),
                    },
                )*]
            }

            /// The section with every key at its default (derived keys from the defaults).
            #[allow(unused_variables, clippy::redundant_clone)]
            fn default_values() -> $name {
                $( let $field: $ty = $crate::model::scene::fields::default_expr!($ty, $mode $({ $default })?); )*
                $name { $($field),* }
            }

            /// Read the section from its table (`None`: absent, every key at its default).
            #[allow(unused_variables, clippy::redundant_clone)]
            pub(super) fn parse(p: &mut $crate::model::scene::fields::Parser<'_>, table: Option<&toml::de::DeTable<'_>>) -> $name {
                $(
                    let $field: $ty = match p.value::<$ty>(table, concat!($sec, ".", stringify!($field)), $range, $unit) {
                        Some(v) => v,
                        None => {
                            $crate::model::scene::fields::on_absent!(p, table, concat!($sec, ".", stringify!($field)), $mode);
                            $crate::model::scene::fields::default_expr!($ty, $mode $({ $default })?)
                        }
                    };
                )*
                $name { $($field),* }
            }

            /// `[scene.ranges]` check every key against its range.
            pub(super) fn check_ranges(&self, out: &mut Vec<$crate::model::scene::SceneError>) {
                $(
                    $crate::model::scene::fields::check_one(
                        out, concat!($sec, ".", stringify!($field)), &self.$field, $range, $unit,
                    );
                )*
            }

            /// The section as canonical TOML lines, every present key written out.
            pub(super) fn emit(&self, out: &mut String) {
                $(
                    if $crate::model::scene::fields::FieldValue::present(&self.$field) {
                        out.push_str(concat!(stringify!($field), " = "));
                        out.push_str(&$crate::model::scene::fields::FieldValue::to_toml(&self.$field));
                        out.push('\n');
                    }
                )*
            }
        }
    };
}
pub(crate) use section;

/// The unit as a doc fragment: ", in m", or nothing for a unitless key.
macro_rules! unit_doc {
    ("") => {
        ""
    };
    ($u:literal) => {
        concat!(", in ", $u)
    };
}
pub(crate) use unit_doc;

/// The value a left-out key takes.
macro_rules! default_expr {
    ($ty:ty, default { $e:expr }) => {
        $e
    };
    ($ty:ty, derived { $e:expr }) => {
        $e
    };
    ($ty:ty, required) => {
        <$ty as Default>::default()
    };
}
pub(crate) use default_expr;

/// What the schema says a left-out key takes.
macro_rules! absent_info {
    ($v:expr, default) => {
        $crate::model::scene::fields::absent_default(&$v)
    };
    ($v:expr, derived) => {
        $crate::model::scene::fields::Absent::Derived
    };
    ($v:expr, required) => {
        $crate::model::scene::fields::Absent::Required
    };
}
pub(crate) use absent_info;

/// What happens when a key is left out: nothing, or an error for a required key.
macro_rules! on_absent {
    ($p:expr, $table:expr, $key:expr, required) => {
        $p.required($table, $key)
    };
    ($p:expr, $table:expr, $key:expr, $mode:ident) => {};
}
pub(crate) use on_absent;

/// `[scene.ranges]` check one key's value; a failure becomes an error naming the key.
pub(super) fn check_one<T: FieldValue>(out: &mut Vec<SceneError>, key: &'static str, value: &T, range: T::Range, unit: &str) {
    let allowed = T::kind(range).range_text(unit);
    if let Err(o) = value.check(range, &allowed) {
        out.push(SceneError { key: key.to_string(), line: None, column: None, message: o.message });
    }
}

/// One problem with a scene: the key, where it is, and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// `section.key` (or the section, or `scene` for a whole-file problem).
    pub key: String,
    /// 1-based line, when the problem has a place in the file.
    pub line: Option<usize>,
    /// 1-based column (in characters).
    pub column: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// `[scene.format]` the longest key an error line shows whole, in characters (the longest key
/// of the scene is under 40).
pub const MAX_SHOWN_KEY_CHARS: usize = 80;

/// `[scene.format]` the longest message an error line shows whole, in characters (the longest
/// of chalk's own is under 400: an unknown key's list of the keys allowed).
pub const MAX_SHOWN_MESSAGE_CHARS: usize = 1000;

/// `[scene.format]` the longest string value an error quotes whole, in characters.
const MAX_SHOWN_VALUE_CHARS: usize = 40;

/// `[scene.format]` text from a scene as an error line shows it: control characters (ESC, CR,
/// newlines, tabs, DEL, C1) and the bidirectional overrides escaped as `\u{..}` (`\n`, `\r`,
/// `\t`), so a value can neither move the terminal's cursor, clear its screen nor start a line
/// of its own; past `max` characters cut, with the length in all.
pub fn shown(text: &str, max: usize) -> String {
    let mut out = String::new();
    let total = text.chars().count();
    for c in text.chars().take(max) {
        match c {
            '\n' => out += "\\n",
            '\r' => out += "\\r",
            '\t' => out += "\\t",
            c if c.is_control() || ('\u{202a}'..='\u{202e}').contains(&c) || ('\u{2066}'..='\u{2069}').contains(&c) => {
                out += &format!("\\u{{{:x}}}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    if total > max {
        out += &format!("... ({total} characters in all)");
    }
    out
}

/// `[scene.format]` every error line is rendered here, key and message through [`shown`]: no
/// path can echo a control character or a 10 MB value.
impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (key, message) = (shown(&self.key, MAX_SHOWN_KEY_CHARS), shown(&self.message, MAX_SHOWN_MESSAGE_CHARS));
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{key} (line {l}, column {c}): {message}"),
            _ => write!(f, "{key}: {message}"),
        }
    }
}

impl std::error::Error for SceneError {}

/// All the problems found in a scene (at least one), in file order.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
pub struct SceneErrors(pub Vec<SceneError>);

/// The scene file being read, a key at a time (`[scene.format]`): the sections' parsers that
/// `section!` writes call it.
/// The parser's state: the text (for line and column numbers) and the problems found so far.
pub(crate) struct Parser<'s> {
    pub(super) src: &'s str,
    pub(super) errors: Vec<SceneError>,
}

/// 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = src[line_start..offset].chars().count() + 1;
    (line, column)
}

impl Parser<'_> {
    pub(super) fn err(&mut self, key: &str, span: Option<Range<usize>>, message: String) {
        let (line, column) = match span {
            Some(s) => {
                let (l, c) = line_col(self.src, s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        self.errors.push(SceneError { key: key.to_string(), line, column, message });
    }

    /// The value of `key` (`section.name`) in `table`, read and range-checked; `None` when the
    /// key is absent or its value is wrong (the error is recorded).
    pub(crate) fn value<T: FieldValue>(
        &mut self,
        table: Option<&DeTable<'_>>,
        key: &'static str,
        range: T::Range,
        unit: &str,
    ) -> Option<T> {
        let v = table?.get(name_of(key))?;
        let allowed = T::kind(range).range_text(unit);
        match T::from_toml(v.get_ref(), range, &allowed) {
            Ok(x) => Some(x),
            Err(o) => {
                self.err(key, Some(part_span(v, o.part)), o.message);
                None
            }
        }
    }

    /// Record an error if the required `key` is absent from a section that is present.
    pub(crate) fn required(&mut self, table: Option<&DeTable<'_>>, key: &'static str) {
        if let Some(t) = table
            && t.get(name_of(key)).is_none()
        {
            let section = key.split('.').next().unwrap_or(key);
            // the [start] table (`Start::SECTION`; the machinery knows no section by its type)
            let why = if section == "start" { " (the state to resume from)" } else { "" };
            self.err(key, None, format!("required when the scene has a [{section}] table{why}"));
        }
    }
}

pub(super) fn name_of(key: &str) -> &str {
    key.split_once('.').map_or(key, |(_, k)| k)
}

#[cfg(test)]
mod part_span_tests {
    use super::part_span;

    /// `[scene.ranges]` an error's line and column: element `k` of an array value when there is one, else
    /// the whole value (a part one past the end, or a part of a value that is no array).
    #[test]
    fn a_part_past_the_end_is_the_whole_value() {
        let src = "a = [10, 20]\nb = 3\n";
        let doc = toml::de::DeTable::parse(src).unwrap();
        let (a, b) = (&doc.get_ref()["a"], &doc.get_ref()["b"]);
        assert_eq!(&src[part_span(a, Some(1))], "20");
        assert_eq!(&src[part_span(a, Some(2))], "[10, 20]");
        assert_eq!(&src[part_span(a, None)], "[10, 20]");
        assert_eq!(&src[part_span(b, Some(0))], "3");
    }
}

#[cfg(test)]
mod line_col_tests {
    use super::line_col;

    /// `[scene.format]` an error's line and column are 1-based.
    #[test]
    fn line_and_column_are_one_based() {
        assert_eq!(line_col("ab\ncd", 3), (2, 1));
        assert_eq!(line_col("ab\ncd", 1), (1, 2));
    }
}
