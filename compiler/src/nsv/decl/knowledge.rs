//! Lowering `knowledge category NAME { ... }` and `knowledge verb CLASS { ... }`: what a
//! lexical database says of a category or verb class (stdlib's generated `wordnet.nsv`).
//! Each child statement is a list of strings: `sense` and `kind_of` (WordNet sense keys),
//! `synonym`, `hypernym` (nearest first), `part`, `gloss`. The name is a [`UseKind`] that
//! `check_against` resolves (`E0811` for an unknown category, `E0817` for an unknown verb
//! class); a second statement about the same name and kind is `E0802`.

use super::cursor::TermCursor;
use super::lowering::{site, Lowering};
use super::model::{UseKind, KNOWLEDGE_KEYWORDS};
use crate::vocab::{Knowledge, KnowledgeOf};

impl Lowering {
    pub(super) fn knowledge(&mut self, s: &crate::nsv::syntax::Statement) {
        let mut cur = TermCursor::new(s);
        let of = if cur.eat_word("category").is_some() {
            KnowledgeOf::Category
        } else if cur.eat_word("verb").is_some() {
            KnowledgeOf::Verb
        } else {
            self.expected(&cur, "`category` or `verb`");
            return;
        };
        let what = match of {
            KnowledgeOf::Category => "the category's name",
            KnowledgeOf::Verb => "the verb class",
        };
        let Some((name, span)) = self.expect_ident(&mut cur, what) else {
            return;
        };
        self.expect_end(&cur, what);
        let kind = match of {
            KnowledgeOf::Category => UseKind::AnyCategory,
            KnowledgeOf::Verb => UseKind::VerbClass,
        };
        self.use_(kind, name, &span);
        let mut k = Knowledge {
            of,
            name: name.to_string(),
            senses: Vec::new(),
            kind_of: Vec::new(),
            synonyms: Vec::new(),
            hypernyms: Vec::new(),
            parts: Vec::new(),
            glosses: Vec::new(),
            doc: s.doc(),
            site: site(self.source, &span),
        };
        for c in s.children() {
            let list = match c.head.name.as_str() {
                "sense" => &mut k.senses,
                "kind_of" => &mut k.kind_of,
                "synonym" => &mut k.synonyms,
                "hypernym" => &mut k.hypernyms,
                "part" => &mut k.parts,
                "gloss" => &mut k.glosses,
                _ => {
                    self.unknown_keyword(c, KNOWLEDGE_KEYWORDS, "in a knowledge block");
                    continue;
                }
            };
            self.no_block(c);
            let mut cur = TermCursor::new(c);
            list.extend(self.string_list(&mut cur, "a string"));
        }
        if let Some(prev) = self
            .m
            .knowledge
            .iter()
            .find(|x| x.of == k.of && x.name == k.name)
        {
            let first = prev.site.span.clone();
            self.duplicate("knowledge of", name, &span, &first);
            return;
        }
        self.m.knowledge.push(k);
    }
}
