# Tiny end-to-end run of the whole workflow (CI): 16 beads, two points, ten periods.
# Snakemake lays this file over config/config.yaml, so every key that sets how much a
# stage computes (periods, iterations, seeds, tracers, multipliers) is given here: a
# size left out would be the paper's.
scene:
  filament:
    n_beads: 16
    length: 1.28
    bead_diameter: 0.005
  initial:
    perturbation:
      amplitude: 1.0e-3
  integrator:
    method: auto
    rtol: 1.0e-5
    atol: 1.0e-5

grid:
  mubar: [3.35e+4, 3.35e+5]
  sigma: [1.0]

runs:
  periods: 10

phases:
  transient: 4
  max_period: 2
  lyapunov_periods: 3

theta_map:
  sigma: 1.0
  mubar: 3.35e+5

phase_grid:
  mubar: {start: 3.35e+4, stop: 3.35e+5, max_step: 1.0}   # the grid's two values
  sigma: [1.0]
  periods: 10
  lyapunov_periods: 0
  integrator: {method: ndf, rtol: 1.0e-5, atol: 1.0e-5}
  variants:               # merged over config.yaml's (tight and noise stay)
    coarse: {n_beads: 8}
    fine: {n_beads: 32}
  tolerance_study:
    tolerances: [1.0e-4, 1.0e-5]
    points:
      - {sigma: 1.0, mubar: 3.35e+4}

bifurcation:
  sigma: 1.0
  mubar: {start: 3.35e+4, stop: 3.35e+5, num: 2}
  zoom: {start: 3.35e+4, stop: 3.35e+5, num: 2}    # the same runs as the scan
  window: {period: 1, near: 3.35e+4}
  keep: 4
  return_maps: 2

figures:
  max_shapes: 3

bench:
  work_precision:
    cases:
      - {mubar: 3.35e+5, warm_periods: 0}
      - {mubar: 3.35e+5, warm_periods: 0, drag: rotne_prager, n_beads: 8}
    methods: [rodas4, ndf, rodas3, ros34pw2, cvode, cash_karp]
    tolerances: [1.0e-4, 1.0e-6]
    method_tolerances:
      cash_karp: [1.0e-6]
    repeats: 1
    budget_s: 20
  spatial:
    mubar: 3.35e+4
    n_beads: [8, 16, 32]
    methods: [rodas4, ndf]
    tol: 1.0e-5
    repeats: 1
    reference_max_beads: null
    fit_min_beads: 8
  profile:
    mubar: 3.35e+5
    tol: 1.0e-5
    warm_periods: 1
    repeats: 1
    loops: 20
  stiffness:
    mubar: [3.35e+4, 3.35e+5]
    methods: [rodas4, ndf, cash_karp]
    tol: 1.0e-5
    warm_periods: 1
    budget_s: 20

tracers:
  mubar: 6.7e+7
  sigma: 0.75
  spin_up_periods: 2
  periods: 3
  n_rings: 2
  per_ring: 8
  n_groups: 4
  n_blocks: 1
  tail_k_min: 5
  gof_samples: 5
  state_block_periods: 1
  snapshot_periods: [1, 2]
  points:                 # the same study at a second point (its own files)
    - {sigma: 0.75, mubar: 1.67e+6}
  bench:
    periods: 1
    warm_periods: 0
    velocity_repeats: 2

cycles:
  search:
    transient: 4
    p_max: 1
    threshold: 10.0
    max_per_period: 1
    max_iter: 5
    tol: 1.0e-7           # reachable with the smoke's integrator tolerance
    rtol: 1.0e-10
    jvp: tangent
    steps_per_period: 2
    floquet: 6
    first_iter: 8
    stall_iter: 3
    relax_periods: 5
    jvp_rtol: 1.0e-8      # rodas4's map, as before config.yaml's search moved to the frozen
    map_integrator: null  # NDF: the smoke's straight N = 16 filament is a fixed point at every
    floquet_rtol: null    # orientation, and each map rotates it a little per period, so Newton
    fallback_iter: null   # wanders along that family on the frozen map (docs/orbits.md)
    seed_return: null
    near_miss_floquet: null
    min_period_tol: null
  points: []              # config.yaml's per-point searches are off this grid
  orbit_point:
    sigma: 1.0
    mubar: 3.35e+4
  continuation:           # the straight fixed point, followed a little in mubar
    sigma: 1.0
    mubar: 3.35e+4
    period: 1
    transient: 4
    extend: 0             # seeds from the run's own period ends only
    from: 3.35e+4
    to: 3.7e+4
    step: 0.05
    min_step: 0.01
    max_iter: 30
    floquet: 2
    jvp_rtol: 0
  branches:               # the smoke's first row holds the straight fixed point: skipped
    max_points: 5         # with its reason (an empty branch diagram)

drag_comparison:
  n_beads: 12
  periods: 6
  transient: 2
  method: ros34pw2
  rtol: 1.0e-5
  points:
    - {mubar: 3.35e+5, sigma: 1.0}

publish:
  dir: results/published  # leaves the committed snapshot in docs/results alone
