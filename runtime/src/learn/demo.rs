//! Demonstrations recorded by `nsvlac demos` and read by `nsvlac train`.
//!
//! # On-disk format (`*.nsvdemo`, one episode per file)
//!
//! ```text
//! magic      8 bytes   "NSVDEMO1"
//! hlen       u32 LE    length of the header in bytes
//! header     hlen bytes UTF-8 JSON: DemoHeader (suite, task, instruction, plan, seed,
//!                      success, steps, the entities' names/categories/fixture flags and
//!                      joint counts, the record layout, and an FNV-1a-64 checksum of the
//!                      payload)
//! payload    steps x record_len f32 LE    one record per control step:
//!              proprio   ee_pos(3) ee_quat(4) gripper(1) joints(7)
//!              objects   per entity: pos(3) quat(4) rel_pos(3) rel_quat(4) joints(k)
//!              action(7) executed(7)
//!            steps x u32 LE               the active primitive of each step
//! ```
//!
//! The file length must match the header exactly; truncation, a wrong magic, a bad
//! checksum or an inconsistent layout is an `E0906` diagnostic. Files are written
//! atomically (temporary file, then rename).

use crate::obs::{Action, ObjectObs, Observation, Proprio, ACTION_DIM, ARM_DOF};
use nsvla_compiler::diag::{Code, Diagnostic};
use nsvla_compiler::ir::Plan;
use nsvla_support::hash::fnv1a;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One control step of a demonstration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemoStep {
    pub obs: Observation,
    /// The expert's clean action (the training target).
    pub action: Action,
    /// The action actually executed (with injected noise, DART-style); equals `action`
    /// when no noise was injected.
    pub executed: Action,
    /// Index into `plan.steps` of the active primitive.
    pub primitive: usize,
}

/// One recorded episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Suite (directory) and task (scene id) names.
    pub suite: String,
    pub task: String,
    pub instruction: String,
    pub plan: Plan,
    pub seed: u64,
    pub success: bool,
    pub steps: Vec<DemoStep>,
}

pub const MAGIC: &[u8; 8] = b"NSVDEMO1";
pub const EXTENSION: &str = "nsvdemo";
/// Floats per step outside the objects: proprio (15) + action (7) + executed (7).
const FIXED: usize = 3 + 4 + 1 + ARM_DOF + 2 * ACTION_DIM;

/// The JSON header of a demonstration file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemoHeader {
    pub format: String,
    pub suite: String,
    pub task: String,
    pub instruction: String,
    pub plan: Plan,
    pub seed: u64,
    pub success: bool,
    pub steps: usize,
    pub entities: Vec<EntityHeader>,
    /// Floats per step record.
    pub record_len: usize,
    /// FNV-1a 64 of the payload, hex.
    pub checksum: String,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EntityHeader {
    pub name: String,
    pub category: String,
    pub fixture: bool,
    pub joints: usize,
}

fn bad(path: &Path, why: impl Into<String>) -> Diagnostic {
    Diagnostic::new(
        Code::DemoFormat,
        format!(
            "`{}` is not a valid demonstration: {}",
            path.display(),
            why.into()
        ),
    )
    .with_help("demonstrations are written by `nsvlac demos`; re-record the file")
}

