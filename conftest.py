"""The notebooks are executed once per test session, by nbval, and that execution is
reused by the widget probes and the site test (tests/notebook_runs.py)."""

pytest_plugins = ["tests.notebook_runs"]
