"""Parameter sweeps of the headless model, on local cores or a Dask cluster (docs/sweeps.md).

Pure core (no rclpy): :mod:`space` (grids and samples over the model's parameters),
:mod:`metrics` (named figures of one run, each with its unit), :mod:`tasks` (one run of the
``simulate`` scenario per configuration), :mod:`engine` (serial, local process pool or Dask
distributed), :mod:`table` (CSV / Parquet tables and plots), :mod:`paper` (the calibration's
uncertainty and the deviation map of the report).
"""