/// Encode an episode.
pub fn encode(ep: &Episode) -> Result<Vec<u8>, String> {
    let first = ep.steps.first().map(|s| &s.obs);
    let entities: Vec<EntityHeader> = first
        .map(|o| {
            o.objects
                .iter()
                .map(|x| EntityHeader {
                    name: x.name.clone(),
                    category: x.category.clone(),
                    fixture: x.fixture,
                    joints: x.joints.len(),
                })
                .collect()
        })
        .unwrap_or_default();
    let record_len = FIXED + entities.iter().map(|e| 14 + e.joints).sum::<usize>();
    let mut payload = Vec::with_capacity(ep.steps.len() * (record_len * 4 + 4));
    let put = |v: f32, payload: &mut Vec<u8>| payload.extend_from_slice(&v.to_le_bytes());
    for (k, s) in ep.steps.iter().enumerate() {
        let o = &s.obs;
        if o.objects.len() != entities.len() {
            return Err(format!(
                "step {k} has {} entities, the first step {}",
                o.objects.len(),
                entities.len()
            ));
        }
        let p = &o.proprio;
        for v in p
            .ee_pos
            .iter()
            .chain(p.ee_quat.iter())
            .chain(std::iter::once(&p.gripper))
            .chain(p.joints.iter())
        {
            put(*v, &mut payload);
        }
        for (x, e) in o.objects.iter().zip(&entities) {
            if x.joints.len() != e.joints || x.name != e.name {
                return Err(format!("step {k}: entity `{}` changed its layout", x.name));
            }
            for v in x
                .pos
                .iter()
                .chain(x.quat.iter())
                .chain(x.rel_pos.iter())
                .chain(x.rel_quat.iter())
                .chain(x.joints.iter())
            {
                put(*v, &mut payload);
            }
        }
        for v in s.action.iter().chain(s.executed.iter()) {
            put(*v, &mut payload);
        }
    }
    for s in &ep.steps {
        payload.extend_from_slice(&(s.primitive as u32).to_le_bytes());
    }
    let header = DemoHeader {
        format: "nsvla.demo/1".into(),
        suite: ep.suite.clone(),
        task: ep.task.clone(),
        instruction: ep.instruction.clone(),
        plan: ep.plan.clone(),
        seed: ep.seed,
        success: ep.success,
        steps: ep.steps.len(),
        entities,
        record_len,
        checksum: format!("{:016x}", fnv1a(&payload)),
    };
    let h = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(12 + h.len() + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decode an episode (`path` only names it in diagnostics).
pub fn decode(bytes: &[u8], path: &Path) -> Result<Episode, Diagnostic> {
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(bad(path, "wrong magic number (expected NSVDEMO1)"));
    }
    let hlen = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    let hend = 12usize
        .checked_add(hlen)
        .filter(|e| *e <= bytes.len())
        .ok_or_else(|| bad(path, "the header is truncated"))?;
    let header: DemoHeader = serde_json::from_slice(&bytes[12..hend])
        .map_err(|e| bad(path, format!("malformed header: {e}")))?;
    let want_len = FIXED + header.entities.iter().map(|e| 14 + e.joints).sum::<usize>();
    if header.record_len != want_len {
        return Err(bad(
            path,
            format!(
                "record length {} does not match the entity layout ({want_len})",
                header.record_len
            ),
        ));
    }
    let payload = &bytes[hend..];
    let expect = header
        .steps
        .checked_mul(header.record_len * 4 + 4)
        .ok_or_else(|| bad(path, "absurd step count"))?;
    if payload.len() != expect {
        return Err(bad(
            path,
            format!(
                "payload is {} bytes, the header announces {expect}",
                payload.len()
            ),
        ));
    }
    if format!("{:016x}", fnv1a(payload)) != header.checksum {
        return Err(bad(path, "checksum mismatch (corrupt file)"));
    }
    let f = |i: usize| {
        f32::from_le_bytes([
            payload[4 * i],
            payload[4 * i + 1],
            payload[4 * i + 2],
            payload[4 * i + 3],
        ])
    };
    let mut steps = Vec::with_capacity(header.steps);
    let prim_base = header.steps * header.record_len * 4;
    for k in 0..header.steps {
        let mut i = k * header.record_len;
        let mut take = |n: usize| {
            let v: Vec<f32> = (i..i + n).map(f).collect();
            i += n;
            v
        };
        let ee_pos = take(3);
        let ee_quat = take(4);
        let gripper = take(1)[0];
        let joints = take(ARM_DOF);
        let proprio = Proprio {
            ee_pos: [ee_pos[0], ee_pos[1], ee_pos[2]],
            ee_quat: [ee_quat[0], ee_quat[1], ee_quat[2], ee_quat[3]],
            gripper,
            joints: joints.try_into().map_err(|_| bad(path, "joint count"))?,
        };
        let mut objects = Vec::with_capacity(header.entities.len());
        for e in &header.entities {
            let v = take(14 + e.joints);
            objects.push(ObjectObs {
                name: e.name.clone(),
                category: e.category.clone(),
                fixture: e.fixture,
                pos: [v[0], v[1], v[2]],
                quat: [v[3], v[4], v[5], v[6]],
                rel_pos: [v[7], v[8], v[9]],
                rel_quat: [v[10], v[11], v[12], v[13]],
                joints: v[14..].to_vec(),
            });
        }
        let a = take(ACTION_DIM);
        let x = take(ACTION_DIM);
        let o = prim_base + 4 * k;
        let primitive =
            u32::from_le_bytes([payload[o], payload[o + 1], payload[o + 2], payload[o + 3]])
                as usize;
        if primitive >= header.plan.steps.len().max(1) {
            return Err(bad(
                path,
                format!(
                    "step {k} points at primitive {primitive}, the plan has {}",
                    header.plan.steps.len()
                ),
            ));
        }
        steps.push(DemoStep {
            obs: Observation {
                step: k as u32,
                proprio,
                objects,
            },
            action: a.try_into().map_err(|_| bad(path, "action size"))?,
            executed: x.try_into().map_err(|_| bad(path, "action size"))?,
            primitive,
        });
    }
    Ok(Episode {
        suite: header.suite,
        task: header.task,
        instruction: header.instruction,
        plan: header.plan,
        seed: header.seed,
        success: header.success,
        steps,
    })
}

/// The file name of an episode: `<suite>__<task>__s<seed>.nsvdemo`.
pub fn file_name(ep: &Episode) -> String {
    let clean = |s: &str| {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect::<String>()
    };
    format!(
        "{}__{}__s{}.{EXTENSION}",
        clean(&ep.suite),
        clean(&ep.task),
        ep.seed
    )
}

fn encoded(ep: &Episode) -> Result<Vec<u8>, Diagnostic> {
    encode(ep).map_err(|e| {
        Diagnostic::new(
            Code::DemoFormat,
            format!("cannot encode episode {} seed {}: {e}", ep.task, ep.seed),
        )
    })
}

/// Stages an episode into the demonstration set being written by `w` (see
/// [`crate::files::begin_set`]); returns its file name.
pub fn stage(w: &nsvla_support::unit::Writer, ep: &Episode) -> Result<String, Diagnostic> {
    let name = file_name(ep);
    crate::files::stage(w, &name, &encoded(ep)?)?;
    Ok(name)
}

/// Write a lone episode into `dir` atomically; returns the file's path.
pub fn write(dir: &Path, ep: &Episode) -> Result<PathBuf, Diagnostic> {
    let bytes = encoded(ep)?;
    std::fs::create_dir_all(dir).map_err(|e| {
        Diagnostic::new(
            Code::IoWrite,
            format!("cannot create `{}`: {e}", dir.display()),
        )
    })?;
    let path = dir.join(file_name(ep));
    crate::files::write_atomic(&path, &bytes)?;
    Ok(path)
}

/// Read one demonstration file.
pub fn read(path: &Path) -> Result<Episode, Diagnostic> {
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostic::new(
            Code::IoRead,
            format!("cannot read `{}`: {e}", path.display()),
        )
    })?;
    decode(&bytes, path)
}

