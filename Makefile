PY := .venv/bin/python

.PHONY: demo test test-slow bench docs lint clean

.venv: pyproject.toml setup.py
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev,docs,robots,campaign]"
	$(PY) -m wbc.cli warmup
	touch .venv

demo: .venv
	$(PY) -m wbc.demo

test: .venv
	$(PY) -m pytest

test-slow: .venv
	$(PY) -m pytest -m slow -s

bench: .venv
	$(PY) benchmarks/run.py

docs: .venv
	NO_MKDOCS_2_WARNING=1 .venv/bin/mkdocs build --strict --site-dir build/site

lint: .venv
	.venv/bin/ruff check .

clean:
	rm -rf .venv out build *.egg-info
