# filsim: the paper's configuration (table I and the grids of figs. 2 and 4).
# Units are the paper's: length, time and energy units in which L = 1.28,
# eta = 10, S = 2. Every key is checked against
# workflow/schemas/config.schema.yaml; scene keys against filsim.scene.

scene:
  filament:
    n_beads: 256          # N, number of beads
    length: 1.28          # L, contour length [length]
    bead_diameter: 0.005  # d [length]; the rest bond length is a = L/(N-1) = 0.00502
    K: 16                 # H a^2 / B, stretching-to-bending ratio (penalty inextensibility)
    dim: 2                # planar filament, as in the paper
  fluid:
    viscosity: 10         # eta [energy time / length^3]; drag mobility 1/(3 pi eta d)
    drag: local           # local isotropic drag (the paper's model)
  flow:
    kind: periodic_shear  # U0 = S sin(omega t) y x_hat
    shear_rate: 2         # S [1/time]
  initial:
    kind: straight        # along y, centred on the origin
    perturbation:
      mode: 1             # x displacement amplitude * L * sin(mode pi s / L) seeds buckling
      amplitude: 1.0e-4   # relative to L
      noise: 0.0          # Gaussian noise std relative to L (seeded)
      seed: 0
  integrator:
    method: rodas4        # `auto` (the scene default, ndf here) is faster, but at sigma 0.75,
                          # mubar 3.35e5 ndf at 1e-6 stays chaotic for 600 periods where rodas4
                          # settles on fig. 3C's period 3 (the phase grid records such labels)
    rtol: 1.0e-6          # relative tolerance
    atol: 1.0e-6          # absolute tolerance [length]

grid:
  # table II rows (elasto-viscous number 8 pi eta S L^4 / B)
  mubar: [3.35e+4, 4.47e+4, 6.67e+4, 9.57e+4, 1.67e+5, 2.23e+5, 3.35e+5, 4.47e+5,
          6.70e+5, 9.57e+5, 1.67e+6, 2.23e+6, 3.34e+6, 6.67e+6, 1.67e+7, 3.35e+7]
  # table II columns (omega / S)
  sigma: [0.75, 1.0, 1.25]

runs:
  periods: 600            # shear periods per grid-point run (stroboscopic samples)

phases:                   # classification of each run (filsim.phases.classify)
  transient: 200          # period ends dropped before judging
  tol: 1.0e-2             # relative shape residual accepted as "repeats" (how well the state
                          # at t = nT is known: docs/model.md, "Numerical traps")
  max_period: 64          # longest period looked for (the window must hold it twice)
  straight_tol: 1.0e-2    # max |kappa| L below which the filament counts as straight
  lyapunov_periods: 100   # periods of the two-trajectory Lyapunov estimate (0: skip)
  lyapunov_eps: 1.0e-3    # norm of the position perturbation over all beads [length]

theta_map:                # fig. 3C: period three in Theta
  sigma: 0.75
  mubar: 3.35e+5

# Fig. 2A over table I's ranges (filsim.dynamics.phase_grid, filsim.dynamics.robustness):
# every point run several times with what should not matter changed, each run labelled;
# results/phase_grid/phases.nc and results/tables/phase_{labels,robustness,buckling}.*
phase_grid:
  mubar:                  # grid.mubar (table II's rows) and log-spaced values filling every
    start: 1.256e+4       # gap wider than max_step decades, from start to stop (table I):
    stop: 8.37e+7         # 26 values
    max_step: 0.2
  sigma: [0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0]   # table I's range, table II's columns
  periods: 600            # periods per run
  integrator:             # laid over scene.integrator for these runs and fig. 4's
    method: ndf           # the fastest accurate method for strobe-only runs (README)
    rtol: 1.0e-7          # the tolerance study: docs/phases.md,
    atol: 1.0e-7          # results/tables/phase_tolerance.md
  long_factor: 2          # the base run goes on to 1200 periods: the long label
  lyapunov_periods: 0     # no Lyapunov estimate (the labels do not use it)
  variants:               # one thing changed each
    coarse: {n_beads: 128}           # d/a kept (Scene.at_resolution)
    fine: {n_beads: 512}
    tight: {tol_factor: 0.1}         # rtol and atol 10x tighter
    noise: {set: {initial.perturbation.noise: 1.0e-5, initial.perturbation.seed: 1}}
  tolerance_study:        # labels and orbit Theta between each tolerance and the next
    tolerances: [1.0e-5, 1.0e-6, 1.0e-7, 1.0e-8, 1.0e-9]
    theta_target: 1.0e-3  # [rad], 10x below what fig. 4 resolves (markers ~1e-2 rad)
    points:
      - {sigma: 1.0, mubar: 6.67e+4}     # buckled (period 1)
      - {sigma: 0.75, mubar: 9.57e+4}    # buckled (period 1)
      - {sigma: 0.75, mubar: 2.23e+5}    # period 2 in fig. 2A at rodas4, 1e-6
      - {sigma: 0.75, mubar: 3.35e+5}    # period 3 (fig. 3C)
      - {sigma: 0.75, mubar: 1.67e+6}    # complex
      - {sigma: 1.25, mubar: 1.67e+6}    # complex transient
      - {sigma: 1.0, mubar: 1.256e+4}    # straight

