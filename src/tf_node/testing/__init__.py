"""Fakes shared by the tests (and usable by users testing their own transfer functions)."""
