"""The ``rvq`` command line."""
