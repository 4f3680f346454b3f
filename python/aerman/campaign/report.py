"""Placeholder."""
def report(*a, **k):  # type: ignore
    raise NotImplementedError
