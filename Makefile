# The two set-up commands of the README are `make demo` and `make test`: each creates .venv/
# (if missing), installs the pinned dependencies of requirements.lock into it, then works.
# The interpreter the venv is made from: Debian's /usr/bin/python3.11 where it is installed with
# its venv module, else the first python3 on PATH; `make PYTHON=...` chooses another.  Debian's is
# linked statically and built with PGO and LTO: the FMUs' physics runs about 15 % faster under it
# than under a plain shared build such as pyenv's (bench/interpreter_bench.py, docs/performance.md).
# An existing .venv is kept: remove it (rm -rf .venv) to make it anew with another interpreter.
PYTHON ?= $(shell /usr/bin/python3.11 -c 'import ensurepip, venv' >/dev/null 2>&1 && echo /usr/bin/python3.11 || echo python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
CASES  := $(patsubst ssp/%/SystemStructure.ssd,%,$(wildcard ssp/*/SystemStructure.ssd))
FMI3_SOURCES := $(wildcard src/*_fmu/*_fmi3.py src/fmu_common/fmi3.py) tools/build_fmus3.py
CCORE_SOURCES := $(wildcard src/eddybrake/csrc/*.c src/eddybrake/csrc/*.h orchestrator/csrc/*.c) tools/build_ccore.py
FMU_SOURCES := $(wildcard src/eddybrake/*.py src/fmu_common/*.py src/*_fmu/*.py tools/fmu_*.py tools/fmi2_shim/*) \
               $(CCORE_SOURCES)

.PHONY: venv ccore test conformance demo fmus fmus3 ssp system-fmus bench validate clean sensors

$(STAMP): requirements.lock pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.lock
	$(PY) -m pip install -q --no-deps -e .
	touch $(STAMP)

venv: $(STAMP)

# The compiled hot path of the physics core (src/eddybrake/csrc/_c*.c -> src/eddybrake/_c*.so,
# tools/build_ccore.py; warnings are errors).  The FMUs ship the modules built here in resources/.
build/ccore.built: $(STAMP) $(CCORE_SOURCES)
	$(PY) tools/build_ccore.py
	mkdir -p build && touch $@

ccore: build/ccore.built

fmus/.built: $(STAMP) build/ccore.built $(FMU_SOURCES)
	$(PY) tools/build_fmus.py --out fmus
	touch $@

fmus: fmus/.built

# The FMI 3.0 variants (pythonfmu3; tools/build_fmus3.py, docs/interop.md "FMI 3.0")
fmus/fmi3/.built: fmus/.built $(FMI3_SOURCES)
	$(PY) tools/build_fmus3.py --out fmus/fmi3
	touch $@

fmus3: fmus/fmi3/.built

# the SSP 2.0 case of the FMI 3.0 FMUs, derived from ssp/ariane4 by tools/ssp_fmi3.py
ssp/ariane4_fmi3/SystemStructure.ssd: ssp/ariane4/SystemStructure.ssd $(wildcard ssp/ariane4/resources/*) tools/ssp_fmi3.py
	$(PY) tools/ssp_fmi3.py

ssp/ariane4_fmi3.ssp: ssp/ariane4_fmi3/SystemStructure.ssd fmus/fmi3/.built
	$(PY) tools/pack_ssp.py --fmus fmus/fmi3 ssp/ariane4_fmi3

.SECONDEXPANSION:
ssp/%.ssp: ssp/%/SystemStructure.ssd $$(wildcard ssp/%/resources/*) fmus/.built
	$(PY) tools/pack_ssp.py ssp/$*

ssp: $(foreach c,$(CASES),ssp/$(c).ssp)

# One FMU per coupled case (controller, target, chaser) for tools that import one FMU and no
# SSP: fmus/systems/<case>.fmu from ssp/<case>.ssp with FMU Manipulation Toolbox
# (tools/system_fmus.py; docs/interop.md, "System FMUs")
system-fmus: ssp
	$(PY) tools/system_fmus.py build --out fmus/systems

test: ssp
	$(PY) -m pytest -q

# FMI/SSP conformance and interoperability alone (also part of `make test`): fmpy validate, the
# cross-check layout, SSP 1.0 / 2.0 schemas, libcosim, ecos, fmpy.ssp, a C host, INTO-CPS
# VDMCheck2 (Java; fetched with Maven into build/ by tools/vdmcheck.py) and the FMI state
# machine fuzzed from a C host (docs/interop.md)
conformance: ssp
	$(PY) -m pytest -q tests/test_fmu_build.py tests/test_body_fmus.py tests/test_fmu_crosscheck.py \
	    tests/test_interop_schemas.py tests/test_interop_engines.py tests/test_interop_c_host.py \
	    tests/test_interop_vdmcheck.py tests/test_fmi_state_machine.py

demo: ssp
	$(PY) orchestrator/run.py ssp/ariane4.ssp

validate: ssp
	$(PY) orchestrator/validate.py

# The pose sensors of seed 000 Table 1 (issue 19 point 4): ariane4 and ariane4_<sensor> over 2 days
# -> docs/data/sensors.json (tools/sensor_study.py; docs/sensors.md)
sensors: ssp
	$(PY) tools/sensor_study.py

# Re-run every study behind a number in docs/ (docs/data/*.json) and rewrite the tagged numbers
# (tools/reproduce.py, docs/reproduce.md); `make reproduce ARGS='--only cases'`, ARGS=--no-run
.PHONY: reproduce
reproduce: ssp
	$(PY) tools/reproduce.py $(ARGS)

bench: ssp
	$(PY) bench/report.py

clean:
	rm -rf build dist src/eddybrake/_c*.so orchestrator/_gs_step.so fmus/*.fmu fmus/.built fmus/fmi3 fmus/cross-check fmus/systems ssp/*.ssp results

# The papers' figures reproduced from full runs of the cases (tools/figures.py, docs/figures.md):
# docs/figures/*.png, the Envisat figures of docs/envisat/ (tools/envisat_report.py) and the
# numbers of the captions, docs/data/figures.json.  The runs go to build/figures_runs/.
.PHONY: figures
figures: ssp
	$(PY) tools/figures.py --out docs/data/figures.json
