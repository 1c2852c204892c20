#!/bin/sh
# tests/recognise_small.sh - the recognition benchmarks on a small subset,
# inside make test (run by tests/run.sh with IA_BUILD set).
exec sh tests/bench_recognise.sh "${IA_BUILD:-build}" --small
