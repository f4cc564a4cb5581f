# Software of every rule: Python 3.11 and the filsim package of this repository
# (with its pinned-by-range dependencies from pyproject.toml). Used with
# `snakemake --use-conda`; without it the rules run in the current environment.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