/// Read every `*.nsvdemo` file of `dir` (sorted by name). Other files are ignored.
pub fn read_dir(dir: &Path) -> Result<Vec<Episode>, Diagnostic> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        Diagnostic::new(
            Code::IoRead,
            format!("cannot read the directory `{}`: {e}", dir.display()),
        )
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == EXTENSION))
        .collect();
    paths.sort();
    paths.iter().map(|p| read(p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nsvla_compiler::ir::{Plan, Step, VERSION};

    fn episode(steps: usize) -> Episode {
        let plan = Plan {
            version: VERSION.into(),
            instruction: "pick the bowl".into(),
            scene: "s".into(),
            steps: vec![Step {
                op: "pick".into(),
                args: Default::default(),
                span: None,
                pre: vec![],
                effects: vec![],
                inserted: None,
            }],
            goal: vec![],
            goal_from_scene: vec![],
            diagnostics: vec![],
        };
        let obj = |k: usize| ObjectObs {
            name: "drawer".into(),
            category: "wooden_cabinet".into(),
            fixture: true,
            pos: [k as f32, 1.0, 2.0],
            quat: [0.0, 0.0, 0.0, 1.0],
            rel_pos: [0.1, 0.2, 0.3],
            rel_quat: [0.0, 0.0, 0.0, 1.0],
            joints: vec![0.01, -0.02, 0.03],
        };
        Episode {
            suite: "libero_goal".into(),
            task: "t".into(),
            instruction: "pick the bowl".into(),
            plan,
            seed: 7,
            success: true,
            steps: (0..steps)
                .map(|k| DemoStep {
                    obs: Observation {
                        step: k as u32,
                        proprio: Proprio {
                            ee_pos: [0.5, 0.0, 1.0],
                            ee_quat: [1.0, 0.0, 0.0, 0.0],
                            gripper: 0.04,
                            joints: [0.1; 7],
                        },
                        objects: vec![obj(k)],
                    },
                    action: [0.1, -0.2, 0.3, 0.0, 0.0, 0.5, 1.0],
                    executed: [0.11, -0.2, 0.3, 0.0, 0.0, 0.5, 1.0],
                    primitive: 0,
                })
                .collect(),
        }
    }

    #[test]
    fn round_trip_bit_for_bit() {
        let ep = episode(5);
        let bytes = encode(&ep).unwrap();
        let back = decode(&bytes, Path::new("x")).unwrap();
        assert_eq!(back, ep);
    }

    #[test]
    fn corruption_is_a_diagnostic() {
        let ep = episode(3);
        let bytes = encode(&ep).unwrap();
        let truncated = &bytes[..bytes.len() - 3];
        assert_eq!(
            decode(truncated, Path::new("x")).unwrap_err().code,
            Code::DemoFormat
        );
        let mut flipped = bytes.clone();
        let n = flipped.len();
        flipped[n - 20] ^= 0x40;
        assert_eq!(
            decode(&flipped, Path::new("x")).unwrap_err().code,
            Code::DemoFormat
        );
        assert_eq!(
            decode(b"garbage!garbage!", Path::new("x"))
                .unwrap_err()
                .code,
            Code::DemoFormat
        );
    }
}
