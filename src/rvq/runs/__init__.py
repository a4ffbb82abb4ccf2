"""Run machinery: one seed's run on either engine, the fan-out of seeds, kernel warm-up, output folders.

Below rvq.experiments: it takes an experiment's config duck-typed (each module says what it reads).
"""
