"""Whole-body check: a Unitree G1 in MuJoCo walks safegait's plans (see README.md).

`python -m safegait.mujoco walk SCENARIO --robot g1 --out DIR`; `run.run_scenario` from Python.
"""
