//! Loading a `.nsv` file into a [`Session`]: parse, lower, check against the session's
//! vocabulary, extend the vocabulary with the module, and read every scene it imports
//! (relative to the file's directory; a diagnostic located in the imported file is
//! re-anchored at the import).

use crate::diag::{has_errors, Code, Diagnostic, Label, SourceId, Span};
use crate::driver::Session;
use crate::nsv::decl::{self, Module, SceneRef};
use crate::scene::{bddl, Scene, SceneOrigin};
use std::path::{Path, PathBuf};

/// A `.nsv` file loaded into a session, ready for [`check_plans`](super::check_plans) and
/// [`run_tests`](super::run_tests).
#[derive(Clone, Debug)]
pub struct Loaded {
    /// Display name (the path as given).
    pub name: String,
    pub source: SourceId,
    pub module: Module,
    /// The directory imports are relative to (`None`: imports cannot be read).
    pub dir: Option<PathBuf>,
    /// Parallel to `module.imports`: the imported scene, `None` if it could not be loaded.
    pub imports: Vec<Option<Scene>>,
    /// Problems of the file itself: syntax, declarations, vocabulary clashes, imports.
    pub diagnostics: Vec<Diagnostic>,
}

impl Loaded {
    /// True when the file's own problems include errors (its tests are not run).
    pub fn has_errors(&self) -> bool {
        has_errors(&self.diagnostics)
    }

    /// The scene a plan or test refers to; `Err` when it is an import that failed.
    pub fn scene(&self, session: &Session, r: Option<SceneRef>) -> Result<Scene, String> {
        match r {
            None => Ok(session.default_scene()),
            Some(SceneRef::Inline(i)) => {
                let mut s = self.module.scenes.get(i).cloned().ok_or("no such scene")?;
                s.origin = Some(SceneOrigin::Nsv {
                    path: self.name.clone(),
                });
                Ok(s)
            }
            Some(SceneRef::Import(i)) => match self.imports.get(i) {
                Some(Some(s)) => Ok(s.clone()),
                _ => Err(format!(
                    "the scene `{}` could not be loaded",
                    self.module
                        .imports
                        .get(i)
                        .map(|m| m.path.as_str())
                        .unwrap_or("?")
                )),
            },
        }
    }
}

/// Read, parse and load a `.nsv` file.
pub fn load_file(session: &mut Session, path: &Path) -> Loaded {
    match crate::diag::input::read_source(path) {
        Ok(text) => load_text(
            session,
            &path.display().to_string(),
            &text,
            path.parent().map(|d| {
                if d.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    d.to_path_buf()
                }
            }),
        ),
        Err(d) => Loaded {
            name: path.display().to_string(),
            source: SourceId::default(),
            module: Module::default(),
            dir: None,
            imports: Vec::new(),
            diagnostics: vec![d],
        },
    }
}

/// Parse and load `.nsv` text; `dir` is what its imports are relative to.
pub fn load_text(session: &mut Session, name: &str, text: &str, dir: Option<PathBuf>) -> Loaded {
    let source = session.sources.add(name, text);
    let (tree, mut diags) = crate::nsv::parse(text, source);
    let (module, d) = crate::nsv::lower(&tree, source);
    diags.extend(d);
    diags.extend(decl::check_against(&module, &session.vocab));
    let mut loaded = prepare(session, name, module, dir);
    diags.append(&mut loaded.diagnostics);
    loaded.diagnostics = diags;
    loaded
}

/// Load a module parsed and checked elsewhere (the language server does it): extend the
/// session's vocabulary with it and read its imports. `module.source` must be a source of
/// `session.sources`. The returned diagnostics are only those of this step.
pub fn prepare(session: &mut Session, name: &str, module: Module, dir: Option<PathBuf>) -> Loaded {
    let source = module.source;
    let mut diags = session.extend(&module);
    let mut imports = Vec::new();
    for imp in &module.imports {
        let Some(dir) = &dir else {
            diags.push(
                Diagnostic::new(
                    Code::IoRead,
                    format!("cannot read `{}`: the document has no directory", imp.path),
                )
                .at(source, imp.path_span.clone(), "imported here")
                .with_help("save the file, so that the path can be resolved relative to it"),
            );
            imports.push(None);
            continue;
        };
        let path = dir.join(&imp.path);
        let (scene, d) = bddl::load(&path, &mut session.sources);
        let failed = scene.is_none() || has_errors(&d);
        diags.extend(
            d.into_iter()
                .map(|d| anchor(d, source, &imp.path_span, "imported here")),
        );
        imports.push(if failed { None } else { scene });
    }
    Loaded {
        name: name.to_string(),
        source,
        module,
        dir,
        imports,
        diagnostics: diags,
    }
}

/// Give `d` a primary label in `source` at `span` unless it already has one there; the old
/// primary label, if any, becomes a secondary one.
pub(super) fn anchor(
    mut d: Diagnostic,
    source: SourceId,
    span: &Span,
    message: &str,
) -> Diagnostic {
    if d.primary.as_ref().is_some_and(|p| p.source == source) {
        return d;
    }
    if let Some(old) = d.primary.take() {
        d.secondary.insert(0, old);
    }
    d.primary = Some(Label {
        source,
        span: span.clone(),
        message: message.to_string(),
    });
    d
}

/// Is any error of the file itself inside `span`? (Such a plan or test is not run: its
/// problem is already reported.)
pub(super) fn has_error_in(loaded: &Loaded, span: &Span) -> bool {
    loaded.diagnostics.iter().any(|d| {
        d.is_error()
            && d.primary.as_ref().is_some_and(|p| {
                p.source == loaded.source && p.span.start >= span.start && p.span.end <= span.end
            })
    })
}
