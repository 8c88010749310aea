#!/usr/bin/env python3
"""Generate stdlib/wordnet.nsv (synonyms, hypernyms and glosses of stdlib's categories and
of the verb classes of its lexicon, as `knowledge` statements of the `.nsv` language) from
the WordNet 3.0 database files.

WordNet is a build-time input only: the generated file is checked in and reviewed, and
nothing at compile time reads the database. Which sense of a word a category means is not
chosen automatically ("plate" is not the geological one): it is read from the hand-reviewed
mapping `stdlib/wordnet-review.toml`, which also keeps every review decision (a synonym or
hypernym word dropped because it would mislead grounding), so regeneration is reproducible.

    apt-get install -y --no-install-recommends wordnet-base   # the database files (28 MB)
    python3 scripts/wordnet_lexicon.py generate --strict   # writes stdlib/wordnet.nsv
    python3 scripts/wordnet_lexicon.py check        # exit 1 if the checked-in file is stale
    python3 scripts/wordnet_lexicon.py show plate [--pos v]   # senses, for reviewing

Only the Python standard library is used (3.11+: tomllib). The format of the database
files is `man 5 wndb`; a sense key (`plate%1:06:00::`) is `lemma%ss_type:lex_filenum:lex_id::`
(`man 5 senseidx`), which is stable across rebuilds of the database, unlike byte offsets.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_WORDNET = Path("/usr/share/wordnet")
MAPPING = REPO / "stdlib" / "wordnet-review.toml"
OUTPUT = REPO / "stdlib" / "wordnet.nsv"
CATEGORIES = REPO / "stdlib" / "categories.nsv"
PRIMITIVES = REPO / "stdlib" / "primitives.nsv"

SS_TYPE_NUMBER = {"n": 1, "v": 2, "a": 3, "r": 4, "s": 5}
POS_FILE = {"n": "noun", "v": "verb"}


class ReviewError(Exception):
    """The mapping names something the database or stdlib does not have."""


# ---- The database -----------------------------------------------------------------------


@dataclass
class Synset:
    offset: str
    pos: str
    lex_filenum: int
    # (lemma as written in the database, lex_id)
    words: list[tuple[str, int]]
    # (pointer symbol, target offset, target pos)
    pointers: list[tuple[str, str, str]]
    gloss: str

    @property
    def lemmas(self) -> list[str]:
        return [normalise(w) for w, _ in self.words]

    @property
    def definition(self) -> str:
        """The gloss without its quoted example sentences."""
        parts = [p.strip() for p in self.gloss.split(";")]
        kept = [p for p in parts if p and not p.startswith('"')]
        return "; ".join(kept)

    @property
    def examples(self) -> list[str]:
        return re.findall(r'"([^"]*)"', self.gloss)

    def sense_key(self, lemma: str) -> str:
        for w, lex_id in self.words:
            if w.lower() == lemma.lower():
                return (
                    f"{w.lower()}%{SS_TYPE_NUMBER[self.pos]}:{self.lex_filenum:02d}:{lex_id:02d}::"
                )
        raise KeyError(lemma)

    def hypernyms(self) -> list[str]:
        return [off for sym, off, pos in self.pointers if sym in ("@", "@i") and pos == self.pos]


def normalise(word: str) -> str:
    """A database lemma as categories.nsv writes nouns: lower case, `_` and `-` as spaces,
    an adjective's syntactic marker ("(a)") removed."""
    word = re.sub(r"\([a-z]+\)$", "", word)
    return re.sub(r"[_\-]+", " ", word.lower()).strip()


def parse_data_line(line: str) -> Synset:
    head, _, gloss = line.partition(" | ")
    f = head.split()
    offset, lex_filenum, ss_type = f[0], int(f[1]), f[2]
    w_cnt = int(f[3], 16)
    i = 4
    words = []
    for _ in range(w_cnt):
        words.append((f[i], int(f[i + 1], 16)))
        i += 2
    p_cnt = int(f[i])
    i += 1
    pointers = []
    for _ in range(p_cnt):
        pointers.append((f[i], f[i + 1], f[i + 2]))
        i += 4
    pos = "a" if ss_type == "s" else ss_type
    return Synset(offset, pos, lex_filenum, words, pointers, gloss.strip())