bifurcation:              # fig. 4: Theta after the transient over a log-spaced mubar range,
  sigma: 0.75             # run with phase_grid's integrator and periods
  mubar: {start: 3.35e+4, stop: 3.35e+7, num: 400}
  zoom: {start: 2.9e+5, stop: 3.9e+5, num: 200}    # around the period-3 window
  window: {period: 3, near: 3.35e+5}
  keep: 100               # period ends plotted per mubar
  return_maps: 4          # complex points of the Theta return-map figure

# Short runs go several to a job (rules phase_runs_*, theta_runs_*): every job is a
# process that pays about 1.6 s of start-up (imports, numba's first call) before its first
# step. Runs share a job when they share a variant and sigma and their mubar lies in one
# bin, bins fixed in log10 mubar so that a value added to the config reruns only its bin.
batching:
  runs_per_job: 8               # at most
  phase_grid_bin_decades: 1.0   # fig. 2A's grid: about 7 values per decade
  bifurcation_bin_decades: 0.05 # fig. 4: 133 values per decade (the zoom about 1500)

figures:
  max_shapes: 6           # period ends drawn per shapes figure

# What accuracy costs (`filsim bench`; results/bench/*.nc and figures). Error is
# the largest bead displacement from a rodas4 reference at tolerance 1e-11,
# measured at T/2; wall times are per period, medians of `repeats` runs.
bench:
  work_precision:
    cases:                # warm_periods 0: perturbed straight start; 3: buckled state
      - {mubar: 3.35e+4, warm_periods: 0}
      - {mubar: 3.35e+5, warm_periods: 0}
      - {mubar: 3.35e+6, warm_periods: 0}
      - {mubar: 3.35e+5, warm_periods: 3}
      - {mubar: 3.35e+6, warm_periods: 3}
      # non-local drag (Rotne-Prager; only ros34pw2 and cash_karp apply, the reference is
      # ros34pw2 at 1e-11); N = 64 with d/a as at N = 256 lets the explicit method finish
      - {mubar: 3.35e+5, warm_periods: 0, drag: rotne_prager, n_beads: 64}
      - {mubar: 3.35e+5, warm_periods: 0, drag: rotne_prager}
    methods: [ndf, radau, rodas4, rodas3, ros34pw2, cvode, scipy_lsoda, scipy_bdf, scipy_radau,
              cash_karp,
              # the NDF with one of its choices undone (filsim.studies.bench.variant_methods)
              ndf_band_lu, ndf_keep_matrix, ndf_two_iterations, ndf_hold_step]
    # rtol = atol [length]: decades, with finer steps between 1e-6 and 1e-7, down to the
    # orbit maps' 1e-10 and beyond (docs/integrators.md)
    tolerances: [1.0e-4, 1.0e-5, 1.0e-6, 5.0e-7, 3.0e-7, 2.0e-7, 1.0e-7, 1.0e-8, 1.0e-9,
                 1.0e-10, 1.0e-11]
    method_tolerances:    # the explicit method is held by stability: one tolerance is enough
      cash_karp: [1.0e-6]
    repeats: 3            # timing repeats (median)
    budget_s: 200         # skip a method whose probed cost per period exceeds this [s]
  spatial:                # Theta(T) and cost per period against N (d/a kept fixed)
    mubar: 3.35e+4
    n_beads: [32, 64, 128, 256, 512, 1024, 2048, 4096]
    methods: [ndf, rodas4, cvode]
    tol: 1.0e-6
    repeats: 3
    reference_max_beads: 1024   # the rodas4 reference at 1e-11 costs ~1 s per period at N = 1024
    fit_min_beads: 64           # cost exponent fitted from here up
  profile:                # where a step's time goes: each kernel alone against one period
    mubar: 3.35e+5
    tol: 1.0e-6
    method: ndf
    warm_periods: 3       # from the buckled state
    repeats: 5
    loops: 2000           # calls per timing loop of each kernel
  stiffness:              # steps per period against mubar
    mubar: [1.256e+4, 3.35e+4, 1.0e+5, 3.35e+5, 1.0e+6, 3.35e+6, 1.0e+7, 3.35e+7]
    methods: [rodas4, ndf, rodas3, cvode, cash_karp]
    tol: 1.0e-6
    warm_periods: 3
    budget_s: 30

