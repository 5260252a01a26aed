"""``shadeview batch``: a sweep manifest rendered by worker processes or a Dask cluster."""
