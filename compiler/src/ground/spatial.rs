//! Space: relations between things ("on the stove", "next to the plate", "between the
//! plate and the ramekin"), position words ("the left plate"), ordinals, and the region
//! that realises "`<relation> <reference>`" for `place_rel`.
//!
//! Every spatial judgement tries the scene's own names first, then geometry:
//! - **names**: LIBERO names the places it initialises things in after what they mean
//!   (`plate_left_region`, `next_to_box_region`, `between_plate_ramekin_region`,
//!   `stove_front_region`, `table_center`); a place whose name holds the direction word and
//!   a word naming the reference realises the relation;
//! - **geometry**: the centres of the places things start in, in the table's frame, read
//!   with the spatial convention below. Positions are compared only within one frame (one
//!   table).
//!
//! # Spatial convention
//!
//! Positions are the centres of the places things start in, in the frame of the table the
//! region targets (x, y in metres). LIBERO's robot stands at the table's -x end and looks
//! along +x; its instructions were written looking at the agentview camera, which faces
//! the robot from the +x end. Hence: **right = +y, left = -y, front = +x (towards the
//! camera), back / behind = -x (towards the robot)**; "middle" is nearest the candidates'
//! centroid (or the table's centre for "in the middle"); "top" and "bottom" only from names
//! (drawers). Derived from the data, and checked by
//! `stdlib_scene.rs::spatial_convention_matches_libero_region_names` over all 40 files (29
//! direction-named regions): `LIVING_ROOM_SCENE5` `plate_left_region` y -0.30 /
//! `plate_right_region` y +0.30; `KITCHEN_SCENE8` `moka_pot_right_init_region` y +0.25 vs
//! left y +0.05; `LIVING_ROOM_SCENE6` `plate_right_region` y +0.10 next to the plate at
//! y 0; `libero_spatial` `table_front` x +0.20 vs `table_center` x -0.075; `libero_goal`
//! `stove_front_region` x -0.05 vs the stove at x -0.41; `KITCHEN_SCENE6`
//! `porcelain_mug_front_region` x 0.0 vs the mug at x -0.10. Thresholds: level within
//! [`LEVEL`] (2 cm), "next to" by geometry within [`NEAR`] (0.3 m), "`<dir>` of" within
//! [`REL_REACH`] (0.4 m).

use super::candidates::Candidate;
use super::referents::{significant, RefKind, World};
use super::words::Dir;
use std::collections::BTreeSet;

/// Two positions closer than this along an axis are "level" (metres).
pub const LEVEL: f64 = 0.02;
/// "Next to" by geometry: at most this far (metres).
pub const NEAR: f64 = 0.3;
/// A place is "<dir> of" a reference by geometry if it is at most this far (metres).
pub const REL_REACH: f64 = 0.4;

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl<'a> World<'a> {
    /// True if `x` (where something starts) is one of `refs`, or a region of one of them.
    fn is_at(&self, x: &str, refs: &[String]) -> bool {
        refs.iter().any(|r| r == x)
            || self
                .scene
                .region(x)
                .is_some_and(|reg| refs.contains(&reg.target))
    }

    /// Same-frame positions of `a` and `b`.
    fn positions(&self, a: &str, b: &str) -> Option<([f64; 2], [f64; 2])> {
        let (fa, pa) = self.position(a)?;
        let (fb, pb) = self.position(b)?;
        (fa == fb).then_some((pa, pb))
    }

    /// Does the place `c` starts in (or `c` itself, for a table region) carry the name of
    /// one of `refs` and, if given, one of `dir_words`?
    fn named_after(&self, c: &str, refs: &[String], dir_words: &[&str]) -> bool {
        let pw = self.place_words_of(c);
        if pw.is_empty() {
            return false;
        }
        let dir_ok = dir_words.is_empty() || pw.iter().any(|p| dir_words.contains(&p.as_str()));
        dir_ok && refs.iter().any(|r| self.names_in(r, &pw).is_some())
    }
}

