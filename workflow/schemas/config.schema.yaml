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
        default: 2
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
required: [grid]
