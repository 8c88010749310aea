//! The scene model.

use crate::diag::{SourceId, Span};
use serde::{Deserialize, Serialize};

/// Where a scene came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum SceneOrigin {
    /// A LIBERO BDDL task file.
    Bddl { path: String },
    /// A `.nsv` scene declaration.
    Nsv { path: String },
    /// One of stdlib's embedded scenes.
    Builtin { name: String },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EntityKind {
    /// A movable object (`(:objects ...)` in BDDL).
    Object,
    /// A fixture: a table, cabinet, stove, microwave... (`(:fixtures ...)`).
    Fixture,
}

/// A named instance of a category, e.g. `porcelain_mug_1 - porcelain_mug`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entity {
    pub name: String,
    pub category: String,
    pub kind: EntityKind,
    /// Where it is declared in the scene's source, if any.
    #[serde(skip)]
    pub span: Option<Span>,
}

/// A named region. Two flavours, as in BDDL:
/// - a table region with `ranges` (x0, y0, x1, y1 in the target fixture's frame) where
///   objects are initialised or must be put, e.g. `living_room_table_plate_left_region`;
/// - an object sub-region (a site of the target's asset) with no ranges, e.g.
///   `wooden_cabinet_1_top_region`, `basket_1_contain_region`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Full name used in atoms: `<target>_<local>`.
    pub name: String,
    /// The name as declared in `(:regions ...)`, e.g. `plate_left_region`, `top_region`.
    pub local: String,
    /// The entity the region belongs to (`:target`).
    pub target: String,
    /// Sampling rectangles `[x0, y0, x1, y1]` (metres, target frame). Empty for sub-regions.
    pub ranges: Vec<[f64; 4]>,
    /// Yaw range `[min, max]` (radians) for objects initialised here.
    pub yaw: Option<[f64; 2]>,
    #[serde(skip)]
    pub span: Option<Span>,
}

impl Region {
    /// The centre of the union of the ranges, if it has any.
    pub fn centre(&self) -> Option<[f64; 2]> {
        if self.ranges.is_empty() {
            return None;
        }
        let n = self.ranges.len() as f64;
        let (mut x, mut y) = (0.0, 0.0);
        for r in &self.ranges {
            x += (r[0] + r[2]) / 2.0;
            y += (r[1] + r[3]) / 2.0;
        }
        Some([x / n, y / n])
    }
}

/// The predicates that say where a thing is (`On(a, b)`, `In(a, b)`): the scene's spatial
/// relations, used to locate things and to evaluate "the bowl on the stove".
pub const LOCATION_PREDICATES: [&str; 2] = ["On", "In"];

/// The predicate of what the hand holds: a scene that states `Holding(x)` in its init has
/// `x` in the gripper at the start (no `HandEmpty()`; "the held block" is `x`).
pub const HOLDING: &str = "Holding";

/// A ground atom such as `On(plate_1, main_table_plate_region)` or `Open(microwave_1)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Atom {
    /// Predicate name in the scene vocabulary: `On`, `In`, `Open`, `Close`, `Turnon`,
    /// `Turnoff`, ... (BDDL spelling; matched case-insensitively on import).
    pub pred: String,
    pub args: Vec<String>,
}

impl Atom {
    pub fn new(pred: impl Into<String>, args: impl IntoIterator<Item = impl Into<String>>) -> Self {
        Atom {
            pred: pred.into(),
            args: args.into_iter().map(Into::into).collect(),
        }
    }
}

impl Atom {
    /// The [`Display`](std::fmt::Display) form, `On(a, b)`, built without the formatting
    /// machinery (the checker writes one per effect).
    pub fn text(&self) -> String {
        self.text_with("")
    }

    /// `!On(a, b)`: the text of the atom's deletion.
    pub fn text_negated(&self) -> String {
        self.text_with("!")
    }

    fn text_with(&self, prefix: &str) -> String {
        let len = prefix.len()
            + self.pred.len()
            + 2
            + self.args.iter().map(|a| a.len() + 2).sum::<usize>();
        let mut out = String::with_capacity(len);
        out.push_str(prefix);
        out.push_str(&self.pred);
        out.push('(');
        for (i, a) in self.args.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            out.push_str(a);
        }
        out.push(')');
        out
    }
}

impl std::fmt::Display for Atom {
    /// `On(a, b)`: the textual form used in the plan IR and in `.nsv` files.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.pred)?;
        f.write_str("(")?;
        for (i, a) in self.args.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(a)?;
        }
        f.write_str(")")
    }
}

