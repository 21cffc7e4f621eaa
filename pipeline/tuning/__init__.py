"""Tuning the optimal washout with the genetic algorithm: objective, kernels, the GA, its
configuration and its report."""
