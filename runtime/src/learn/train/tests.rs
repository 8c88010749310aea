//! Tests of the training pipeline on the synthetic toy world ([`crate::policy::toy`]).

use super::split::block_is_heldout;
use super::*;
use crate::control::Controller;
use crate::obs::ACTION_DIM;
use crate::policy::checkpoint;
use crate::policy::controller::NsController;
use crate::policy::features::{ArchConfig, Featurizer, OpVocab};
use crate::policy::toy::{self, ToyWorld};
use nsvla_support::hash::fnv1a;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub(crate) fn tiny(variant: Variant, epochs: usize) -> TrainConfig {
    TrainConfig {
        arch: ArchConfig {
            variant,
            horizon: 4,
            top_k: 3,
            flat_k: 3,
            d_embed: 64,
            solver_hidden: 64,
            solver_blocks: 1,
            cls_hidden: 32,
            ..Default::default()
        },
        epochs,
        batch_size: 64,
        lr: 3e-3,
        eval_every: 5,
        ..Default::default()
    }
}

/// The featurizer of `cfg` over `enc` and `vocab`.
fn toy_featurizer<'a>(
    enc: &'a crate::policy::encode::ObjectCentricEncoder,
    cfg: &'a TrainConfig,
    vocab: &'a OpVocab,
) -> Featurizer<'a> {
    Featurizer {
        encoder: enc,
        arch: &cfg.arch,
        vocab,
    }
}

fn demos(n: u64) -> Vec<Episode> {
    (0..n).map(|s| ToyWorld::demo(s, 200)).collect()
}

