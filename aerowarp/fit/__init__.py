"""Fitting the model to data: the run executor and its cache, sweeps and calibration."""
