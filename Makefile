# Two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test bench lint clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -c constraints.txt -e '.[test,scale]'
	touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/reorient demo

test: $(STAMP)
	sh tools/install_browser.sh
	MPLBACKEND=Agg $(PY) -m pytest -n 2 --dist loadfile

bench: $(STAMP)
	MPLBACKEND=Agg $(PY) -m benchmarks

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks tools
	$(PY) tools/check_layers.py src

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info out
