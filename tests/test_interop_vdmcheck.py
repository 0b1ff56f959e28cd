"""Our FMI 2.0 FMUs under INTO-CPS VDMCheck2, a second checker independent of fmpy's validator.

VDMCheck2 (Maven Central ``org.into-cps.vdmcheck.fmi2:vdmcheck2:1.1.3``) is the FMI 2.0 rules
written as a formal VDM-SL model, evaluated by VDMJ on the model description after an FMI 2.0
XML Schema check; ``tools/vdmcheck.py`` fetches it with Maven into ``build/`` and runs it.
The truth is the checker's own verdict: "No errors found." for every FMU we build from the
current sources and every FMI 2.0 FMU file we ship (``fmus/``, the cross-check folders, the
system FMUs of ``fmus/systems/`` when ``make system-fmus`` has built them, the FMUs inside
``ssp/*.ssp``), and a rejection of copies of our FMU with a known defect (negative controls:
that the checker runs and can say no).  VDMCheck2 is an FMI 2.0 checker: each shipped FMU's
``fmiVersion`` (its modelDescription.xml) decides; for the FMI 3.0 FMUs (``fmus/fmi3/``, inside
``ssp/ariane4_fmi3.ssp``) no checker is run (docs/interop.md: VDMCheck3 is not on Maven Central),
and the test says so, one skipped test per FMU.

Skipped (with the reason) when ``java`` or ``mvn`` is missing, unless the environment variable
CI is set: then the test fails (.ci/run installs Debian's default-jre-headless and maven).
"""
from __future__ import annotations

import hashlib
import io
import os
import re
import xml.etree.ElementTree as ET
import zipfile
from datetime import datetime, timedelta, timezone
from pathlib import Path

import pytest

from tools import vdmcheck
from tools.fmu_build import FmuBuildError, fmi2_date_and_time

REPO = Path(__file__).resolve().parents[1]
# FMI 2.0 section 2.2.1: "YYYY-MM-DDThh:mm:ssZ (with one T between date and time; Z characterizes
# the Zulu time zone, in other words Greenwich meantime)"
FMI2_DATE = re.compile(r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z$")


def _fmi_version(data: bytes) -> str:
    """The ``fmiVersion`` attribute of an FMU's modelDescription.xml (FMI 2.0 and 3.0 alike)."""
    with zipfile.ZipFile(io.BytesIO(data)) as fmu:
        return ET.fromstring(fmu.read("modelDescription.xml")).get("fmiVersion", "")


def _shipped_fmus() -> tuple[dict[str, list[str]], dict[str, str]]:
    """({sha256: [where it is, ...]}, {sha256: fmiVersion}) of every FMU file of fmus/ (with
    fmus/fmi3/ and the system FMUs of fmus/systems/), its cross-check folders and inside the SSP
    archives (the SSPs and cross-check folders hold byte copies: each content once)."""
    found: dict[str, list[str]] = {}
    versions: dict[str, str] = {}

    def add(data: bytes, where: str) -> None:
        digest = hashlib.sha256(data).hexdigest()
        if digest not in found:
            versions[digest] = _fmi_version(data)
        found.setdefault(digest, []).append(where)

    fmus = REPO / "fmus"
    for path in (sorted(fmus.glob("*.fmu")) + sorted((fmus / "systems").glob("*.fmu"))
                 + sorted((fmus / "fmi3").glob("*.fmu")) + sorted((fmus / "cross-check").rglob("*.fmu"))):
        add(path.read_bytes(), str(path.relative_to(REPO)))
    for ssp in sorted((REPO / "ssp").glob("*.ssp")):
        with zipfile.ZipFile(ssp) as archive:
            for name in archive.namelist():
                if name.endswith(".fmu"):
                    add(archive.read(name), f"{ssp.relative_to(REPO)}!{name}")
    return found, versions


SHIPPED_ALL, FMI_VERSION = _shipped_fmus()
#: the FMI 2.0 FMUs, which VDMCheck2 checks
SHIPPED = {d: w for d, w in SHIPPED_ALL.items() if FMI_VERSION[d] == "2.0"}
#: the FMI 3.0 FMUs, for which no checker is run
SHIPPED_FMI3 = {d: w for d, w in SHIPPED_ALL.items() if FMI_VERSION[d] == "3.0"}


@pytest.fixture(scope="session")   # session: set up before the session fixture project_fmus
def launcher():
    """VDMCheck2, fetched and laid out once (tools/vdmcheck.py); skip/fail if Java/Maven are missing."""
    missing = vdmcheck.missing_tools(need_maven=not vdmcheck.is_installed())
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"VDMCheck2 cannot run in CI (.ci/run installs Java and Maven): {missing}")
        pytest.skip(f"VDMCheck2 needs Java and Maven: {missing}")
    return vdmcheck.install()


def _assert_passes(path: Path, where: str = "") -> None:
    result = vdmcheck.check(path)
    assert result.ok, f"VDMCheck2 on {where or path}:\n{result.output}"


def _with_model_description(fmu: Path, out: Path, edit) -> Path:
    """A copy of ``fmu`` whose modelDescription.xml is ``edit(text)`` (which must change it)."""
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        text = zin.read("modelDescription.xml").decode("utf-8")
        changed = edit(text)
        assert changed != text, "the negative control did not change the model description"
        for info in zin.infolist():
            if info.filename != "modelDescription.xml":
                zout.writestr(info, zin.read(info.filename))
        zout.writestr("modelDescription.xml", changed)
    return out


