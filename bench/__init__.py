"""The benchmark suite of fawkes-py (``make bench``, SPEC §23).

:mod:`bench.harness` holds the registry types and the timing helpers; every module
``bench/<name>.py`` with a top-level ``BENCHMARKS`` list is a benchmark module that
``bench/run.py`` discovers and runs. See ``docs/benchmarks.md``.
"""
