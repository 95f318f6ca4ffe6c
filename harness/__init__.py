"""The adxl-fmu harness: simulations, the paper's study, logs and comparisons (python -m harness)."""