/// Keep the candidates standing in relation `rel` to (one of) each set of references.
/// `None` if the relation is not one grounding can evaluate.
pub fn filter_relation(
    w: &World,
    rel: &str,
    cands: &[Candidate],
    sets: &[Vec<String>],
) -> Option<Vec<Candidate>> {
    let refs: Vec<String> = sets.iter().flatten().cloned().collect();
    let out = match rel {
        "on" | "in" | "at" | "from" | "off" => located(w, rel, cands, &refs),
        // "the top layer of the drawer": the drawer may have resolved to the cabinet's
        // drawers, so the regions' owners count as the reference too.
        "of" => keep_if(
            w,
            cands,
            |n| {
                w.scene.region(n).is_some_and(|r| {
                    refs.iter()
                        .any(|x| *x == r.target || w.owner_or_self(x) == r.target)
                })
            },
            |n| format!("it is part of `{}`", w.owner_or_self(n)),
        ),
        "under" => keep_if(
            w,
            cands,
            |n| {
                refs.iter().any(|r| {
                    w.support(r).is_some_and(|s| {
                        s == n || w.scene.region(s).is_some_and(|reg| reg.target == n)
                    })
                })
            },
            |n| format!("something named starts on `{n}`"),
        ),
        "next_to" | "near" | "beside" => {
            let named = keep_if(
                w,
                cands,
                |n| w.place_words_of(n).contains("next") && w.named_after(n, &refs, &[]),
                |n| starts_in(w, n),
            );
            if !named.is_empty() {
                named
            } else {
                nearest(w, cands, &refs)
            }
        }
        "between" => between_refs(w, cands, sets, &refs),
        // "the button that controls the lamp": a control whose category drives one of the
        // references' categories.
        "drives" => keep_if(
            w,
            cands,
            |n| refs.iter().any(|r| drives(w, n, r)),
            |n| format!("`{n}` drives the device named"),
        ),
        // "turn on the bulb with the switch": the device the named control drives (what
        // the instrument works; a control that drives none of the candidates fits nothing).
        "with" => keep_if(
            w,
            cands,
            |n| refs.iter().any(|r| drives(w, r, n)),
            |n| format!("the control named drives `{n}`"),
        ),
        r => {
            let dir = Dir::of_relation(r)?;
            let named = keep_if(
                w,
                cands,
                |n| w.named_after(n, &refs, dir.name_words()),
                |n| starts_in(w, n),
            );
            if !named.is_empty() {
                named
            } else {
                keep_if(
                    w,
                    cands,
                    |n| refs.iter().any(|r| is_towards(w, n, r, dir)),
                    |_| format!("it starts {} of the reference", dir.word()),
                )
            }
        }
    };
    Some(out)
}

/// Does the control `control` drive `device` (its category's `drives` lists the device's)?
fn drives(w: &World, control: &str, device: &str) -> bool {
    let cat = |n: &str| w.scene.entity(n).map(|e| e.category.clone());
    let (Some(c), Some(d)) = (cat(control), cat(device)) else {
        return false;
    };
    w.vocab.category(&c).is_some_and(|c| c.drives.contains(&d))
}

/// The candidates whose name passes `pred`, each with the evidence `why` gives for it.
fn keep_if(
    w: &World,
    cands: &[Candidate],
    pred: impl Fn(&str) -> bool,
    why: impl Fn(&str) -> String,
) -> Vec<Candidate> {
    cands
        .iter()
        .filter(|c| pred(&w.refs[c.idx].name))
        .map(|c| {
            let mut c = c.clone();
            let n = w.refs[c.idx].name.clone();
            c.evidence.push(why(&n));
            c
        })
        .collect()
}

fn starts_in(w: &World, n: &str) -> String {
    format!("it starts in `{}`", w.support(n).unwrap_or(n))
}

