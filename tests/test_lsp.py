"""`pfc lsp` driven as an editor drives it: a `pfc lsp` process, JSON-RPC over its stdio."""

import json
import pathlib
import queue
import re
import subprocess
import sys
import threading

import pytest

from conftest import ROOT, SPECS, pfc_command

pytest.importorskip("pygls")

from pfc.lang.parser import normalise, parse_text  # noqa: E402
from pfc.lang.printer import print_spec  # noqa: E402

QUADRUPED = SPECS / "quadruped.pf"
URI = QUADRUPED.as_uri()
TEXT = QUADRUPED.read_text(encoding="utf-8")
WAIT = 20      # seconds for one answer; a live server gives each in well under one


class Client:
    """A minimal LSP client: Content-Length framed JSON-RPC, answers matched by id, the
    server's notifications kept in order for `notification` to wait on."""

    def __init__(self):
        self.process = subprocess.Popen(pfc_command() + ["lsp"], cwd=ROOT, stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self.messages: queue.Queue = queue.Queue()
        self.notifications: list = []
        self.next_id = 0
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        out = self.process.stdout
        while True:
            headers = {}
            while (line := out.readline().decode("ascii")) not in ("\r\n", ""):
                key, _, value = line.partition(":")
                headers[key.strip().lower()] = value.strip()
            if not line:
                return
            self.messages.put(json.loads(out.read(int(headers["content-length"]))))

    def send(self, message: dict):
        body = json.dumps({"jsonrpc": "2.0", **message}).encode("utf-8")
        self.process.stdin.write(b"Content-Length: %d\r\n\r\n%s" % (len(body), body))
        self.process.stdin.flush()

    def notify(self, method: str, params: dict):
        self.send({"method": method, "params": params})

    def _next(self) -> dict:
        message = self.messages.get(timeout=WAIT)
        if "id" not in message:
            self.notifications.append(message)
        return message

    def request(self, method: str, params: dict | None = None):
        self.next_id += 1
        self.send({"id": self.next_id, "method": method, "params": params})
        while True:
            message = self._next()
            if message.get("id") == self.next_id and "method" not in message:
                assert "error" not in message, message
                return message["result"]

    def notification(self, method: str, test=lambda params: True) -> dict:
        """The first notification of `method` (seen before, or still to come) whose params pass `test`;
        those it passes over are dropped."""
        while True:
            while self.notifications:
                message = self.notifications.pop(0)
                if message["method"] == method and test(message["params"]):
                    return message["params"]
            self._next()

    def open(self, text: str, uri: str = URI):
        self.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "pf", "version": 1,
                                                              "text": text}})

    def change(self, text: str, version: int, uri: str = URI):
        self.notify("textDocument/didChange", {"textDocument": {"uri": uri, "version": version},
                                               "contentChanges": [{"text": text}]})

    def diagnostics(self, version: int, uri: str = URI) -> list:
        return self.notification("textDocument/publishDiagnostics",
                                 lambda p: p["uri"] == uri and p.get("version") == version)["diagnostics"]


@pytest.fixture
def lsp():
    client = Client()
    try:
        result = client.request("initialize", {"processId": None, "rootUri": ROOT.as_uri(), "capabilities": {}})
        assert result["serverInfo"]["name"] == "pfc"
        client.notify("initialized", {})
        yield client
        client.request("shutdown")
        client.notify("exit", None)
        assert client.process.wait(timeout=WAIT) == 0
    finally:
        client.process.kill()
        client.process.wait()


def at(text: str, needle: str, occurrence: int = 1, offset: int = 0) -> dict:
    """The LSP position of the `occurrence`-th `needle` in text, `offset` characters into it."""
    index = -1
    for _ in range(occurrence):
        index = text.index(needle, index + 1)
    index += offset
    line = text.count("\n", 0, index)
    return {"line": line, "character": index - (text.rfind("\n", 0, index) + 1)}


def line_of(text: str, needle: str) -> int:
    return at(text, needle)["line"]


def test_a_misspelt_target_is_reported_where_it_is_typed_in_the_unsaved_buffer(lsp):
    lsp.open(TEXT)
    assert lsp.diagnostics(1) == []                       # the paper's spec is clean
    broken = TEXT.replace("-> Urgent when any front3 <= danger priority 5",
                          "-> Urgnet when any front3 <= danger priority 5", 1)
    lsp.change(broken, 2)
    [d] = lsp.diagnostics(2)
    start = at(broken, "Urgnet")
    assert d["range"] == {"start": start, "end": {**start, "character": start["character"] + len("Urgnet")}}
    assert d["code"] == "E0205" and d["severity"] == 1 and d["source"] == "pfc"
    assert "`Urgnet`" in d["message"] and "hint: did you mean `Urgent`?" in d["message"]
    assert QUADRUPED.read_text(encoding="utf-8") == TEXT       # checked from the editor, not the disk


