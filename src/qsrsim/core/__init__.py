"""Shared foundations: the parameter and unit facts, errors, paths of the
ASP encodings, the clingo wrapper, atomic output and state parsing."""
