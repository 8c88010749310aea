//! stdlib's object knowledge and default scenes, checked against LIBERO's data:
//! - every category of `stdlib/objects.json` is declared with the right kind, and every
//!   site LIBERO's task files use is a region with the joint objects.json gives it;
//! - the default scenes lay their objects out without overlaps on the table, using the
//!   footprints of objects.json;
//! - the spatial convention of grounding (right = +y, front = +x) agrees with every
//!   LIBERO region whose name says where it is.

use nsvla_compiler::scene::{bddl, Scene};
use nsvla_compiler::stdlib;
use nsvla_compiler::vocab::CategoryKind;
use serde_json::Value;
use std::path::Path;

fn objects() -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../stdlib/objects.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn every_libero_category_is_declared_with_its_sites_and_joints() {
    let v = &stdlib::get().vocab;
    let o = objects();
    let cats = o["categories"].as_object().unwrap();
    assert_eq!(cats.len(), 38);
    for (name, c) in cats {
        let decl = v
            .category(name)
            .unwrap_or_else(|| panic!("category {name} is not in stdlib/categories.nsv"));
        let kind = if c["kind"] == "fixture" {
            CategoryKind::Fixture
        } else {
            CategoryKind::Object
        };
        assert_eq!(decl.kind, kind, "{name}");
        assert!(!decl.nouns.is_empty() && !decl.types.is_empty(), "{name}");
        if let Some(sites) = c["sites"].as_object() {
            for (site, s) in sites {
                // Sites BDDL files name as regions (all but the stove's burner mesh site).
                let used = s["bddl_predicates"]
                    .as_object()
                    .is_some_and(|m| !m.is_empty());
                let Some(r) = decl.region(site) else {
                    assert!(
                        !used,
                        "{name}: site {site} is used by LIBERO but not declared"
                    );
                    continue;
                };
                assert_eq!(
                    r.joint.as_deref(),
                    s["joint"].as_str(),
                    "{name}.{site} joint"
                );
                assert!(!r.nouns.is_empty() && !r.types.is_empty(), "{name}.{site}");
            }
        }
    }
}

#[test]
fn brief_synonyms_and_attributes() {
    let v = &stdlib::get().vocab;
    let has_noun = |c: &str, n: &str| v.category(c).unwrap().nouns.iter().any(|x| x == n);
    for (c, n) in [
        ("plate", "dish"),
        ("flat_stove", "cooking surface"),
        ("flat_stove", "burner"),
        ("flat_stove", "cooktop"),
        ("wooden_cabinet", "cupboard"),
        ("moka_pot", "espresso maker"),
        ("cookies", "cookie box"),
        ("cream_cheese", "cream cheese box"),
        ("black_book", "book"),
        ("desk_caddy", "caddy"),
        ("desk_caddy", "desk organiser"),
    ] {
        assert!(has_noun(c, n), "{c} lacks noun {n}");
    }
    let attrs = |c: &str| v.category(c).unwrap().attrs.clone();
    assert!(attrs("porcelain_mug").contains(&"white".to_string()));
    assert!(
        attrs("white_yellow_mug").contains(&"yellow".to_string())
            && attrs("white_yellow_mug").contains(&"white".to_string())
    );
    assert!(attrs("akita_black_bowl").contains(&"black".to_string()));
    assert!(attrs("red_coffee_mug").contains(&"red".to_string()));
    let top = v
        .category("wooden_cabinet")
        .unwrap()
        .region("top_region")
        .unwrap();
    assert!(top.nouns.iter().any(|n| n == "top layer of the drawer"));
    assert!(v
        .category("microwave")
        .unwrap()
        .region("heating_region")
        .unwrap()
        .default_for
        .contains(&"Container".to_string()));
    assert!(v
        .category("basket")
        .unwrap()
        .region("contain_region")
        .unwrap()
        .default_for
        .contains(&"Container".to_string()));
    // Beyond LIBERO: kitchen, living-room and study objects.
    for c in [
        "cup", "glass", "spoon", "fork", "knife", "pan", "pot", "kettle", "sponge", "towel",
        "apple", "banana", "soda_can", "box", "bottle", "remote", "laptop", "pen", "notebook",
        "lamp", "vase",
    ] {
        assert!(
            v.category(c)
                .is_some_and(|d| !d.nouns.is_empty() && !d.types.is_empty()),
            "{c}"
        );
    }
    assert!(
        v.categories.len() >= 120,
        "{} categories",
        v.categories.len()
    );
}

