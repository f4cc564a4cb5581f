filsim_version: 0.1.0
git_revision: 6e4e8e76297e121eb6c6b51841f79858c20f11dc
python_version: 3.11.7
numpy_version: 2.4.6
numba_version: 0.68.1
scipy_version: 1.17.1
xarray_version: 2026.9.0
created_utc: '2026-12-25T14:27:46+00:00'
host: vm
configfiles:
- config/config.yaml
- config/docs_snapshot.yaml
- config/smoke.yaml
tables:
  table1_parameters:
    title: 'Table I: parameters of the simulation'
    source: results/tables/table1_parameters.csv
    sha256: 14b815a5af577c46971027eff47f3613edd6f48b876c3b5802852fa0ec807876
    rows: 12
  phase_robustness:
    title: 'Phase of each grid point (fig. 2A): the consensus and every robustness
      run''s label'
    source: results/tables/phase_robustness.csv
    sha256: 3b2eb58317efcb51efb32fdb6a332925971ffd536114e5ec5ecfbb670fc42643
    rows: 2
  drag_comparison:
    title: Phases with local and with Rotne-Prager drag
    source: results/tables/drag_comparison.csv
    sha256: 7bb9d09b74afa2521785752ed563923eb4976020ad24cad028ff5c2894d14a54
    rows: 1
  table2_cycles:
    title: 'Table II: periods of the converged cycles of the stroboscopic map'
    source: results/tables/table2_cycles.csv
    sha256: 1d134821c0b2de51c20886cc5656bbaf8f4dc47e72300056b596149b1440fedb
    rows: 2
  table2_entry_classes:
    title: 'Table II entry by entry: how many entries in each class'
    source: results/tables/table2_entry_classes.csv
    sha256: 12dcdec1348151a4fb139d0051321ab2a5fc718262fabb76f2916df047d9fee1
    rows: 7
  table2_entries:
    title: Table II entry by entry, each with its class and evidence
    source: results/tables/table2_entries.csv
    sha256: 5c8fa0f01b30f14c32c78b29d4bca42586a2ca2505a7c371638e57bac3cf5acc
    rows: 3
  table2_vs_paper:
    title: Table II against the paper's, cell by cell
    source: results/tables/table2_vs_paper.csv
    sha256: f5b995ce52e84efd988ed744b10101ff1bd8c52536d9a589a04982d79609e5ae
    rows: 2
  mixing_summary:
    title: 'Mixing: the MSD slope, the tails and the window''s state beside the paper''s
      claims'
    source: results/tables/mixing_summary.csv
    sha256: 94141a85e6112b2d079c430559d38014fdd8e8c92bfdb8b0a1efa93dffab218d
    rows: 24
  mixing_summary_sigma0.75_mubar1.67e+06:
    title: 'Mixing at sigma 0.75, mubar 1.67e+06 (tracers.points): the MSD slope,
      the tails and the window''s state beside the paper''s claims'
    source: results/tables/mixing_summary_sigma0.75_mubar1.67e+06.csv
    sha256: 412f98e8a2d6ba1a3d52f4f9dc2a54f1da4d934f89f37e756fcb94f75e5360ff
    rows: 24
  work_precision_summary:
    title: 'What an error costs: the cheapest time per period within an error of 1e-6
      and 1e-9'
    source: results/tables/work_precision_summary.csv
    sha256: 9854f6d84ec3fce7ab902150caeda932030635e0d136af0bca6e8325a55e26e9
    rows: 24
  step_profile:
    title: 'Where an implicit step''s time goes: each kernel alone against one period'
    source: results/tables/step_profile.csv
    sha256: c572dcc5895a1e2125f66382c98195b50baba27174a233d0d5bb13f8cf1d6a8d
    rows: 10
  branch_summary:
    title: 'Branches: the period-1 orbits of each column followed along it'
    source: results/tables/branch_summary.csv
    sha256: 528092bb1e863f6d3c39f3e2d8574159e73d87515aa85f08a456b66f8500c414
    rows: 1
  claims:
    title: The paper's claims, one by one
    source: results/claims.csv
    sha256: cdb202fd0e6f039ca0b13050ea02205576113ff176c91c37090caf29a3336f97
    rows: 28
