"""tools/envisat_field_study.py (docs/envisat.md, "The mean field along the body axes").

Truths: an explicitly spinning body (the transverse axes turned about X_b at Envisat's 2.67 deg/s,
sampled every 3 s) for the spin average (2/pi) mean |B_perp| and sqrt(mean |B_perp|^2 / 2) that the
study uses; the dipole law B ~ r^-3 for the altitude variants; the stored study file for its keys.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

pytest.importorskip("ppigrf")
import envisat_field_study as S  # noqa: E402


def test_spin_average_equals_an_explicitly_spinning_body():
    avg = S.body_field(days=0.5, step_s=3.0)
    spin = S.body_field(days=0.5, step_s=3.0, spin_deg_s=2.67)
    assert spin["mean_abs"][0] == avg["mean_abs"][0]                      # X_b does not spin
    for k in ("mean_abs", "rms"):
        for j in (1, 2):
            assert spin[k][j] == pytest.approx(avg[k][1], rel=2e-3)


def test_altitude_scaling_is_close_to_the_dipole_law():
    lo, hi = S.body_field(days=1.0, alt_km=760.0), S.body_field(days=1.0, alt_km=780.0)
    ratio = ((S.R_EARTH + 780e3) / (S.R_EARTH + 760e3)) ** 3
    # degrees n > 1 fall faster than r^-3: the ratio is the dipole's to within 0.2 %
    assert lo["mean_abs"][1] / hi["mean_abs"][1] == pytest.approx(ratio, rel=2e-3)


def test_bad_input_is_refused():
    with pytest.raises(SystemExit):
        S.main(["--step", "0", "--quiet", "--out", "/dev/null"])


def test_stored_study_file_follows_the_contract():
    f = ROOT / "docs" / "data" / "envisat_field.json"
    d = json.loads(f.read_text())
    assert d["study"] == "envisat_field" and d["command"][0] == "tools/envisat_field_study.py"
    v = d["values"]
    assert all(isinstance(x, (int, float, str, bool)) or x is None for x in v.values())
    # the finding docs/envisat.md states: the paper's eq 59 is ours scaled uniformly (~0.93)
    assert v["paper_over_baseline.x"] == pytest.approx(v["paper_over_baseline.yz"], rel=0.01)


def test_envisat_run_study_file_follows_the_contract_and_its_factor_chain_closes():
    """docs/data/envisat_run.json (tools/envisat_report.py --run --data): flat lower-case values,
    and the factor chain of docs/envisat.md multiplies out to the fitted T-dot over 59.6 ms/day
    (each factor is a ratio of the stored readings; the chain ends at the exact RMS reading, the
    fit differs from it by derived.fit_vs_exact_rms_mid)."""
    import re
    d = json.loads((ROOT / "docs" / "data" / "envisat_run.json").read_text())
    assert d["study"] == "envisat_run" and d["command"][0] == "tools/envisat_report.py"
    v = d["values"]
    assert all(re.fullmatch(r"[a-z0-9_.-]+", k) for k in v)
    assert all(isinstance(x, (int, float, str, bool)) or x is None for x in v.values())
    chain = 1.0
    for k in ("pairing", "mean_field", "rms", "t_mid", "paper_pairing_vs_printed"):
        chain *= v[f"derived.factor_{k}"]
    assert chain * (1.0 + v["derived.fit_vs_exact_rms_mid"]) == pytest.approx(v["derived.factor_product"], rel=1e-12)
    assert v["derived.factor_product"] == pytest.approx(v["fit.tdot_ms_per_day"] / 59.6, rel=1e-12)
    for c in ("envisat_gg_case1", "envisat_gg_case1_body", "envisat_gg_case2", "envisat_gg_2013",
              "flat_satellite_gg"):
        assert v[f"gg.{c}.jacobi_ptp_rel"] < 1e-9                # Jacobi integral conserved (eq 32)