# Mixing of passive tracers (paper III.C, fig. 5; `filsim tracers`; results/tracers/mixing.nc).
# The scene is the base scene above with this mubar and sigma (the complex phase).
# Rule tracers does the advection (results/tracers/mixing_run.nc), rule tracers_statistics
# the statistics: the keys from n_groups on change the statistics only.
tracers:
  mubar: 6.7e+7           # elasto-viscous number (write 6.7e+7: YAML reads 6.7e7 as text)
  sigma: 0.75             # omega / S
  initial: null           # run file whose last state starts the spin-up (null: the scene's shape)
  spin_up_periods: 50     # periods of the filament alone before the tracers are seeded (its
                          # length: docs/mixing.md, "The spin-up")
  periods: 1024           # periods of tracer advection (P); stroboscopic samples at t = jT
  n_rings: 16             # concentric rings of tracers about the filament midpoint
  per_ring: 64            # tracers per ring (16 x 64 = 1024 tracers)
  r_min: 0.01             # smallest ring radius [length]
  r_max: 0.16             # largest ring radius [length]
  offset: 0.02            # ring plane above the filament's plane, z = offset [length]
  rtol: 1.0e-6            # tracer relative tolerance (Dormand-Prince 5(4); filament: scene's)
  atol: 1.0e-8            # tracer absolute tolerance [length]
  norm: max               # every tracer's error within tolerance (max), or the RMS over tracers
  controller: predictive  # step-size proposal: predictive (Gustafsson) or standard
  substep_fraction: 0.01  # up to 1 % of the tracers per step (those over tolerance) are re-run
                          # with their own steps instead of shrinking every tracer's step
  lyapunov: true          # the period map's tangent along the window (the filament's state)
  seed: 0                 # seed of the tangent's first direction and of the bootstrap
  n_groups: 8             # interleaved tracer groups x
  n_blocks: 4             # consecutive time blocks: the cells behind every interval
  confidence: 0.95        # of the intervals
  tail_k_min: 100         # smallest tail tried when choosing a tail fit's x_min
  gof_samples: 50         # bootstrap samples of the tail fits' goodness of fit (0: none)
  state_block_periods: 32 # periods per block of the filament's state (curvature, Lyapunov)
  snapshot_periods: [8, 128]  # fig. 5: the tracers at t = 0 and these multiples of T
  points:                 # the same study at more points, each with its own files (results/
                          # tracers/sigma{sigma}_mubar{mubar}/, figures and summary named after
                          # it); initial is null unless given. This one is complex in every run of
                          # the phase grid (docs/mixing.md, "A robustly complex point")
    - {sigma: 0.75, mubar: 1.67e+6}
  bench:                  # rule tracers_bench: steps and cost per controller and thread count
    periods: 2            # periods per case, all from one state (after warm_periods)
    warm_periods: 2
    velocity_repeats: 20  # repeated evaluations of one state, serial and threaded
    cases:
      - {controller: standard, substep_fraction: 0.0, threads: 1}
      - {controller: predictive, substep_fraction: 0.0, threads: 1}
      - {controller: standard, substep_fraction: 0.01, threads: 1}
      - {controller: predictive, substep_fraction: 0.01, threads: 1}
      - {controller: predictive, substep_fraction: 0.01, threads: 2}

