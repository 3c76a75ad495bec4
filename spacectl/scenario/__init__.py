"""Scenarios: extends chains, from:/scale: reuse, --set overrides, and resolving a scenario file against its
robot into a runnable Scenario (plant, model, reference, disturbance, controllers).
"""
