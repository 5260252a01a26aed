"""``shadeview batch``: a sweep manifest rendered by worker processes or a Dask cluster."""

MAX_JOBS = 1_000_000  # the default limit of a batch's job count, checked before anything runs; --max-jobs raises it
