//! [`Vocabulary::extend`]: assembling vocabularies from `.nsv` modules. stdlib is built by
//! extending an empty vocabulary with its files in order; a user's `.nsv` file extends the
//! session's. A name the vocabulary already declares is an `E0802` and the first
//! declaration stays; frames are resolved here, against the primitives known by then.

use super::{DeclSite, Frame, FrameItem, Vocabulary, WordClass};
use crate::diag::{Code, Diagnostic};
use crate::nsv::decl::Module;

impl Vocabulary {
    /// Add `module`'s declarations. A name the vocabulary already declares is an error
    /// (`E0802`) and keeps the vocabulary's declaration. Frames are resolved here: an
    /// item that names a parameter (or alias) of the op becomes [`FrameItem::Slot`] with
    /// the parameter's name, any other item a [`FrameItem::Word`] (`check_against`
    /// reports items that are neither).
    pub fn extend(&mut self, module: &Module) -> Vec<Diagnostic> {
        // The lookup tables are rebuilt on the next lookup, over the extended lists.
        self.positions = Default::default();
        let src = module.source;
        let mut out = Vec::new();
        let dup = |what: &str, name: &str, at: &DeclSite, first: &DeclSite| {
            let mut d = Diagnostic::new(
                Code::NsvDuplicate,
                format!("{what} `{name}` is already declared"),
            )
            .at(
                at.source.unwrap_or(src),
                at.span.clone(),
                "declared again here",
            );
            if let Some(s) = first.source {
                d = d.with_label(s, first.span.clone(), "first declared here");
            }
            d
        };
        for t in &module.types {
            match self.types.iter().find(|x| x.name == t.name) {
                Some(prev) => out.push(dup("type", &t.name, &t.site, &prev.site)),
                None => self.types.push(t.clone()),
            }
        }
        for p in &module.predicates {
            match self.predicates.iter().find(|x| x.name == p.name) {
                Some(prev) => out.push(dup("predicate", &p.name, &p.site, &prev.site)),
                None => self.predicates.push(p.clone()),
            }
        }
        for p in &module.primitives {
            match self.primitives.iter().find(|x| x.name == p.name) {
                Some(prev) => out.push(dup("primitive", &p.name, &p.site, &prev.site)),
                None => self.primitives.push(p.clone()),
            }
        }
        for c in &module.categories {
            match self.categories.iter().find(|x| x.name == c.name) {
                Some(prev) => out.push(dup("category", &c.name, &c.site, &prev.site)),
                None => self.categories.push(c.clone()),
            }
        }
        for k in &module.knowledge {
            match self
                .knowledge
                .iter()
                .find(|x| x.of == k.of && x.name == k.name)
            {
                Some(prev) => out.push(dup("knowledge of", &k.name, &k.site, &prev.site)),
                None => self.knowledge.push(k.clone()),
            }
        }
        let lex = &module.lexicon;
        let classes: [(&str, &Vec<WordClass>, &mut Vec<WordClass>); 4] = [
            ("verb class", &lex.verbs, &mut self.lexicon.verbs),
            (
                "relation class",
                &lex.relations,
                &mut self.lexicon.relations,
            ),
            (
                "particle class",
                &lex.particles,
                &mut self.lexicon.particles,
            ),
            ("word class", &lex.words, &mut self.lexicon.words),
        ];
        for (what, new, base) in classes {
            for w in new {
                match base.iter().find(|x| x.class == w.class) {
                    Some(prev) => out.push(dup(what, &w.class, &w.site, &prev.site)),
                    None => base.push(w.clone()),
                }
            }
        }
        for f in &lex.fillers {
            if !self.lexicon.fillers.contains(f) {
                self.lexicon.fillers.push(f.clone());
            }
        }
        for f in &module.frames {
            let prim = self.primitive(&f.op).cloned();
            let pattern: Vec<FrameItem> = f
                .items
                .iter()
                .map(
                    |(item, _)| match prim.as_ref().and_then(|p| p.param(item)) {
                        Some(param) => FrameItem::Slot(param.name.clone()),
                        None => FrameItem::Word(item.clone()),
                    },
                )
                .collect();
            let frame = Frame {
                op: f.op.clone(),
                alternatives: f.alternatives.clone(),
                verb: f.verb.clone(),
                pattern,
                site: f.site.clone(),
            };
            match self.lexicon.frames.iter().find(|x| {
                x.op == frame.op
                    && x.alternatives == frame.alternatives
                    && x.verb == frame.verb
                    && x.pattern == frame.pattern
            }) {
                Some(prev) => out.push(dup("frame", &f.op, &f.site, &prev.site)),
                None => self.lexicon.frames.push(frame),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::SourceId;
    use crate::nsv::{self, decl::check_against};

    fn lower_ok(text: &str) -> Module {
        let (f, d) = nsv::parse(text, SourceId(7));
        assert!(d.is_empty(), "{d:#?}");
        let (m, d) = nsv::lower(&f, SourceId(7));
        assert!(d.is_empty(), "{d:#?}");
        m
    }

    const FILE: &str = include_str!("../../tests/nsv/valid_everything.nsv");

    #[test]
    fn extend_resolves_frames_and_rejects_duplicates() {
        let std = crate::stdlib::get();
        let m = lower_ok(FILE);
        let mut v = std.vocab.clone();
        assert!(check_against(&m, &v).is_empty());
        let first = v.extend(&m);
        assert!(first.is_empty(), "{first:#?}");
        let f = v.lexicon.frames.iter().find(|f| f.op == "wipe").unwrap();
        assert_eq!(
            f.pattern,
            [
                FrameItem::Slot("object".into()),
                FrameItem::Word("with".into()),
                FrameItem::Slot("tool".into())
            ]
        );
        // Checking against a vocabulary that already holds the module changes nothing.
        assert!(check_against(&m, &v).is_empty());
        let again = v.extend(&m);
        assert!(!again.is_empty() && again.iter().all(|d| d.code == Code::NsvDuplicate));
        let d = &again[0];
        assert_eq!(d.secondary[0].span, m.types[0].site.span);
    }

    #[test]
    fn frame_items_resolve_through_aliases() {
        let std = crate::stdlib::get();
        // Class names stdlib/lexicon.nsv does not use (a second `relation in` would be a duplicate).
        let m = lower_ok("relation inward = \"inward\"\nverb stow = \"stow\"\nframe place_in = stow object inward support\n");
        assert!(check_against(&m, &std.vocab).is_empty());
        let mut v = std.vocab.clone();
        assert!(v.extend(&m).is_empty());
        let f = v.lexicon.frames.last().unwrap();
        assert_eq!(f.pattern[2], FrameItem::Slot("container".into()));
    }
}