fn opts(dir: &Path) -> TrainOptions {
    TrainOptions {
        out: dir.to_path_buf(),
        resume: false,
        progress: false,
        threads: 2,
        stop_after: None,
        force: false,
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsvla-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn window_supervision_labels_both_sides_of_each_boundary() {
    let ep = ToyWorld::demo(3, 200);
    let enc = crate::policy::encode::ObjectCentricEncoder::default();
    let vocab = OpVocab::new(["pick", "place_on"]);
    for negatives in [Negatives::All, Negatives::Window] {
        let cfg = TrainConfig {
            negatives,
            ..tiny(Variant::NsVla, 1)
        };
        let f = Featurizer {
            encoder: &enc,
            arch: &cfg.arch,
            vocab: &vocab,
        };
        let rows = episode_rows(&f, &cfg, &ep, StepSelection::All);
        let boundary = ep.steps.iter().position(|s| s.primitive == 1).unwrap();
        let win = cfg.window * cfg.arch.horizon;
        let pos = rows.cls_y.iter().filter(|&&y| y == 1).count();
        let neg = rows.cls_y.iter().filter(|&&y| y == 0).count();
        assert_eq!(
            pos,
            win.min(ep.steps.len() - boundary),
            "advance rows: the first w·H steps after the boundary"
        );
        match negatives {
            Negatives::All => assert_eq!(neg, boundary),
            Negatives::Window => assert_eq!(neg, win.min(boundary)),
        }
        assert_eq!(
            rows.solver_x.len() / f.solver_layout().width(),
            ep.steps.len()
        );
        // Chunk targets past the end are masked.
        let masked = rows.solver_mask.iter().filter(|&&m| m == 0.0).count();
        assert_eq!(masked, ACTION_DIM * (1..cfg.arch.horizon).sum::<usize>());
    }
}

#[test]
fn class_weights_balance_pairs() {
    let w = class_weights(&[1, 1, 1, 2], &[0, 0, 1, 0]);
    let s0: f32 = w[..2].iter().sum();
    assert!(
        (s0 - w[2]).abs() < 1e-6 && (w[2] - w[3]).abs() < 1e-6,
        "{w:?}"
    );
    assert!((w.iter().sum::<f32>() / 4.0 - 1.0).abs() < 1e-6);
}

#[test]
fn split_holds_out_the_next_demo_of_each_task() {
    let eps = demos(3);
    let s = split(&eps, 1, 0.1);
    assert_eq!(s.train.len(), 1);
    assert_eq!(s.train[0].seed, 0);
    assert_eq!(s.heldout.len(), 1);
    assert_eq!(s.heldout[0].seed, 1);
    assert!(!s.block_heldout);
    let s = split(&eps[..1], 1, 0.1);
    assert!(s.heldout.is_empty() && s.block_heldout);
}

/// End to end on the synthetic world: training lowers the losses, the pointer follows
/// held-out demonstrations, the checkpoint reloads to the same decisions, and the
/// learned controller solves unseen initial states.
#[test]
fn learns_the_toy_task_end_to_end() {
    let dir = tmp("e2e");
    let eps: Vec<Episode> = (0..40).map(|s| ToyWorld::demo_noisy(s, 300, 0.1)).collect();
    let cfg = TrainConfig {
        shots: 36,
        ..tiny(Variant::NsVla, 40)
    };
    let r = train(&eps, &cfg, &opts(&dir)).unwrap();
    let log: Vec<LogLine> = std::fs::read_to_string(dir.join(LOG_FILE))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(log.len(), 8);
    assert!(
        log.last().unwrap().train_solver_l2 < 0.7 * log[0].train_solver_l2,
        "{log:?}"
    );
    let acc = log.last().unwrap().heldout_pointer_acc.unwrap();
    assert!(acc > 0.85, "held-out pointer accuracy {acc}");
    assert!(r.best_heldout_solver_l2.is_some());
    let policy = Arc::new(checkpoint::load(&dir).unwrap());
    let mut wins = 0;
    for seed in 1000..1010 {
        let mut c = NsController::new(policy.clone());
        let (ok, _, trace) = toy::rollout(&mut c, seed, 150);
        assert!(trace.windows(2).all(|w| w[1] >= w[0] && w[1] - w[0] <= 1));
        wins += ok as usize;
    }
    // An untrained policy solves none; this configuration solved 14/20 when written.
    assert!(
        wins >= 5,
        "learned controller solved {wins}/10 unseen toy episodes"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn same_seed_same_bytes_and_resume_continues_exactly() {
    let eps = demos(3);
    let cfg = tiny(Variant::NsVla, 10);
    let (a, b, c) = (tmp("det-a"), tmp("det-b"), tmp("det-c"));
    train(&eps, &cfg, &opts(&a)).unwrap();
    train(&eps, &cfg, &opts(&b)).unwrap();
    let bytes = |d: &Path, f: &str| fnv1a(&std::fs::read(d.join(f)).unwrap());
    assert_eq!(bytes(&a, "last.safetensors"), bytes(&b, "last.safetensors"));
    assert_eq!(
        bytes(&a, "model.safetensors"),
        bytes(&b, "model.safetensors")
    );
    // 5 epochs, then resume to 10: identical to the uninterrupted run.
    train(
        &eps,
        &cfg,
        &TrainOptions {
            stop_after: Some(5),
            ..opts(&c)
        },
    )
    .unwrap();
    assert_ne!(bytes(&a, "last.safetensors"), bytes(&c, "last.safetensors"));
    train(
        &eps,
        &cfg,
        &TrainOptions {
            resume: true,
            ..opts(&c)
        },
    )
    .unwrap();
    assert_eq!(bytes(&a, "last.safetensors"), bytes(&c, "last.safetensors"));
    // Another seed, other weights.
    let d = tmp("det-d");
    train(
        &eps,
        &TrainConfig {
            seed: 1,
            ..cfg.clone()
        },
        &opts(&d),
    )
    .unwrap();
    assert_ne!(bytes(&a, "last.safetensors"), bytes(&d, "last.safetensors"));
    // Resuming with another configuration is refused.
    let e = train(
        &eps,
        &TrainConfig {
            lr: 1e-4,
            ..cfg.clone()
        },
        &TrainOptions {
            resume: true,
            ..opts(&c)
        },
    )
    .err()
    .unwrap();
    assert_eq!(e.code, Code::CheckpointMismatch);
    for d in [a, b, c, d] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn corrupt_and_mismatched_checkpoints_are_diagnosed() {
    let dir = tmp("corrupt");
    train(&demos(2), &tiny(Variant::Flat, 5), &opts(&dir)).unwrap();
    assert!(checkpoint::load(&dir).is_ok());
    let model = dir.join("model.safetensors");
    let good = std::fs::read(&model).unwrap();
    // Truncated weights.
    std::fs::write(&model, &good[..good.len() / 2]).unwrap();
    assert_eq!(
        checkpoint::load(&dir).err().unwrap().code,
        Code::CheckpointCorrupt
    );
    // Valid weights of the same architecture from another run: the hash does not match.
    let other = tmp("corrupt-other");
    train(
        &demos(2),
        &TrainConfig {
            seed: 7,
            ..tiny(Variant::Flat, 5)
        },
        &opts(&other),
    )
    .unwrap();
    std::fs::copy(other.join("model.safetensors"), &model).unwrap();
    let _ = std::fs::remove_dir_all(&other);
    assert_eq!(
        checkpoint::load(&dir).err().unwrap().code,
        Code::CheckpointMismatch
    );
    let cfg = checkpoint::read_config(&dir.join("config.json")).unwrap();
    // Weights of another architecture under a matching hash.
    std::fs::write(&model, &good).unwrap();
    let mut wrong = cfg.clone();
    wrong.arch.d_embed = 32;
    checkpoint::write_config(&dir, "config.json", &wrong).unwrap();
    let e = checkpoint::load(&dir).err().unwrap();
    assert_eq!(e.code, Code::CheckpointMismatch);
    assert!(e.notes.iter().any(|n| n.contains("shape")), "{e:?}");
    // Garbage config, missing directory.
    std::fs::write(dir.join("config.json"), "{not json").unwrap();
    assert_eq!(
        checkpoint::load(&dir).err().unwrap().code,
        Code::CheckpointCorrupt
    );
    assert_eq!(
        checkpoint::load(&dir.join("nope")).err().unwrap().code,
        Code::CheckpointRead
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_demo_files_are_diagnosed() {
    let dir = tmp("demos");
    std::fs::create_dir_all(&dir).unwrap();
    assert_eq!(load_demos(&dir).err().unwrap().code, Code::DemosMissing);
    let ep = ToyWorld::demo(0, 200);
    std::fs::write(dir.join("a.json"), serde_json::to_string(&ep).unwrap()).unwrap();
    let (eps, _) = load_demos(&dir).unwrap();
    assert_eq!(eps, vec![ep]);
    std::fs::write(dir.join("b.jsonl"), "{\"suite\": 3}\n").unwrap();
    let e = load_demos(&dir).err().unwrap();
    assert_eq!(e.code, Code::DemosInvalid);
    assert!(e.notes[0].starts_with("line 1"), "{e:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn recorded_nsvdemo_files_are_read_and_corrupt_ones_diagnosed() {
    let dir = tmp("nsvdemo");
    let ep = ToyWorld::demo(3, 200);
    let path = crate::learn::demo::write(&dir, &ep).unwrap();
    std::fs::write(dir.join("index.json"), "{\"format\": \"nsvla.demo/1\"}").unwrap();
    let (eps, _) = load_demos(&dir).unwrap();
    assert_eq!(eps, vec![ep]);
    let mut bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    bytes[n - 5] ^= 0x10;
    std::fs::write(&path, bytes).unwrap();
    assert_eq!(load_demos(&dir).err().unwrap().code, Code::DemoFormat);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn held_out_blocks_reach_short_episodes_at_the_requested_rate() {
    // 48-step episodes (6 chunks of 8): about 60 % hold a block out, 10 % of all blocks.
    let (mut with, mut held, mut total) = (0, 0, 0);
    for key in 0..1000u64 {
        let k = fnv1a(&key.to_le_bytes());
        let n = (0..48).filter(|&t| block_is_heldout(t, 8, k, 0.1)).count();
        assert_eq!(n % 8, 0, "blocks are whole chunks");
        with += (n > 0) as usize;
        held += n;
        total += 48;
    }
    assert!(
        (500..700).contains(&with),
        "{with} of 1000 episodes hold a block out"
    );
    let rate = held as f64 / total as f64;
    assert!((0.08..0.12).contains(&rate), "held-out rate {rate}");
}

#[test]
fn the_gripper_head_learns_from_close_labels_and_the_regression_only_from_openings() {
    let ep = ToyWorld::demo(3, 200);
    let enc = crate::policy::encode::ObjectCentricEncoder::default();
    let vocab = OpVocab::new(["pick", "place_on"]);
    let mut cfg = tiny(Variant::NsVla, 1);
    cfg.arch.gripper_head = true;
    let f = Featurizer {
        encoder: &enc,
        arch: &cfg.arch,
        vocab: &vocab,
    };
    let rows = episode_rows(&f, &cfg, &ep, StepSelection::All);
    let h = cfg.arch.horizon;
    assert_eq!(rows.solver_close.len(), ep.steps.len() * h);
    let closed = |t: usize| ep.steps[t].action[ACTION_DIM - 1] > super::rows::CLOSE_THRESHOLD;
    assert!((0..ep.steps.len()).any(closed) && !(0..ep.steps.len()).all(closed));
    for t in 0..ep.steps.len() {
        let j0 = t * h;
        assert_eq!(rows.solver_close[j0], closed(t) as u8 as f32);
        assert_eq!(rows.solver_close_mask[j0], 1.0);
        assert_eq!(
            rows.solver_mask[j0 * ACTION_DIM + ACTION_DIM - 1],
            if closed(t) { 0.0 } else { 1.0 }
        );
        assert_eq!(rows.solver_mask[j0 * ACTION_DIM], 1.0);
    }
    // Without the head, no labels and the gripper is regressed everywhere.
    cfg.arch.gripper_head = false;
    let f = Featurizer {
        encoder: &enc,
        arch: &cfg.arch,
        vocab: &vocab,
    };
    let rows = episode_rows(&f, &cfg, &ep, StepSelection::All);
    assert!(rows.solver_close.is_empty());
    assert_eq!(rows.solver_mask[ACTION_DIM - 1], 1.0);
}

#[test]
fn a_policy_with_a_gripper_head_and_relative_inputs_trains_and_reloads() {
    let dir = tmp("gripper-head");
    let eps = demos(3);
    let mut cfg = tiny(Variant::NsVla, 10);
    cfg.shots = 3;
    cfg.arch.gripper_head = true;
    cfg.arch.proprio = crate::policy::features::ProprioMode::Hand;
    cfg.encoder.kind = crate::policy::RELATIVE.into();
    let r = train(&eps, &cfg, &opts(&dir)).unwrap();
    assert!(r.last.as_ref().unwrap().train_solver_l2.is_finite());
    let p = checkpoint::load(&dir).unwrap();
    assert!(p.config.arch.gripper_head);
    assert!(p.vars.keys().any(|k| k.starts_with("solver.grip")));
    let mut c = NsController::new(Arc::new(p));
    let mut w = ToyWorld::new(5);
    c.reset(&toy::plan(), &w.observe());
    for _ in 0..16 {
        let a = c.act(&w.observe()).action;
        let g = a[ACTION_DIM - 1];
        assert!(
            g == 1.0 || g <= crate::policy::GRIPPER_OPEN_MAX,
            "the gripper is closed fully or opened, never half: {g}"
        );
        w.apply(&a);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn layout_augmentation_adds_moved_copies_of_the_training_rows_only() {
    let ep = ToyWorld::demo(3, 200);
    let enc = crate::policy::encode::ObjectCentricEncoder::default();
    let vocab = OpVocab::new(["pick", "place_on"]);
    let mut cfg = tiny(Variant::NsVla, 1);
    cfg.arch.proprio = crate::policy::features::ProprioMode::Hand;
    cfg.augment = AugmentConfig {
        copies: 3,
        shift: 0.1,
        yaw: 0.0,
    };
    cfg.validate().unwrap();
    let f = toy_featurizer(&enc, &cfg, &vocab);
    let w = f.solver_layout().width();
    let plain = episode_rows(&f, &cfg, &ep, StepSelection::All);
    let aug = build_rows(&f, &cfg, &[&ep], StepSelection::All, 1, true);
    let n = ep.steps.len();
    assert_eq!(
        plain.solver_x.len(),
        n * w,
        "held-out rows are never augmented"
    );
    assert_eq!(aug.solver_x.len(), 3 * n * w);
    assert_eq!(aug.cls_y.len(), 3 * plain.cls_y.len());
    // Copy 0 of step 0 is the row itself; copy 1 differs in its world positions only,
    // and a translation leaves the chunk target unchanged.
    assert_eq!(&aug.solver_x[..w], &plain.solver_x[..w]);
    assert_ne!(&aug.solver_x[w..2 * w], &plain.solver_x[..w]);
    let chunk = cfg.arch.horizon * ACTION_DIM;
    assert_eq!(&aug.solver_y[chunk..2 * chunk], &plain.solver_y[..chunk]);
    let again = build_rows(&f, &cfg, &[&ep], StepSelection::All, 2, true);
    assert_eq!(again.solver_x, aug.solver_x, "seeded: the same rows again");
    // The joint angles are not moved with the layout: full proprioception is refused.
    cfg.arch.proprio = crate::policy::features::ProprioMode::Full;
    assert!(cfg.validate().is_err());
}

#[test]
fn corrective_rows_are_added_to_the_training_solver_rows_before_each_grip_change_only() {
    let ep = ToyWorld::demo(3, 200);
    let enc = crate::policy::encode::ObjectCentricEncoder::default();
    let vocab = OpVocab::new(["pick", "place_on"]);
    let mut cfg = tiny(Variant::NsVla, 1);
    cfg.corrective = CorrectiveConfig {
        copies: 2,
        shift: 0.03,
        steps: 2,
        ..Default::default()
    };
    cfg.validate().unwrap();
    let f = toy_featurizer(&enc, &cfg, &vocab);
    let w = f.solver_layout().width();
    let chunk = cfg.arch.horizon * ACTION_DIM;
    let plain = episode_rows(&f, &cfg, &ep, StepSelection::All);
    let rows = build_rows(&f, &cfg, &[&ep], StepSelection::All, 1, true);
    let close = |t: usize| ep.steps[t].action[ACTION_DIM - 1] > super::rows::CLOSE_THRESHOLD;
    let eligible: Vec<usize> = (0..ep.steps.len())
        .filter(|&t| {
            let p = ep.steps[t].primitive;
            let start = ep.steps.iter().position(|s| s.primitive == p).unwrap();
            (start..=t).all(|u| close(u) == close(start))
        })
        .collect();
    assert!(!eligible.is_empty() && eligible.len() < ep.steps.len());
    assert_eq!(
        plain.solver_x.len(),
        ep.steps.len() * w,
        "held-out rows stay as recorded"
    );
    assert_eq!(
        rows.solver_x.len(),
        (ep.steps.len() + 2 * eligible.len()) * w
    );
    assert_eq!(
        rows.cls_y, plain.cls_y,
        "the classifier sees the recorded rows only"
    );
    // Step 0 (eligible): its row, then two displaced copies whose first chunk action adds
    // +δ / (steps · MAX_DPOS) and whose third one is the recorded action.
    assert_eq!(eligible[0], 0);
    assert_eq!(&rows.solver_x[..w], &plain.solver_x[..w]);
    assert_ne!(&rows.solver_x[w..2 * w], &plain.solver_x[..w]);
    let c = Correction::draw(
        &cfg.corrective,
        cfg.seed,
        super::split::block_key(&ep),
        0,
        1,
    );
    let y = &rows.solver_y[chunk..2 * chunk];
    let want = c.action(0, &ep.steps[0].action);
    assert_eq!(&y[..ACTION_DIM], &want);
    assert_eq!(&y[2 * ACTION_DIM..3 * ACTION_DIM], &ep.steps[2].action);
    let again = build_rows(&f, &cfg, &[&ep], StepSelection::All, 2, true);
    assert_eq!(again.solver_x, rows.solver_x, "seeded: the same rows again");
    // Displacing the hand leaves the joint angles behind: full proprioception is refused.
    cfg.corrective.displace = Displace::Hand;
    assert!(cfg.validate().is_err());
    cfg.arch.proprio = crate::policy::features::ProprioMode::Hand;
    cfg.validate().unwrap();
}

#[test]
fn keep_last_makes_the_last_epoch_the_model_and_records_it() {
    let dir = tmp("keep-last");
    let cfg = TrainConfig {
        keep: Keep::Last,
        ..tiny(Variant::NsVla, 10)
    };
    train(&demos(2), &cfg, &opts(&dir)).unwrap();
    let bytes = |f: &str| std::fs::read(dir.join(f)).unwrap();
    assert_eq!(bytes("model.safetensors"), bytes("last.safetensors"));
    let config: serde_json::Value =
        serde_json::from_slice(&bytes(checkpoint::CONFIG_FILE)).unwrap();
    assert_eq!(config["training"]["config"]["keep"], "last");
    assert_eq!(
        config["weights_fnv1a"],
        format!("{:016x}", fnv1a(&bytes("model.safetensors")))
    );
    checkpoint::load(&dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pointer_corrective_rows_copy_the_finished_picks_advance_rows_as_displaced_stays_only() {
    let ep = ToyWorld::demo(3, 200);
    let enc = crate::policy::encode::ObjectCentricEncoder::default();
    let vocab = OpVocab::new(["pick", "place_on"]);
    let mut cfg = tiny(Variant::NsVla, 1);
    let plain = {
        let f = toy_featurizer(&enc, &cfg, &vocab);
        build_rows(&f, &cfg, &[&ep], StepSelection::All, 1, true)
    };
    cfg.pointer_corrective = PointerCorrective {
        copies: 2,
        ..Default::default()
    };
    cfg.validate().unwrap();
    let f = toy_featurizer(&enc, &cfg, &vocab);
    let rows = build_rows(&f, &cfg, &[&ep], StepSelection::All, 1, true);
    assert_eq!(
        rows.solver_x, plain.solver_x,
        "the solver rows are unchanged"
    );
    assert_eq!(rows.solver_y, plain.solver_y);
    let pick = vocab.ops.iter().position(|o| o == "pick").unwrap();
    let count = |r: &Rows, label: u8, op: usize| {
        r.cls_y
            .iter()
            .zip(&r.cls_op)
            .filter(|(y, o)| **y == label && **o == op)
            .count()
    };
    let advances = count(&plain, 1, pick);
    assert!(advances > 0, "the toy demonstration finishes a pick");
    assert_eq!(count(&rows, 1, pick), advances, "no advance row is added");
    assert_eq!(count(&rows, 0, pick), count(&plain, 0, pick) + 2 * advances);
    assert_eq!(rows.cls_y.len(), plain.cls_y.len() + 2 * advances);
    // Every added row is a displaced copy: none equals a recorded row.
    let w = f.classifier_width();
    let recorded: Vec<&[f32]> = plain.cls_x.chunks_exact(w).collect();
    let added = rows
        .cls_x
        .chunks_exact(w)
        .filter(|r| !recorded.contains(r))
        .count();
    assert_eq!(added, 2 * advances);
    let again = build_rows(&f, &cfg, &[&ep], StepSelection::All, 2, true);
    assert_eq!(again.cls_x, rows.cls_x, "seeded: the same rows again");
    assert_eq!(
        episode_rows(&f, &cfg, &ep, StepSelection::All).cls_y.len(),
        episode_rows(
            &toy_featurizer(&enc, &tiny(Variant::NsVla, 1), &vocab),
            &tiny(Variant::NsVla, 1),
            &ep,
            StepSelection::All
        )
        .cls_y
        .len(),
        "held-out rows stay as recorded"
    );
    // Only the listed primitives: none listed, none added.
    cfg.pointer_corrective.ops = vec!["open".into()];
    let f = toy_featurizer(&enc, &cfg, &vocab);
    let none = build_rows(&f, &cfg, &[&ep], StepSelection::All, 1, true);
    assert_eq!(none.cls_y, plain.cls_y);
    // Off by default, and absent from the default config's record.
    let json = serde_json::to_value(TrainConfig::default()).unwrap();
    assert!(json.get("pointer_corrective").is_none());
    cfg.arch.variant = Variant::Flat;
    cfg.pointer_corrective.ops = vec!["pick".into()];
    assert!(cfg.validate().is_err(), "the flat policy has no classifier");
}