/// `on`/`in` by the init atom (leniently either, if the strict reading keeps nothing);
/// `at`/`from` by any location.
fn located(w: &World, rel: &str, cands: &[Candidate], refs: &[String]) -> Vec<Candidate> {
    let loc_str = |n: &str| {
        w.location(n)
            .map(|(_, a)| a.to_string())
            .unwrap_or_default()
    };
    let strict_pred = match rel {
        "on" => Some("On"),
        "in" => Some("In"),
        _ => None,
    };
    let strict = keep_if(
        w,
        cands,
        |n| {
            w.location(n).is_some_and(|(_, a)| {
                strict_pred.is_none_or(|p| a.pred == p) && w.is_at(&a.args[1], refs)
            })
        },
        |n| format!("it starts there: `{}`", loc_str(n)),
    );
    if strict.is_empty() && strict_pred.is_some() {
        // "in the drawer" for something on it, and the other way round.
        keep_if(
            w,
            cands,
            |n| {
                w.location(n)
                    .is_some_and(|(_, a)| w.is_at(&a.args[1], refs))
            },
            |n| format!("it starts there: `{}`", loc_str(n)),
        )
    } else {
        strict
    }
}

/// "between A and B": by the names of the places things start in, else by geometry.
fn between_refs(
    w: &World,
    cands: &[Candidate],
    sets: &[Vec<String>],
    refs: &[String],
) -> Vec<Candidate> {
    let groups: Vec<Vec<String>> = if sets.len() >= 2 {
        sets.to_vec()
    } else {
        refs.iter().map(|r| vec![r.clone()]).collect()
    };
    if groups.len() < 2 {
        return vec![];
    }
    let named = keep_if(
        w,
        cands,
        |n| {
            w.place_words_of(n).contains("between")
                && groups.iter().all(|g| w.named_after(n, g, &[]))
        },
        |n| starts_in(w, n),
    );
    if !named.is_empty() {
        named
    } else {
        between(w, cands, &groups[0], &groups[1])
    }
}

/// `n` lies in direction `dir` of `r` (by geometry, within [`REL_REACH`]).
fn is_towards(w: &World, n: &str, r: &str, dir: Dir) -> bool {
    let (Some((pn, pr)), Some(ax)) = (w.positions(n, r), dir.axis()) else {
        return false;
    };
    let d = [pn[0] - pr[0], pn[1] - pr[1]];
    let along = d[0] * ax[0] + d[1] * ax[1];
    let across = (d[0] * ax[1] - d[1] * ax[0]).abs();
    along > LEVEL && along >= across && dist(pn, pr) <= REL_REACH
}

/// The candidate nearest to any reference, if it is within [`NEAR`] and clearly nearer
/// than the others.
fn nearest(w: &World, cands: &[Candidate], refs: &[String]) -> Vec<Candidate> {
    let mut ds: Vec<(f64, &Candidate)> = cands
        .iter()
        .filter_map(|c| {
            let n = &w.refs[c.idx].name;
            refs.iter()
                .filter(|r| *r != n)
                .filter_map(|r| w.positions(n, r).map(|(a, b)| dist(a, b)))
                .reduce(f64::min)
                .map(|d| (d, c))
        })
        .collect();
    ds.sort_by(|a, b| a.0.total_cmp(&b.0));
    match ds.as_slice() {
        [(d, c), rest @ ..] if *d <= NEAR && rest.first().is_none_or(|(d2, _)| d2 - d > LEVEL) => {
            let mut c = (*c).clone();
            c.evidence.push(format!("it is the nearest ({d:.2} m)"));
            vec![c]
        }
        _ => vec![],
    }
}

