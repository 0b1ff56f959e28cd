#!/usr/bin/env python3
"""``make reproduce``: re-run every study behind a number in docs/ and re-write those numbers.

    python tools/reproduce.py                 # run every study, then rewrite the tags of docs/**/*.md
    python tools/reproduce.py --only cases    # only these studies (repeatable, or a,b)
    python tools/reproduce.py --list          # the studies, their commands and last wall times
    python tools/reproduce.py --no-run        # only rewrite the tags from the data files as they are

Discovers ``docs/data/*.json`` (one file per study, the contract of docs/reproduce.md and
``orchestrator/docdata.py``), runs each one's ``command`` from the repository root with this
interpreter (the venv's python under make), one after the other, printing a line per study with its
wall time, and records that wall time in the study's file.  A study that fails (non-zero exit, or a
data file it left unreadable) is reported with the end of its output and the others still run;
then every ``<!--n:STUDY:KEY:FMT-->TEXT<!--/n-->`` tag of docs/**/*.md is re-written from the
values.  Exit status: 0 all well; 1 a study failed or a tag could not be rendered (the tags that
could are still written); 2 bad input (an unknown --only name, a malformed study file).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator import docdata  # noqa: E402

DOCS = REPO / "docs"


def _markdown_files(docs: Path = DOCS):
    return sorted(p for p in docs.rglob("*.md") if ".venv" not in p.parts)


def _names(values):
    out = []
    for v in values or []:
        out.extend(n.strip() for n in v.split(",") if n.strip())
    return out


def _tail(text, lines=15):
    rows = text.rstrip().splitlines()
    return "\n".join("    | " + r for r in rows[-lines:])


def run_study(record: dict, python: str, log_dir: Path) -> tuple[bool, float, str]:
    """Run one study's command; (ok, wall seconds, message)."""
    name = record["study"]
    argv = [python, *record["command"]]
    log_dir.mkdir(parents=True, exist_ok=True)
    log = log_dir / f"{name}.log"
    t0 = time.perf_counter()
    try:
        with open(log, "w", encoding="utf-8") as fh:
            proc = subprocess.run(argv, cwd=REPO, stdout=fh, stderr=subprocess.STDOUT, text=True)
    except OSError as exc:
        return False, time.perf_counter() - t0, f"cannot start {argv[:2]}: {exc}"
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return False, wall, (f"exit status {proc.returncode} (log: {log.relative_to(REPO)})\n"
                             + _tail(log.read_text(encoding="utf-8", errors="replace")))
    try:
        new = docdata.read_study(docdata.data_path(name))
    except docdata.DocDataError as exc:
        return False, wall, f"ran, but its data file is bad: {exc}"
    new["wall_s"] = new["values"]["wall_s"] = round(wall, 1)      # the wall time make reproduce measured
    docdata.data_path(name).write_text(json.dumps(new, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return True, wall, "ok"


def rewrite_docs(records: dict, files=None) -> tuple[int, list[str]]:
    changed, problems = 0, []
    for md in files if files is not None else _markdown_files():
        n, bad = docdata.rewrite(md, records)
        changed += n
        problems.extend(bad)
    return changed, problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Studies: docs/data/*.json; contract: docs/reproduce.md.")
    ap.add_argument("--only", action="append", metavar="NAME[,NAME]",
                    help="run only these studies (repeatable); the tags of all are rewritten")
    ap.add_argument("--list", action="store_true", help="list the studies and exit")
    ap.add_argument("--no-run", action="store_true", help="run nothing: only rewrite the tags")
    ap.add_argument("--python", default=sys.executable,
                    help="interpreter for the study commands (default: this one, %(default)s)")
    ap.add_argument("--log-dir", default=str(REPO / "results" / "reproduce"),
                    help="where each study's output goes (default: results/reproduce/)")
    args = ap.parse_args(argv)

    try:
        records = docdata.studies()
    except docdata.DocDataError as exc:
        print(f"reproduce: {exc}", file=sys.stderr)
        return 2
    if args.list:
        for name, r in records.items():
            print(f"{name:24s} {r['wall_s']:8.1f} s  {' '.join(r['command'])}\n{'':24s} {r['description']}")
        return 0
    chosen = _names(args.only) or list(records)
    unknown = [n for n in chosen if n not in records]
    if unknown:
        print(f"reproduce: no study {', '.join(unknown)} (known: {', '.join(records) or 'none'}; "
              f"a study is a docs/data/<name>.json)", file=sys.stderr)
        return 2

    failed = []
    if not args.no_run:
        total0 = time.perf_counter()
        for i, name in enumerate(chosen, 1):
            print(f"[{i}/{len(chosen)}] {name}: {' '.join(records[name]['command'])} "
                  f"(last {records[name]['wall_s']:.0f} s) ...", flush=True)
            ok, wall, msg = run_study(records[name], args.python, Path(args.log_dir))
            print(f"[{i}/{len(chosen)}] {name}: {'done' if ok else 'FAILED'} in {wall:.1f} s"
                  + ("" if ok else f": {msg}"), flush=True)
            if not ok:
                failed.append(name)
        print(f"studies: {len(chosen) - len(failed)} of {len(chosen)} ran in "
              f"{time.perf_counter() - total0:.1f} s", flush=True)
        try:
            records = docdata.studies()
        except docdata.DocDataError as exc:
            print(f"reproduce: {exc}", file=sys.stderr)
            return 1
    changed, problems = rewrite_docs(records)
    print(f"tags: {changed} rewritten in docs/")
    for p in problems:
        print(f"reproduce: {p}", file=sys.stderr)
    if failed:
        print(f"reproduce: FAILED studies (their old values kept): {', '.join(failed)}", file=sys.stderr)
    return 1 if failed or problems else 0


if __name__ == "__main__":
    sys.exit(main())
