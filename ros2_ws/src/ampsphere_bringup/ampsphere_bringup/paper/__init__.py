"""The paper's experiments, run through the graph or on the model, and the report (no rclpy).

``experiments`` defines the six experiments (runs, analysis, checks against the paper),
``graph_runs`` flies a mission through ``ampsphere up`` into a bag, ``model_runs`` writes the
headless model's runs as bags of the same format, ``series`` reads bags back into arrays,
``report`` renders ``out/report.html``.
"""
