"""Design optimisation: problems, global searches, refinement, Pareto fronts."""
