//! What a place or push target name denotes in the model: an entity (stack on it) or a
//! region (a table range, a fixture's site), as a point, a box and the supporting entity.

use crate::expert::model::Model;
use crate::sim::geometry::{self, Obb, RegionFrame, V3};
use nsvla_compiler::scene::model::Scene;

/// Where a name points for placing: a target point (xy), the box to be inside / on, and
/// the entity that supports it.
pub struct Target {
    /// The reference point the object's origin should end over.
    pub point: V3,
    /// Region box (site or table region), if a region.
    pub region: Option<Obb>,
    /// The entity the region belongs to / the object to stack on.
    pub parent: usize,
    /// Object-on-object (LIBERO's 3 cm rule).
    pub on_object: bool,
    /// The region moves with a joint of its entity (a drawer's).
    pub moving: bool,
}

fn region_frame(scene: &Scene, m: &Model, target: &str) -> Option<RegionFrame> {
    let i = m.index(target)?;
    if m.entities[i].arena {
        let ws = m.entities[i]
            .cat
            .and_then(|c| c.workspace_offset)
            .unwrap_or([0.0; 3]);
        let _ = scene;
        Some(RegionFrame {
            pose: geometry::Iso::translation(ws[0], ws[1], ws[2]),
        })
    } else {
        Some(RegionFrame { pose: m.poses[i] })
    }
}

pub fn resolve_target(scene: &Scene, m: &Model, name: &str, inside: bool) -> Option<Target> {
    if let Some(j) = m.index(name) {
        let p = m.poses[j].translation.vector;
        return Some(Target {
            point: p,
            region: None,
            parent: j,
            on_object: true,
            moving: false,
        });
    }
    match geometry::resolve_region(scene, name)? {
        geometry::RegionRef::Ranges { region, target } => {
            let frame = region_frame(scene, m, target)?;
            let boxes = geometry::range_boxes(region, &frame);
            let b = *boxes.first()?;
            Some(Target {
                point: b.center(),
                region: Some(b),
                parent: m.index(target)?,
                on_object: false,
                moving: false,
            })
        }
        geometry::RegionRef::Site { target, site } => {
            let j = m.index(target)?;
            let cat = m.entities[j].cat?;
            let b = if inside {
                geometry::site_test_box(cat, site, &m.poses[j], &m.joints[j])?
            } else {
                geometry::site_box(cat, site, &m.poses[j], &m.joints[j])?
            };
            Some(Target {
                point: b.center(),
                region: Some(b),
                parent: j,
                on_object: false,
                moving: cat.sites.get(site).is_some_and(|s| s.joint.is_some()),
            })
        }
    }
}