def test_the_exhaustive_checks_publish_after_the_fast_ones(lsp):
    # Urgent no longer forbids B when the rear is blocked: only the exhaustive check sees the property fail
    weak = TEXT.replace("B 5, B VETO when dist[7] <= near or dist[0] <= danger or dist[6] <= danger, else -5",
                        "B 5, else -5", 1)
    lsp.open(weak)
    fast = lsp.diagnostics(1)
    assert not any(d["code"] == "E0504" for d in fast)
    full = lsp.diagnostics(1)
    failed = [d for d in full if d["code"] == "E0504"]
    assert failed and all(d["severity"] == 1 for d in failed)
    assert any("note: " in d["message"] for d in failed)      # the counterexample comes along


def test_hover_on_a_state_shows_its_vector(lsp):
    lsp.open(TEXT)
    result = lsp.request("textDocument/hover", {"textDocument": {"uri": URI},
                                                "position": at(TEXT, "-> Narrow when", offset=4)})
    value = result["contents"]["value"]
    assert "Avoid.Narrow" in value
    assert "F 8, FL 2, FR 2, L -5, R -5, BL -10, B -10, BR -10, each dist <= near: VETO, " \
           "each sweep <= danger: VETO" in value


def test_hover_on_a_sensor_shows_its_levels_and_on_a_constant_its_value(lsp):
    lsp.open(TEXT)
    sensor = lsp.request("textDocument/hover", {"textDocument": {"uri": URI},
                                                "position": at(TEXT, "any front3 <= danger", offset=5)})
    assert "group front3 = dist[2..4]" in sensor["contents"]["value"]
    assert "levels { danger < 15, near < 30, mid < 50, far }" in sensor["contents"]["value"]
    const = lsp.request("textDocument/hover", {"textDocument": {"uri": URI},
                                               "position": at(TEXT, "each dist <= near: VETO", offset=20)})
    assert "const VETO = -5" in const["contents"]["value"]
    tunable = lsp.request("textDocument/hover", {"textDocument": {"uri": URI},
                                                 "position": at(TEXT, "F AHEAD, FL 2", offset=3)})
    assert "const AHEAD = 6 tune 1 .. 10" in tunable["contents"]["value"]


def test_definition_of_a_target_is_the_state_of_its_own_module(lsp):
    lsp.open(TEXT)
    # `Avoid` names a state of Avoid (line of `state Avoid initial`) and the module; a target is the state
    [target] = lsp.request("textDocument/definition", {"textDocument": {"uri": URI},
                                                       "position": at(TEXT, "-> Avoid when dist[1] >= far", offset=3)})
    assert target["uri"] == URI and target["range"]["start"] == at(TEXT, "state Avoid initial", offset=6)
    # `Short` is a state of LMnavi only; the mode's `-> Blindness` is a mode
    [short] = lsp.request("textDocument/definition", {"textDocument": {"uri": URI},
                                                      "position": at(TEXT, "-> Short when", offset=4)})
    assert short["range"]["start"]["line"] == line_of(TEXT, "state Short {")
    [mode] = lsp.request("textDocument/definition", {"textDocument": {"uri": URI},
                                                     "position": at(TEXT, "-> Blindness on leg", offset=4)})
    assert mode["range"]["start"]["line"] == line_of(TEXT, "mode Blindness initial")


def test_references_of_a_sensor_are_its_uses_everywhere(lsp):
    lsp.open(TEXT)
    found = lsp.request("textDocument/references", {"textDocument": {"uri": URI}, "context": {"includeDeclaration": True},
                                                    "position": at(TEXT, "module LMnavi uses ir", offset=19)})
    lines = normalise(TEXT).split("\n")
    words = [lines[r["range"]["start"]["line"]][r["range"]["start"]["character"]:r["range"]["end"]["character"]]
             for r in found]
    assert set(words) == {"ir"}
    # every `ir` of the text outside comments (no other symbol is called `ir`), counted independently
    expected = sum(len(re.findall(r"\bir\b", line.split("#")[0])) for line in lines)
    assert len(found) == expected
    assert found[0]["range"]["start"] == at(TEXT, "sensor ir: landmark", offset=7)
    without = lsp.request("textDocument/references", {"textDocument": {"uri": URI}, "context": {"includeDeclaration": False},
                                                      "position": at(TEXT, "module LMnavi uses ir", offset=19)})
    assert len(without) == expected - 1


