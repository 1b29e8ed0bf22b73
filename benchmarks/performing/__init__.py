"""The performed-motion benchmark's parts (benchmarks/performed.py): the cached requests, the measures, the page."""
