PY := .venv/bin/python

.PHONY: demo test bench lint clean

.venv: pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev]"
	touch .venv

demo: .venv
	$(PY) -m wbc.demo

test: .venv
	$(PY) -m pytest

bench: .venv
	$(PY) benchmarks/run.py

lint: .venv
	.venv/bin/ruff check .

clean:
	rm -rf .venv out build *.egg-info
