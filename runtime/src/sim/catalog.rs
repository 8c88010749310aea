//! The object catalog: sizes, masses, collision geometry, sites, joints and predicate
//! thresholds of LIBERO's categories, from `stdlib/objects.json` (embedded at build time).
//!
//! Frames: object entries are in the asset body frame; arena entries (tables, floor) are in
//! the world frame. Quaternions in the file are `[w, x, y, z]`.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

const OBJECTS_JSON: &str = include_str!("../../../stdlib/objects.json");

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CategoryKind {
    Object,
    Fixture,
}

/// A site (named box of an asset): BDDL sub-regions such as `top_region`, `contain_region`.
#[derive(Clone, Debug, Deserialize)]
pub struct Site {
    #[serde(rename = "type")]
    pub shape: String,
    pub pos: [f64; 3],
    /// Box half-extents in the site frame (cylinder: radius, half-height).
    pub half_size: Vec<f64>,
    /// Site orientation in the body frame (`[w, x, y, z]`), identity when absent.
    #[serde(default)]
    pub quat_wxyz: Option<[f64; 4]>,
    /// Half-extents of the rotated box along the body axes.
    #[serde(default)]
    pub half_extent_axis_aligned: Option<[f64; 3]>,
    /// LIBERO's own (slightly different) extent for `In`, where it differs.
    #[serde(default)]
    pub libero_in_box_half_extent: Option<[f64; 3]>,
    /// The asset body the site is attached to.
    pub body: String,
    /// The joint that carries the site (a drawer's slide joint), if any.
    #[serde(default)]
    pub joint: Option<String>,
    #[serde(default)]
    pub role: Option<String>,
}

impl Site {
    /// Half-extents along the body axes used by `In`/`On` tests.
    pub fn aabb_half(&self) -> [f64; 3] {
        if let Some(h) = self.libero_in_box_half_extent {
            return h;
        }
        if let Some(h) = self.half_extent_axis_aligned {
            return h;
        }
        let mut h = [0.0; 3];
        for (i, v) in self.half_size.iter().take(3).enumerate() {
            h[i] = *v;
        }
        h
    }
    /// True for BDDL regions (not visual-only indicators).
    pub fn is_region(&self) -> bool {
        self.role.is_none() && self.shape == "box"
    }
}

#[derive(Clone, Debug, Deserialize)]
pub struct JointSpec {
    pub name: String,
    /// `slide` or `hinge`.
    #[serde(rename = "type")]
    pub kind: String,
    pub axis: [f64; 3],
    pub pos: [f64; 3],
    pub range: [f64; 2],
    #[serde(default)]
    pub damping: f64,
    /// The asset body the joint moves.
    pub body: String,
}

impl JointSpec {
    pub fn is_slide(&self) -> bool {
        self.kind == "slide"
    }
}

/// Articulation thresholds, as strings such as `"qpos < -0.14 m"` in the file.
#[derive(Clone, Debug, Default, Deserialize)]
pub struct Articulation {
    #[serde(default)]
    pub open_if: Option<String>,
    #[serde(default)]
    pub close_if: Option<String>,
    #[serde(default)]
    pub turnon_if: Option<String>,
    #[serde(default)]
    pub turnoff_if: Option<String>,
    #[serde(default)]
    pub init_open_sample_range: Option<[f64; 2]>,
    #[serde(default)]
    pub init_close_sample_range: Option<[f64; 2]>,
    #[serde(default)]
    pub init_turnon_sample_range: Option<[f64; 2]>,
    #[serde(default)]
    pub init_turnoff_sample_range: Option<[f64; 2]>,
}

/// A parsed threshold: `q < v`, `q <= v`, `q > v` or `q >= v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Threshold {
    Lt(f64),
    Le(f64),
    Gt(f64),
    Ge(f64),
}

