"""The robustness study and its report."""