/// Candidates whose position lies between one of `a` and one of `b`.
fn between(w: &World, cands: &[Candidate], a: &[String], b: &[String]) -> Vec<Candidate> {
    let mut best: Vec<(f64, Candidate)> = Vec::new();
    for c in cands {
        let n = &w.refs[c.idx].name;
        for ra in a {
            for rb in b {
                let (Some((pn, pa)), Some((_, pb))) = (w.positions(n, ra), w.positions(n, rb))
                else {
                    continue;
                };
                let ab = [pb[0] - pa[0], pb[1] - pa[1]];
                let len2 = ab[0] * ab[0] + ab[1] * ab[1];
                if len2 < 1e-9 {
                    continue;
                }
                let t = ((pn[0] - pa[0]) * ab[0] + (pn[1] - pa[1]) * ab[1]) / len2;
                let off = ((pn[0] - pa[0]) * ab[1] - (pn[1] - pa[1]) * ab[0]).abs() / len2.sqrt();
                if (0.15..=0.85).contains(&t) && off <= 0.4 * len2.sqrt() {
                    let mut c = c.clone();
                    c.evidence
                        .push(format!("it lies between `{ra}` and `{rb}`"));
                    best.push((off, c));
                }
            }
        }
    }
    best.sort_by(|x, y| x.0.total_cmp(&y.0));
    best.dedup_by_key(|x| x.1.idx);
    match best.as_slice() {
        [(o, c), rest @ ..] if rest.first().is_none_or(|(o2, _)| o2 - o > LEVEL) => vec![c.clone()],
        _ => best.into_iter().map(|x| x.1).collect(),
    }
}

/// Keep the candidates a position word selects: those whose place is named with it (if
/// some but not all are), else the extreme one in that direction.
///
/// `absolute`: the word said where on the table ("the bowl in the middle"), not which of
/// the candidates ("the middle bowl"): "middle" is then the one nearest the table's centre.
pub fn select(
    w: &World,
    cands: &[Candidate],
    dir: Dir,
    word: &str,
    absolute: bool,
) -> Vec<Candidate> {
    let named: Vec<Candidate> = cands
        .iter()
        .filter(|c| {
            let n = &w.refs[c.idx].name;
            let mut pw = w.place_words_of(n);
            if w.refs[c.idx].kind == RefKind::SubRegion {
                pw.extend(significant(
                    &w.scene
                        .region(n)
                        .map(|r| r.local.clone())
                        .unwrap_or_default(),
                ));
            }
            pw.iter().any(|p| dir.name_words().contains(&p.as_str()))
        })
        .cloned()
        .map(|mut c| {
            c.evidence.push(format!(
                "`{word}`: its place is named so (`{}`)",
                w.support(&w.refs[c.idx].name)
                    .unwrap_or(&w.refs[c.idx].name)
            ));
            c
        })
        .collect();
    if !named.is_empty() && named.len() < cands.len() {
        return named;
    }
    let pos: Vec<Option<(String, [f64; 2])>> = cands
        .iter()
        .map(|c| w.position(&w.refs[c.idx].name))
        .collect();
    let frames: BTreeSet<&str> = pos.iter().flatten().map(|p| p.0.as_str()).collect();
    if pos.iter().any(Option::is_none) || frames.len() != 1 {
        return cands.to_vec();
    }
    let xy: Vec<[f64; 2]> = pos.into_iter().map(|p| p.expect("checked").1).collect();
    let pick = |i: usize, why: String| {
        let mut c = cands[i].clone();
        c.evidence.push(why);
        vec![c]
    };
    match dir.axis() {
        Some(ax) => {
            let score: Vec<f64> = xy.iter().map(|p| p[0] * ax[0] + p[1] * ax[1]).collect();
            let mut idx: Vec<usize> = (0..cands.len()).collect();
            idx.sort_by(|&a, &b| score[b].total_cmp(&score[a]));
            if score[idx[0]] - score[idx[1]] > LEVEL {
                pick(
                    idx[0],
                    format!(
                        "`{word}`: it is the {}most ({})",
                        dir.word(),
                        coord(xy[idx[0]])
                    ),
                )
            } else {
                cands.to_vec()
            }
        }
        None if dir == Dir::Middle && (cands.len() >= 3 || absolute) => {
            // The one nearest the centroid of all candidates (or the table's centre).
            let n = xy.len() as f64;
            let c = if absolute {
                [0.0, 0.0]
            } else {
                [
                    xy.iter().map(|p| p[0]).sum::<f64>() / n,
                    xy.iter().map(|p| p[1]).sum::<f64>() / n,
                ]
            };
            let mut idx: Vec<usize> = (0..cands.len()).collect();
            idx.sort_by(|&a, &b| dist(xy[a], c).total_cmp(&dist(xy[b], c)));
            if dist(xy[idx[1]], c) - dist(xy[idx[0]], c) > LEVEL {
                pick(
                    idx[0],
                    format!("`{word}`: it is in the middle ({})", coord(xy[idx[0]])),
                )
            } else {
                cands.to_vec()
            }
        }
        None => cands.to_vec(),
    }
}

