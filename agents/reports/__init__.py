"""Reports: HTML pages, plots and TensorBoard scalars read back from records.

Reports read JSON and run directories only: they import the record formats
(``agents.run_log.record``, ``agents.evaluation.stats``), the plan's data model and SVG rendering
(``planners``), and the foundation — never the env, the policies, torch or the hardware.
"""
