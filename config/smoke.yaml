# Tiny end-to-end run of the whole workflow (CI): 16 beads, two points, two periods.
scene:
  filament:
    n_beads: 16
    length: 1.28
    bead_diameter: 0.005
  initial:
    perturbation:
      amplitude: 1.0e-3
  integrator:
    method: rodas4
    rtol: 1.0e-5
    atol: 1.0e-5

grid:
  mubar: [3.35e+4, 3.35e+5]
  sigma: [1.0]

runs:
  periods: 2

figures:
  max_shapes: 3
