"""INTO-CPS VDMCheck2 (the FMI 2.0 rules as a VDM-SL model) on FMUs, fetched with Maven on demand.

    python tools/vdmcheck.py FMU_OR_XML [...]     # prints VDMCheck's output per file, exit 1 on errors

Nothing of VDMCheck is in the repository.  :func:`install` asks Maven (``mvn``, from Maven Central,
cached in the local repository ``~/.m2``) for ``org.into-cps.vdmcheck.fmi2:vdmcheck2`` at
:data:`VERSION` and its runtime dependencies as its own POM names them (``maven-dependency-plugin``
``copy-dependencies`` on a throw-away POM that depends on it), then lays the files out as the
launcher ``vdmcheck2.jar`` (main class ``VDMCheckPlus``) looks for them beside itself:
``vdmj.jar``, ``annotations.jar``, ``xsd2vdm.jar``, ``fmuReader.jar`` (plain file names), the
folders ``fmi2-rule-model/`` and ``fmi2-static-model/`` (extracted from the ``rule-model`` and
``static-model`` jars) and ``fmi2schema/`` (extracted from ``vdmcheck2.jar`` itself; the launcher
passes ``-Dfmureader.xsd=fmi2schema/fmi2.xsd`` relative to its folder).  The result lives in
``build/vdmcheck2-<VERSION>/`` (gitignored), made once and reused.

VDMCheck prints one line per violated rule (``ruleName: text at modelDescription.xml:LINE``, then
a link into the standard) and ends with ``No errors found.`` (exit status 0) or
``Errors found.`` (exit status 1); a file that the FMI 2.0 XML Schema rejects gets one line
``Internal 0000: Cannot read file: XML validation: <the parser's message>`` (exit status 1).  It needs ``java`` (8 or later; 17 here) on PATH, and ``mvn``
for the first fetch.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

REPO = Path(__file__).resolve().parents[1]
GROUP, ARTIFACT, VERSION = "org.into-cps.vdmcheck.fmi2", "vdmcheck2", "1.1.3"
CACHE_DIR = REPO / "build" / f"vdmcheck2-{VERSION}"
# beside vdmcheck2.jar, under these names (the launcher's hard-coded class path)
JARS = {"vdmcheck2": "vdmcheck2.jar", "vdmj": "vdmj.jar", "annotations": "annotations.jar",
        "xsd2vdm": "xsd2vdm.jar", "fmuReader": "fmuReader.jar"}
# folder the launcher expects -> artifact (by artifactId) it is extracted from
FOLDERS = {"fmi2-rule-model": "rule-model", "fmi2-static-model": "static-model",
           "fmi2schema": "vdmcheck2"}
STAMP = ".complete"
NO_ERRORS = "No errors found."
ERRORS = "Errors found."
XML_INVALID = "XML validation: "   # the launcher's message when the FMI 2.0 XML Schema rejects it

_POM = f"""<?xml version="1.0" encoding="UTF-8"?>
<project>
  <modelVersion>4.0.0</modelVersion>
  <groupId>eddybrake.local</groupId>
  <artifactId>vdmcheck2-fetch</artifactId>
  <version>0</version>
  <packaging>pom</packaging>
  <dependencies>
    <dependency>
      <groupId>{GROUP}</groupId>
      <artifactId>{ARTIFACT}</artifactId>
      <version>{VERSION}</version>
    </dependency>
  </dependencies>