config:
  scene:
    filament:
      n_beads: 16
      length: 1.28
      bead_diameter: 0.005
      K: 16
      dim: 2
    initial:
      perturbation:
        amplitude: 0.001
        mode: 1
        noise: 0.0
        seed: 0
      kind: straight
    integrator:
      method: auto
      rtol: 1.0e-05
      atol: 1.0e-05
    fluid:
      viscosity: 10
      drag: local
    flow:
      kind: periodic_shear
      shear_rate: 2
  grid:
    mubar:
    - 33500.0
    - 335000.0
    sigma:
    - 1.0
  runs:
    periods: 10
  phases:
    transient: 4
    max_period: 2
    lyapunov_periods: 3
    tol: 0.01
    straight_tol: 0.01
    lyapunov_eps: 0.001
  theta_map:
    sigma: 1.0
    mubar: 335000.0
  phase_grid:
    mubar:
      start: 33500.0
      stop: 335000.0
      max_step: 1.0
    sigma:
    - 1.0
    periods: 10
    lyapunov_periods: 0
    integrator:
      method: ndf
      rtol: 1.0e-05
      atol: 1.0e-05
    variants:
      coarse:
        n_beads: 8
      fine:
        n_beads: 32
      tight:
        tol_factor: 0.1
      noise:
        set:
          initial.perturbation.noise: 1.0e-05
          initial.perturbation.seed: 1
    tolerance_study:
      tolerances:
      - 0.0001
      - 1.0e-05
      points:
      - sigma: 1.0
        mubar: 33500.0
      theta_target: 0.001
    long_factor: 2
  bifurcation:
    sigma: 1.0
    mubar:
      start: 33500.0
      stop: 335000.0
      num: 2
    zoom:
      start: 33500.0
      stop: 335000.0
      num: 2
    window:
      period: 1
      near: 33500.0
    keep: 4
    return_maps: 2
  figures:
    max_shapes: 3
  bench:
    work_precision:
      cases:
      - mubar: 335000.0
        warm_periods: 0
        sigma: 1.0
        drag: local
      - mubar: 335000.0
        warm_periods: 0
        drag: rotne_prager
        n_beads: 8
        sigma: 1.0
      methods:
      - rodas4
      - ndf
      - rodas3
      - ros34pw2
      - cvode
      - cash_karp
      tolerances:
      - 0.0001
      - 1.0e-06
      method_tolerances:
        cash_karp:
        - 1.0e-06
      repeats: 1
      budget_s: 20
    spatial:
      mubar: 33500.0
      n_beads:
      - 8
      - 16
      - 32
      methods:
      - rodas4
      - ndf
      tol: 1.0e-05
      repeats: 1
      reference_max_beads: null
      fit_min_beads: 8
      sigma: 1.0
      reference: null
    profile:
      mubar: 335000.0
      tol: 1.0e-05
      warm_periods: 1
      repeats: 1
      loops: 20
      method: ndf
      sigma: 1.0
    stiffness:
      mubar:
      - 33500.0
      - 335000.0
      methods:
      - rodas4
      - ndf
      - cash_karp
      tol: 1.0e-05
      warm_periods: 1
      budget_s: 20
      sigma: 1.0
  tracers:
    mubar: 67000000.0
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
    snapshot_periods:
    - 1
    - 2
    points:
    - sigma: 0.75
      mubar: 1670000.0
    bench:
      periods: 1
      warm_periods: 0
      velocity_repeats: 2
      cases:
      - controller: standard
        substep_fraction: 0.0
        threads: 1
      - controller: predictive
        substep_fraction: 0.0
        threads: 1
      - controller: standard
        substep_fraction: 0.01
        threads: 1
      - controller: predictive
        substep_fraction: 0.01
        threads: 1
      - controller: predictive
        substep_fraction: 0.01
        threads: 2
    initial: null
    r_min: 0.01
    r_max: 0.16
    offset: 0.02
    rtol: 1.0e-06
    atol: 1.0e-08
    norm: max
    controller: predictive
    substep_fraction: 0.01
    lyapunov: true
    seed: 0
    confidence: 0.95
  cycles:
    search:
      transient: 4
      p_max: 1
      threshold: 10.0
      max_per_period: 1
      max_iter: 5
      tol: 1.0e-07
      rtol: 1.0e-10
      jvp: tangent
      steps_per_period: 2
      floquet: 6
      first_iter: 8
      stall_iter: 3
      relax_periods: 5
      jvp_rtol: 1.0e-08
      map_integrator: null
      floquet_rtol: null
      fallback_iter: null
      seed_return: null
      near_miss_floquet: null
      min_period_tol: null
      divisor_margin: 3.0
      floquet_tol: 1.0e-06
      coarse_rtol: 1.0e-08
      coarse_tol: 0.001
    points: []
    orbit_point:
      sigma: 1.0
      mubar: 33500.0
    continuation:
      sigma: 1.0
      mubar: 33500.0
      period: 1
      transient: 4
      extend: 0
      from: 33500.0
      to: 37000.0
      step: 0.05
      min_step: 0.01
      max_iter: 30
      floquet: 2
      jvp_rtol: 0
      seed_rank: 0
      divisor_margin: 3.0
      rtol: 1.0e-10
      tol: 1.0e-09
      steps_per_period: 1
    branches:
      max_points: 5
      map_integrator: ndf
      steps_per_period: 4
      n_shoot: 4
      step: 0.02
      max_step: 0.1
      locate_tol: 0.001
      switch_doublings: 1
      max_time_s: 600
      rms_state: true
      rtol: 1.0e-10
      tol: 1.0e-09
      max_iter: 20
      min_step: 0.0001
      max_turn: 0.3
      below: 0.5
      above: 0.0
      duplicate_tol: 1.0e-06
      jvp_integrator: null
      rows_around: 1
      reach_tol: 0.005
      station_tol: 0.001
    straight:
      orientations: 8
      rtol: 1.0e-12
      method: ndf
      n_eig: 6
  drag_comparison:
    n_beads: 12
    periods: 6
    transient: 2
    method: ros34pw2
    rtol: 1.0e-05
    points:
    - mubar: 335000.0
      sigma: 1.0
  publish:
    dir: docs/results
  batching:
    runs_per_job: 8
    phase_grid_bin_decades: 1.0
    bifurcation_bin_decades: 0.05
