//! nsvla-semantic: the sentence encoder of the compiler's semantic second route.
//!
//! Contract:
//! - [`Encoder::load`] reads all-MiniLM-L6-v2 from a directory holding `model.safetensors`,
//!   `tokenizer.json` and `config.json` (set up by `scripts/fetch-model.sh`); nothing is
//!   fetched at run time. A missing or malformed file is an [`Error`], never a panic, so a
//!   caller can run without the route ("the semantic route is off").
//! - [`Encoder::encode`] gives one [`Embedding`] per text: BERT's last hidden layer,
//!   averaged over the attention mask (padding excluded), L2-normalised; 384 dimensions.
//!   This is what sentence-transformers computes for this model (known-pair test:
//!   `tests/known_pairs.rs` against `tests/fixtures/minilm_reference.json`, cosine > 0.9999).
//! - Texts longer than 256 word pieces are truncated to 256, as sentence-transformers does
//!   (`max_seq_length` of the model's `sentence_bert_config.json`).
//! - Deterministic: the same texts in the same call give the same bits, run after run.
//!   A batch is padded to its longest text; padding is masked out, so a text's embedding
//!   agrees with its single encoding (bit for bit in the known-pair test, but the summation
//!   order of a longer padded product is candle's to choose, so only float rounding is
//!   promised). [`Encoder::encode_each`] runs one text per forward pass, for results that
//!   cannot depend on what else is in the batch.
//! - CPU only, f32. candle's matrix products use the rayon pool (`RAYON_NUM_THREADS`).
//! - [`LazyEncoder`] is the compiler's `semantic::Embedder` over this encoder, loaded on
//!   first use (what `nsvlac` gives its sessions).

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use candle_transformers::models::bert::{BertModel, Config};
use std::path::{Path, PathBuf};
use tokenizers::{PaddingParams, PaddingStrategy, Tokenizer, TruncationParams};

/// Dimensions of an embedding.
pub const DIM: usize = 384;

/// An L2-normalised sentence embedding.
pub type Embedding = [f32; DIM];

/// The files [`Encoder::load`] reads from the model directory.
pub const MODEL_FILES: [&str; 3] = ["model.safetensors", "tokenizer.json", "config.json"];

/// The environment variable that names the model directory.
pub const MODEL_DIR_ENV: &str = "NSVLA_MODEL_DIR";

/// The directory `scripts/fetch-model.sh` writes to, relative to the repository root.
pub const DEFAULT_MODEL_DIR: &str = "models/all-minilm-l6-v2";

/// Word pieces per text, [CLS] and [SEP] included (sentence-transformers' `max_seq_length`).
pub const MAX_TOKENS: usize = 256;

/// Why the encoder could not be loaded or could not encode.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{dir}: no {file} (set the model up with `scripts/fetch-model.sh`)")]
    MissingFile { dir: PathBuf, file: &'static str },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a BERT configuration: {source}")]
    Config {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("the model has {found} hidden dimensions; the encoder expects {DIM}")]
    Dimension { found: usize },
    #[error("tokenizer: {0}")]
    Tokenizer(String),
    #[error("model: {0}")]
    Model(#[from] candle_core::Error),
}

/// all-MiniLM-L6-v2 with its tokenizer, ready to encode.
pub struct Encoder {
    model: BertModel,
    tokenizer: Tokenizer,
    device: Device,
    dir: PathBuf,
}

impl std::fmt::Debug for Encoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Encoder").field("dir", &self.dir).finish()
    }
}

