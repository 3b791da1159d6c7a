"""The package list, found rather than written out: every folder under core/ and app/ (data folders such
as core/rotorcraft/weight_presets included), plus the web assets of the top-level static/, installed as
app.static (pyproject.toml's package-dir). pyproject.toml holds everything else; its ``packages.find``
cannot map static/ into app/, hence this file."""

from setuptools import find_namespace_packages, setup

found = find_namespace_packages(include=["core", "core.*", "app", "app.*"], exclude=["*.__pycache__"])
setup(packages=[*found, "app.static"])