class WordNet:
    def __init__(self, root: Path):
        self.root = Path(root)
        self._data: dict[str, dict[str, Synset]] = {}
        self._index: dict[str, dict[str, list[str]]] = {}
        for pos in POS_FILE:
            for kind in ("index", "data"):
                p = self.root / f"{kind}.{POS_FILE[pos]}"
                if not p.is_file():
                    raise FileNotFoundError(
                        f"{p} is missing: install the database with "
                        "`apt-get install -y --no-install-recommends wordnet-base` "
                        "or pass --wordnet DIR"
                    )

    def _load(self, pos: str) -> None:
        if pos in self._data:
            return
        data: dict[str, Synset] = {}
        with open(self.root / f"data.{POS_FILE[pos]}", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("  "):  # the licence header
                    continue
                s = parse_data_line(line.rstrip("\n"))
                data[s.offset] = s
        index: dict[str, list[str]] = {}
        with open(self.root / f"index.{POS_FILE[pos]}", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("  "):
                    continue
                f = line.split()
                lemma, synset_cnt, p_cnt = f[0], int(f[2]), int(f[3])
                offsets = f[4 + p_cnt + 2 :]
                assert len(offsets) == synset_cnt, line
                index[lemma] = offsets
        self._data[pos] = data
        self._index[pos] = index

    def synset(self, offset: str, pos: str) -> Synset:
        self._load(pos)
        return self._data[pos][offset]

    def senses(self, word: str, pos: str) -> list[tuple[Synset, str]]:
        """The senses of a word in WordNet's order (most frequent first), with the word's
        sense key in each."""
        self._load(pos)
        lemma = word.lower().replace(" ", "_")
        out = []
        for off in self._index[pos].get(lemma, []):
            s = self._data[pos][off]
            out.append((s, s.sense_key(lemma)))
        return out

    def by_key(self, key: str) -> Synset:
        m = re.fullmatch(r"([^%]+)%([1-5]):(\d\d):(\d\d)::", key)
        if not m:
            raise ReviewError(f"malformed sense key {key!r} (expected lemma%n:ff:ii::)")
        lemma, ss, filenum, lex_id = m.group(1), int(m.group(2)), int(m.group(3)), int(m.group(4))
        pos = {1: "n", 2: "v"}.get(ss)
        if pos is None:
            raise ReviewError(f"{key}: only noun and verb senses are used")
        for s, _ in self.senses(lemma, pos):
            for w, lid in s.words:
                if w.lower() == lemma and lid == lex_id and s.lex_filenum == filenum:
                    return s
        raise ReviewError(f"sense key {key} is not in the database")

    def hypernym_levels(self, s: Synset, depth: int, stop: set[str]) -> list[list[Synset]]:
        """Hypernyms level by level (all parents of a level, breadth first), stopping at
        `depth` levels or at a synset in `stop` (which is not included)."""
        levels: list[list[Synset]] = []
        frontier = [s]
        seen = {s.offset}
        for _ in range(depth):
            nxt = []
            for node in frontier:
                for off in node.hypernyms():
                    if off in seen or off in stop:
                        continue
                    seen.add(off)
                    nxt.append(self.synset(off, s.pos))
            if not nxt:
                break
            levels.append(nxt)
            frontier = nxt
        return levels

    def hypernym_words(self, s: Synset, depth: int = 4, stop: set[str] = frozenset()) -> list[str]:
        return [w for level in self.hypernym_levels(s, depth, set(stop)) for n in level for w in n.lemmas]

    def licence(self) -> str:
        """The licence header of the database files (the WordNet 3.0 licence)."""
        lines = []
        with open(self.root / "data.noun", encoding="utf-8") as fh:
            for line in fh:
                if not line.startswith("  "):
                    break
                lines.append(re.sub(r"^\s+\d+ ?", "", line.rstrip()))
        return "\n".join(lines).strip()


# ---- stdlib's names -----------------------------------------------------------------------


def stdlib_categories(path: Path = CATEGORIES) -> list[str]:
    """Category names in declaration order (a light scan: the compiler owns the parser)."""
    return re.findall(r"^category\s+(\w+)", path.read_text(encoding="utf-8"), re.M)


def stdlib_names(path: Path, head: str) -> set[str]:
    return set(re.findall(rf"^{head}\s+(\w+)", path.read_text(encoding="utf-8"), re.M))


# ---- Generation ---------------------------------------------------------------------------


def dedup(words):
    seen, out = set(), []
    for w in words:
        if w and w not in seen:
            seen.add(w)
            out.append(w)
    return out


def sense_record(s: Synset, key: str, relation: str) -> dict:
    return {
        "key": key,
        "offset": f"{s.offset}-{s.pos}",
        "relation": relation,
        "lemmas": dedup(s.lemmas),
        "gloss": s.definition,
    }


def entry(
    wn: WordNet, name: str, spec: dict, depth: int, stop: set[str], global_drop: set[str], seen: set[str]
) -> dict:
    """One category or verb class from its reviewed mapping. `global_drop` words are removed
    too; every word generated before the drops is added to `seen`."""
    known = {"is", "kind_of", "package", "part", "drop", "depth", "note", "ops"}
    unknown = set(spec) - known
    if unknown:
        raise ReviewError(f"{name}: unknown field(s) {sorted(unknown)}")
    depth = int(spec.get("depth", depth))
    senses, synonyms, levels = [], [], []

    def add_levels(new_levels):
        for i, level in enumerate(new_levels):
            while len(levels) <= i:
                levels.append([])
            levels[i].extend(level)

    for relation in ("is", "package", "kind_of"):
        for key in spec.get(relation, []):
            s = wn.by_key(key)
            senses.append(sense_record(s, key, relation))
            hyper = [[w for n in level for w in n.lemmas] for level in wn.hypernym_levels(s, depth, stop)]
            if relation == "kind_of":
                # The synset itself is the first level of the path.
                add_levels([s.lemmas] + hyper[: max(depth - 1, 0)])
            else:
                synonyms.extend(s.lemmas)
                add_levels(hyper)
    if not any(r in spec for r in ("is", "kind_of")):
        raise ReviewError(f"{name}: needs `is` or `kind_of`")

    parts = []
    for key in spec.get("part", []):
        s = wn.by_key(key)
        parts.append({"key": key, "offset": f"{s.offset}-{s.pos}", "lemmas": dedup(s.lemmas), "gloss": s.definition})

    drop = spec.get("drop", [])
    produced = set(synonyms) | {w for level in levels for w in level} | {w for p in parts for w in p["lemmas"]}
    stale = [w for w in drop if w not in produced]
    if stale:
        raise ReviewError(f"{name}: dropped word(s) {stale} are not in the generated words")
    seen |= produced
    dropped = set(drop) | global_drop
    synonyms = [w for w in dedup(synonyms) if w not in dropped]
    hypernyms = [w for w in dedup(w for level in levels for w in level) if w not in dropped and w not in synonyms]
    for p in parts:
        p["lemmas"] = [w for w in p["lemmas"] if w not in dropped]

    gloss = next((s["gloss"] for s in senses if s["relation"] == "is"), None)
    out = {}
    if "ops" in spec:
        out["ops"] = list(spec["ops"])
    out["senses"] = senses
    out["synonyms"] = synonyms
    out["hypernyms"] = hypernyms
    if parts:
        out["parts"] = parts
    out["gloss"] = gloss
    if drop:
        out["dropped"] = list(drop)
    if "note" in spec:
        out["note"] = spec["note"]
    return out


def generate(wordnet: Path, mapping: Path = MAPPING, strict: bool = False) -> tuple[str, list[str]]:
    """The text of stdlib/wordnet.nsv, and warnings. `strict`: a stdlib category without a
    reviewed sense is an error, not a warning."""
    wn = WordNet(wordnet)
    review = tomllib.loads(mapping.read_text(encoding="utf-8"))
    settings = review.get("settings", {})
    stop = set()
    for key in settings.get("stop", []):
        stop.add(wn.by_key(key).offset)
    warnings = []

    cats_spec = review.get("category", {})
    stdlib = stdlib_categories()
    # The output follows the mapping's order, so that a category arriving in categories.nsv
    # under a name the mapping already has changes nothing here.
    missing = [c for c in stdlib if c not in cats_spec]
    if missing:
        msg = f"categories of {CATEGORIES.name} without a reviewed sense (no WordNet data): {', '.join(missing)}"
        if strict:
            raise ReviewError(msg)
        warnings.append(msg)
    pending = [c for c in cats_spec if c not in stdlib]
    if pending:
        warnings.append(f"mapped but not (yet) in {CATEGORIES.name}: {', '.join(pending)}")
    order = list(cats_spec)
    global_drop = set(settings.get("drop", []))
    seen: set[str] = set()
    categories = {
        c: entry(wn, c, cats_spec[c], settings.get("noun_depth", 4), stop, global_drop, seen) for c in order
    }

    verb_classes = stdlib_names(REPO / "stdlib" / "lexicon.nsv", "verb")
    primitives = stdlib_names(PRIMITIVES, "primitive")
    verbs = {}
    for cls, spec in review.get("verb", {}).items():
        if cls not in verb_classes:
            raise ReviewError(f"verb class {cls} is not declared in stdlib/lexicon.nsv")
        for op in spec.get("ops", []):
            if op not in primitives:
                raise ReviewError(f"verb.{cls}: {op} is not a primitive of {PRIMITIVES.name}")
        verbs[cls] = entry(wn, cls, spec, settings.get("verb_depth", 1), stop, global_drop, seen)
    stale = sorted(global_drop - seen)
    if stale:
        raise ReviewError(f"settings.drop: {stale} are not in any generated words")

    import hashlib

    sums = {}
    for f in ("data.noun", "index.noun", "data.verb", "index.verb"):
        sums[f] = hashlib.sha256((wordnet / f).read_bytes()).hexdigest()
    doc = {
        "generated": (
            "GENERATED FILE, do not edit: `python3 scripts/wordnet_lexicon.py generate` writes it "
            "from the WordNet 3.0 database files (Debian package wordnet-base) and the reviewed "
            "sense mapping stdlib/wordnet-review.toml; edit the mapping and regenerate. "
            "`python3 scripts/wordnet_lexicon.py check` fails when this file is stale."
        ),
        "source": {"wordnet": "3.0", "files_sha256": sums},
        "licence": wn.licence(),
        "dropped_everywhere": sorted(global_drop),
        "format": (
            "One `knowledge category NAME` per stdlib category and one `knowledge verb CLASS` per "
            "verb class of the lexicon: `sense` (the sense keys the category or class is; for a "
            "grocery also its package), `kind_of` (sense keys it is a kind of, when WordNet has "
            "no synset for it), `synonym` (lemmas of the `sense` synsets, lower case, '_' and '-' "
            "as spaces), `hypernym` (nearest first, up to the reviewed depth, stopping below "
            "settings.stop), `part` (a part it is known by), `gloss` (definitions without "
            "examples, of the senses and parts). The doc comment is the review note: why this "
            "sense. The semantic route of grounding reads them (compiler/src/semantic)."
        ),
        "categories": categories,
        "verbs": verbs,
    }
    return render_nsv(doc), warnings


def nsv_string(text: str) -> str:
    """A `.nsv` string literal (one line; `\\` and `"` escaped)."""
    text = " ".join(text.split())
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def nsv_list(words) -> str:
    return ", ".join(nsv_string(w) for w in words)


def comment_block(text: str, width: int = 92) -> list[str]:
    """`text` as `//` comment lines (paragraphs kept, lines wrapped at `width`)."""
    import textwrap

    out = []
    for para in text.split("\n"):
        para = para.strip()
        if not para:
            out.append("//")
            continue
        out.extend("// " + line for line in textwrap.wrap(para, width - 3))
    return out


def render_entry(kind: str, name: str, e: dict) -> list[str]:
    out = []
    if e.get("note"):
        out.extend("/// " + line for line in __import__("textwrap").wrap(e["note"], 88))
    out.append(f"knowledge {kind} {name} {{")
    is_keys = [s["key"] for s in e["senses"] if s["relation"] in ("is", "package")]
    kind_keys = [s["key"] for s in e["senses"] if s["relation"] == "kind_of"]
    if is_keys:
        out.append(f"  sense {nsv_list(is_keys)}")
    if kind_keys:
        out.append(f"  kind_of {nsv_list(kind_keys)}")
    if e.get("ops"):
        out.append(f"  // selects {', '.join(e['ops'])}")
    if e["synonyms"]:
        out.append(f"  synonym {nsv_list(e['synonyms'])}")
    if e["hypernyms"]:
        out.append(f"  hypernym {nsv_list(e['hypernyms'])}")
    glosses = []
    for s in e["senses"]:
        if s["relation"] in ("is", "package") and s["gloss"] and s["gloss"] not in glosses:
            glosses.append(s["gloss"])
    for p in e.get("parts", []):
        if p["lemmas"]:
            out.append(f"  part {nsv_list(p['lemmas'])}")
        if p["gloss"] and p["gloss"] not in glosses:
            glosses.append(p["gloss"])
    for g in glosses:
        out.append(f"  gloss {nsv_string(g)}")
    if e.get("dropped"):
        out.extend("  " + line for line in comment_block("dropped in review: " + ", ".join(e["dropped"]), 90))
    out.append("}")
    return out


def render_nsv(doc: dict) -> str:
    lines = comment_block(doc["generated"])
    lines.append("//")
    lines.extend(comment_block(doc["format"]))
    lines.append("//")
    sums = doc["source"]["files_sha256"]
    lines.append(f"// Source: WordNet {doc['source']['wordnet']}; sha256 of the database files read:")
    for f, h in sums.items():
        lines.append(f"//   {f} {h}")
    if doc["dropped_everywhere"]:
        lines.extend(comment_block("Dropped everywhere in review: " + ", ".join(doc["dropped_everywhere"])))
    lines.append("//")
    lines.extend(comment_block("The WordNet 3.0 licence, as the database files state it:"))
    lines.extend(comment_block(doc["licence"]))
    lines.append("")
    lines.append("// ---- Categories " + "-" * 74)
    for name, e in doc["categories"].items():
        lines.append("")
        lines.extend(render_entry("category", name, e))
    lines.append("")
    lines.append("// ---- Verb classes " + "-" * 72)
    for name, e in doc["verbs"].items():
        lines.append("")
        lines.extend(render_entry("verb", name, e))
    return "\n".join(lines) + "\n"


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wordnet", type=Path, default=DEFAULT_WORDNET, help="directory of the database files")
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate", help=f"write {OUTPUT.relative_to(REPO)}")
    g.add_argument("--out", type=Path, default=OUTPUT)
    g.add_argument("--strict", action="store_true", help="fail on a stdlib category without a reviewed sense")
    sub.add_parser("check", help=f"exit 1 if {OUTPUT.relative_to(REPO)} differs from a fresh generation")
    s = sub.add_parser("show", help="list the senses of a word, for reviewing the mapping")
    s.add_argument("word")
    s.add_argument("--pos", choices=["n", "v"], default="n")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "show":
            wn = WordNet(args.wordnet)
            for syn, key in wn.senses(args.word, args.pos):
                hyper = " > ".join(", ".join(n.lemmas) for level in wn.hypernym_levels(syn, 6, set()) for n in level[:1])
                print(f"{key:32} {', '.join(syn.lemmas)}\n{'':32} {syn.definition}\n{'':32} > {hyper}")
            return 0
        text, warnings = generate(args.wordnet, strict=getattr(args, "strict", False))
        for w in warnings:
            print(f"wordnet_lexicon: note: {w}", file=sys.stderr)
        if args.cmd == "generate":
            write_atomic(args.out, text)
            print(f"wordnet_lexicon: wrote {args.out}", file=sys.stderr)
            return 0
        current = OUTPUT.read_text(encoding="utf-8") if OUTPUT.exists() else ""
        if current != text:
            print(f"wordnet_lexicon: {OUTPUT} is stale: run `python3 scripts/wordnet_lexicon.py generate`", file=sys.stderr)
            return 1
        print(f"wordnet_lexicon: {OUTPUT.relative_to(REPO)} is up to date", file=sys.stderr)
        return 0
    except (ReviewError, FileNotFoundError) as e:
        print(f"wordnet_lexicon: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
