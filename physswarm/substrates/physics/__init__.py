"""The continuous substrate: Ishida's controller on disk modules in a Pymunk world.

One module per concept: `space` (bodies, walls, batched state), `joints` (magnetic bonds),
`sensing` (the per-face view from contacts, light), `motion` (pivot moves, dormant walk),
`substrate` (one control step, tying them together), `stability` (the integrator's limits on
the physics keys).
"""
