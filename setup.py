"""What the wheel holds; the project's metadata is in pyproject.toml.

The packages are found, not listed. The top-level xml/ and meshes/ folders ship inside the wheel
as tactofind_envs/xml and tactofind_envs/meshes (tactofind_envs.paths finds them in either place),
which pyproject.toml cannot say beside package discovery.
"""

from setuptools import find_packages, setup

CODE = find_packages(include=["tactofind", "tactofind.*", "tactofind_envs", "tactofind_envs.*",
                              "tactofind_policies", "tactofind_policies.*"])
DATA_FOLDERS = {"tactofind_envs.xml": "xml", "tactofind_envs.meshes": "meshes"}

setup(
    packages=CODE + list(DATA_FOLDERS),
    package_dir=DATA_FOLDERS,
    package_data={
        "tactofind_envs.xml": ["*.xml"],
        "tactofind_envs.meshes": ["*.json", "*.md", "*/*"],
        "tactofind_policies.encoder": ["weights/*.pt", "weights/*.json"],
        "tactofind_policies": ["agents/*.zip", "agents/*.json", "zoo/*.yml", "py.typed"],
        # PEP 561: the packages' type hints are for type checkers
        "tactofind": ["py.typed"],
        "tactofind_envs": ["py.typed"],
        # the scripted localization's measured errors, where Identify and Grasp start
        "tactofind_envs.components": ["localization_errors.json"],
    },
)
