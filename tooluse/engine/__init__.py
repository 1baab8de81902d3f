"""The engine layer: a task compiled into its constraint graph and registry
(:mod:`~tooluse.engine.compile`), the search both built-in engines share
(:mod:`~tooluse.engine.search`: drawing the grasp, tool pose, action
(:mod:`~tooluse.engine.action`) and paths (:mod:`~tooluse.engine.connect`), checking each
constraint when what it reads is assigned), the engines themselves and the ``tooluse.engines``
entry points (:mod:`~tooluse.engine.engines`), the re-check of a plan
(:mod:`~tooluse.engine.recheck`), solving a task end to end (:mod:`~tooluse.engine.solve`)
and plan.json (:mod:`~tooluse.engine.plan_file`)."""