# ------------------------------------------------------------------------ the date, at its source
@pytest.mark.parametrize("written, expected", [
    ("2026-12-20T10:09:22+00:00", "2026-12-20T10:09:22Z"),   # what pythonfmu 0.7 writes
    ("2026-12-20T11:09:22.123456+01:00", "2026-12-20T10:09:22Z"),
    ("2026-12-31T23:30:00-01:00", "2027-01-01T00:30:00Z"),
    ("2026-12-20T10:09:22Z", "2026-12-20T10:09:22Z"),
])
def test_generation_date_and_time_is_written_in_utc_as_fmi2_asks(written, expected):
    assert fmi2_date_and_time(written) == expected
    assert FMI2_DATE.match(expected)


@pytest.mark.parametrize("written", ["2026-12-20T10:09:22", "yesterday", ""])
def test_generation_date_and_time_without_zone_or_unreadable_is_an_error(written):
    with pytest.raises(FmuBuildError, match="generationDateAndTime"):
        fmi2_date_and_time(written)


def test_built_fmus_carry_the_build_time_in_fmi2_format(project_fmus):
    assert project_fmus, "no project FMU script found"
    for name, fmu in project_fmus.items():
        with zipfile.ZipFile(fmu) as archive:
            root = archive.read("modelDescription.xml").decode()
        value = re.search(r'generationDateAndTime="([^"]*)"', root).group(1)
        assert FMI2_DATE.match(value), (name, value)
        built = datetime.strptime(value, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=timezone.utc)
        assert abs(datetime.now(timezone.utc) - built) < timedelta(hours=2), (name, value)


# ------------------------------------------------------------------------ VDMCheck2
@pytest.mark.parametrize("name", ["target", "chaser", "controller"])
def test_vdmcheck_finds_no_errors_in_fmus_built_from_the_sources(launcher, project_fmus, name):
    if name not in project_fmus:
        pytest.skip(f"no FMU script for {name}")
    _assert_passes(project_fmus[name])


@pytest.mark.parametrize("digest", sorted(SHIPPED) or [None],
                         ids=[SHIPPED[d][0] for d in sorted(SHIPPED)] or ["none-built"])
def test_vdmcheck_finds_no_errors_in_every_shipped_fmu(launcher, digest, tmp_path):
    if digest is None:
        if os.environ.get("CI"):
            pytest.fail("no FMU in fmus/ or ssp/*.ssp: `make test` builds them before pytest")
        pytest.skip("no FMU built in fmus/ or ssp/*.ssp (run `make fmus ssp`)")
    where = SHIPPED[digest]
    first = where[0]
    if "!" in first:                       # only inside an SSP archive
        ssp, member = first.split("!", 1)
        path = tmp_path / Path(member).name
        with zipfile.ZipFile(REPO / ssp) as archive:
            path.write_bytes(archive.read(member))
    else:
        path = REPO / first
    _assert_passes(path, ", ".join(where))


def test_every_shipped_fmu_is_fmi_2_or_3():
    """Each shipped FMU is checked (FMI 2.0) or reported as unchecked (FMI 3.0), none forgotten."""
    other = {SHIPPED_ALL[d][0]: v for d, v in FMI_VERSION.items() if v not in ("2.0", "3.0")}
    assert other == {}


@pytest.mark.parametrize("digest", sorted(SHIPPED_FMI3) or [None],
                         ids=[SHIPPED_FMI3[d][0] for d in sorted(SHIPPED_FMI3)] or ["none-built"])
def test_no_checker_is_run_on_the_fmi3_fmus(digest):
    if digest is None:
        pytest.skip("no FMI 3.0 FMU built (make fmus3 ssp)")
    pytest.skip(f"FMI 3.0 (fmiVersion {FMI_VERSION[digest]}): no checker is run on "
                f"{', '.join(SHIPPED_FMI3[digest])}; VDMCheck2 checks FMI 2.0 only and VDMCheck3 is "
                "not on Maven Central (docs/interop.md, Conformance checkers)")


NEGATIVE_CONTROLS = {
    # pythonfmu 0.7's own date format (fmpy validate accepts it)
    "date-with-utc-offset": (
        lambda xml: re.sub(r'generationDateAndTime="([^"]*)Z"', r'generationDateAndTime="\1+00:00"',
                           xml, count=1),
        "validGenerationDateAndTime"),
    # a parameter cannot be continuous (FMI 2.0 section 2.2.7, table of causality x variability)
    "continuous-parameter": (
        lambda xml: re.sub(r'(causality="parameter" variability=)"fixed"', r'\1"continuous"',
                           xml, count=1),
        "validVariableAttributes"),
    # an attribute the FMI 2.0 XML Schema does not have
    "unknown-attribute": (
        lambda xml: xml.replace('variableNamingConvention="structured"',
                                'variableNamingConvention="structured" eddybrake="1"', 1),
        vdmcheck.XML_INVALID),
}


@pytest.mark.parametrize("defect", sorted(NEGATIVE_CONTROLS))
def test_vdmcheck_rejects_a_copy_of_our_fmu_with_a_known_defect(launcher, project_fmus, defect,
                                                                tmp_path):
    edit, expected = NEGATIVE_CONTROLS[defect]
    bad = _with_model_description(project_fmus["target"], tmp_path / f"{defect}.fmu", edit)
    result = vdmcheck.check(bad)
    assert result.rejected and not result.ok, result.output
    assert expected in result.output, result.output
