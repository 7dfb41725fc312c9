"""Extensions written from docs/extending.md alone: one file each, each with its test in tests/test_ext_*.py."""
