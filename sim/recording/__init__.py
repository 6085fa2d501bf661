"""Rerun recordings: the writer, the data entities, the viewer blueprint, read-back."""
