"""The search wing: the optimisers every kind of problem uses; it imports only the core.

Population evaluation (`population`), differential evolution and the GA with restarts
(`evolution`, `pymoo_state`), Sobol points and grids (`sampling`), the compass search
(`pattern`), Box's complex method (`complex`), NSGA-II fronts (`nsga2`), target-by-target
polishing of a front (`targets`), the global and finishing stages (`global_stages`,
`finishing`) and what every IPOPT refinement shares (`ipopt`).
"""
