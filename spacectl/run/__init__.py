"""Running: executors (threads, processes, Dask), recording a run into the store, sweeps expanded into
samples and executed, interrupts.
"""
