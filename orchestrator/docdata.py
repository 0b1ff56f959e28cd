"""The numbers of docs/: one data file per study (``docs/data/<study>.json``) and the tags that
print its values in the markdown (the contract of docs/reproduce.md).

A study script ends with::

    from orchestrator.docdata import write_study
    write_study("my_study", ["tools/my_study.py"], "what it is (~40 s)", values, wall_s)

which writes ``docs/data/my_study.json``::

    {"study": "my_study", "command": ["tools/my_study.py"], "description": "...",
     "generated_at": "2026-12-24T14:05:00Z", "commit": "4649f3e", "wall_s": 41.2,
     "values": {"ariane4.dv_m_s": 26.92, ...}}

``command`` is the argv (a ``.py`` path first, relative to the repository root) that
``make reproduce`` (tools/reproduce.py) runs with the venv's python to re-write the file.  Values are
flat (keys ``[a-z0-9_.-]+``; a nested dict is flattened with dots) and each a number, string, bool or
None; a non-finite float is refused (JSON has no NaN).  The value ``wall_s`` is reserved: the
study's wall time, as in the record's field (``make reproduce`` writes its own measure into both).

In the markdown a value is printed by a tag ``<!--n:STUDY:KEY:FMT-->TEXT<!--/n-->`` where TEXT is
``format(value, FMT)`` (FMT a Python format spec, empty = ``str(value)``); :func:`tags` finds them,
:func:`render` gives the TEXT a value prints as and :func:`rewrite` re-writes a file's tags.
A region between ``<!--numbers-->`` and ``<!--/numbers-->`` is *checked*: every numeric literal in it
outside a tag is reported by :func:`untagged_numbers` (tests/test_docs_numbers.py fails on one), so
a result table cannot keep a number that no study wrote.

This module is a leaf of the ``orchestrator`` layer (standard library only): study scripts in
``orchestrator/``, ``tools/`` and ``bench/`` may import it.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import numbers
import re
import subprocess
from pathlib import Path

__all__ = ["REPO", "DATA_DIR", "DocDataError", "Tag", "write_study", "read_study", "studies",
           "flatten", "render", "tags", "rewrite", "untagged_numbers", "git_commit", "data_path"]

REPO = Path(__file__).resolve().parents[1]
DATA_DIR = REPO / "docs" / "data"

STUDY_NAME = re.compile(r"[a-z0-9_]+\Z")
KEY_NAME = re.compile(r"[a-z0-9_.\-]+\Z")
FIELDS = ("study", "command", "description", "generated_at", "commit", "wall_s", "values")

# a tag: <!--n:STUDY:KEY:FMT-->TEXT<!--/n-->, on one line; FMT may be empty (and may hold ':')
OPEN = re.compile(r"<!--n:(?P<head>.*?)-->")
CLOSE = "<!--/n-->"
TAG = re.compile(r"<!--n:(?P<head>[^\n]*?)-->(?P<text>[^\n]*?)<!--/n-->")
REGION_OPEN, REGION_CLOSE = "<!--numbers-->", "<!--/numbers-->"
# a number as a reader sees one: 26.92, -3, 1.5e-3, 2,400, 0.5 % ... (not inside a word: Fig9, tau_m3)
NUMBER = re.compile(r"(?<![\w.\-+−/^])[-+−]?\d(?:[\d,]*\d)?(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w])")


class DocDataError(ValueError):
    """A study file or a tag that breaks the contract (the message says which and why)."""


def data_path(study: str) -> Path:
    return DATA_DIR / f"{study}.json"


def git_commit(repo: Path = REPO) -> str:
    """``git rev-parse --short HEAD`` of ``repo``, or ``'unknown'`` (no git, not a checkout)."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=repo, capture_output=True,
                             text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


