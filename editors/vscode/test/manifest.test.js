// The manifest declares what the extension ships: the `nsv` language for `.nsv` files,
// with its language configuration and its grammar, and the server path setting. The files
// it names must exist and agree with each other.
"use strict";

const test = require("node:test");
const assert = require("node:assert");
const fs = require("node:fs");
const path = require("node:path");

const root = path.join(__dirname, "..");
const manifest = JSON.parse(fs.readFileSync(path.join(root, "package.json"), "utf8"));

test("the nsv language is associated with .nsv files", () => {
  const langs = manifest.contributes.languages;
  assert.deepStrictEqual(langs.map((l) => l.id), ["nsv"]);
  assert.deepStrictEqual(langs[0].extensions, [".nsv"]);
  const conf = JSON.parse(fs.readFileSync(path.join(root, langs[0].configuration), "utf8"));
  assert.strictEqual(conf.comments.lineComment, "//");
});

test("the grammar file exists and declares the scope the manifest names", () => {
  const [g] = manifest.contributes.grammars;
  assert.strictEqual(g.language, "nsv");
  const grammar = JSON.parse(fs.readFileSync(path.join(root, g.path), "utf8"));
  assert.strictEqual(grammar.scopeName, g.scopeName);
});

test("the server binary is a setting and the entry point exists", () => {
  const props = manifest.contributes.configuration.properties;
  assert.strictEqual(props["nsvla.server.path"].default, "nsvlac");
  assert.ok(fs.existsSync(path.join(root, manifest.main)));
  const src = fs.readFileSync(path.join(root, manifest.main), "utf8");
  assert.match(src, /TransportKind\.stdio/, "the client starts `nsvlac lsp --stdio`");
});
