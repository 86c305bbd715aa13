"""The cable rehabilitator's wing of the optimiser (Mustafa et al.): it imports the core and the
search wing, never the exoskeleton's wing.

The workspace problem and its defaults (`problem`), its part of the schema (`schema`), the task
of poses (`task`, `poses`), its NLP (`nlp`) and stages (`task_stages`), the polish of WMI-GSCI
fronts (`front`) and the configuration study's optimisation (`configurations`).
"""