fn coord(p: [f64; 2]) -> String {
    format!("x {:.2}, y {:.2}", p[0], p[1])
}

/// Order candidates from the left (-y) to the right, then back to front; declaration
/// order when positions are unknown.
pub fn order_left_to_right(w: &World, cands: &mut [Candidate]) {
    let pos: Vec<Option<[f64; 2]>> = cands
        .iter()
        .map(|c| w.position(&w.refs[c.idx].name).map(|p| p.1))
        .collect();
    if pos.iter().all(Option::is_some) {
        let mut z: Vec<(Candidate, [f64; 2])> = cands
            .iter()
            .cloned()
            .zip(pos.into_iter().map(|p| p.expect("checked")))
            .collect();
        z.sort_by(|a, b| {
            a.1[1]
                .total_cmp(&b.1[1])
                .then(a.1[0].total_cmp(&b.1[0]))
                .then(a.0.idx.cmp(&b.0.idx))
        });
        for (slot, (c, _)) in cands.iter_mut().zip(z) {
            *slot = c;
        }
    } else {
        cands.sort_by_key(|c| c.idx);
    }
}

/// The table region that realises "<rel> <reference>" (`place_rel`'s target): one whose
/// name holds the direction and names the reference, else the nearest free region in that
/// direction. Returns the region and how it was found.
pub fn region_for(w: &World, rel: &str, reference: &str) -> Result<(String, String), Vec<String>> {
    let dir_words: Vec<&str> = match rel {
        "next_to" => vec!["next"],
        r => match Dir::of_relation(r) {
            Some(d) => d.name_words().to_vec(),
            None => return Err(vec![]),
        },
    };
    let refs = vec![reference.to_string()];
    let regions: Vec<&str> = w
        .refs
        .iter()
        .filter(|r| r.kind == RefKind::TableRegion)
        .map(|r| r.name.as_str())
        .collect();
    let occupied: BTreeSet<&str> = w
        .scene
        .init
        .iter()
        .filter(|a| a.args.len() == 2)
        .map(|a| a.args[1].as_str())
        .collect();
    let named: Vec<&str> = regions
        .iter()
        .copied()
        .filter(|r| w.named_after(r, &refs, &dir_words))
        .collect();
    let free_named: Vec<&str> = named
        .iter()
        .copied()
        .filter(|r| !occupied.contains(r))
        .collect();
    let pick = if free_named.len() == 1 {
        Some(free_named[0])
    } else if named.len() == 1 {
        Some(named[0])
    } else {
        None
    };
    if let Some(r) = pick {
        return Ok((r.to_string(), format!("the place `{r}` is named for it")));
    }
    if !named.is_empty() {
        return Err(named.into_iter().map(str::to_string).collect());
    }
    // Geometry: free regions in that direction, nearest first.
    let Some(dir) = Dir::of_relation(rel) else {
        // next_to: the nearest free region.
        let mut ds: Vec<(f64, &str)> = regions
            .iter()
            .copied()
            .filter(|r| !occupied.contains(r))
            .filter_map(|r| w.positions(r, reference).map(|(a, b)| (dist(a, b), r)))
            .filter(|(d, _)| *d <= NEAR)
            .collect();
        ds.sort_by(|a, b| a.0.total_cmp(&b.0));
        return match ds.first() {
            Some((d, r)) => Ok((
                r.to_string(),
                format!("the nearest free place ({d:.2} m away)"),
            )),
            None => Err(vec![]),
        };
    };
    let mut ds: Vec<(f64, &str)> = regions
        .iter()
        .copied()
        .filter(|r| !occupied.contains(r) && is_towards(w, r, reference, dir))
        .filter_map(|r| w.positions(r, reference).map(|(a, b)| (dist(a, b), r)))
        .collect();
    ds.sort_by(|a, b| a.0.total_cmp(&b.0));
    match ds.first() {
        Some((d, r)) => Ok((
            r.to_string(),
            format!("the nearest free place {} of it ({d:.2} m)", dir.word()),
        )),
        None => Err(vec![]),
    }
}

