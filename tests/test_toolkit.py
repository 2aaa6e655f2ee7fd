"""The composition root (olga.toolkit): one command table, the same whatever is imported first."""

from __future__ import annotations

import json
import subprocess
import sys

from olga import toolkit
from olga.tclbridge import CommandTable

ROWS = ("import json, sys; from olga import toolkit; "
        "t = toolkit.build_table(); "
        "print(json.dumps([[r.name, r.spec, r.source] for r in t]))")

FIRST = [
    None,
    "olga.speech.commands",
    "olga.speech.timeline",
    "olga.anim.commands",
    "olga.anim.idle",
    "olga.commands",
    "olga.video",
    "olga.headless",
    "olga.tclbridge",
    "olga.app.timeline",
    "olga.app.window",
    "editor.commands",
]


def _rows_after_importing(first: str | None) -> list:
    code = ROWS if first is None else f"import {first}; " + ROWS
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_every_import_order_gives_the_same_rows():
    rows = {first: _rows_after_importing(first) for first in FIRST}
    expected = rows[None]
    for first, got in rows.items():
        assert got == expected, f"importing {first} first changed the command table"
    names = [r[0] for r in expected]
    # the documented order: builtins, the stage, gestures, speech, the timeline
    assert names[:3] == ["olga::help", "olga::doc", "olga::character load"]
    assert names.index("olga::held") < names.index("olga::say") < names.index("olga::timeline info")
    assert names[-1] == "olga::timeline scrub"


def test_importing_a_subsystem_adds_no_rows_anywhere():
    code = ("import olga.commands, olga.anim.commands, olga.speech.commands, olga.speech.timeline, "
            "editor.commands; from olga.tclbridge import CommandTable; "
            "print(len(CommandTable()))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(len(CommandTable()))  # the two builtins only


def test_build_table_calls_each_subsystem_once_in_order():
    table = toolkit.build_table()
    assert len({r.name for r in table}) == len(table)
    again = toolkit.build_table()
    assert [r.name for r in again] == [r.name for r in table]
    assert again is not table  # fresh each call: callers may add rows
    again.add("olga::extra", "", lambda ctx: None, "Extra.")
    assert "olga::extra" not in toolkit.standard_table()


def test_editor_table_is_the_toolkit_table_then_its_own():
    from editor.commands import full_table

    toolkit_names = [r.name for r in toolkit.build_table()]
    names = [r.name for r in full_table()]
    assert names[:len(toolkit_names)] == toolkit_names
    assert all(n.startswith("olga::edit") for n in names[len(toolkit_names):])
    assert len(names) > len(toolkit_names)
