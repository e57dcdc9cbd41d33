// Starts `pfc lsp` (pfc.command) for .pf files and talks to it over stdio.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const [command, ...args] = vscode.workspace.getConfiguration("pfc").get("command", ["pfc", "lsp"]);
  client = new LanguageClient(
    "pfc",
    "pfc language server",
    { command, args },
    {
      documentSelector: [
        { scheme: "file", language: "pf" },
        { scheme: "untitled", language: "pf" },
      ],
    },
  );
  context.subscriptions.push(client);
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
