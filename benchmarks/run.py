"""The benchmark harness behind `make bench`: every benchmark in one process on one machine."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_pairs  # noqa: E402


def main() -> None:
    print(bench_pairs.report(bench_pairs.run()))


if __name__ == "__main__":
    main()
