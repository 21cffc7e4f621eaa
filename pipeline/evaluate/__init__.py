"""Measuring cueing on the delivered motion: one flight compared across algorithms, the batch
evaluation of a matrix of flights on Dask, its report, and the OMCT run."""
