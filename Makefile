# Two commands on a fresh machine: `make demo` and `make test`.
# `make demo` installs what the package needs to run (pinned by constraints.txt); `make test`
# adds the test extras (pytest, sympy, example-robot-data, ...), Dask and the docs tools on top
# of it; both first compile every numba kernel into the disk cache (`reorient compile`); its
# suite builds the docs (tests/test_docs_site.py), so CI does. `make docs` builds
# the HTML site into build/site (mkdocs.yml; warnings are errors).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
RUNTIME := $(VENV)/.installed-runtime
TESTING := $(VENV)/.installed-test

.PHONY: demo test bench lint docs clean

$(RUNTIME): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -c constraints.txt -e .
	touch $(RUNTIME)

$(TESTING): $(RUNTIME)
	$(PY) -m pip install -q -c constraints.txt -e '.[test,scale,docs]'
	touch $(TESTING)

demo: $(RUNTIME)
	MPLBACKEND=Agg $(VENV)/bin/reorient compile
	MPLBACKEND=Agg $(VENV)/bin/reorient demo

test: $(TESTING)
	sh tools/install_browser.sh
	MPLBACKEND=Agg $(VENV)/bin/reorient compile
	MPLBACKEND=Agg $(PY) -m pytest -n 2 --dist loadfile

bench: $(TESTING)
	MPLBACKEND=Agg $(PY) -m benchmarks

docs: $(TESTING)
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict

lint: $(TESTING)
	$(VENV)/bin/ruff check src tests benchmarks tools
	$(PY) tools/check_layers.py src

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info out
