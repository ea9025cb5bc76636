"""The analysis layer: techniques' results, ideals, error metrics and the demo/run/chart commands.

Modules (imported on use): `result` (TechniqueResult), `metrics` (display-space 8-bit steps),
`registry` (load ``programs/<name>/technique.py``), `host` (full-screen passes on a Device),
`scene` (the built-in scene, ``scene_at``), `sh` (SH9 irradiance), `tonemap`, `filters`,
`runner`, and the CLI modules `demo_cli`, `run_cli`, `chart_cli`.
"""