/// Axis-aligned footprint (x0, y0, x1, y1) of an entity of `cat` placed at `c` with `yaw`.
fn footprint(o: &Value, cat: &str, c: [f64; 2], yaw: f64) -> [f64; 4] {
    let e = &o["categories"][cat];
    let (min, max) = (&e["bbox_min"], &e["bbox_max"]);
    if e["kind"] == "object" {
        // Objects spawn with a fixed rotation: their world extents, centred.
        let s = &e["bbox_at_spawn"];
        let (hx, hy) = (s[0].as_f64().unwrap() / 2.0, s[1].as_f64().unwrap() / 2.0);
        return [c[0] - hx, c[1] - hy, c[0] + hx, c[1] + hy];
    }
    let (cy, sy) = (yaw.cos(), yaw.sin());
    let mut out = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for x in [min[0].as_f64().unwrap(), max[0].as_f64().unwrap()] {
        for y in [min[1].as_f64().unwrap(), max[1].as_f64().unwrap()] {
            let (wx, wy) = (c[0] + cy * x - sy * y, c[1] + sy * x + cy * y);
            out = [
                out[0].min(wx),
                out[1].min(wy),
                out[2].max(wx),
                out[3].max(wy),
            ];
        }
    }
    out
}

fn layout(s: &Scene, o: &Value) -> Vec<(String, [f64; 4])> {
    let mut out = Vec::new();
    for e in s.entities() {
        let Some((_, a)) = s.initial_location(&e.name) else {
            continue;
        };
        let Some(r) = s.region(&a.args[1]) else {
            continue;
        };
        let Some(c) = r.centre() else { continue };
        let yaw = r.yaw.map(|y| (y[0] + y[1]) / 2.0).unwrap_or(0.0);
        out.push((e.name.clone(), footprint(o, &e.category, c, yaw)));
    }
    out
}

#[test]
fn default_scenes_are_laid_out_without_overlaps() {
    let o = objects();
    let std = stdlib::get();
    let kitchen = std.scene("kitchen").expect("the CLI's default scene");
    for need in [
        "porcelain_mug",
        "plate",
        "akita_black_bowl",
        "basket",
        "microwave",
        "flat_stove",
        "wooden_cabinet",
    ] {
        assert!(
            kitchen.entities().any(|e| e.category == need),
            "kitchen lacks a {need}"
        );
    }
    assert!(kitchen
        .init
        .iter()
        .any(|a| a.to_string() == "Turnoff(flat_stove_1)"));
    for d in ["top_region", "middle_region", "bottom_region"] {
        assert!(kitchen
            .init
            .iter()
            .any(|a| a.to_string() == format!("Close(wooden_cabinet_1_{d})")));
    }
    for s in &std.scenes {
        let fp = layout(s, &o);
        assert!(fp.len() >= 5, "{}: {fp:?}", s.id);
        for (n, f) in &fp {
            assert!(
                f[0] >= -0.5 && f[2] <= 0.5 && f[1] >= -0.6 && f[3] <= 0.6,
                "{}: {n} leaves the table: {f:?}",
                s.id
            );
        }
        for (i, (a, fa)) in fp.iter().enumerate() {
            for (b, fb) in &fp[i + 1..] {
                let overlap = fa[0] < fb[2] && fb[0] < fa[2] && fa[1] < fb[3] && fb[1] < fa[3];
                assert!(!overlap, "{}: {a} {fa:?} overlaps {b} {fb:?}", s.id);
            }
        }
        // Places to put things (table regions nothing starts in) are clear of everything.
        for r in s.regions.iter().filter(|r| !r.ranges.is_empty()) {
            if s.init.iter().any(|a| a.args.get(1) == Some(&r.name)) {
                continue;
            }
            for q in &r.ranges {
                for (n, f) in &fp {
                    let overlap = q[0] < f[2] && f[0] < q[2] && q[1] < f[3] && f[1] < q[3];
                    assert!(!overlap, "{}: place {} overlaps {n}", s.id, r.name);
                }
            }
        }
    }
}

