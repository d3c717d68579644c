"""Stability methods (zero-order, semi-discretization), their results and the sweep."""
