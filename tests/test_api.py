"""The public Python API: every name in `physswarm.__all__` resolves, and the package
docstring's example runs as written."""

import doctest

import physswarm


def test_every_public_name_resolves():
    for name in physswarm.__all__:
        assert getattr(physswarm, name) is not None, name


def test_the_docstring_example_runs():
    failed, tried = doctest.testmod(physswarm, verbose=False)
    assert tried >= 4 and failed == 0
