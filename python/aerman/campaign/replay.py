"""Placeholder."""
def replay(*a, **k):  # type: ignore
    raise NotImplementedError
