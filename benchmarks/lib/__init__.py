"""Helpers of the headline benchmarks: where results go and their provenance (common), the method
rows of the tables (rows), the clips the retargeting benchmarks run on (retarget_clips) and the
generation-quality measures (generation_metrics)."""
