"""Parameter sweeps (issue 13): a spec of inputs x backends x parameter settings, one task per run.

`spec` reads and validates SPEC.toml, `tasks` runs one headless run as a task,
`runner` runs the tasks on a local process pool or a Dask cluster, `outputs`
writes results.csv, the heatmap and the contact sheet. Nothing here imports Qt.
"""
