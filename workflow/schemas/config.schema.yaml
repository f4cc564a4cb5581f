$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  filsim workflow configuration. The `scene` section is a filsim scene
  (filament, fluid, flow, initial, integrator, record); its keys and defaults
  are those of filsim.scene and are validated there when the DAG is built.
type: object
additionalProperties: false
properties:
  scene:
    description: base scene for every run; grid values and run length are set per point
    type: object
    default: {}
    additionalProperties: false
    properties:
      filament: {type: object}
      fluid: {type: object}
      flow: {type: object}
      initial: {type: object}
      integrator: {type: object}
      record: {type: object}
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
    description: phase classification of each run (filsim.phases.classify)
    type: object
    default: {}
    additionalProperties: false
    properties:
      transient: {type: integer, minimum: 0, default: 200}
      tol: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
      max_period: {type: integer, minimum: 1, default: 64}
      straight_tol: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
      lyapunov_periods: {type: integer, minimum: 0, default: 0}
      lyapunov_eps: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
  theta_map:
    description: the point of fig. 3C
    type: object
    default: {}
    additionalProperties: false
    properties:
      sigma: {type: number, exclusiveMinimum: 0, default: 0.75}
      mubar: {type: number, exclusiveMinimum: 0, default: 3.35e+5}
  bifurcation:
    description: the log-spaced mubar range of fig. 4
    type: object
    default: {}
    additionalProperties: false
    properties:
      sigma: {type: number, exclusiveMinimum: 0, default: 0.75}
      mubar:
        type: object
        additionalProperties: false
        default: {start: 3.35e+4, stop: 3.35e+7, num: 40}
        properties:
          start: {type: number, exclusiveMinimum: 0}
          stop: {type: number, exclusiveMinimum: 0}
          num: {type: integer, minimum: 1}
        required: [start, stop, num]
      keep: {type: integer, minimum: 1, default: 100}
  cycles:
    description: periodic orbits of the period map (filsim.pipeline.cycles_run_to_file)
    type: object
    default: {}
    additionalProperties: false
    properties:
      search:
        type: object
        default: {}
        additionalProperties: false
        properties:
          transient: {type: integer, minimum: 0, default: 200}
          p_max: {type: integer, minimum: 1, default: 3}
          threshold: {type: number, exclusiveMinimum: 0, default: 0.5}
          max_per_period: {type: integer, minimum: 1, default: 1}
          max_iter: {type: integer, minimum: 1, default: 15}
          tol: {type: number, exclusiveMinimum: 0, default: 1.0e-9}
          rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-10}
          jvp: {type: string, enum: [fd, tangent], default: fd}
          floquet: {type: integer, minimum: 0, default: 6}
          floquet_tol: {type: number, exclusiveMinimum: 0, default: 1.0e-6}
          steps_per_period: {type: integer, minimum: 1, default: 1}
          coarse_rtol: {type: [number, "null"], exclusiveMinimum: 0, default: null}
          coarse_tol: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
          jvp_rtol: {type: [number, "null"], exclusiveMinimum: 0, default: null}
          stall_iter: {type: integer, minimum: 0, default: 0}
          relax_periods: {type: integer, minimum: 0, default: 0}
          # no defaults: a key left out keeps the params (and the results) of
          # searches made before it existed
          polish_iter: {type: integer, minimum: 0}
          picard_iter: {type: integer, minimum: 0}
          picard_basis: {type: integer, minimum: 1}
          extend_periods: {type: integer, minimum: 0}
          periods: {type: array, items: {type: integer, minimum: 1}, minItems: 1}
          divisor_margin: {type: number, minimum: 0, default: 0.0}
          first_iter: {type: integer, minimum: 0, default: 5}
      points:
        description: per-point search settings laid over `search` (filsim.pipeline.cycles_params)
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [sigma, mubar, search]
          properties:
            sigma: {type: number, exclusiveMinimum: 0}
            mubar: {type: number, exclusiveMinimum: 0}
            search: {type: object, minProperties: 1}
      orbit_point:
        type: object
        default: {}
        additionalProperties: false
        properties:
          sigma: {type: number, exclusiveMinimum: 0, default: 1.0}
          mubar: {type: number, exclusiveMinimum: 0, default: 1.67e+6}
      continuation:
        description: one orbit followed in mubar to where it ends (filsim.pipeline.continuation_to_file)
        type: object
        additionalProperties: false
        required: [sigma, mubar, period, from, to]
        properties:
          sigma: {type: number, exclusiveMinimum: 0}
          mubar: {type: number, exclusiveMinimum: 0}
          period: {type: integer, minimum: 1}
          from: {type: number, exclusiveMinimum: 0}
          to: {type: number, exclusiveMinimum: 0}
          step: {type: number, exclusiveMinimum: 0}
          min_step: {type: number, exclusiveMinimum: 0}
          seed_rank: {type: integer, minimum: 0}
          transient: {type: integer, minimum: 0}
          extend: {type: integer, minimum: 0}
          divisor_margin: {type: number, minimum: 0}
          rtol: {type: number, exclusiveMinimum: 0}
          jvp_rtol: {type: [number, "null"], minimum: 0}
          tol: {type: number, exclusiveMinimum: 0}
          max_iter: {type: integer, minimum: 1}
          floquet: {type: integer, minimum: 0}
          steps_per_period: {type: integer, minimum: 1}
  drag_comparison:
    description: local vs Rotne-Prager drag at a few points (filsim.pipeline.drag_comparison_to_file)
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
    description: benchmark studies (see filsim.bench.run_study)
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
          n_beads: {type: array, minItems: 1, items: {type: integer, minimum: 3}}
          methods: {type: array, minItems: 1, items: {type: string}}
          tol: {type: number, exclusiveMinimum: 0}
          repeats: {type: integer, minimum: 1, default: 3}
        required: [mubar, n_beads, tol]
      stiffness:
        type: object
        additionalProperties: false
        properties:
          mubar: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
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
      periods: {type: integer, minimum: 1, default: 128}
      n_rings: {type: integer, minimum: 1, default: 16}
      per_ring: {type: integer, minimum: 1, default: 64}
      r_min: {type: number, minimum: 0, default: 0.01}
      r_max: {type: number, exclusiveMinimum: 0, default: 0.16}
      offset: {type: number, default: 0.02}
      rtol: {type: number, exclusiveMinimum: 0, default: 1.0e-6}
      atol: {type: number, exclusiveMinimum: 0, default: 1.0e-8}
      norm: {enum: [max, rms], default: max}
      msd_q_min: {type: [integer, "null"], minimum: 1, default: null}
      msd_q_max: {type: [integer, "null"], minimum: 2, default: null}
      n_boot: {type: integer, minimum: 0, default: 200}
      tail_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1}
      seed: {type: integer, minimum: 0, default: 0}
      snapshot_period: {type: integer, minimum: 0, default: 8}
required: [grid]
