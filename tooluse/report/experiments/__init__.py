"""One report module per experiment (its ``VIEW``): the records of that experiment to its
tables and figures. :mod:`tooluse.bench.catalogue` pairs each with its bench module."""