impl Threshold {
    pub fn parse(s: &str) -> Option<Threshold> {
        let mut words = s.split_whitespace();
        let _q = words.next()?;
        let op = words.next()?;
        let v: f64 = words.next()?.parse().ok()?;
        Some(match op {
            "<" => Threshold::Lt(v),
            "<=" => Threshold::Le(v),
            ">" => Threshold::Gt(v),
            ">=" => Threshold::Ge(v),
            _ => return None,
        })
    }
    pub fn holds(self, q: f64) -> bool {
        match self {
            Threshold::Lt(v) => q < v,
            Threshold::Le(v) => q <= v,
            Threshold::Gt(v) => q > v,
            Threshold::Ge(v) => q >= v,
        }
    }
    pub fn value(self) -> f64 {
        match self {
            Threshold::Lt(v) | Threshold::Le(v) | Threshold::Gt(v) | Threshold::Ge(v) => v,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize)]
pub struct PlacementSites {
    pub bottom_site_z: f64,
    pub top_site_z: f64,
    pub horizontal_radius: f64,
}

/// One collision primitive in the asset frame.
#[derive(Clone, Debug)]
pub struct Geom {
    pub shape: GeomShape,
    /// The asset body it belongs to (`object`, `base`, `cabinet_top`, `microdoorroot`...).
    pub body: String,
    pub pos: [f64; 3],
    pub quat_wxyz: [f64; 4],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeomShape {
    /// Half-extents.
    Box([f64; 3]),
    /// Radius and half-length along the local z axis.
    Capsule { radius: f64, half_length: f64 },
}

impl<'de> Deserialize<'de> for Geom {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let (kind, body, pos, quat, size): (String, String, [f64; 3], [f64; 4], serde_json::Value) =
            Deserialize::deserialize(d)?;
        let nums: Vec<f64> = size
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default();
        let shape = match (kind.as_str(), nums.len()) {
            ("box", 3) => GeomShape::Box([nums[0], nums[1], nums[2]]),
            ("capsule", 2) | ("cylinder", 2) => GeomShape::Capsule {
                radius: nums[0],
                half_length: nums[1],
            },
            _ => {
                return Err(D::Error::custom(format!(
                    "unsupported collision geom `{kind}` {size}"
                )))
            }
        };
        Ok(Geom {
            shape,
            body,
            pos,
            quat_wxyz: quat,
        })
    }
}

#[derive(Clone, Debug, Deserialize)]
pub struct Category {
    #[serde(skip)]
    pub name: String,
    pub kind: CategoryKind,
    pub bbox: [f64; 3],
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
    /// Fixed spawn orientation of movable objects (`[w, x, y, z]`).
    #[serde(default)]
    pub spawn_quat_wxyz: Option<[f64; 4]>,
    #[serde(default)]
    pub mass: Option<f64>,
    #[serde(default)]
    pub friction: Option<[f64; 3]>,
    #[serde(default)]
    pub shape: String,
    #[serde(default)]
    pub sites: BTreeMap<String, Site>,
    #[serde(default)]
    pub joints: Vec<JointSpec>,
    #[serde(default)]
    pub articulation: Option<Articulation>,
    #[serde(default)]
    pub placement_sites: Option<PlacementSites>,
    #[serde(default)]
    pub collision_geoms: Vec<Geom>,
    /// Arena surfaces: world height of the top surface.
    #[serde(default)]
    pub surface_height: Option<f64>,
    /// Arena surfaces: the frame BDDL region ranges are relative to.
    #[serde(default)]
    pub workspace_offset: Option<[f64; 3]>,
    #[serde(default)]
    pub fixture_z_offset: Option<f64>,
    #[serde(default)]
    pub nominal_size_in_code: Option<[f64; 3]>,
    /// Explicit masses of asset bodies or geoms (drawers, door, knob).
    #[serde(default)]
    pub mass_explicit_in_xml: Vec<MassExplicit>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct MassExplicit {
    pub body: String,
    #[serde(default)]
    pub mass: Option<f64>,
    #[serde(default)]
    pub geom_mass: Option<f64>,
}

impl Category {
    /// True for the arena surfaces (tables and the floor): static world geometry.
    pub fn is_arena(&self) -> bool {
        self.workspace_offset.is_some()
    }
    pub fn joint(&self, name: &str) -> Option<&JointSpec> {
        self.joints.iter().find(|j| j.name == name)
    }
    /// Index of a joint in `joints`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    pub fn threshold(&self, which: &str) -> Option<Threshold> {
        let a = self.articulation.as_ref()?;
        let s = match which {
            "open" => a.open_if.as_deref(),
            "close" => a.close_if.as_deref(),
            "turnon" => a.turnon_if.as_deref(),
            "turnoff" => a.turnoff_if.as_deref(),
            _ => None,
        }?;
        Threshold::parse(s)
    }
    /// The explicit mass of an asset body (sum of body and geom masses given in the XML).
    pub fn explicit_body_mass(&self, body: &str) -> Option<f64> {
        let m: f64 = self
            .mass_explicit_in_xml
            .iter()
            .filter(|e| e.body == body)
            .map(|e| e.mass.unwrap_or(0.0) + e.geom_mass.unwrap_or(0.0))
            .sum();
        (m > 0.0).then_some(m)
    }
    /// Sliding friction coefficient.
    pub fn sliding_friction(&self) -> f64 {
        self.friction.map(|f| f[0]).unwrap_or(1.0)
    }
}

#[derive(Debug, Deserialize)]
struct File {
    categories: BTreeMap<String, Category>,
}

/// All categories of `stdlib/objects.json`.
#[derive(Debug)]
pub struct Catalog {
    pub categories: BTreeMap<String, Category>,
}

impl Catalog {
    /// The embedded catalog (parsed once).
    pub fn get() -> &'static Catalog {
        static CATALOG: OnceLock<Catalog> = OnceLock::new();
        CATALOG.get_or_init(|| {
            // The file is part of the build; a parse failure is a build defect caught by the
            // `catalog_parses` test, so failing loudly here is correct.
            Catalog::parse(OBJECTS_JSON).expect("stdlib/objects.json is valid")
        })
    }
    pub fn parse(text: &str) -> Result<Catalog, String> {
        let file: File = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let mut categories = file.categories;
        for (k, v) in categories.iter_mut() {
            v.name = k.clone();
        }
        Ok(Catalog { categories })
    }
    pub fn category(&self, name: &str) -> Option<&Category> {
        self.categories.get(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalog_parses() {
        let c = Catalog::get();
        assert_eq!(c.categories.len(), 38);
        let cab = c.category("wooden_cabinet").unwrap();
        assert_eq!(cab.joints.len(), 3);
        assert_eq!(cab.threshold("open"), Some(Threshold::Lt(-0.14)));
        assert_eq!(cab.threshold("close"), Some(Threshold::Gt(0.0)));
        assert_eq!(cab.sites["top_region"].joint.as_deref(), Some("top_level"));
        let stove = c.category("flat_stove").unwrap();
        assert_eq!(stove.threshold("turnon"), Some(Threshold::Ge(0.5)));
        let mw = c.category("microwave").unwrap();
        assert!(mw
            .collision_geoms
            .iter()
            .any(|g| matches!(g.shape, GeomShape::Capsule { .. })));
        let bowl = c.category("akita_black_bowl").unwrap();
        assert_eq!(bowl.kind, CategoryKind::Object);
        assert!(bowl.collision_geoms.len() > 10);
        assert!(c.category("kitchen_table").unwrap().is_arena());
        assert!(!cab.is_arena());
    }

    #[test]
    fn thresholds() {
        assert!(Threshold::parse("qpos < -1.3 rad").unwrap().holds(-1.5));
        assert!(!Threshold::parse("qpos < -1.3 rad").unwrap().holds(-1.0));
        assert!(Threshold::parse("qpos >= 0.5 rad").unwrap().holds(0.5));
        assert_eq!(Threshold::parse("nonsense"), None);
    }
}
