"""JIGSAWS (App. "JIGSAWS"): the ratings loader and the per-expertise graph analysis."""
