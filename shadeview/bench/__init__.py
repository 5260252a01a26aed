"""``shadeview bench``: run time against error, what skipping saves, host-side costs."""
