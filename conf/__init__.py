"""Hydra config groups and experiment presets, shipped as the package data of aofstsm.conf."""