</project>
"""


class VDMCheckError(RuntimeError):
    """VDMCheck could not be fetched or run (not: it found errors in an FMU)."""


@dataclass
class Result:
    path: Path
    returncode: int
    output: str

    @property
    def ok(self) -> bool:
        """VDMCheck said "No errors found." and exited 0."""
        lines = self.output.strip().splitlines()
        return self.returncode == 0 and bool(lines) and lines[-1].strip() == NO_ERRORS

    @property
    def rejected(self) -> bool:
        """A verdict against the file, not a crash: VDMCheck exited non-zero after "Errors found."
        (rules violated) or after its XML Schema check failed (``XML validation: ...``)."""
        lines = self.output.strip().splitlines()
        return self.returncode != 0 and bool(lines) and (lines[-1].strip() == ERRORS
                                                         or XML_INVALID in self.output)


def missing_tools(need_maven: bool = True) -> Optional[str]:
    """Why VDMCheck cannot run here (``java``/``mvn`` not on PATH), or None."""
    missing = [tool for tool in (("java", "mvn") if need_maven else ("java",))
               if shutil.which(tool) is None]
    if missing:
        return (f"{' and '.join(missing)} not on PATH (Debian: apt-get install "
                "default-jre-headless maven; .ci/run installs them)")
    return None


def is_installed(cache_dir: Path = CACHE_DIR) -> bool:
    return (Path(cache_dir) / STAMP).is_file()


def install(cache_dir: Path = CACHE_DIR) -> Path:
    """Fetch VDMCheck2 with Maven and lay it out in ``cache_dir`` (once); return its launcher jar."""
    cache_dir = Path(cache_dir)
    launcher = cache_dir / JARS["vdmcheck2"]
    if is_installed(cache_dir):
        return launcher
    reason = missing_tools()
    if reason:
        raise VDMCheckError(f"cannot fetch VDMCheck2: {reason}")
    cache_dir.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{cache_dir.name}.", dir=cache_dir.parent))
    try:
        (work / "pom.xml").write_text(_POM)
        lib = work / "lib"
        command = ["mvn", "-B", "-q", "-f", str(work / "pom.xml"), "dependency:copy-dependencies",
                   f"-DoutputDirectory={lib}", "-Dmdep.stripVersion=true",
                   "-DincludeScope=runtime"]
        done = subprocess.run(command, capture_output=True, text=True, timeout=900)
        if done.returncode != 0:
            raise VDMCheckError(f"Maven could not fetch {GROUP}:{ARTIFACT}:{VERSION} "
                                f"(exit {done.returncode}):\n{' '.join(command)}\n"
                                f"{(done.stdout + done.stderr)[-3000:]}")
        out = work / "vdmcheck2"
        out.mkdir()
        for artifact, name in JARS.items():
            jar = lib / f"{artifact}.jar"
            if not jar.is_file():
                raise VDMCheckError(f"{GROUP}:{ARTIFACT}:{VERSION} did not bring {artifact}.jar "
                                    f"(got {sorted(p.name for p in lib.iterdir())})")
            shutil.copy2(jar, out / name)
        for folder, artifact in FOLDERS.items():
            with zipfile.ZipFile(lib / f"{artifact}.jar") as jar:
                members = [m for m in jar.namelist() if m.startswith(folder + "/")]
                if not members:
                    raise VDMCheckError(f"{artifact}.jar has no folder {folder}/")
                jar.extractall(out, members)
        (out / STAMP).write_text(f"{GROUP}:{ARTIFACT}:{VERSION} laid out by tools/vdmcheck.py\n")
        if cache_dir.exists():          # an incomplete earlier attempt
            shutil.rmtree(cache_dir)
        try:
            os.replace(out, cache_dir)
        except OSError:
            if not is_installed(cache_dir):   # else a concurrent install won: use that one
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return launcher


def check(path: Path | str, cache_dir: Path = CACHE_DIR, timeout: float = 600) -> Result:
    """Run VDMCheck2 on an FMU (or a modelDescription.xml); the verdict is in the Result."""
    path = Path(path).resolve()
    if not path.is_file():
        raise VDMCheckError(f"{path} does not exist")
    launcher = install(cache_dir)
    if shutil.which("java") is None:
        raise VDMCheckError("java not on PATH")
    with tempfile.TemporaryDirectory(prefix="vdmcheck_") as tmp:
        # -v: the VDM-SL translation of the model description goes to a file of this run (without
        # it the launcher writes one named "null" beside itself, shared by concurrent runs)
        vdm = Path(tmp) / "modelDescription.vdmsl"
        done = subprocess.run(["java", "-jar", str(launcher), "-v", str(vdm), str(path)],
                              capture_output=True, text=True, timeout=timeout, cwd=tmp)
    lines = [line for line in (done.stdout + done.stderr).strip().splitlines()
             if not line.startswith("VDM source written to")]
    result = Result(path, done.returncode, "\n".join(lines).strip())
    if not (result.ok or result.rejected):
        raise VDMCheckError(f"VDMCheck2 gave no verdict on {path} (exit {done.returncode}):\n"
                            f"{result.output}")
    return result


def main(argv=None) -> int:
    files = sys.argv[1:] if argv is None else argv
    if not files or files[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if files else 2
    try:
        status = 0
        for name in files:
            result = check(name)
            print(f"== {name}\n{result.output}")
            status = status or (0 if result.ok else 1)
        return status
    except VDMCheckError as exc:
        print(f"vdmcheck: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
