// Grammar tests: each fixture in test/fixtures/*.nsv is tokenised with the extension's
// TextMate grammar (vscode-textmate + vscode-oniguruma, the engine VS Code itself uses) and
// checked against the scope assertions written in it.
//
// An assertion is a comment line under the source line it checks (assertion lines are not
// source lines themselves):
//   //   ^^^^ entity.name.type.nsv            the columns under the carets
//   // <---- keyword.declaration.type.nsv    `<` then one `-` per column, from column 0
//   //   ^^^ - entity.name.type.nsv          `-` before a scope: must NOT be there
// Every marked column's token must carry each listed scope (exactly, as one of its scopes)
// and none of the excluded ones. A fixture must make at least one assertion.
"use strict";

const test = require("node:test");
const assert = require("node:assert");
const fs = require("node:fs");
const path = require("node:path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const root = path.join(__dirname, "..");
const wasm = fs.readFileSync(require.resolve("vscode-oniguruma/release/onig.wasm"));
const onigLib = oniguruma.loadWASM(wasm.buffer).then(() => ({
  createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
  createOnigString: (s) => new oniguruma.OnigString(s),
}));

const registry = new vsctm.Registry({
  onigLib,
  loadGrammar: async (scopeName) => {
    if (scopeName !== "source.nsv") return null;
    const file = path.join(root, "syntaxes", "nsv.tmLanguage.json");
    return vsctm.parseRawGrammar(fs.readFileSync(file, "utf8"), file);
  },
});

const ASSERTION = /^\s*\/\/\s*(\^+|<-+)\s+(.+)$/;

/** Parse a fixture into source lines and assertions about them. */
function parseFixture(text) {
  const lines = text.split("\n");
  const source = []; // { line, text }
  const assertions = []; // { sourceIndex, columns, want, not, at }
  lines.forEach((text, i) => {
    const m = ASSERTION.exec(text);
    if (!m || source.length === 0) {
      source.push({ line: i + 1, text });
      return;
    }
    const marker = m[1];
    let columns;
    if (marker.startsWith("<")) {
      columns = [...Array(marker.length - 1).keys()];
    } else {
      const start = text.indexOf(marker);
      columns = [...Array(marker.length).keys()].map((k) => start + k);
    }
    const want = [];
    const not = [];
    let negate = false;
    for (const word of m[2].trim().split(/\s+/)) {
      if (word === "-") {
        negate = true;
      } else {
        (negate ? not : want).push(word);
      }
    }
    assertions.push({ sourceIndex: source.length - 1, columns, want, not, at: i + 1 });
  });
  return { source, assertions };
}

async function tokenize(lines) {
  const grammar = await registry.loadGrammar("source.nsv");
  let ruleStack = vsctm.INITIAL;
  return lines.map(({ text }) => {
    const r = grammar.tokenizeLine(text, ruleStack);
    ruleStack = r.ruleStack;
    return r.tokens;
  });
}

const fixtures = fs
  .readdirSync(path.join(__dirname, "fixtures"))
  .filter((f) => f.endsWith(".nsv"))
  .sort();

test("there are grammar fixtures", () => {
  assert.ok(fixtures.length >= 3, `fixtures: ${fixtures}`);
});

for (const name of fixtures) {
  test(`grammar: ${name}`, async () => {
    const text = fs.readFileSync(path.join(__dirname, "fixtures", name), "utf8");
    const { source, assertions } = parseFixture(text);
    assert.ok(assertions.length > 0, `${name} makes no assertion`);
    const tokens = await tokenize(source);
    const failures = [];
    for (const a of assertions) {
      const src = source[a.sourceIndex];
      for (const col of a.columns) {
        const tok = tokens[a.sourceIndex].find((t) => t.startIndex <= col && col < t.endIndex);
        const scopes = tok ? tok.scopes : [];
        const shown = `${name}:${src.line}:${col + 1} \`${src.text.slice(tok ? tok.startIndex : col, tok ? tok.endIndex : col + 1)}\` has [${scopes.join(", ")}] (assertion on line ${a.at})`;
        for (const s of a.want) {
          if (!scopes.includes(s)) failures.push(`${shown}: missing ${s}`);
        }
        for (const s of a.not) {
          if (scopes.includes(s)) failures.push(`${shown}: must not have ${s}`);
        }
      }
    }
    assert.deepStrictEqual(failures, []);
  });
}
