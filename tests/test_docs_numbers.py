"""Every number tagged in docs/ equals its data file (the contract of docs/reproduce.md).

* every ``<!--n:STUDY:KEY:FMT-->TEXT<!--/n-->`` of docs/**/*.md names a study file
  (docs/data/STUDY.json, valid against the contract) and a key of it, and TEXT is exactly
  ``format(value, FMT)``; a malformed tag fails with its file and line;
* inside the checked regions (``<!--numbers-->`` ... ``<!--/numbers-->``: the result tables and
  paragraphs of the docs that have them) no numeric literal stands outside a tag;
* every study file is well formed and its command's script exists;
* the machinery itself: tags found, rewritten, refused when malformed (docdata on small files).

The fix for a failure here is ``make reproduce`` (or ``--no-run`` to rewrite the tags from the data
files as they are), or a tag/key corrected by hand.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator import docdata  # noqa: E402

DOCS = REPO / "docs"
MARKDOWN = sorted(p for p in DOCS.rglob("*.md"))
# docs that carry checked regions: a doc listed here must have at least one
CHECKED_DOCS = ["cases.md", "sweeps.md"]


def _rel(p):
    return p.relative_to(REPO)


@pytest.fixture(scope="module")
def records():
    return docdata.studies()


def test_every_study_file_is_well_formed(records):
    for name, rec in records.items():
        script = REPO / rec["command"][0]
        assert script.is_file(), f"docs/data/{name}.json: command script {rec['command'][0]} does not exist"
        assert isinstance(rec["wall_s"], (int, float)) and rec["wall_s"] >= 0, f"{name}: wall_s"
        assert rec["description"].strip(), f"{name}: empty description"


@pytest.mark.parametrize("md", MARKDOWN, ids=lambda p: str(p.relative_to(DOCS)))
def test_tags_equal_their_data(md, records):
    bad = []
    try:
        found = docdata.tags(md)
    except docdata.DocDataError as exc:
        pytest.fail(f"{exc}")
    for tag in found:
        rec = records.get(tag.study)
        if rec is None:
            bad.append(f"{_rel(md)}:{tag.line}: study {tag.study!r} has no docs/data/{tag.study}.json")
            continue
        if tag.key not in rec["values"]:
            bad.append(f"{_rel(md)}:{tag.line}: study {tag.study!r} has no key {tag.key!r}")
            continue
        try:
            want = docdata.render(rec["values"][tag.key], tag.fmt)
        except docdata.DocDataError as exc:
            bad.append(f"{_rel(md)}:{tag.line}: {exc}")
            continue
        if tag.text != want:
            bad.append(f"{_rel(md)}:{tag.line}: {tag.study}:{tag.key} reads {tag.text!r}, its data "
                       f"file gives {want!r}")
    assert not bad, "run `make reproduce` (or tools/reproduce.py --no-run):\n" + "\n".join(bad)


@pytest.mark.parametrize("md", MARKDOWN, ids=lambda p: str(p.relative_to(DOCS)))
def test_checked_regions_hold_only_tagged_numbers(md):
    bad = docdata.untagged_numbers(md)
    assert not bad, ("numbers in a checked region (<!--numbers--> ... <!--/numbers-->) must come "
                     "from a study (tag them, docs/reproduce.md):\n" + "\n".join(bad))


@pytest.mark.parametrize("name", CHECKED_DOCS)
def test_result_docs_have_checked_regions(name):
    text = (DOCS / name).read_text(encoding="utf-8")
    assert docdata.REGION_OPEN in text, f"docs/{name} has no checked region for its results"
    assert docdata.tags(DOCS / name), f"docs/{name} has no tagged number"


# ---- the machinery on small files (independent of the repository's docs) -----------------------

def _study(tmp_path, values, name="demo"):
    path = docdata.write_study(name, ["tools/reproduce.py"], "a test study", values, 1.25,
                               path=tmp_path / f"{name}.json")
    return {name: docdata.read_study(path)}


def test_write_study_fills_the_contract_fields(tmp_path):
    rec = _study(tmp_path, {"a": {"b": 1.5}, "n": 3, "s": "x", "none": None})["demo"]
    assert rec["values"] == {"a.b": 1.5, "n": 3, "s": "x", "none": None, "wall_s": 1.2}
    assert rec["generated_at"].endswith("Z") and len(rec["generated_at"]) == 20
    assert rec["commit"] and rec["wall_s"] == pytest.approx(1.2, abs=0.051)
    assert json.loads((tmp_path / "demo.json").read_text())["study"] == "demo"


@pytest.mark.parametrize("values, match", [({"Bad Key": 1}, "must match"), ({"x": float("nan")}, "NaN"),
                                           ({"x": [1, 2]}, "number, string")])
def test_write_study_refuses_bad_values(tmp_path, values, match):
    with pytest.raises(docdata.DocDataError, match=match):
        _study(tmp_path, values)


def test_write_study_refuses_a_bad_command(tmp_path):
    with pytest.raises(docdata.DocDataError, match=r"\.py path"):
        docdata.write_study("demo", ["python", "x.py"], "d", {}, 1, path=tmp_path / "demo.json")


def test_rewrite_and_format(tmp_path):
    records = _study(tmp_path, {"dv": 26.91963, "steps": 1634042, "name": "ariane4"})
    md = tmp_path / "a.md"
    md.write_text("ΔV <!--n:demo:dv:.2f-->0<!--/n--> m/s, <!--n:demo:steps:,d-->x<!--/n--> steps, "
                  "<!--n:demo:name:-->?<!--/n-->\n", encoding="utf-8")
    assert docdata.rewrite(md, records) == (3, [])
    assert md.read_text() == ("ΔV <!--n:demo:dv:.2f-->26.92<!--/n--> m/s, "
                              "<!--n:demo:steps:,d-->1,634,042<!--/n--> steps, <!--n:demo:name:-->ariane4<!--/n-->\n")
    assert docdata.rewrite(md, records) == (0, [])                 # idempotent


@pytest.mark.parametrize("line, match", [
    ("<!--n:demo:dv-->1<!--/n-->", "malformed tag"),
    ("<!--n:demo:dv:.2f-->1", "unbalanced"),
    ("<!--n:Demo:dv:.2f-->1<!--/n-->", "must match"),
])
def test_malformed_tags_say_where_and_why(tmp_path, line, match):
    md = tmp_path / "b.md"
    md.write_text("ok\n" + line + "\n", encoding="utf-8")
    with pytest.raises(docdata.DocDataError, match=match) as info:
        docdata.tags(md)
    assert f"{md}:2" in str(info.value)


def test_rewrite_reports_missing_study_and_key(tmp_path):
    records = _study(tmp_path, {"dv": 1.0})
    md = tmp_path / "c.md"
    md.write_text("<!--n:demo:nope:.1f-->1<!--/n--> <!--n:other:dv:.1f-->1<!--/n-->\n", encoding="utf-8")
    changed, problems = docdata.rewrite(md, records)
    assert changed == 0 and len(problems) == 2
    assert "no value 'nope'" in problems[0] + problems[1] and "other.json" in problems[0] + problems[1]


def test_untagged_numbers_in_checked_regions(tmp_path):
    md = tmp_path / "d.md"
    md.write_text("free 1.5 text\n<!--numbers-->\n| Ariane-4 | 12.5 | <!--n:demo:dv:.1f-->1.0<!--/n--> "
                  "| `--stop-time 3000` τ_m3 Fig9 -3 1,200 |\n<!--/numbers-->\n", encoding="utf-8")
    found = docdata.untagged_numbers(md)
    assert [f.split(": ")[1].split(" ")[0] for f in found] == ["'12.5'", "'-3'", "'1,200'"]
    md.write_text("<!--numbers-->\nx\n", encoding="utf-8")
    with pytest.raises(docdata.DocDataError, match="never closed"):
        docdata.untagged_numbers(md)


def test_untagged_numbers_in_tables_skip_header_and_label_column(tmp_path):
    md = tmp_path / "e.md"
    md.write_text("<!--numbers-->\n| time to 3 deg/s [s] | ours (5 926 s) |\n|---|---:|\n"
                  "| ΔV eq (42) | <!--n:demo:dv:.1f-->1.0<!--/n--> m/s |\n| \\|ω\\| at 30 d | 8.5 deg/s |\n"
                  "<!--/numbers-->\n", encoding="utf-8")
    found = docdata.untagged_numbers(md)
    assert len(found) == 1 and "'8.5'" in found[0] and f"{md}:5" in found[0]


def test_studies_run_after_the_ones_they_need(tmp_path):
    docdata.write_study("a_late", ["tools/reproduce.py"], "d", {}, 1, path=tmp_path / "a_late.json", needs=["b_first"])
    docdata.write_study("b_first", ["tools/reproduce.py"], "d", {}, 1, path=tmp_path / "b_first.json")
    docdata.write_study("c", ["tools/reproduce.py"], "d", {}, 1, path=tmp_path / "c.json")
    assert list(docdata.studies(tmp_path)) == ["b_first", "a_late", "c"]
    docdata.write_study("b_first", ["tools/reproduce.py"], "d", {}, 1, path=tmp_path / "b_first.json", needs=["a_late"])
    with pytest.raises(docdata.DocDataError, match="circular"):
        docdata.studies(tmp_path)
    docdata.write_study("b_first", ["tools/reproduce.py"], "d", {}, 1, path=tmp_path / "b_first.json", needs=["zz"])
    with pytest.raises(docdata.DocDataError, match="needs 'zz'"):
        docdata.studies(tmp_path)


def test_reproduce_cli_lists_and_refuses_unknown(capsys):
    from tools import reproduce
    assert reproduce.main(["--list"]) == 0
    assert "short_horizons" in capsys.readouterr().out
    assert reproduce.main(["--only", "no_such_study"]) == 2
    assert "no study no_such_study" in capsys.readouterr().err


def test_tags_in_code_are_examples(tmp_path):
    md = tmp_path / "f.md"
    md.write_text("`<!--n:demo:dv:.2f-->x<!--/n-->` and\n    <!--n:STUDY:KEY:FMT-->TEXT<!--/n-->\n```\n<!--n:x\n```\n"
                  "real <!--n:demo:dv:.2f-->1<!--/n-->\n", encoding="utf-8")
    assert [(t.line, t.text) for t in docdata.tags(md)] == [(6, "1")]
