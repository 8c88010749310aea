// The VS Code client of the nsvlac language server: starts `nsvlac lsp --stdio` (the binary
// from the `nsvla.server.path` setting) for `.nsv` documents, and restarts it when that
// setting changes or on the "nsvla: Restart the language server" command.
"use strict";

const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

/** @type {LanguageClient | undefined} */
let client;

function serverOptions() {
  const config = vscode.workspace.getConfiguration("nsvla");
  const command = config.get("server.path", "nsvlac") || "nsvlac";
  const args = ["lsp", ...config.get("server.extraArgs", [])];
  // vscode-languageclient appends `--stdio` for the stdio transport.
  return { command, args, transport: TransportKind.stdio };
}

async function start(context) {
  client = new LanguageClient(
    "nsvla",
    "nsvla",
    serverOptions(),
    {
      documentSelector: [{ language: "nsv" }],
      synchronize: {
        // What documents import: a change on disk re-checks the documents that import it.
        fileEvents: vscode.workspace.createFileSystemWatcher("**/*.{nsv,bddl}"),
      },
    }
  );
  try {
    await client.start();
  } catch (e) {
    const path = serverOptions().command;
    vscode.window.showErrorMessage(
      `nsvla: could not start \`${path} lsp --stdio\` (${e}). Set "nsvla.server.path" to the nsvlac binary.`
    );
  }
}

async function restart(context) {
  if (client) {
    await client.stop().catch(() => {});
    client = undefined;
  }
  await start(context);
}

async function activate(context) {
  context.subscriptions.push(
    vscode.commands.registerCommand("nsvla.restartServer", () => restart(context)),
    vscode.workspace.onDidChangeConfiguration((e) => {
      if (e.affectsConfiguration("nsvla.server")) {
        restart(context);
      }
    })
  );
  await start(context);
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate, serverOptions };
