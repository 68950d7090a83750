# Examples: each builds in CI and runs in a smoke test.