def test_completion_after_an_arrow_offers_the_states_of_the_module_being_written(lsp):
    lsp.open(TEXT)
    lsp.diagnostics(1)
    typing = TEXT.replace("    state Wide {\n", "    state Wide {\n        -> \n", 1)   # does not parse
    lsp.change(typing, 2)
    position = at(typing, "        -> \n", offset=11)
    items = lsp.request("textDocument/completion", {"textDocument": {"uri": URI}, "position": position})
    labels = {i["label"] for i in (items["items"] if isinstance(items, dict) else items)}
    assert labels == {"None", "Wide", "Short", "Goal"}      # LMnavi's, not Avoid's or Compass's
    levels = lsp.request("textDocument/completion", {"textDocument": {"uri": URI},
                                                     "position": at(TEXT, "dist[1] <= mid and", offset=11)})
    assert [i["label"] for i in levels] == ["danger", "near", "mid", "far"]


def test_formatting_gives_what_pfc_fmt_writes(lsp):
    messy = TEXT.replace("\n    state ", "\n  state ").replace("    on Avoid, LMnavi", "on Avoid,LMnavi")
    assert messy != TEXT
    lsp.open(messy)
    [edit] = lsp.request("textDocument/formatting", {"textDocument": {"uri": URI},
                                                     "options": {"tabSize": 4, "insertSpaces": True}})
    spec_file, _, comments = parse_text(messy, str(QUADRUPED))
    assert edit["newText"] == print_spec(spec_file, comments, normalise(messy)) == TEXT
    assert edit["range"]["start"] == {"line": 0, "character": 0}
    assert edit["range"]["end"] == {"line": messy.count("\n"), "character": 0}
    lsp.change(TEXT, 2)
    assert lsp.request("textDocument/formatting", {"textDocument": {"uri": URI},
                                                   "options": {"tabSize": 4, "insertSpaces": True}}) == []
    lsp.change(TEXT.replace("mode Found {", "mode Found {{"), 3)
    assert lsp.request("textDocument/formatting", {"textDocument": {"uri": URI},
                                                   "options": {"tabSize": 4, "insertSpaces": True}}) == []


def test_the_outline_lists_the_modules_with_their_states(lsp):
    lsp.open(TEXT)
    symbols = lsp.request("textDocument/documentSymbol", {"textDocument": {"uri": URI}})
    by_name = {s["name"]: s for s in symbols}
    assert [s["name"] for s in symbols if s["kind"] == 2] == ["Avoid", "Compass", "LMnavi"]    # Module
    assert [c["name"] for c in by_name["LMnavi"]["children"]] == ["None", "Wide", "Short", "Goal"]
    assert {"quadruped", "dist", "heading", "ir", "front3", "Blindness", "Found", "Arrival", "mission",
            "table"} <= set(by_name)
    avoid = by_name["Avoid"]
    assert avoid["selectionRange"]["start"] == at(TEXT, "module Avoid uses", offset=7)
    assert avoid["range"]["start"]["line"] == line_of(TEXT, "module Avoid uses")


def test_an_imported_files_names_resolve_into_it(lsp, tmp_path):
    common = tmp_path / "common"
    common.mkdir()
    (common / "consts.pf").write_text("const GAIN = 4\n", encoding="utf-8")
    main = tmp_path / "main.pf"
    text = 'import "common/consts.pf"\n' + TEXT.replace("F 8, FL 2", "F GAIN, FL 2")
    main.write_text("", encoding="utf-8")                    # on disk: nothing yet
    uri = main.as_uri()
    lsp.open(text, uri)
    assert lsp.diagnostics(1, uri) == []
    [where] = lsp.request("textDocument/definition", {"textDocument": {"uri": uri},
                                                      "position": at(text, "F GAIN", offset=3)})
    assert where["uri"] == (common / "consts.pf").as_uri()
    assert where["range"]["start"] == {"line": 0, "character": 6}
    # an error in the imported file shows at the import that reads it
    (common / "consts.pf").write_text("const GAIN = x\n", encoding="utf-8")
    lsp.change(text, 2, uri)
    [d] = lsp.diagnostics(2, uri)
    assert d["range"]["start"]["line"] == 0 and d["message"].startswith(str(pathlib.Path("common", "consts.pf")) + ":1:")


def test_without_pygls_the_command_says_what_to_install():
    hide = "import sys; sys.modules.update(pygls=None, lsprotocol=None); from pfc.cli import main; main(['lsp'])"
    r = subprocess.run([sys.executable, "-c", hide], cwd=ROOT, capture_output=True, text=True, timeout=WAIT)
    assert r.returncode == 2 and "pip install 'pfc[lsp]'" in r.stderr