def flatten(values: dict, prefix: str = "") -> dict:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}`` (keys joined with dots)."""
    flat = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def _plain(key, value):
    """A JSON scalar for ``value`` (numpy scalars to Python's), or a DocDataError."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if hasattr(value, "item") and not isinstance(value, (list, tuple, dict)):   # numpy scalar
        value = value.item()
        if isinstance(value, bool):
            return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        value = float(value)
        if not math.isfinite(value):
            raise DocDataError(f"value {key!r} is {value}: JSON has no NaN/inf; store None and say why")
        return value
    raise DocDataError(f"value {key!r} is a {type(value).__name__}: a study value is a number, "
                       f"string, bool or None (flat; tables as several keys)")


def _check_command(command):
    if (not isinstance(command, (list, tuple)) or not command
            or not all(isinstance(a, str) for a in command)):
        raise DocDataError(f"command must be a non-empty list of strings (argv), got {command!r}")
    first = command[0]
    if not first.endswith(".py") or Path(first).is_absolute():
        raise DocDataError(f"command[0] must be a .py path relative to the repository root "
                           f"(run with the venv's python), got {first!r}")
    return [str(a) for a in command]


def write_study(name: str, command, description: str, values: dict, wall_s: float,
                path: Path | str | None = None, needs=()) -> Path:
    """Write ``docs/data/<name>.json`` (or ``path``) with ``generated_at`` (UTC now) and ``commit``
    filled in; returns the path.  ``values`` may be nested (flattened with dots).  ``needs``: the
    studies whose data files this one reads (make reproduce runs them first; optional field)."""
    if not isinstance(name, str) or not STUDY_NAME.match(name):
        raise DocDataError(f"study name {name!r} must match [a-z0-9_]+")
    command = _check_command(command)
    if not isinstance(description, str) or not description.strip() or "\n" in description:
        raise DocDataError("description must be one non-empty line")
    if not isinstance(values, dict):
        raise DocDataError("values must be a dict")
    flat = {}
    for key, value in flatten(values).items():
        if not KEY_NAME.match(key):
            raise DocDataError(f"value key {key!r} of study {name!r} must match [a-z0-9_.-]+")
        flat[key] = _plain(key, value)
    wall = float(wall_s)
    if not math.isfinite(wall) or wall < 0:
        raise DocDataError(f"wall_s must be a finite non-negative number of seconds, got {wall_s!r}")
    flat["wall_s"] = round(wall, 1)          # also a value, so that docs can quote it (reproduce updates it)
    record = {
        "study": name,
        "command": command,
        "description": description.strip(),
        "generated_at": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "commit": git_commit(),
        "wall_s": round(wall, 1),
        "values": dict(sorted(flat.items())),
    }
    needs = list(needs)
    if needs:
        bad = [n for n in needs if not isinstance(n, str) or not STUDY_NAME.match(n)]
        if bad:
            raise DocDataError(f"needs: {bad!r} are not study names")
        record["needs"] = needs
    out = Path(path) if path is not None else data_path(name)
    if path is None and not out.parent.is_dir():
        out.parent.mkdir(parents=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(record, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    tmp.replace(out)
    return out


def read_study(source: str | Path) -> dict:
    """The record of a study (its name, or a path to its json), checked against the contract."""
    path = Path(source) if isinstance(source, Path) or str(source).endswith(".json") else data_path(source)
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DocDataError(f"{path}: no such study file (run its study, or `make reproduce`)") from None
    except json.JSONDecodeError as exc:
        raise DocDataError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(record, dict):
        raise DocDataError(f"{path}: a study file holds one JSON object")
    missing = [f for f in FIELDS if f not in record]
    if missing:
        raise DocDataError(f"{path}: missing field(s) {', '.join(missing)}")
    if record["study"] != path.stem:
        raise DocDataError(f"{path}: 'study' is {record['study']!r}, must equal the file's stem {path.stem!r}")
    try:
        _check_command(record["command"])
    except DocDataError as exc:
        raise DocDataError(f"{path}: {exc}") from None
    if not isinstance(record["values"], dict):
        raise DocDataError(f"{path}: 'values' must be an object")
    needs = record.get("needs", [])
    if not isinstance(needs, list) or not all(isinstance(n, str) and STUDY_NAME.match(n) for n in needs):
        raise DocDataError(f"{path}: 'needs' must be a list of study names")
    for key, value in record["values"].items():
        if not KEY_NAME.match(key):
            raise DocDataError(f"{path}: value key {key!r} must match [a-z0-9_.-]+")
        if not (value is None or isinstance(value, (bool, int, float, str))):
            raise DocDataError(f"{path}: value {key!r} is not a scalar (flat values only)")
    return record


def studies(data_dir: Path = DATA_DIR) -> dict:
    """name -> record of every ``data_dir/*.json``, in run order: by name, a study after the ones
    it ``needs`` (an unknown or circular need is a DocDataError)."""
    found = {p.stem: read_study(p) for p in sorted(Path(data_dir).glob("*.json"))}
    ordered, state = {}, {}

    def visit(name, chain):
        if state.get(name) == "done":
            return
        if state.get(name) == "visiting":
            raise DocDataError(f"circular 'needs': {' -> '.join(chain + [name])}")
        state[name] = "visiting"
        for need in found[name].get("needs", []):
            if need not in found:
                raise DocDataError(f"study {name!r} needs {need!r}, which has no docs/data/{need}.json")
            visit(need, chain + [name])
        state[name] = "done"
        ordered[name] = found[name]

    for name in found:
        visit(name, [])
    return ordered


class Tag:
    """One ``<!--n:STUDY:KEY:FMT-->TEXT<!--/n-->`` of a markdown file."""

    __slots__ = ("path", "line", "study", "key", "fmt", "text", "span")

    def __init__(self, path, line, study, key, fmt, text, span):
        self.path, self.line, self.study, self.key = path, line, study, key
        self.fmt, self.text, self.span = fmt, text, span

    def where(self):
        return f"{self.path}:{self.line}"

    def __repr__(self):
        return f"Tag({self.where()} {self.study}:{self.key}:{self.fmt} = {self.text!r})"


def render(value, fmt: str) -> str:
    """The TEXT a value prints as: ``format(value, fmt)``."""
    try:
        return format(value, fmt)
    except (ValueError, TypeError) as exc:
        raise DocDataError(f"format spec {fmt!r} does not apply to {value!r}: {exc}") from None


def _parse_head(head, where):
    parts = head.split(":", 2)
    if len(parts) != 3:
        raise DocDataError(f"{where}: malformed tag <!--n:{head}-->: expected "
                           f"<!--n:STUDY:KEY:FMT-->TEXT<!--/n--> (FMT may be empty: STUDY:KEY:)")
    study, key, fmt = parts
    if not STUDY_NAME.match(study):
        raise DocDataError(f"{where}: tag study {study!r} must match [a-z0-9_]+")
    if not KEY_NAME.match(key):
        raise DocDataError(f"{where}: tag key {key!r} must match [a-z0-9_.-]+")
    return study, key, fmt


def tags(path: Path | str, text: str | None = None) -> list[Tag]:
    """Every tag of a markdown file, in order; a malformed one raises DocDataError naming its line.
    Tags in code (indented or fenced blocks, `inline code`) are examples of the syntax and skipped."""
    path = Path(path)
    text = path.read_text(encoding="utf-8") if text is None else text
    found, fenced = [], False
    for lineno, raw in enumerate(text.splitlines(), 1):
        where = f"{path}:{lineno}"
        if raw.strip().startswith("```"):
            fenced = not fenced
            continue
        if fenced or raw.startswith(("    ", "\t")):      # code blocks show the syntax: not tags
            continue
        line = re.sub(r"`[^`]*`", lambda m: " " * len(m.group(0)), raw)   # nor does inline code
        complete = list(TAG.finditer(line))
        if len(list(OPEN.finditer(line))) != len(complete) or line.count(CLOSE) != len(complete):
            raise DocDataError(f"{where}: unbalanced tag (each <!--n:STUDY:KEY:FMT--> needs its "
                               f"<!--/n--> on the same line, no tag inside another)")
        for m in complete:
            if "<!--" in m.group("text"):
                raise DocDataError(f"{where}: a tag's TEXT holds another comment/tag")
            study, key, fmt = _parse_head(m.group("head"), where)
            found.append(Tag(path, lineno, study, key, fmt, raw[m.start("text"):m.end("text")], m.span()))
    return found


def _value(tag, records):
    record = records.get(tag.study)
    if record is None:
        raise DocDataError(f"{tag.where()}: tag of study {tag.study!r}, but docs/data/{tag.study}.json "
                           f"does not exist")
    if tag.key not in record["values"]:
        raise DocDataError(f"{tag.where()}: study {tag.study!r} has no value {tag.key!r}")
    return record["values"][tag.key]


def rewrite(path: Path | str, records: dict) -> tuple[int, list[str]]:
    """Re-write the TEXT of every tag of ``path`` from ``records`` (name -> study record).
    Returns (tags changed, problems); a tag that fails keeps its TEXT, the others are written."""
    path = Path(path)
    original = path.read_text(encoding="utf-8")
    problems, changed = [], 0
    try:
        found = tags(path, original)
    except DocDataError as exc:
        return 0, [str(exc)]
    lines = original.split("\n")
    by_line = {}
    for tag in found:
        by_line.setdefault(tag.line, []).append(tag)
    for lineno, line_tags in by_line.items():
        line = lines[lineno - 1]
        for tag in reversed(line_tags):                       # right to left: spans stay valid
            try:
                new = render(_value(tag, records), tag.fmt)
            except DocDataError as exc:
                problems.append(str(exc) if str(exc).startswith(str(path)) else f"{tag.where()}: {exc}")
                continue
            if "\n" in new or "<!--" in new:
                problems.append(f"{tag.where()}: value prints as {new!r}, which cannot stand in a tag")
                continue
            if new != tag.text:
                changed += 1
                start, end = tag.span
                line = f"{line[:start]}<!--n:{tag.study}:{tag.key}:{tag.fmt}-->{new}{CLOSE}{line[end:]}"
        lines[lineno - 1] = line
    if changed:
        path.write_text("\n".join(lines), encoding="utf-8")
    return changed, problems


def _cells(line):
    """The cells of a markdown table row (``\\|`` is not a separator)."""
    cells = re.split(r"(?<!\\)\|", line.strip())
    return cells[1:-1] if len(cells) >= 2 else cells


_SEPARATOR = re.compile(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")


def untagged_numbers(path: Path | str, text: str | None = None) -> list[str]:
    """Numeric literals outside tags inside the checked regions (``<!--numbers-->`` ...
    ``<!--/numbers-->``) of a markdown file, as ``file:line: 'literal' untagged in: <line>``.

    In a table the header row and the first column (the quantity's name, e.g. "time to |w| <= 3
    deg/s") are labels and not checked; every other cell, and every line of text, is.  Inline code
    (`...`), indented and fenced code blocks and link targets are skipped: commands are not results."""
    path = Path(path)
    text = path.read_text(encoding="utf-8") if text is None else text
    lines = text.splitlines()
    found, inside, fenced = [], False, False
    for lineno, line in enumerate(lines, 1):
        stripped = line.strip()
        if stripped.startswith("```"):
            fenced = not fenced
            continue
        if fenced or line.startswith(("    ", "\t")):       # code blocks: commands, not results
            continue
        if stripped == REGION_OPEN:
            if inside:
                raise DocDataError(f"{path}:{lineno}: {REGION_OPEN} inside another checked region")
            inside = True
            continue
        if stripped == REGION_CLOSE:
            if not inside:
                raise DocDataError(f"{path}:{lineno}: {REGION_CLOSE} without its {REGION_OPEN}")
            inside = False
            continue
        if not inside:
            continue
        checked = line
        if stripped.startswith("|"):
            following = lines[lineno] if lineno < len(lines) else ""
            if _SEPARATOR.match(stripped) or _SEPARATOR.match(following):
                continue                                         # separator, header row
            checked = " | ".join(_cells(line)[1:])               # not the label column
        bare = TAG.sub(" ", checked)
        bare = re.sub(r"`[^`]*`", " ", bare)
        bare = re.sub(r"<!--.*?-->", " ", bare)
        bare = re.sub(r"\]\([^)]*\)", "]", bare)                   # link targets: figures/x_3.png
        for m in NUMBER.finditer(bare):
            found.append(f"{path}:{lineno}: {m.group(0)!r} untagged in: {stripped[:120]}")
    if inside:
        raise DocDataError(f"{path}: {REGION_OPEN} never closed")
    return found
