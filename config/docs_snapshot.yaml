# Laid over config/smoke.yaml, it makes the smoke run publish its tables into the
# committed snapshot docs/results/ (the smoke config alone writes results/published;
# the paper config writes docs/results/ by default):
#   snakemake --configfile config/smoke.yaml config/docs_snapshot.yaml --cores 2
publish:
  dir: docs/results
