"""`mandelbulb bench`: GPU time against error, tables and sweeps."""
