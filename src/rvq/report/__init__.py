"""Reports and plots of output folders: summaries over seeds, figures, the report document.

Below rvq.experiments: it reads output folders and summaries, never an experiment's config class.
"""
