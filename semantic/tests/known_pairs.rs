//! Known pairs: our embeddings of 13 phrases against those of an independent implementation
//! (the Python sentence-transformers package on PyTorch, same model files), stored in
//! `fixtures/minilm_reference.json` by `fixtures/make_reference.py`. A wrong pooling, a
//! missing normalisation or a tokenizer setting (lower case, accents, truncation) shows here.
//!
//! Needs the model (`scripts/fetch-model.sh`, or `$NSVLA_MODEL_DIR`). Without it each test
//! says why it is skipped and passes, unless `NSVLA_REQUIRE_MODEL=1` (CI sets it after
//! fetching the model), when a missing model fails the test.

use nsvla_semantic::{cosine, model_dir, Encoder, DEFAULT_MODEL_DIR, DIM};
use serde::Deserialize;
use std::path::PathBuf;
use std::sync::OnceLock;

#[derive(Deserialize)]
struct Reference {
    max_seq_length: usize,
    phrases: Vec<Phrase>,
}

#[derive(Deserialize)]
struct Phrase {
    text: String,
    input_ids: Vec<u32>,
    embedding: Vec<f32>,
}

fn reference() -> Reference {
    let text = include_str!("fixtures/minilm_reference.json");
    serde_json::from_str(text).expect("the fixture parses")
}

/// The encoder, loaded once for all tests of this file; `None` (with a message) when the
/// model is not set up.
fn encoder() -> Option<&'static Encoder> {
    static ENCODER: OnceLock<Option<Encoder>> = OnceLock::new();
    ENCODER
        .get_or_init(|| {
            let repo = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
            let dir = model_dir(&repo.join(DEFAULT_MODEL_DIR));
            match Encoder::load(&dir) {
                Ok(e) => Some(e),
                Err(err) => {
                    if std::env::var("NSVLA_REQUIRE_MODEL").as_deref() == Ok("1") {
                        panic!("NSVLA_REQUIRE_MODEL=1 but the model does not load: {err}");
                    }
                    eprintln!("skipped: the sentence encoder is not set up ({err})");
                    None
                }
            }
        })
        .as_ref()
}

#[test]
fn every_reference_phrase_is_embedded_as_sentence_transformers_embeds_it() {
    let Some(enc) = encoder() else { return };
    let reference = reference();
    assert_eq!(reference.max_seq_length, nsvla_semantic::MAX_TOKENS);
    let texts: Vec<&str> = reference.phrases.iter().map(|p| p.text.as_str()).collect();
    let ours = enc.encode(&texts).unwrap();
    let mut worst = (f32::MAX, "");
    for (p, e) in reference.phrases.iter().zip(&ours) {
        assert_eq!(p.embedding.len(), DIM);
        let c = cosine(e, &p.embedding);
        let max_abs = e
            .iter()
            .zip(&p.embedding)
            .map(|(a, b)| (a - b).abs())
            .fold(0f32, f32::max);
        eprintln!(
            "1 - cosine {:.1e}  max |diff| {max_abs:.1e}  {:?}",
            1.0 - c,
            short(&p.text)
        );
        assert!(c > 0.9999, "{:?}: cosine {c} with the reference", p.text);
        // Cosine ignores scale: the components themselves must agree too (normalisation).
        assert!(
            max_abs < 1e-4,
            "{:?}: a component differs by {max_abs}",
            p.text
        );
        if c < worst.0 {
            worst = (c, &p.text);
        }
    }
    eprintln!(
        "lowest cosine: 1 - {:.1e} ({:?})",
        1.0 - worst.0,
        short(worst.1)
    );
}

#[test]
fn the_word_pieces_are_those_of_the_reference_tokenizers() {
    let Some(enc) = encoder() else { return };
    for p in reference().phrases {
        assert_eq!(
            enc.token_ids(&p.text).unwrap(),
            p.input_ids,
            "{:?}",
            short(&p.text)
        );
    }
}

#[test]
fn a_text_longer_than_256_word_pieces_is_truncated_to_256() {
    let Some(enc) = encoder() else { return };
    let long = reference()
        .phrases
        .into_iter()
        .find(|p| p.input_ids.len() == nsvla_semantic::MAX_TOKENS)
        .expect("the fixture has a truncated phrase");
    assert_eq!(enc.token_ids(&long.text).unwrap().len(), 256);
}

#[test]
fn embeddings_have_unit_length() {
    let Some(enc) = encoder() else { return };
    for e in enc.encode(&["the cooker", "x", ""]).unwrap() {
        let n: f32 = e.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-5, "norm {n}");
    }
}

#[test]
fn encoding_is_deterministic_and_a_batch_agrees_with_single_encodings() {
    let Some(enc) = encoder() else { return };
    let texts = [
        "the wicker container",
        "put the mug on the plate",
        "lightbulb",
    ];
    let a = enc.encode(&texts).unwrap();
    let b = enc.encode(&texts).unwrap();
    assert_eq!(a, b, "the same batch gives the same bits");
    let each = enc.encode_each(&texts).unwrap();
    assert_eq!(each, enc.encode_each(&texts).unwrap());
    let mut max_abs = 0f32;
    for (x, y) in a.iter().zip(&each) {
        assert!(cosine(x, y) > 0.99999, "padding changed an embedding");
        max_abs = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(max_abs, f32::max);
    }
    eprintln!("batch vs one at a time: max |diff| {max_abs:.1e}");
}

#[test]
fn related_phrases_are_closer_than_unrelated_ones() {
    let Some(enc) = encoder() else { return };
    let e = enc
        .encode(&["the stove", "the cooker", "the wine bottle"])
        .unwrap();
    assert!(cosine(&e[0], &e[1]) > cosine(&e[0], &e[2]));
}

#[test]
fn an_empty_batch_gives_no_embeddings() {
    let Some(enc) = encoder() else { return };
    assert!(enc.encode(&[]).unwrap().is_empty());
}

fn short(text: &str) -> String {
    text.chars().take(60).collect()
}
