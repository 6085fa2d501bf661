"""The pre-hardware gate: suites, validation, the report."""
