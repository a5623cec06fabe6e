"""The ``report`` / ``check`` pair of the tools that build a docs page from raw results."""

from __future__ import annotations

import pathlib


def report_or_check(cmd: str, doc: pathlib.Path, text: str, root: pathlib.Path,
                    command: str) -> int:
    """``report``: write ``text`` to ``doc``; ``check``: 0 if ``doc`` holds exactly
    ``text``, else 1 with a message naming the ``command`` that rebuilds it."""
    rel = doc.relative_to(root) if doc.is_relative_to(root) else doc
    if cmd == "report":
        doc.write_text(text)
        print(f"wrote {rel}")
        return 0
    if not doc.is_file() or doc.read_text() != text:
        print(f"{rel} differs from `{command}`")
        return 1
    print(f"{rel} is up to date")
    return 0
