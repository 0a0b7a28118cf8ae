# Two commands on a fresh machine (Python 3.11): `make demo` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test bench clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "need $(PYTHON) on PATH (or make PYTHON=python3)"; exit 2; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	@echo "compiling the numba kernels once (a few minutes on a fresh machine; later runs load them)"
	$(PY) -c "import sys; from pipeline_fmu.warmup import main; sys.exit(main())"
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/pipeline-fmu statics models/scr_1000m.toml --plot out/scr_1000m_statics.png
	$(PY) examples/fmu_demo.py --scene models/scr_1000m_tuned.toml --motion examples/data/heave_2m_10s.csv \
		--stop-time 60 --output-interval 0.2 --out out/scr_1000m_fmu.csv --plot out/scr_1000m_fmu.png

test: $(STAMP)
	$(VENV)/bin/pytest -q

bench: $(STAMP)
	$(PY) examples/bench_statics.py

clean:
	rm -rf $(VENV) out build
