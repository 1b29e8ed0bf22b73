"""The physical-plausibility study (benchmarks/physical_plausibility.py): clips, cached stages, backends, report."""