impl Encoder {
    /// Loads the model from `dir` (see [`MODEL_FILES`]).
    pub fn load(dir: impl AsRef<Path>) -> Result<Encoder, Error> {
        let dir = dir.as_ref().to_path_buf();
        check_dir(&dir)?;
        let config_path = dir.join("config.json");
        let config_text = read(&config_path)?;
        let config: Config =
            serde_json::from_slice(&config_text).map_err(|source| Error::Config {
                path: config_path.clone(),
                source,
            })?;
        if config.hidden_size != DIM {
            return Err(Error::Dimension {
                found: config.hidden_size,
            });
        }

        let mut tokenizer = Tokenizer::from_file(dir.join("tokenizer.json")).map_err(|e| {
            Error::Tokenizer(format!("{}: {e}", dir.join("tokenizer.json").display()))
        })?;
        // tokenizer.json pads every text to 128 and truncates at 128; sentence-transformers
        // truncates at 256 and pads a batch to its longest text.
        let max_len = MAX_TOKENS.min(config.max_position_embeddings);
        tokenizer
            .with_truncation(Some(TruncationParams {
                max_length: max_len,
                ..TruncationParams::default()
            }))
            .map_err(|e| Error::Tokenizer(e.to_string()))?;
        let padding = match tokenizer.get_padding() {
            Some(p) => PaddingParams {
                strategy: PaddingStrategy::BatchLongest,
                ..p.clone()
            },
            None => PaddingParams::default(),
        };
        tokenizer.with_padding(Some(padding));

        let device = Device::Cpu;
        let weights_path = dir.join("model.safetensors");
        let weights = read(&weights_path)?;
        let vb = VarBuilder::from_buffered_safetensors(weights, DType::F32, &device)?;
        let model = BertModel::load(vb, &config)?;
        Ok(Encoder {
            model,
            tokenizer,
            device,
            dir,
        })
    }

    /// The directory the model was loaded from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Embeds `texts` in one padded batch.
    pub fn encode(&self, texts: &[&str]) -> Result<Vec<Embedding>, Error> {
        if texts.is_empty() {
            return Ok(Vec::new());
        }
        let encodings = self
            .tokenizer
            .encode_batch(texts.to_vec(), true)
            .map_err(|e| Error::Tokenizer(e.to_string()))?;
        let batch = encodings.len();
        let len = encodings[0].get_ids().len();
        let mut ids = Vec::with_capacity(batch * len);
        let mut mask = Vec::with_capacity(batch * len);
        for e in &encodings {
            ids.extend_from_slice(e.get_ids());
            mask.extend_from_slice(e.get_attention_mask());
        }
        let ids = Tensor::from_vec(ids, (batch, len), &self.device)?;
        let mask = Tensor::from_vec(mask, (batch, len), &self.device)?;
        let types = ids.zeros_like()?;
        let hidden = self.model.forward(&ids, &types, Some(&mask))?; // (batch, len, DIM)

        // Mean over the tokens the mask keeps, then L2 normalisation (as torch's
        // F.normalize: divide by max(norm, 1e-12)).
        let mask = mask.to_dtype(DType::F32)?.unsqueeze(2)?; // (batch, len, 1)
        let summed = hidden.broadcast_mul(&mask)?.sum(1)?; // (batch, DIM)
        let counts = mask.sum(1)?.clamp(1e-9f32, f32::MAX)?; // (batch, 1)
        let mean = summed.broadcast_div(&counts)?;
        let rows = mean.to_vec2::<f32>()?;
        Ok(rows.into_iter().map(|row| normalised(&row)).collect())
    }

    /// Embeds one text.
    pub fn encode_one(&self, text: &str) -> Result<Embedding, Error> {
        Ok(self.encode(&[text])?.remove(0))
    }

    /// Embeds each text in its own forward pass: a text's embedding does not depend on the
    /// others (bit for bit), at the cost of batching.
    pub fn encode_each(&self, texts: &[&str]) -> Result<Vec<Embedding>, Error> {
        texts.iter().map(|t| self.encode_one(t)).collect()
    }

    /// The word-piece ids the model sees for `text` ([CLS] ... [SEP], truncated).
    pub fn token_ids(&self, text: &str) -> Result<Vec<u32>, Error> {
        let e = self
            .tokenizer
            .encode(text, true)
            .map_err(|e| Error::Tokenizer(e.to_string()))?;
        Ok(e.get_ids().to_vec())
    }
}

