"""The one thing pyproject.toml cannot say: the top-level recipes/ ships inside the wheel as the
package data wlcli/recipes (found by wlcli.paths.recipes_dir), so an installed `wl` has its world
presets, method recipes and found strengths wherever it runs."""

from setuptools import find_namespace_packages, setup

RECIPES = [
    "wlcli.recipes",
    *(f"wlcli.recipes.{p}" for p in find_namespace_packages(where="recipes", exclude=["*__pycache__*"])),
]

setup(
    packages=[*find_namespace_packages(include=["wlcli", "wlcli.*"], exclude=["*__pycache__*"]), *RECIPES],
    package_dir={"wlcli.recipes": "recipes"},
    package_data={name: ["*.md", "*.toml"] for name in RECIPES},
)