/// The convention, derived from LIBERO's own names: a region called `<thing>_<dir>_region`
/// (or `table_<dir>`) lies in direction `dir` of the thing's (or the table's) centre:
/// right = +y, left = -y, front = +x, back = -x.
#[test]
fn spatial_convention_matches_libero_region_names() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/libero");
    let mut checked = 0;
    for suite in std::fs::read_dir(&root).unwrap() {
        let suite = suite.unwrap().path();
        if !suite.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&suite).unwrap() {
            let f = f.unwrap().path();
            let text = std::fs::read_to_string(&f).unwrap();
            let (s, _) = bddl::import(&text, Default::default(), "x");
            // Pairs: `<stem>_left_...` lies at smaller y than `<stem>_right_...`
            // (KITCHEN_SCENE8's two moka pot regions, LIVING_ROOM's plate regions).
            for a in &s.regions {
                let Some(ca) = a.centre() else { continue };
                if let Some(other) = a
                    .local
                    .contains("_left")
                    .then(|| a.local.replace("_left", "_right"))
                {
                    if let Some(cb) = s
                        .regions
                        .iter()
                        .find(|b| b.local == other && b.target == a.target)
                        .and_then(|b| b.centre())
                    {
                        assert!(
                            ca[1] < cb[1],
                            "{}: {} is not left of {}",
                            f.display(),
                            a.name,
                            other
                        );
                        checked += 1;
                    }
                }
            }
            for r in &s.regions {
                let Some(c) = r.centre() else { continue };
                let words: Vec<&str> = r.local.split('_').collect();
                let Some((i, dir)) = words.iter().enumerate().find_map(|(i, w)| {
                    ["left", "right", "front", "back"]
                        .contains(w)
                        .then_some((i, *w))
                }) else {
                    continue;
                };
                // The reference: the table's centre for `table_front`, else the place the
                // named thing starts in (`plate_left_region` -> the plate's init region,
                // `porcelain_mug_front_region` -> `porcelain_mug_init_region`).
                let stem = words[..i].join("_");
                let reference: Option<[f64; 2]> = if stem == "table" {
                    Some([0.0, 0.0])
                } else {
                    let e = s.entities().find(|e| {
                        e.category == stem
                            || e.category.ends_with(&stem)
                            || e.name.starts_with(&stem)
                    });
                    e.and_then(|e| s.initial_location(&e.name))
                        .and_then(|(_, a)| s.region(&a.args[1]))
                        .and_then(|x| x.centre())
                        .filter(|p| *p != c)
                };
                let Some(p) = reference else { continue };
                let d = [c[0] - p[0], c[1] - p[1]];
                let ok = match dir {
                    "right" => d[1] > 0.0,
                    "left" => d[1] < 0.0,
                    "front" => d[0] > 0.0,
                    _ => d[0] < 0.0,
                };
                assert!(
                    ok,
                    "{}: {} at {c:?} is not {dir} of {p:?}",
                    f.display(),
                    r.name
                );
                checked += 1;
            }
        }
    }
    eprintln!("{checked} direction-named regions agree with the convention");
    assert!(checked >= 12, "only {checked} regions checked");
}
