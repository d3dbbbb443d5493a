"""Side-by-side benchmarks (`make bench`); never timing assertions in tests."""
