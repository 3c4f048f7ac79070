$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Settings of the cranberry-bog workflow: config/config.yaml and config/sweep.yaml, merged, then any
  --configfile / --config given to snakemake. The Snakefile validates them with snakemake.utils.validate
  before any rule is defined; an unknown key is an error (a typo would otherwise be ignored).
type: object
additionalProperties: false
required: [scenes_dir, results_dir, cluster, sweep]

$defs:
  positive_list:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0}

properties:
  scenes_dir:
    type: string
    minLength: 1
    description: Folder of the scene folders (each with a scene.yaml), relative to the repository root.
  results_dir:
    type: string
    minLength: 1
    description: Folder every result goes into (results/<scene>/, figures/, logs/, bench/), relative to the repository root.

  cluster:
    type: object
    additionalProperties: false
    required: [sweep]
    description: The cluster scenes' model fit (rules/cluster.smk).
    properties:
      sweep:
        type: object
        additionalProperties: false
        required: [A, bond]
        description: >-
          The (A, Bo) grid of the fit's first step: one `cranberry simulate` job per combination, into
          <results>/<scene>/sweep/A<A>_Bo<Bo>/; the fit takes the points from the collected sweep.csv.
        properties:
          A:
            $ref: "#/$defs/positive_list"
            description: Morse well depths A (dimensionless, > 0).
          bond:
            $ref: "#/$defs/positive_list"
            description: Bond numbers Bo (dimensionless, > 0).

  sweep:
    type: object
    additionalProperties: false
    required: [n, A, bond, boom, t_end, seed, threads]
    description: >-
      The parameter sweep of the aggregation model (config/sweep.yaml, rules/simulate.smk, target `sweep`,
      not in the default run): every combination of the lists is one `cranberry simulate` run.
    properties:
      n:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1}
        description: Numbers of berries.
      A:
        $ref: "#/$defs/positive_list"
        description: Morse well depths A.
      bond:
        $ref: "#/$defs/positive_list"
        description: Bond numbers Bo.
      boom:
        type: array
        minItems: 1
        description: Boom schedules; a shrinking boom gives both `final` and `shrink_time`.
        items:
          type: object
          additionalProperties: false
          required: [name, radius]
          dependentRequired:
            final: [shrink_time]
            shrink_time: [final]
          properties:
            name:
              type: string
              pattern: "^[A-Za-z0-9_-]+$"
              description: Schedule name, the last part of a point's folder name (n150_A1_Bo10_<name>).
            radius: {type: number, exclusiveMinimum: 0, description: "Boom radius at t = 0, berry radii R."}
            final: {type: number, exclusiveMinimum: 0, description: "Final boom radius, R (linear shrink)."}
            shrink_time: {type: number, exclusiveMinimum: 0, description: "Shrink duration, viscous times tau."}
      t_end:
        type: number
        minimum: 0
        description: Duration of each run, viscous times tau.
      seed:
        type: integer
        description: Seed of the random dense placement of the berries.
      threads:
        type: integer
        minimum: 1
        description: Numba threads per run (points run in parallel instead).