/// Words that would single out `c` among `others` ("left", "red", "on the stove"):
/// `(word to put before the noun, phrase to put after the noun phrase)`.
pub fn distinguishing(
    w: &World,
    c: usize,
    others: &[usize],
    said: &[String],
) -> Option<(Option<String>, Option<String>)> {
    let me = &w.refs[c];
    // A colour or attribute only it has.
    for a in me.colours.iter().chain(me.attrs.iter()) {
        if said.contains(a) || me.nouns.iter().any(|n| n.head.contains(a)) {
            continue;
        }
        if others.iter().all(|&o| !w.refs[o].attrs.contains(a)) && w.words.is_colour(a) {
            return Some((Some(a.clone()), None));
        }
    }
    // A position word its place is named with, or an extreme position.
    let own_words = |o: usize| {
        let r = &w.refs[o];
        let mut p = w.place_words_of(&r.name);
        if r.kind == RefKind::SubRegion {
            let local = w
                .scene
                .region(&r.name)
                .map(|x| x.local.clone())
                .unwrap_or_default();
            p.extend(significant(&local));
        }
        p
    };
    let my_place = own_words(c);
    for d in Dir::ALL {
        let word = d.word();
        if my_place.contains(word) && others.iter().all(|&o| !own_words(o).contains(word)) {
            return Some((Some(word.to_string()), None));
        }
    }
    // Where it starts, if that is a thing (not a table place) and unique.
    if let Some(s) = w.support(&me.name) {
        let owner = w.owner_or_self(s);
        let is_place = w.scene.region(s).is_some_and(|r| !r.ranges.is_empty());
        let others_there = others.iter().any(|&o| {
            w.support(&w.refs[o].name).map(|x| w.owner_or_self(x)) == Some(owner.clone())
        });
        if !is_place && !others_there {
            if let Some(o) = w.get(&owner) {
                let prep = w
                    .location(&me.name)
                    .map(|(_, a)| if a.pred == "In" { "in" } else { "on" })
                    .unwrap_or("on");
                return Some((None, Some(format!("{prep} the {}", o.noun()))));
            }
        }
    }
    if let Some((f, p)) = w.position(&me.name) {
        let ops: Vec<Option<[f64; 2]>> = others
            .iter()
            .map(|&o| {
                w.position(&w.refs[o].name)
                    .filter(|(fo, _)| *fo == f)
                    .map(|x| x.1)
            })
            .collect();
        if ops.iter().all(Option::is_some) && !ops.is_empty() {
            let ops: Vec<[f64; 2]> = ops.into_iter().map(|x| x.expect("checked")).collect();
            for d in [Dir::Left, Dir::Right, Dir::Front, Dir::Back] {
                let ax = d.axis().expect("horizontal");
                let s = p[0] * ax[0] + p[1] * ax[1];
                if ops
                    .iter()
                    .all(|q| s - (q[0] * ax[0] + q[1] * ax[1]) > LEVEL)
                {
                    return Some((Some(d.word().to_string()), None));
                }
            }
        }
    }
    // An attribute only it has (not a colour).
    for a in &me.attrs {
        if said.contains(a)
            || me.nouns.iter().any(|n| n.head.contains(a))
            || a.chars().all(|c| c.is_ascii_digit())
        {
            continue;
        }
        if others.iter().all(|&o| !w.refs[o].attrs.contains(a)) {
            return Some((Some(a.clone()), None));
        }
    }
    None
}

/// True for the relation keywords a region can realise (`place_rel`'s relations).
pub fn region_for_relation(k: &str) -> bool {
    k == "next_to" || Dir::of_relation(k).is_some()
}