impl std::str::FromStr for Atom {
    type Err = String;
    /// Parse `Pred(a, b)` (spaces optional) or BDDL's `(Pred a b)`.
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        let is_name =
            |w: &str| !w.is_empty() && w.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if let Some(inner) = s.strip_prefix('(').and_then(|r| r.strip_suffix(')')) {
            let mut words = inner.split_whitespace();
            let pred = words.next().ok_or("empty atom")?;
            let args: Vec<&str> = words.collect();
            if !is_name(pred) || !args.iter().all(|a| is_name(a)) {
                return Err(format!("`{s}` is not an atom"));
            }
            return Ok(Atom::new(pred, args));
        }
        let open = s
            .find('(')
            .ok_or_else(|| format!("`{s}` is not an atom: expected `Pred(arg, ...)`"))?;
        let pred = s[..open].trim();
        let rest = s[open + 1..]
            .strip_suffix(')')
            .ok_or_else(|| format!("`{s}`: missing `)`"))?;
        let args: Vec<&str> = if rest.trim().is_empty() {
            vec![]
        } else {
            rest.split(',').map(str::trim).collect()
        };
        if !is_name(pred) || !args.iter().all(|a| is_name(a)) {
            return Err(format!("`{s}` is not an atom"));
        }
        Ok(Atom::new(pred, args))
    }
}

/// A scene: entities, regions, initial atoms, and (for task files) the instruction and goal.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Identifier used in the plan IR (`scene` field): the BDDL file stem, or the `.nsv`
    /// scene's name.
    pub id: String,
    pub origin: Option<SceneOrigin>,
    /// BDDL `(problem ...)` name, e.g. `LIBERO_Kitchen_Tabletop_Manipulation`.
    pub problem: Option<String>,
    /// The task's own instruction (`(:language ...)`).
    pub language: Option<String>,
    #[serde(skip)]
    pub language_span: Option<Span>,
    pub fixtures: Vec<Entity>,
    pub objects: Vec<Entity>,
    pub regions: Vec<Region>,
    pub init: Vec<Atom>,
    /// The task's goal (`(:goal (And ...))`); empty for scenes without one.
    pub goal: Vec<Atom>,
    pub obj_of_interest: Vec<String>,
    /// Spans of the `init` atoms in the scene's source, parallel to `init` (empty, or
    /// shorter than `init`, when the scene was not read from a source).
    #[serde(skip)]
    pub init_spans: Vec<Span>,
    /// Spans of the `goal` atoms, parallel to `goal` (same rules as `init_spans`).
    #[serde(skip)]
    pub goal_spans: Vec<Span>,
    /// The source text the spans above point into, if it is registered in a `Sources`.
    #[serde(skip)]
    pub source: Option<SourceId>,
}

impl Scene {
    /// All entities, fixtures first, in declaration order.
    pub fn entities(&self) -> impl Iterator<Item = &Entity> {
        self.fixtures.iter().chain(self.objects.iter())
    }
    pub fn entity(&self, name: &str) -> Option<&Entity> {
        self.entities().find(|e| e.name == name)
    }
    pub fn region(&self, name: &str) -> Option<&Region> {
        self.regions.iter().find(|r| r.name == name)
    }
    /// Regions that belong to `target`.
    pub fn regions_of<'a>(&'a self, target: &'a str) -> impl Iterator<Item = &'a Region> + 'a {
        self.regions.iter().filter(move |r| r.target == target)
    }
    /// True if `name` is an entity or a region of this scene.
    pub fn has_name(&self, name: &str) -> bool {
        self.entity(name).is_some() || self.region(name).is_some()
    }
    /// The entity a name denotes: itself, or a region's target.
    pub fn owner_of<'a>(&'a self, name: &str) -> Option<&'a Entity> {
        self.entity(name)
            .or_else(|| self.region(name).and_then(|r| self.entity(&r.target)))
    }
    /// Span of the `i`-th init atom in the scene's source, if known.
    pub fn init_span(&self, i: usize) -> Option<Span> {
        self.init_spans.get(i).cloned()
    }
    /// Span of the declaration of an entity or region, if known.
    pub fn decl_span(&self, name: &str) -> Option<Span> {
        match self.entity(name) {
            Some(e) => e.span.clone(),
            None => self.region(name).and_then(|r| r.span.clone()),
        }
    }
    /// Where `name` starts: the first init atom `On(name, X)` or `In(name, X)` (the
    /// [`LOCATION_PREDICATES`]), with its index in `init`.
    pub fn initial_location(&self, name: &str) -> Option<(usize, &Atom)> {
        self.init.iter().enumerate().find(|(_, a)| {
            a.args.len() == 2 && a.args[0] == name && LOCATION_PREDICATES.contains(&a.pred.as_str())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn atoms_round_trip() {
        let a: Atom = "On(plate_1, main_table_plate_region)".parse().unwrap();
        assert_eq!(a, Atom::new("On", ["plate_1", "main_table_plate_region"]));
        assert_eq!(a.to_string().parse::<Atom>().unwrap(), a);
        let b: Atom = "(Open microwave_1)".parse().unwrap();
        assert_eq!(b.to_string(), "Open(microwave_1)");
        assert_eq!("HandEmpty()".parse::<Atom>().unwrap().args.len(), 0);
        assert!("On(a b)".parse::<Atom>().is_err());
        assert!("On".parse::<Atom>().is_err());
    }
}
