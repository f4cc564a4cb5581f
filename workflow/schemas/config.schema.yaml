$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  filsim workflow configuration, validated once when the DAG is built, with the
  defaults filled in. Where a library function also takes a section's settings,
  it holds the same defaults (tests/test_config_schema.py checks that they agree).
$defs:
  search:
    description: the settings of an orbit search, typed; `cycles.search` adds the defaults
    type: object
    additionalProperties: false
    properties:
      transient: {type: integer, minimum: 0}
      p_max: {type: integer, minimum: 1}
      threshold: {type: number, exclusiveMinimum: 0}
      max_per_period: {type: integer, minimum: 1}
      max_iter: {type: integer, minimum: 1}
      tol: {type: number, exclusiveMinimum: 0}
      rtol: {type: number, exclusiveMinimum: 0}
      jvp: {type: string, enum: [fd, tangent]}
      floquet: {type: integer, minimum: 0}
      floquet_tol: {type: number, exclusiveMinimum: 0}
      steps_per_period: {type: integer, minimum: 1}
      coarse_rtol: {type: [number, "null"], exclusiveMinimum: 0}
      coarse_tol: {type: number, exclusiveMinimum: 0}
      jvp_rtol: {type: [number, "null"], exclusiveMinimum: 0}
      stall_iter: {type: integer, minimum: 0}
      relax_periods: {type: integer, minimum: 0}
      divisor_margin: {type: number, minimum: 0}
      first_iter: {type: integer, minimum: 0}
      polish_iter: {type: integer, minimum: 0}
      picard_iter: {type: integer, minimum: 0}
      picard_basis: {type: integer, minimum: 1}
      extend_periods: {type: integer, minimum: 0}
      periods: {type: array, items: {type: integer, minimum: 1}, minItems: 1}
      jvp_integrator:
        description: >
          method of the Jacobian-vector products' map (ndf: its exact tangent, a
          fraction of rodas4's cost); null - the residual map's
        type: [string, "null"]
        enum: [ndf, rodas4, rodas3, null]
      map_integrator:
        description: >
          method of the search's map (ndf: the NDF with its steps frozen, smooth to
          round-off, for residuals, products and multipliers); null - rodas4
        type: [string, "null"]
        enum: [ndf, null]
      floquet_rtol:
        description: >
          map tolerance of the Floquet multipliers' products (rtol = atol); null - rtol
        type: [number, "null"]
        exclusiveMinimum: 0
      fallback_iter:
        description: >
          with map_integrator ndf, iterations on rodas4's map (the NDF's products) for a
          seed whose frozen-map period-end stage ends below 1e-4; null - none
        type: [integer, "null"]
        minimum: 1
      seed_return:
        description: >
          solve only the seeds whose shape returns within this relative distance after
          their period (|kappa_{n+p} - kappa_n| / |kappa_n|, the closest returns' norm);
          null - every seed
        type: [number, "null"]
        exclusiveMinimum: 0
      min_period_tol:
        description: >
          relative distance within which an orbit's points repeating after a divisor of
          its period make that divisor its minimal period; null - 1e-6
        type: [number, "null"]
        exclusiveMinimum: 0
      near_miss_floquet:
        description: >
          leading Floquet multipliers at the best failed iterate of each period that did
          not converge, where its residual is below 2e-2 (the evidence of a near
          return); null - none
        type: [integer, "null"]
        minimum: 1
type: object
additionalProperties: false
properties:
  scene:
    description: >
      base scene for every run; the grid values and the run length are set per
      point (filsim.scene.Scene.at_point). Every key is typed here; the defaults
      of keys left out are filsim.scene's (a test checks that the keys agree).
    type: object
    default: {}
    additionalProperties: false
    properties:
      filament:
        type: object
        additionalProperties: false
        properties:
          n_beads: {type: integer, minimum: 3}
          length: {type: number, exclusiveMinimum: 0}
          bead_diameter: {type: number, exclusiveMinimum: 0}
          mubar: {type: [number, "null"], exclusiveMinimum: 0}
          bending_modulus: {type: [number, "null"], exclusiveMinimum: 0}
          K: {type: number, exclusiveMinimum: 0}
          dim: {enum: [2, 3]}
          inextensible: {type: boolean}
      fluid:
        type: object
        additionalProperties: false
        properties:
          viscosity: {type: number, exclusiveMinimum: 0}
          drag: {enum: [local, rotne_prager]}
      flow:
        type: object
        additionalProperties: false
        properties:
          kind: {enum: [periodic_shear, steady_shear, none]}
          shear_rate: {type: number, exclusiveMinimum: 0}
          sigma: {type: number, exclusiveMinimum: 0}
      initial:
        type: object
        additionalProperties: false
        properties:
          kind: {enum: [straight, file]}
          file: {type: [string, "null"]}
          perturbation:
            type: object
            additionalProperties: false
            properties:
              mode: {type: integer, minimum: 0}
              amplitude: {type: number}
              noise: {type: number, minimum: 0}
              out_of_plane: {type: number}
              seed: {type: integer, minimum: 0}
      integrator:
        type: object
        additionalProperties: false
        properties:
          method: {type: string, description: "a name of filsim.integrate.METHODS (filsim methods)"}
          rtol: {type: number, minimum: 1.0e-14, maximum: 0.1}
          atol: {type: number, exclusiveMinimum: 0}
          max_steps: {type: integer, minimum: 1}
          first_step: {type: number, minimum: 0}
      record:
        type: object
        additionalProperties: false
        properties:
          periods: {type: integer, minimum: 0}
          samples_per_period: {type: integer, minimum: 0}
          observables:
            type: array
            items: {enum: [curvature, theta, energy, length, end_to_end, self_crossing]}
  grid:
    description: the (mubar, sigma) points of the phase diagram
    type: object
    additionalProperties: false
    properties:
      mubar:
        description: elasto-viscous numbers 8 pi eta S L^4 / B
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
      sigma:
        description: dimensionless frequencies omega / S
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
    required: [mubar, sigma]
  runs:
    type: object
    default: {}
    additionalProperties: false
    properties:
      periods:
        description: shear periods per grid-point run
        type: integer
        minimum: 1
        default: 600
  phases:
    description: >
      phase classification of each run (filsim.dynamics.phase_files.PHASE_DEFAULTS
      holds the same defaults)
    type: object
    default: {}
    additionalProperties: false
    properties:
      transient: {type: integer, minimum: 0, default: 200}
      tol: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
      max_period: {type: integer, minimum: 1, default: 64}
      straight_tol: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
      lyapunov_periods: {type: integer, minimum: 0, default: 0}
      lyapunov_eps:
        description: norm of the Lyapunov estimate's position perturbation over all beads [length]
        type: number
        exclusiveMinimum: 0
        default: 1.0e-3
  theta_map:
    description: the point of fig. 3C
    type: object
    default: {}
    additionalProperties: false
    properties:
      sigma: {type: number, exclusiveMinimum: 0, default: 0.75}
      mubar: {type: number, exclusiveMinimum: 0, default: 3.35e+5}
  phase_grid:
    description: >
      fig. 2A over table I's ranges, every point labelled by several runs
      (filsim.dynamics.phase_grid, filsim.dynamics.robustness)
    type: object
    default: {}
    additionalProperties: false
    properties:
      mubar:
        description: >
          grid.mubar and log-spaced values filling every gap wider than max_step
          decades, from start to stop
        type: object
        additionalProperties: false
        default: {start: 1.256e+4, stop: 8.37e+7, max_step: 0.2}
        properties:
          start: {type: number, exclusiveMinimum: 0}
          stop: {type: number, exclusiveMinimum: 0}
          max_step: {type: number, exclusiveMinimum: 0}
        required: [start, stop, max_step]
      sigma:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0]
      periods:
        description: periods per run (the base run goes long_factor times as far)
        type: integer
        minimum: 1
        default: 600
      integrator:
        description: integrator keys laid over scene.integrator for these runs and fig. 4's
        type: object
        default: {}
        additionalProperties: false
        properties:
          method: {type: string}
          rtol: {type: number, exclusiveMinimum: 0}
          atol: {type: number, exclusiveMinimum: 0}
      long_factor:
        description: the long label judges the base run continued to long_factor x periods (1 none)
        type: integer
        minimum: 1
        default: 2
      lyapunov_periods:
        description: Lyapunov estimate of the base label (phases.lyapunov_eps), 0 skips it
        type: integer
        minimum: 0
        default: 0
      variants:
        description: runs with one thing changed, by name (base and long are reserved)
        type: object
        default: {}
        additionalProperties:
          type: object
          additionalProperties: false
          minProperties: 1
          properties:
            n_beads: {type: integer, minimum: 3}
            tol_factor: {type: number, exclusiveMinimum: 0}
            set:
              description: dotted scene overrides, e.g. initial.perturbation.noise
              type: object
              minProperties: 1
      tolerance_study:
        description: labels and orbit Theta between each tolerance and the next (filsim.dynamics.tolerance)
        type: object
        default: {}
        additionalProperties: false
        properties:
          tolerances:
            type: array
            minItems: 2
            items: {type: number, exclusiveMinimum: 0}
            default: [1.0e-5, 1.0e-6, 1.0e-7, 1.0e-8]
          theta_target:
            description: largest move of orbit Theta accepted between a tolerance and the next [rad]
            type: number
            exclusiveMinimum: 0
            default: 1.0e-3
          points:
            type: array
            minItems: 1
            default: [{sigma: 0.75, mubar: 3.35e+5}]
            items:
              type: object
              additionalProperties: false
              properties:
                sigma: {type: number, exclusiveMinimum: 0}
                mubar: {type: number, exclusiveMinimum: 0}
              required: [sigma, mubar]
  batching:
    description: >
      short runs several to a job: runs share a job when they share a variant
      and sigma and their mubar lies in one bin of a fixed width in log10 mubar
    type: object
    default: {}
    additionalProperties: false
    properties:
      runs_per_job: {type: integer, minimum: 1, default: 8}
      phase_grid_bin_decades: {type: number, exclusiveMinimum: 0, default: 1.0}
      bifurcation_bin_decades: {type: number, exclusiveMinimum: 0, default: 0.05}
  bifurcation:
    description: >
      the log-spaced mubar range of fig. 4 and its zoom, run with phase_grid's
      integrator and periods
    type: object
    default: {}
    additionalProperties: false
    properties:
      sigma: {type: number, exclusiveMinimum: 0, default: 0.75}
      mubar:
        type: object
        additionalProperties: false
        default: {start: 3.35e+4, stop: 3.35e+7, num: 400}
        properties:
          start: {type: number, exclusiveMinimum: 0}
          stop: {type: number, exclusiveMinimum: 0}
          num: {type: integer, minimum: 1}
        required: [start, stop, num]
      zoom:
        description: a denser range around a window
        type: object
        additionalProperties: false
        default: {start: 3.0e+5, stop: 4.0e+5, num: 200}
        properties:
          start: {type: number, exclusiveMinimum: 0}
          stop: {type: number, exclusiveMinimum: 0}
          num: {type: integer, minimum: 1}
        required: [start, stop, num]
      window:
        description: the periodic window the zoom locates
        type: object
        additionalProperties: false
        default: {period: 3, near: 3.35e+5}
        properties:
          period: {type: integer, minimum: 1}
          near: {type: number, exclusiveMinimum: 0}
        required: [period, near]
      keep: {type: integer, minimum: 1, default: 100, description: period ends drawn per mubar}
      return_maps: {type: integer, minimum: 1, default: 4, description: complex points of the return-map figure}
  cycles:
    description: periodic orbits of the period map (filsim.orbits.run_files.cycles_run_to_file)
    type: object
    default: {}
    additionalProperties: false
    properties:
      search:
        description: >
          the orbit search of every grid point (filsim.orbits.run_files.SEARCH_DEFAULTS
          holds the same defaults)
        $ref: "#/$defs/search"
        default: {}
        properties:
          transient: {default: 200}
          p_max: {default: 3}
          threshold: {default: 0.5}
          max_per_period: {default: 1}
          max_iter: {default: 15}
          tol: {default: 1.0e-9}
          rtol: {default: 1.0e-10}
          jvp: {default: tangent}
          floquet: {default: 6}
          floquet_tol: {default: 1.0e-6}
          steps_per_period: {default: 1}
          coarse_rtol: {default: null}
          coarse_tol: {default: 1.0e-3}
          jvp_rtol: {default: null}
          stall_iter: {default: 0}
          relax_periods: {default: 0}
          divisor_margin: {default: 0.0}
          first_iter: {default: 5}
          # polish_iter, picard_iter, picard_basis, extend_periods, periods,
          # jvp_integrator, map_integrator, floquet_rtol, fallback_iter, seed_return,
          # near_miss_floquet and min_period_tol have no default: left out they are off, and the
          # params of searches made
          # before they existed stay unchanged (so those are not rerun)
      points:
        description: per-point search settings laid over `search` (filsim.workflow.cycles_params)
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [sigma, mubar, search]
          properties:
            sigma: {type: number, exclusiveMinimum: 0}
            mubar: {type: number, exclusiveMinimum: 0}
            search: {$ref: "#/$defs/search", minProperties: 1}
      orbit_point:
        type: object
        default: {}
        additionalProperties: false
        properties:
          sigma: {type: number, exclusiveMinimum: 0, default: 1.0}
          mubar: {type: number, exclusiveMinimum: 0, default: 1.67e+6}
      continuation:
        description: >
          one orbit followed in mubar to where it ends (filsim.orbits.run_files.continuation_to_file;
          its CONTINUATION_DEFAULTS holds the same defaults)
        type: object
        additionalProperties: false
        required: [sigma, mubar, period, from, to]
        properties:
          sigma: {type: number, exclusiveMinimum: 0}
          mubar: {type: number, exclusiveMinimum: 0}
          period: {type: integer, minimum: 1}
          from: {type: number, exclusiveMinimum: 0}
          to: {type: number, exclusiveMinimum: 0}
          step: {type: number, exclusiveMinimum: 0, default: 0.01}
          min_step: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
          seed_rank: {type: integer, minimum: 0, default: 0}
          transient: {type: integer, minimum: 0, default: 200}
          extend: {type: integer, minimum: 0, default: 0}
          divisor_margin: {type: number, minimum: 0, default: 3.0}
          rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-10}
          jvp_rtol: {type: [number, "null"], minimum: 0, default: 1.0e-8}
          tol: {type: number, exclusiveMinimum: 0, default: 1.0e-9}
          max_iter: {type: integer, minimum: 1, default: 20}
          floquet: {type: integer, minimum: 0, default: 4}
          steps_per_period: {type: integer, minimum: 1, default: 1}
      straight:
        description: >
          the straight fixed point of every grid cell at evenly spaced orientations, with its
          Floquet multipliers, for table II's period-1 entries
          (filsim.orbits.straight.straight_to_file; its STRAIGHT_DEFAULTS holds the same defaults)
        type: object
        default: {}
        additionalProperties: false
        properties:
          orientations: {type: integer, minimum: 1, default: 8}
          rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-12}
          method: {type: string, enum: [ndf], default: ndf}
          n_eig: {type: integer, minimum: 2, default: 6}
      branches:
        description: >
          every period-1 orbit converged at the smallest mubar of each sigma column followed up
          the column by pseudo-arclength (filsim.orbits.grid_branches.branches_to_file; its
          BRANCH_DEFAULTS holds the same defaults); absent: not run
        type: object
        additionalProperties: false
        properties:
          rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-10}
          tol: {type: number, exclusiveMinimum: 0, default: 1.0e-9}
          max_iter: {type: integer, minimum: 1, default: 20}
          step: {type: number, exclusiveMinimum: 0, default: 0.02}
          min_step: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
          max_step: {type: number, exclusiveMinimum: 0, default: 0.1}
          max_turn: {type: number, exclusiveMinimum: 0, default: 0.3}
          locate_tol: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
          max_points: {type: integer, minimum: 1, default: 300}
          max_time_s:
            description: wall time per branch at most [s] (null - no bound)
            type: [number, "null"]
            exclusiveMinimum: 0
            default: null
          steps_per_period: {type: integer, minimum: 1, default: 1}
          n_shoot: {type: integer, minimum: 1, default: 1}
          switch_doublings: {type: integer, minimum: 0, default: 0}
          below: {type: number, minimum: 0, maximum: 1, default: 0.5}
          above: {type: number, minimum: 0, default: 0.0}
          duplicate_tol: {type: number, minimum: 0, default: 1.0e-6}
          jvp_integrator:
            description: >
              method of the products and dense Jacobians (ndf: its exact tangent, with
              rodas4's residuals); null - rodas4's tangent
            type: [string, "null"]
            enum: [ndf, null]
            default: null
          map_integrator:
            description: >
              method of residuals, products and multipliers alike (ndf: the NDF with its
              steps frozen, one book of anchors over mubar, re-anchored at every point;
              takes no jvp_integrator); null - rodas4's residuals
            type: [string, "null"]
            enum: [ndf, null]
            default: null
          rms_state:
            description: >
              the orbit's part of the arclength by its root mean square over the shooting
              unknowns (filsim.orbits.arclength.ArclengthSettings.rms_state)
            type: boolean
            default: false
          rows_around:
            description: >
              grid rows down and up from its row that a branch started at a later row
              is followed (the lowest row's orbits go up through the column); null -
              every branch may cover the whole column
            type: [integer, "null"]
            minimum: 1
            default: 1
          reach_tol:
            description: >
              relative distance from an earlier branch (interpolated at its mubar) within
              which a row's orbit counts as on it and starts no branch of its own, where
              the branch has no station at the row (distinct period-1 orbits of one cell
              were found 1.7 % apart)
            type: number
            exclusiveMinimum: 0
            default: 5.0e-3
          station_tol:
            description: >
              relative distance from a branch's own orbit converged at the row (its
              station there) within which a row's orbit is that orbit (the bound of one
              orbit across maps, filsim.orbits.search.ACROSS_MAPS_TOL); reach_tol
              stands in where the branch has no station at the row
            type: number
            exclusiveMinimum: 0
            default: 1.0e-3
  drag_comparison:
    description: local vs Rotne-Prager drag at a few points (filsim.studies.drag.drag_comparison_to_file)
    type: object
    additionalProperties: false
    default:
      n_beads: 128
      periods: 400
      transient: 200
      method: ros34pw2
      rtol: 1.0e-6
      points: [{mubar: 3.35e+5, sigma: 1.0}]
    properties:
      n_beads: {type: integer, minimum: 3}
      periods: {type: integer, minimum: 1}
      transient: {type: integer, minimum: 0}
      method: {type: string, enum: [ros34pw2, cash_karp]}
      rtol: {type: number, exclusiveMinimum: 0}
      points:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          properties:
            mubar: {type: number, exclusiveMinimum: 0}
            sigma: {type: number, exclusiveMinimum: 0}
          required: [mubar, sigma]
  figures:
    type: object
    default: {}
    additionalProperties: false
    properties:
      max_shapes:
        description: number of period ends drawn in a shapes figure
        type: integer
        minimum: 1
        default: 6
  bench:
    description: >
      benchmark studies (filsim.studies.bench.run_study; its BENCH_DEFAULTS holds
      the same defaults)
    type: object
    default: {}
    additionalProperties: false
    properties:
      work_precision:
        type: object
        additionalProperties: false
        properties:
          cases:
            type: array
            minItems: 1
            items:
              type: object
              additionalProperties: false
              properties:
                mubar: {type: number, exclusiveMinimum: 0}
                sigma: {type: number, exclusiveMinimum: 0, default: 1.0}
                warm_periods: {type: integer, minimum: 0, default: 0}
                drag: {type: string, enum: [local, rotne_prager], default: local}
                n_beads: {type: integer, minimum: 3}
              required: [mubar]
          methods: {type: array, minItems: 1, items: {type: string}}
          tolerances: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
          method_tolerances:
            type: object
            additionalProperties: {type: array, items: {type: number, exclusiveMinimum: 0}}
          repeats: {type: integer, minimum: 1, default: 3}
          budget_s: {type: number, exclusiveMinimum: 0, default: 60}
        required: [cases, methods, tolerances]
      spatial:
        type: object
        additionalProperties: false
        properties:
          mubar: {type: number, exclusiveMinimum: 0}
          sigma: {type: number, exclusiveMinimum: 0, default: 1.0}
          n_beads: {type: array, minItems: 1, items: {type: integer, minimum: 3}}
          methods: {type: array, minItems: 1, items: {type: string}}
          tol: {type: number, exclusiveMinimum: 0}
          repeats: {type: integer, minimum: 1, default: 3}
          reference:
            description: method of the tight reference runs (null - rodas4, ros34pw2 for non-local drag)
            type: [string, "null"]
            default: null
          reference_max_beads:
            description: no reference (and no error) above this N; null - every N
            type: [integer, "null"]
            minimum: 3
            default: null
          fit_min_beads:
            description: the cost exponent is fitted from this N up
            type: integer
            minimum: 3
            default: 64
        required: [mubar, n_beads, tol]
      profile:
        description: where a step's time goes (filsim.studies.profile)
        type: object
        additionalProperties: false
        properties:
          mubar: {type: number, exclusiveMinimum: 0}
          sigma: {type: number, exclusiveMinimum: 0, default: 1.0}
          n_beads: {type: integer, minimum: 3}
          tol: {type: number, exclusiveMinimum: 0}
          method: {type: string, default: ndf}
          warm_periods: {type: integer, minimum: 0, default: 3}
          repeats: {type: integer, minimum: 1, default: 5}
          loops: {type: integer, minimum: 1, default: 2000}
        required: [mubar, tol]
      stiffness:
        type: object
        additionalProperties: false
        properties:
          mubar: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
          sigma: {type: number, exclusiveMinimum: 0, default: 1.0}
          methods: {type: array, minItems: 1, items: {type: string}}
          tol: {type: number, exclusiveMinimum: 0}
          warm_periods: {type: integer, minimum: 0, default: 3}
          budget_s: {type: number, exclusiveMinimum: 0, default: 60}
        required: [mubar, methods, tol]
  tracers:
    description: the mixing study (filsim.mixing.run_mixing; paper III.C, fig. 5)
    type: object
    default: {}
    additionalProperties: false
    properties:
      mubar:
        description: elasto-viscous number of the study (null keeps the base scene's)
        type: [number, "null"]
        exclusiveMinimum: 0
        default: 6.7e+7
      sigma:
        description: omega / S of the study (null keeps the base scene's)
        type: [number, "null"]
        exclusiveMinimum: 0
        default: 0.75
      initial:
        description: run file whose last state starts the spin-up (null; the scene's shape)
        type: [string, "null"]
        default: null
      spin_up_periods: {type: integer, minimum: 0, default: 50}
      periods: {type: integer, minimum: 1, default: 1024}
      n_rings: {type: integer, minimum: 1, default: 16}
      per_ring: {type: integer, minimum: 1, default: 64}
      r_min: {type: number, minimum: 0, default: 0.01}
      r_max: {type: number, exclusiveMinimum: 0, default: 0.16}
      offset: {type: number, default: 0.02}
      rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-6}
      atol: {type: number, exclusiveMinimum: 0, default: 1.0e-8}
      norm: {enum: [max, rms], default: max}
      controller: {enum: [predictive, standard], default: predictive}
      substep_fraction: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.01}
      lyapunov: {type: boolean, default: true}
      seed: {type: integer, minimum: 0, default: 0}
      n_groups: {type: integer, minimum: 1, default: 8}
      n_blocks: {type: integer, minimum: 1, default: 4}
      confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.95}
      tail_k_min: {type: integer, minimum: 2, default: 100}
      gof_samples: {type: integer, minimum: 0, default: 50}
      state_block_periods: {type: integer, minimum: 1, default: 32}
      snapshot_periods:
        type: array
        items: {type: integer, minimum: 0}
        default: [8, 128]
      points:
        description: >
          the same study at more points, each with its own files
          (filsim.mixing.study.mixing_points; left out: none); initial defaults to
          null here
        type: array
        items:
          type: object
          additionalProperties: false
          properties:
            sigma: {type: number, exclusiveMinimum: 0}
            mubar: {type: number, exclusiveMinimum: 0}
            initial: {type: [string, "null"]}
          required: [sigma, mubar]
      bench:
        description: rule tracers_bench (filsim.mixing.bench; keys left out take its defaults)
        type: object
        additionalProperties: false
        properties:
          periods: {type: integer, minimum: 1, default: 2}
          warm_periods: {type: integer, minimum: 0, default: 2}
          velocity_repeats: {type: integer, minimum: 1, default: 20}
          cases:
            type: array
            items:
              type: object
              additionalProperties: false
              properties:
                controller: {enum: [predictive, standard]}
                substep_fraction: {type: number, minimum: 0, exclusiveMaximum: 1}
                threads: {type: integer, minimum: 1}
  publish:
    description: >
      the snapshot of small results tables that rule publish writes (CSV and
      Markdown with their provenance; docs/results is committed)
    type: object
    default: {}
    additionalProperties: false
    properties:
      dir:
        description: folder of the snapshot, relative to the project root
        type: string
        minLength: 1
        default: docs/results
required: [grid]
