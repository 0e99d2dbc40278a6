"""Small reference systems used by the tests, the benchmarks and the example scenario."""
