"""``tooluse report``: the thesis's tables and figures from a results store alone."""