# Periodic orbits of the period map (table II, figs. 2B and 3A-B; filsim.cycles).
cycles:
  search:
    transient: 200        # period ends dropped before looking for near-recurrences
    p_max: 12             # longest period searched (the paper lists up to 132; 98 of its 144
                          # entries have period <= 12)
    threshold: 0.5        # recurrence distance |z_{n+p} - z_n| accepted as a seed (z: angles, l/a)
    seed_return: 0.1      # ... and the shape's own return |k_{n+p} - k_n| / |k_n|, the closest
                          # returns' norm (at the orbits confirmed to period 3 the closest
                          # return was at most 3.2e-2);
                          # in the chaotic cells it leaves the few seeds that are near returns
    max_per_period: 3     # seeds tried per period (the closest three)
    divisor_margin: 3.0   # skip a period-p seed that is within 3x as close to recurring after a
                          # divisor of p (it would converge to that shorter orbit again)
    max_iter: 15          # Newton-Krylov-hookstep iterations per seed
    tol: 1.0e-9           # relative residual |P^p(z) - z| / |z| accepted as converged
    rtol: 1.0e-10         # integrator tolerance of the map (rtol = atol), tighter than the runs'
    jvp: tangent          # Jacobian-vector products: tangent (exact derivative of the discrete
                          # map) or fd (finite differences); docs/orbits.md, "The search"
    map_integrator: ndf   # the NDF with frozen steps: residuals, products and multipliers
                          # (docs/orbits.md, "The search"); rodas4's map costs about 9x more
    floquet_rtol: 1.0e-12 # the multipliers from a tighter map of their own
    fallback_iter: 4      # a frozen-map stage that stalls below 1e-4 goes on for 4 iterations
                          # on rodas4's map (its own products at 1e-8)
    floquet: 6            # leading Floquet multipliers per orbit
    floquet_tol: 1.0e-6   # their relative accuracy (ARPACK; each product integrates the orbit)
    near_miss_floquet: 3  # leading multipliers at the best failed iterate of each period that
                          # did not converge (residual below 2e-2): a near return's evidence
    min_period_tol: 1.0e-3  # points repeating after a divisor d of p within this make d the
                          # minimal period: on the frozen map each segment replays its own steps,
                          # so laps of one orbit differ (up to 2.2e-5 here: the period-2 orbit
                          # at sigma 1, mubar 4.47e5 solved as period 6); the bound of orbits
                          # across maps (filsim.orbits.search.ACROSS_MAPS_TOL)
    first_iter: 8         # iterations with shooting points at period ends only, before the
                          # points inside the period
    stall_iter: 3         # give up a stage whose residual fell less than 2x in 3 iterations
    relax_periods: 0      # the relaxed retry (docs/orbits.md, "Optional stages") is off: on the
                          # frozen map it collapses its trust region at once, on rodas4's it
                          # took 100 s per seed and converged none of 3 stalls tried
    # Two further stages, off here (docs/orbits.md, "Optional stages"); switching them
    # on reruns the cycle stage:
    # polish_iter: 2      # a period-end stage that ends within 100x of tol gets 2 iterations
                          # with the accurate map's Jacobian (the linear tail of the 1e-8 one)
    # picard_iter: 20     # then, below 1e-3: Newton-Picard iterations (Newton on the dominant
    # picard_basis: 6     # 6 Floquet directions, the flow's contraction on the rest)
    # extend_periods: 4400  # seed from the run plus 4400 more periods from its last state
    # periods: [3]        # solve only the seeds of these periods
    steps_per_period: 4   # shooting points per period (T/4 apart), which bound how much one
                          # segment amplifies perturbations and the integrator's error
    coarse_rtol: 1.0e-8   # map tolerance while |F|/|X| > coarse_tol
    coarse_tol: 1.0e-3
  points: []              # searches that go further than `search` at single grid points, e.g.
                          # - {sigma: 1.0, mubar: 1.67e+6, search: {p_max: 16}}
  orbit_point:            # fig. 3A-B: the grid point whose orbit is drawn (period 3 if one
    sigma: 0.75           # converged there). The paper's is sigma 1, mubar 1.67e6; why this
    mubar: 3.35e+5        # one: docs/orbits.md, "Period three"
  continuation:           # results/figures/continuation.png: one periodic orbit followed in
    sigma: 1.0            # mubar from `from` towards `to`, seeded from the run at (sigma, mubar)
    mubar: 1.67e+6        # extended by `extend` periods (the fig.-3 point's period-1 orbit, a
    period: 1             # saddle; what the run itself lives on: docs/orbits-fig3.md)
    extend: 4400
    from: 1.6199e+6
    to: 1.67e+6
    step: 0.0025          # fraction of `from`; a failed step is halved down to min_step
    min_step: 1.25e-4
    max_iter: 30
    floquet: 6
  straight:               # results/straight/sigma{sigma}/mubar{mubar}.nc: the straight chain, a
    orientations: 8       # fixed point at every orientation psi, at psi = k pi / 8 (about 20 s of
    rtol: 1.0e-12         # CPU per cell at N = 256), with its multipliers (Arnoldi, n_eig) for
    method: ndf           # table II's period-1 entries; the NDF's steps frozen, so that its
    n_eig: 6              # tangent is the map's exact derivative
  branches:               # results/branches/sigma{sigma}.nc: the period-1 orbits converged in a
                          # column followed along it by pseudo-arclength in ln mubar: those of
                          # its lowest row with one up through it, those of later rows that no
                          # branch passes one row down and up (rows_around 1), the straight
                          # fixed point skipped (a family over the orientation, where the
                          # arclength system is singular). Every branch is converged at each
                          # row it passes (a station); a row's orbit within station_tol 1e-3 of
                          # it there is on that branch. Each point takes the dense Jacobian of
                          # its segments (2N - 2 = 510 tangent directions): rodas4's tangent
                          # costs 0.54 s of CPU per direction and period at mubar 3.35e4, rtol
                          # 1e-10, the NDF's 6 ms (32 at once)
    map_integrator: ndf   # residuals, products and multipliers from the NDF with its steps
                          # frozen (one book of anchors over mubar, re-anchored at each point),
                          # as in the search: at sigma 1, mubar 9.57e5 it took 11 points in 238 s
                          # where rodas4's residuals with the NDF's products took 407 s, along
                          # the same branch (docs/orbits.md, "Branches")
    steps_per_period: 4   # shooting points T/4 apart, as in the search
    n_shoot: 4
    step: 0.02            # in ln mubar: 2 % of mubar, growing to max_step after easy steps
    max_step: 0.1
    locate_tol: 1.0e-3    # bisection of a bifurcation (arclength)
    switch_doublings: 1   # follow the doubled branch of a period doubling
    max_time_s: 600       # per branch: from a later row a branch mostly ends at its bounds within
                          # this; a bound keeps the column at 7-25 branches x 10 min
    rms_state: true       # the orbit's part of a step by its RMS over the 4 x 510 unknowns: in
                          # the Euclidean norm steps of 0.03 moved mubar by 0.1 % each at sigma
                          # 0.75, mubar 9.57e4 (|dz / d ln mubar| about 30); max_turn bounds the
                          # unweighted tangent's turn too (docs/orbits.md, "Branches")

# Local vs non-local (Rotne-Prager) drag at a few points (the paper's comparison).
drag_comparison:
  n_beads: 128            # fewer beads than the runs: the non-local product is O(N^2)
  periods: 400            # periods per run
  transient: 200          # period ends dropped before classifying
  method: ros34pw2        # W-method, valid with the approximate Jacobian of non-local drag
  rtol: 1.0e-6            # rtol = atol [length]
  points:
    - {mubar: 3.35e+5, sigma: 0.75}
    - {mubar: 3.35e+5, sigma: 1.0}
    - {mubar: 3.35e+5, sigma: 1.25}
    - {mubar: 1.67e+6, sigma: 0.75}
    - {mubar: 1.67e+6, sigma: 1.0}
    - {mubar: 1.67e+6, sigma: 1.25}
    - {mubar: 6.7e+6, sigma: 0.75}
    - {mubar: 6.7e+6, sigma: 1.0}
    - {mubar: 6.7e+6, sigma: 1.25}
