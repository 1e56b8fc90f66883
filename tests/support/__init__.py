"""Helpers shared by test files in several folders (one copy each).

``tests/<package>/conftest.py`` holds the fixtures of one folder; this package holds
plain functions, classes and constants that test files import by name:
:mod:`tests.support.references` (stand-in references), :mod:`tests.support.viz`
(viewer scenes and mesh URDFs), :mod:`tests.support.arms` (catalog names, random
states), :mod:`tests.support.processes` (fresh interpreters).
"""
