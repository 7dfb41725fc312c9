"""The bad-input tables together (tests/test_inputs_*.py): large, and every row id distinct."""

import importlib
from pathlib import Path

TABLES = sorted(p.stem for p in Path(__file__).parent.glob("test_inputs_*.py") if p.stem != Path(__file__).stem)


def test_the_tables_are_large_and_ids_are_distinct():
    params = {name: importlib.import_module(name).rows.params for name in TABLES}
    ids = [p.id for table in params.values() for p in table]
    assert len(ids) == len(set(ids)), sorted({i for i in ids if ids.count(i) > 1})
    assert len(ids) >= 250, {name: len(table) for name, table in params.items()}
