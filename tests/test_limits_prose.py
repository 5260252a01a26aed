"""The server's and the notebook's timeouts and limits as docs/internals.md states them ("Timeouts and limits of
`shadeview serve` and a notebook's view"): each row's value and the line it quotes follow the code's constant,
so changing a timeout without its row fails here (issue 31, "the README's limits section lists every limit and
timeout with its value and the error line it gives")."""

from __future__ import annotations

import re

from conftest import ROOT

HEADING = "### Timeouts and limits of `shadeview serve` and a notebook's view"


def rows() -> dict[str, str]:
    """Each row of the table, whole, by the first constant its first cell names."""
    text = (ROOT / "docs" / "internals.md").read_text(encoding="utf-8")
    table = text.split(HEADING, 1)[1].split("\n### ", 1)[0]
    out = {}
    for line in table.splitlines():
        names = re.findall(r"`([A-Z][A-Za-z_]*)`", line.split("|")[1]) if line.startswith("| ") else []
        for name in names:
            out.setdefault(name, line)
    return out


def expected() -> dict[str, list[str]]:
    """What each constant's row must say, made from the code's values."""
    from shadeview import notebook
    from shadeview.web import logtext, protocol, server

    rate = protocol.RateLimit()
    drops = protocol.DropLog(print)
    return {
        "HEADER_TIMEOUT_S": [f"| {server.HEADER_TIMEOUT_S:g} s |"],
        "ACK_TIMEOUT_S": [f"| {server.ACK_TIMEOUT_S:g} s |", f"no acknowledgement of a frame in {server.ACK_TIMEOUT_S:g} s",
                          f"not acknowledged in {server.ACK_TIMEOUT_S:g} s"],
        "HEARTBEAT_S": [f"every {server.HEARTBEAT_S:g} s; closed when its pong is {server.HEARTBEAT_S / 2:g} s late",
                        f"No PONG received after {server.HEARTBEAT_S / 2:.1f} seconds"],
        "WATCH_S": [f"| {server.WATCH_S:g} s |"],
        "MAX_SESSIONS": [f"| {server.MAX_SESSIONS} |", f"the server holds its limit of {server.MAX_SESSIONS} sessions",
                         f"the limit of {server.MAX_SESSIONS} sessions is reached"],
        "MAX_MESSAGE_BYTES": [f"| {protocol.MAX_MESSAGE_BYTES:,} bytes |",
                              f"exceeds limit {protocol.MAX_MESSAGE_BYTES}"],
        "MAX_SET_CHARS": [f"| {protocol.MAX_SET_CHARS} characters |",
                          f"KEY=VALUE line of 1 to {protocol.MAX_SET_CHARS} printable characters"],
        "RateLimit": [f"| {rate.rate:g} a second, bursts of {rate.burst:g} |",
                      f"more than {rate.rate:g} messages a second; its messages are read at {rate.rate:g} a second"],
        "DropLog": [f"once per {drops.every:g} s, at most {drops.lines} lines per {drops.every:g} s"],
        "LOG_VALUE_CHARS": [f"| {logtext.LOG_VALUE_CHARS} characters |"],
        "TOKEN_BYTES": [f"| {server.TOKEN_BYTES} random bytes ({server.TOKEN_BYTES * 8} bits) |"],
        "DESCRIPTOR_LOG_S": [f"one line per {server.DESCRIPTOR_LOG_S:g} s at most",
                             f"(after {server.HEADER_TIMEOUT_S:g} s)"],
        "LOW_DESCRIPTORS": [f"below {server.LOW_DESCRIPTORS:,} it is said"],
        "START_TIMEOUT_S": [f"| {notebook.START_TIMEOUT_S:g} s |"],
        "VIEW_MAX": [f"{notebook.VIEW_MAX[0]} × {notebook.VIEW_MAX[1]}, {notebook.INLINE_MAX}, {notebook.CONTROLS_MAX} "
                     "pixels"],
    }


def stale(table: dict[str, str], want: dict[str, list[str]]) -> dict[str, list[str]]:
    """The constants whose row is missing, or lacks what the code makes of it."""
    return {name: ([] if name not in table else [t for t in texts if t not in table[name]])
            for name, texts in want.items() if name not in table or any(t not in table[name] for t in texts)}


def test_every_timeout_and_limit_of_the_server_is_stated_with_its_value_and_its_line():
    assert stale(rows(), expected()) == {}


def test_the_check_sees_a_changed_value_and_a_missing_row(monkeypatch):
    from shadeview.web import server

    monkeypatch.setattr(server, "ACK_TIMEOUT_S", 25.0)
    found = stale(rows(), expected())
    assert set(found) == {"ACK_TIMEOUT_S"} and "| 25 s |" in found["ACK_TIMEOUT_S"]
    table = rows()
    del table["WATCH_S"]
    assert "WATCH_S" in stale(table, expected())


def test_every_timing_and_count_constant_of_the_server_has_a_row():
    """A new constant of web/server.py (a timeout in seconds, a limit, a count) needs its row here too."""
    source = (ROOT / "shadeview" / "web" / "server.py").read_text(encoding="utf-8")
    constants = set(re.findall(r"^([A-Z][A-Z0-9_]*) = [0-9]", source, re.M))
    assert constants and constants <= set(rows()), constants - set(rows())
