//! Benchmark support (empty: the benchmarks live in `benches/`).
