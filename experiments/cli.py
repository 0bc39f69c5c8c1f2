"""Shared command-line plumbing for the entry points."""
from __future__ import annotations

import argparse
import sys


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr (``error: …``) and exit status 2."""

    def error(self, message):
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def fail(message) -> int:
    """A refusal: ``error: message`` on stderr, one line; returns the exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    return 2


def finish(text: str, out=None) -> int:
    """A report command's end: ``text`` written to ``out`` (an ``--out FILE``, or None) and printed; 0, or 2
    with one line where the file cannot be written."""
    if out is not None:
        try:
            write_out_file(out, text)
        except ValueError as err:
            return fail(err)
    print(text)
    return 0


def unwritable(path) -> str | None:
    """Why ``path`` cannot be written, or None: checked before any work by creating and removing a probe file
    beside it, so that a read-only or virtual file system (``/proc``) is caught too."""
    import tempfile
    from pathlib import Path

    path = Path(path)
    parent = path.resolve().parent
    if path.is_dir():
        return "is a directory"
    if not parent.is_dir():
        return f"no such directory {path.parent}"
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=".probe-"):
            pass
    except OSError as err:
        return f"cannot write there ({err.strerror or err})"
    return None


def check_out_file(path, flag: str = "--out") -> None:
    """Refuse an ``--out FILE`` (or another ``flag``'s file) that cannot be written, before any work
    (ValueError, one line)."""
    why = None if path is None else unwritable(path)
    if why:
        raise ValueError(f"{flag} {path}: {why}")


def write_out_file(path, text: str) -> None:
    """Write an ``--out FILE`` report; an OS failure becomes a one-line ValueError."""
    try:
        path.write_text(text + "\n")
    except OSError as err:
        raise ValueError(f"--out {path}: cannot write it ({err.strerror})") from None


def check_out_stem(stem: str) -> None:
    """Refuse an ``--out STEM`` whose STEM.md or STEM.json cannot be written (ValueError, one line)."""
    from pathlib import Path

    for ext in (".md", ".json"):
        check_out_file(Path(stem + ext))


def write_md_and_json(stem: str, markdown: str, numbers) -> None:
    """STEM.md (``markdown``, also printed) and STEM.json (``numbers``, every number the table shows)."""
    import json
    from pathlib import Path

    write_out_file(Path(stem + ".json"), json.dumps(numbers, indent=1))
    write_out_file(Path(stem + ".md"), markdown.rstrip("\n"))
    print(markdown)
    print(f"wrote {stem}.md, {stem}.json")


def parse_named_dirs(items) -> list[tuple[str, str]]:
    """"NAME=DIR" arguments → [(name, dir)]; ValueError naming the first that is not NAME=DIR of a directory."""
    import os

    out = []
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name or not os.path.isdir(path):
            raise ValueError(f"{item!r} is not NAME=DIR with DIR a directory")
        out.append((name, path))
    return out