/// Checks that `dir` holds every file of [`MODEL_FILES`], without reading them.
pub fn check_dir(dir: &Path) -> Result<(), Error> {
    for file in MODEL_FILES {
        if !dir.join(file).is_file() {
            return Err(Error::MissingFile {
                dir: dir.to_path_buf(),
                file,
            });
        }
    }
    Ok(())
}

/// The model directory named by `$NSVLA_MODEL_DIR`, else `fallback` (for the CLI: the
/// repository's [`DEFAULT_MODEL_DIR`] or a `--model` flag). Whether it holds a model is
/// for [`check_dir`] or [`Encoder::load`] to say.
pub fn model_dir(fallback: &Path) -> PathBuf {
    match std::env::var_os(MODEL_DIR_ENV) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => fallback.to_path_buf(),
    }
}

/// Cosine similarity (the compiler's, which the route ranks by): for two embeddings of
/// [`Encoder::encode`] (unit length) their dot product; zero vectors, and vectors of
/// different lengths, have similarity 0.
pub use nsvla_compiler::semantic::cosine;

/// The compiler's [`Embedder`](nsvla_compiler::semantic::Embedder): the encoder in `dir`,
/// loaded when first asked to embed (a load error is the error of every call), each text
/// embedded on its own ([`Encoder::encode_one`]).
pub struct LazyEncoder {
    dir: PathBuf,
    cell: std::sync::OnceLock<Result<Encoder, String>>,
}

impl LazyEncoder {
    pub fn new(dir: impl Into<PathBuf>) -> LazyEncoder {
        LazyEncoder {
            dir: dir.into(),
            cell: std::sync::OnceLock::new(),
        }
    }
}

impl nsvla_compiler::semantic::Embedder for LazyEncoder {
    fn embed(&self, text: &str) -> Result<Vec<f32>, String> {
        let enc = self
            .cell
            .get_or_init(|| Encoder::load(&self.dir).map_err(|e| e.to_string()))
            .as_ref()
            .map_err(Clone::clone)?;
        enc.encode_one(text)
            .map(|e| e.to_vec())
            .map_err(|e| e.to_string())
    }
    fn model(&self) -> String {
        "all-MiniLM-L6-v2".into()
    }
}

fn normalised(row: &[f32]) -> Embedding {
    let norm = row
        .iter()
        .map(|x| f64::from(*x) * f64::from(*x))
        .sum::<f64>()
        .sqrt()
        .max(1e-12);
    let mut out = [0f32; DIM];
    for (o, x) in out.iter_mut().zip(row) {
        *o = (f64::from(*x) / norm) as f32;
    }
    out
}

fn read(path: &Path) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_of_a_vector_with_itself_is_one_and_with_its_opposite_minus_one() {
        let a = [0.3f32, -1.2, 2.0];
        let b = a.map(|x| -x);
        assert!((cosine(&a, &a) - 1.0).abs() < 1e-6);
        assert!((cosine(&a, &b) + 1.0).abs() < 1e-6);
    }

    #[test]
    fn cosine_with_a_zero_vector_is_zero() {
        assert_eq!(cosine(&[0.0, 0.0], &[1.0, 2.0]), 0.0);
    }

    #[test]
    fn a_directory_without_the_model_files_is_an_error_that_names_the_file_and_the_set_up_command()
    {
        let dir = std::env::temp_dir().join("nsvla-semantic-no-model");
        let _ = std::fs::create_dir_all(&dir);
        let err = Encoder::load(&dir).unwrap_err();
        let text = err.to_string();
        assert!(matches!(
            err,
            Error::MissingFile {
                file: "model.safetensors",
                ..
            }
        ));
        assert!(text.contains("scripts/fetch-model.sh"), "{text}");
    }

    #[test]
    fn a_malformed_config_is_an_error_not_a_panic() {
        let dir = std::env::temp_dir().join(format!("nsvla-semantic-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in MODEL_FILES {
            std::fs::write(dir.join(f), b"{ not json").unwrap();
        }
        let err = Encoder::load(&dir).unwrap_err();
        assert!(matches!(err, Error::Config { .. }), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
